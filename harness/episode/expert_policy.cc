#include "harness/episode/expert_policy.h"

#include <algorithm>
#include <condition_variable>
#include <list>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.h"
#include "harness/episode/expert_factory.h"
#include "harness/episode/run.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::episode {
namespace {

using nlohmann::json;

struct HistoryCall {
  std::string name, arguments;
  bool operator==(const HistoryCall& o) const { return name == o.name && arguments == o.arguments; }
};

// One conversation kept live: a thread runs the episode in its own world through the same runner
// as the client's, feeding the expert's agent the calls the client executed, and pauses at the
// turn after the last of them with the expert's answer. The next request of the conversation
// resumes it, so an episode costs one run whatever its length (a fresh replay per request would
// cost quadratically). Requests are served one at a time, so at most one session thread runs.
class Session {
 public:
  Session(const tasks::Task& task, const scenes::Scene& scene, const perception::SemanticMap& map,
          RunnerOptions options, const FlawOptions& flaws, const std::string& marker)
      : task_(task), mode_(options.mode), flaws_(flaws), marker_(marker) {
    thread_ = std::thread([this, &scene, &map, options] { Main(scene, map, options); });
  }
  ~Session() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      cancelled_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Whether `history` continues this conversation: same task and mode, and the calls fed so far
  // are its first ones.
  bool Continues(const tasks::Task& task, Mode mode,
                 const std::vector<HistoryCall>& history) const {
    if (&task != &task_ || mode != mode_ || history.size() < fed_.size()) return false;
    if (finished_ && history.size() != fed_.size()) return false;
    return std::equal(fed_.begin(), fed_.end(), history.begin());
  }

  // Feeds the calls of `history` past those already fed and returns the next answer: the expert's
  // turn or a flaw's (kDone once the episode is over). Throws what the episode thread failed with.
  FlawPlayer::Answer Advance(const std::vector<HistoryCall>& history) {
    std::unique_lock<std::mutex> lock(mutex_);
    fed_ = history;
    changed_.notify_all();
    answered_.wait(lock, [&] { return finished_ || (paused_ && taken_ == fed_.size()); });
    if (!error_.empty()) throw InternalError(error_);
    if (finished_) {
      FlawPlayer::Answer done;
      done.turn.kind = agent::Turn::Kind::kDone;
      return done;
    }
    return answer_;
  }

 private:
  // The episode's agent: the expert, fed the client's calls. At every turn, replayed or new, the
  // flaws decide what the answer would be, so that their state follows the calls executed.
  class Feeder : public agent::Agent {
   public:
    Feeder(Session& s, std::unique_ptr<agent::Agent> expert, const EpisodeView& view)
        : s_(s), expert_(std::move(expert)), flaws_(s.flaws_, view, s.marker_) {}
    void Begin(const agent::EpisodeStart& start) override { expert_->Begin(start); }
    agent::Turn Next() override {
      const agent::Turn own = expert_->Next();
      // Only this thread changes taken_, so it may read it unlocked.
      const FlawPlayer::Answer answer = flaws_.Decide(own, static_cast<int>(s_.taken_));
      std::unique_lock<std::mutex> lock(s_.mutex_);
      if (s_.taken_ == s_.fed_.size()) {
        if (answer.turn.kind != agent::Turn::Kind::kToolCall) return answer.turn;  // the end
        s_.answer_ = answer;
        s_.paused_ = true;
        s_.answered_.notify_all();
        s_.changed_.wait(lock, [&] { return s_.cancelled_ || s_.taken_ < s_.fed_.size(); });
        s_.paused_ = false;
        if (s_.cancelled_) {
          agent::Turn stop;
          stop.kind = agent::Turn::Kind::kDone;
          return stop;
        }
      }
      agent::Turn t;
      t.call.name = s_.fed_[s_.taken_].name;
      t.call.arguments_json = s_.fed_[s_.taken_].arguments;
      ++s_.taken_;
      return t;
    }
    void Observe(const agent::ToolCall& call, const agent::Observation& o) override {
      expert_->Observe(call, o);
      flaws_.Executed(call, o);
    }
    void Notify(const std::string& message) override { expert_->Notify(message); }

   private:
    Session& s_;
    std::unique_ptr<agent::Agent> expert_;
    FlawPlayer flaws_;
  };

  void Main(const scenes::Scene& scene, const perception::SemanticMap& map,
            const RunnerOptions& options) {
    std::string error;
    try {
      sim::World world(scene);
      sim::Renderer renderer(world);
      Workbench bench{world, renderer, map};
      RunEpisode(
          task_, bench,
          [&](const EpisodeView& view) {
            return std::make_unique<Feeder>(*this, expert::MakeExpertAgent(ExpertViewOf(view)),
                                            view);
          },
          options, nullptr);
    } catch (const std::exception& e) {
      error = std::string("the expert's episode failed: ") + e.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = error;
    finished_ = true;
    answered_.notify_all();
  }

  const tasks::Task& task_;
  const Mode mode_;
  const FlawOptions flaws_;
  const std::string marker_;
  std::mutex mutex_;
  std::condition_variable changed_;   // fed_ grew or the session is cancelled
  std::condition_variable answered_;  // paused at a new turn, or finished
  std::vector<HistoryCall> fed_;      // the client's calls so far
  size_t taken_ = 0;                  // of fed_, handed to the runner
  bool paused_ = false, finished_ = false, cancelled_ = false;
  FlawPlayer::Answer answer_;
  std::string error_;
  std::thread thread_;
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
  // Live conversations kept at most (each holds a world, ~250 MB); the least recently used goes.
  static constexpr size_t kMaxSessions = 4;
  tasks::Suite suite;
  std::string marker, model;
  FlawOptions flaws;
  scenes::Scene scene;
  perception::SemanticMap map;
  std::list<std::unique_ptr<Session>> sessions;  // most recently used first
  Impl(tasks::Suite s, const std::string& map_spec, std::string m, std::string mod, FlawOptions f)
      : suite(std::move(s)),
        marker(std::move(m)),
        model(std::move(mod)),
        flaws((f.Validate(), std::move(f))),
        scene(scenes::BuildScene(scenes::LoadBuiltinScene(suite.env))),
        map(map_spec == "gt"
                ? perception::BuildGroundTruthMap(scene)
                : perception::LoadSemanticMap(map_spec == "noisy"
                                                  ? DataDir() + "/maps/" + suite.env + "_noisy.json"
                                                  : map_spec,
                                              scene)) {}
};

ExpertPolicy::ExpertPolicy(tasks::Suite suite, std::string map, std::string completion_marker,
                           std::string model, FlawOptions flaws)
    : impl_(std::make_unique<Impl>(std::move(suite), map, std::move(completion_marker),
                                   std::move(model), std::move(flaws))) {}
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
  if (task == nullptr)
    return Error(400, "no task of suite " + impl_->suite.name + " in the prompt");
  std::vector<HistoryCall> history;
  for (const auto& m : messages) {
    if (m.value("role", "") != "assistant" || !m.contains("tool_calls")) continue;
    const json& calls = m["tool_calls"];
    if (!calls.is_array() || calls.empty()) continue;
    const json& f = calls[0].value("function", json::object());
    const json args = f.value("arguments", json("{}"));
    history.push_back(
        {f.value("name", ""), args.is_string() ? args.get<std::string>() : args.dump()});
  }
  // The mode is the one whose own tools the request serves (the runner's default without tools).
  RunnerOptions options;
  for (const auto& tool : request.value("tools", json::array())) {
    const std::string name = tool.value("function", json::object()).value("name", "");
    if (name == "get_robot_centric_map_with_objects") options.mode = Mode::kRobotCentric;
    if (name == "execute_action_id") options.mode = Mode::kPolar;
  }
  auto& sessions = impl_->sessions;
  auto live = std::find_if(sessions.begin(), sessions.end(), [&](const auto& session) {
    return session->Continues(*task, options.mode, history);
  });
  if (live == sessions.end()) {
    if (sessions.size() >= Impl::kMaxSessions) sessions.pop_back();
    sessions.push_front(std::make_unique<Session>(*task, impl_->scene, impl_->map, options,
                                                  impl_->flaws, impl_->marker));
  } else {
    sessions.splice(sessions.begin(), sessions, live);
  }
  const FlawPlayer::Answer next = sessions.front()->Advance(history);
  const bool call = next.turn.kind == agent::Turn::Kind::kToolCall;
  const agent::ToolCall answer = call ? next.turn.call : CompletionTurn(impl_->marker).call;
  std::string text = call ? answer.reasoning : "";
  // The flaw is named in the message text only: the client executes and scores the tool call.
  if (next.flaw) text = std::string("[flaw ") + FlawName(*next.flaw) + "] " + text;
  const std::vector<agent::vlm::MockToolCall> calls = {
      {"call_" + std::to_string(history.size() + 1), answer.name, answer.arguments_json}};
  return agent::vlm::MakeChatReply(impl_->model, text, calls, "", true, 1000, 50);
}

}  // namespace horti::episode
