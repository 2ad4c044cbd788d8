#include "harness/episode/expert_policy.h"

#include <nlohmann/json.hpp>

#include "harness/episode/expert_agent.h"
#include "harness/episode/run.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::episode {
namespace {

using nlohmann::json;

struct HistoryCall {
  std::string name, arguments;
};

// Returns the recorded calls in order, then the expert's own: `next` receives the expert's answer
// to the first turn past the history.
class ReplayingExpert : public agent::Agent {
 public:
  ReplayingExpert(std::unique_ptr<agent::Agent> expert, std::vector<HistoryCall> history,
                  agent::Turn* next)
      : expert_(std::move(expert)), history_(std::move(history)), next_(next) {}
  void Begin(const agent::EpisodeStart& start) override { expert_->Begin(start); }
  agent::Turn Next() override {
    agent::Turn own = expert_->Next();
    if (calls_ >= history_.size()) {
      *next_ = own;
      agent::Turn stop;
      stop.kind = agent::Turn::Kind::kDone;
      return stop;
    }
    agent::Turn t;
    t.call.name = history_[calls_].name;
    t.call.arguments_json = history_[calls_].arguments;
    ++calls_;
    return t;
  }
  void Observe(const agent::ToolCall& call, const agent::Observation& o) override {
    expert_->Observe(call, o);
  }
  void Notify(const std::string& message) override { expert_->Notify(message); }

 private:
  std::unique_ptr<agent::Agent> expert_;
  std::vector<HistoryCall> history_;
  size_t calls_ = 0;
  agent::Turn* next_;
};

std::string ContentText(const json& content) {
  if (content.is_string()) return content.get<std::string>();
  std::string out;
  if (content.is_array()) {
    for (const auto& part : content) {
      if (part.value("type", "") == "text") out += part.value("text", "");
    }
  }
  return out;
}

agent::vlm::MockReply Error(int status, const std::string& message) {
  agent::vlm::MockReply r;
  r.status = status;
  r.body = json{{"error", {{"message", message}, {"type", "invalid_request_error"}}}}.dump();
  return r;
}

}  // namespace

struct ExpertPolicy::Impl {
  tasks::Suite suite;
  std::string marker, model;
  sim::World world;
  sim::Renderer renderer;
  perception::SemanticMap map;
  Impl(tasks::Suite s, const std::string& map_spec, std::string m, std::string mod)
      : suite(std::move(s)),
        marker(std::move(m)),
        model(std::move(mod)),
        world(scenes::BuildScene(scenes::LoadBuiltinScene(suite.env))),
        renderer(world),
        map(map_spec == "gt" ? perception::BuildGroundTruthMap(world.scene())
                             : perception::LoadSemanticMap(
                                   map_spec == "noisy"
                                       ? DataDir() + "/maps/" + suite.env + "_noisy.json"
                                       : map_spec,
                                   world.scene())) {}
};

ExpertPolicy::ExpertPolicy(tasks::Suite suite, std::string map, std::string completion_marker,
                           std::string model)
    : impl_(std::make_unique<Impl>(std::move(suite), map, std::move(completion_marker),
                                   std::move(model))) {}
ExpertPolicy::~ExpertPolicy() = default;

agent::vlm::MockReply ExpertPolicy::Respond(const std::string& request_body) {
  std::lock_guard<std::mutex> lock(mutex_);
  json request;
  try {
    request = json::parse(request_body);
  } catch (const json::exception&) {
    return Error(400, "the request body is not JSON");
  }
  const json messages = request.value("messages", json::array());
  // The task: the first user message names it.
  const tasks::Task* task = nullptr;
  for (const auto& m : messages) {
    if (m.value("role", "") != "user") continue;
    const std::string text = ContentText(m.value("content", json()));
    for (const auto& t : impl_->suite.tasks) {
      if (text.find(t.prompt) != std::string::npos) task = &t;
    }
    break;
  }
  if (task == nullptr) return Error(400, "no task of suite " + impl_->suite.name + " in the prompt");
  std::vector<HistoryCall> history;
  for (const auto& m : messages) {
    if (m.value("role", "") != "assistant" || !m.contains("tool_calls")) continue;
    const json& calls = m["tool_calls"];
    if (!calls.is_array() || calls.empty()) continue;
    const json& f = calls[0].value("function", json::object());
    const json args = f.value("arguments", json("{}"));
    history.push_back({f.value("name", ""), args.is_string() ? args.get<std::string>() : args.dump()});
  }
  RunnerOptions options;
  options.mode = "polar";
  for (const auto& tool : request.value("tools", json::array())) {
    if (tool.value("function", json::object()).value("name", "") ==
        "get_robot_centric_map_with_objects") {
      options.mode = "robot_centric";
    }
  }
  agent::Turn next;
  next.kind = agent::Turn::Kind::kDone;
  Workbench bench{impl_->world, impl_->renderer, impl_->map};
  RunEpisode(
      *task, bench,
      [&](const EpisodeView& view) {
        return std::make_unique<ReplayingExpert>(MakeExpertAgent(view), history, &next);
      },
      options, nullptr);
  std::vector<agent::vlm::MockToolCall> calls;
  std::string text;
  if (next.kind == agent::Turn::Kind::kToolCall) {
    calls.push_back({"call_" + std::to_string(history.size() + 1), next.call.name,
                     next.call.arguments_json});
    text = next.call.reasoning;
  } else {
    const std::string message = impl_->marker + ": every part of the task is done.";
    calls.push_back({"call_" + std::to_string(history.size() + 1), "ask_or_notify_human",
                     json{{"reasoning", "the task is complete"}, {"message", message}}.dump()});
  }
  return agent::vlm::MakeChatReply(impl_->model, text, calls, "", true, 1000, 50);
}

}  // namespace horti::episode
