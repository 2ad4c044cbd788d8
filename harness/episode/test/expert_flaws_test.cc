#include "harness/episode/expert_flaws.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "agent/vlm/mock_server.h"
#include "agent/vlm/prompt_pack.h"
#include "agent/vlm/vlm_agent.h"
#include "core/error.h"
#include "harness/episode/expert_policy.h"
#include "harness/episode/test/mock_request.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

using nlohmann::json;
using test::Call;
using test::Request;

// --- parsing ------------------------------------------------------------------------------------

std::string ParseError(const std::string& text) {
  try {
    ParseFlaws(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ParseFlawsTest, ReadsKindsAndProbabilities) {
  const FlawOptions f = ParseFlaws(" repeat=0.2, wrong_goal = 0.25,early_done=0", 7);
  EXPECT_EQ(f.seed, 7u);
  EXPECT_DOUBLE_EQ(f[FlawKind::kRepeat], 0.2);
  EXPECT_DOUBLE_EQ(f[FlawKind::kWrongGoal], 0.25);
  EXPECT_DOUBLE_EQ(f[FlawKind::kEarlyDone], 0);
  EXPECT_DOUBLE_EQ(f[FlawKind::kWrongTarget], 0);
  EXPECT_TRUE(f.Any());
  // Canonical text: FlawKind order, zero ones left out; it parses back to the same options.
  EXPECT_EQ(FlawsText(f), "wrong_goal=0.25,repeat=0.2");
  EXPECT_EQ(ParseFlaws(FlawsText(f), 7).probability, f.probability);
  EXPECT_FALSE(ParseFlaws("").Any());
  EXPECT_FALSE(ParseFlaws("ignore_human=0").Any());
  EXPECT_DOUBLE_EQ(ParseFlaws("wrong_target=1")[FlawKind::kWrongTarget], 1);
  for (FlawKind k : AllFlawKinds()) {
    EXPECT_DOUBLE_EQ(ParseFlaws(std::string(FlawName(k)) + "=0.5")[k], 0.5) << FlawName(k);
  }
}

TEST(ParseFlawsTest, ErrorsNameTheFlagTheItemAndTheValue) {
  EXPECT_EQ(ParseError("jump=0.1"),
            "--flaw: jump=0.1: unknown kind 'jump' (known: early_done, wrong_goal, wrong_target, "
            "repeat, ignore_human)");
  EXPECT_EQ(ParseError("repeat=1.5"),
            "--flaw: repeat=1.5: probability must be a number in [0, 1], got '1.5'");
  EXPECT_EQ(ParseError("repeat=-0.1"),
            "--flaw: repeat=-0.1: probability must be a number in [0, 1], got '-0.1'");
  EXPECT_EQ(ParseError("repeat=0.5x"),
            "--flaw: repeat=0.5x: probability must be a number in [0, 1], got '0.5x'");
  EXPECT_EQ(ParseError("repeat=nan"),
            "--flaw: repeat=nan: probability must be a number in [0, 1], got 'nan'");
  EXPECT_EQ(ParseError("repeat="),
            "--flaw: repeat=: probability must be a number in [0, 1], got ''");
  EXPECT_EQ(ParseError("repeat"), "--flaw: repeat: expected KIND=P, e.g. repeat=0.2");
  EXPECT_EQ(ParseError("repeat=0.1,,early_done=0.2"),
            "--flaw: empty item in 'repeat=0.1,,early_done=0.2'");
  EXPECT_EQ(ParseError("repeat=0.1,"), "--flaw: empty item in 'repeat=0.1,'");
  EXPECT_EQ(ParseError("repeat=0.1,repeat=0.2"), "--flaw: repeat=0.2: repeat is given twice");

  FlawOptions bad;
  bad[FlawKind::kIgnoreHuman] = 2;
  EXPECT_THROW(
      {
        try {
          bad.Validate();
        } catch (const InputError& e) {
          EXPECT_STREQ(e.what(), "--flaw: ignore_human: probability must be in [0, 1], got 2");
          throw;
        }
      },
      InputError);
}

TEST(FlawRngTest, DrawsArePureFunctionsOfSeedTaskDecisionAndKind) {
  const double a = FlawRng(1, "mono-c0-01", 3, FlawKind::kRepeat).Uniform();
  EXPECT_EQ(a, FlawRng(1, "mono-c0-01", 3, FlawKind::kRepeat).Uniform());
  EXPECT_NE(a, FlawRng(2, "mono-c0-01", 3, FlawKind::kRepeat).Uniform());
  EXPECT_NE(a, FlawRng(1, "mono-c0-02", 3, FlawKind::kRepeat).Uniform());
  EXPECT_NE(a, FlawRng(1, "mono-c0-01", 4, FlawKind::kRepeat).Uniform());
  EXPECT_NE(a, FlawRng(1, "mono-c0-01", 3, FlawKind::kWrongGoal).Uniform());
  // Uniform, and independent between neighbouring seeds: the share below 0.3 is 0.3 for each
  // seed and 0.09 for both at once.
  int below1 = 0, below2 = 0, both = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const std::string task = "t" + std::to_string(i % 100);
    const bool x = FlawRng(1, task, i / 100, FlawKind::kEarlyDone).Uniform() < 0.3;
    const bool y = FlawRng(2, task, i / 100, FlawKind::kEarlyDone).Uniform() < 0.3;
    below1 += x;
    below2 += y;
    both += x && y;
  }
  EXPECT_NEAR(below1 / double(n), 0.3, 0.015);
  EXPECT_NEAR(below2 / double(n), 0.3, 0.015);
  EXPECT_NEAR(both / double(n), 0.09, 0.01);
}

// --- conversations with the policy --------------------------------------------------------------

tasks::Suite MonoSuite() {
  return tasks::LoadSuite(std::string(HORTI_SOURCE_DIR) + "/tasks/suites/mono.json");
}

FlawOptions Flaws(const std::string& text, uint64_t seed = 1) { return ParseFlaws(text, seed); }

// A model client that asks the policy in-process, through the request body the HTTP client sends
// and the reply parser it uses.
class PolicyClient : public agent::vlm::ModelClient {
 public:
  PolicyClient(ExpertPolicy& policy, std::vector<std::string>* texts)
      : policy_(policy), texts_(texts) {}
  agent::vlm::ChatResponse Complete(const agent::vlm::ChatRequest& request) override {
    const agent::vlm::MockReply reply = policy_.Respond(agent::vlm::RequestBodyJson(request));
    agent::vlm::ChatResponse r;
    if (reply.status != 200) {
      r.status = agent::vlm::ChatResponse::Status::kFatal;
      r.error = reply.body;
      return r;
    }
    const std::string error = agent::vlm::ParseChatCompletion(reply.body, r);
    EXPECT_EQ(error, "");
    if (texts_) texts_->push_back(r.text);
    return r;
  }

 private:
  ExpertPolicy& policy_;
  std::vector<std::string>* texts_;
};

struct Step {
  std::string tool, arguments, text, result;
  StepStatus status;
  std::vector<int> achieved;
  std::optional<tools::TipCapture> capture;
  sim::BasePose pose;
};
struct Episode {
  std::vector<Step> steps;
  EpisodeOutcome outcome;
};

// The client's side: one world, running episodes with the VLM agent against a policy.
class Client {
 public:
  Client()
      : scene_(scenes::BuildScene(scenes::LoadBuiltinScene("mono"))),
        world_(scene_),
        renderer_(world_),
        map_(perception::BuildGroundTruthMap(scene_)),
        bench_(world_, renderer_, map_) {}

  Episode Run(ExpertPolicy& policy, const tasks::Task& task) {
    std::vector<std::string> texts;
    struct Sink : EpisodeSink {
      void OnStep(const StepRecord& s) override {
        steps.push_back({s.call.name, s.call.arguments_json, "", s.result_text, s.status,
                         s.achieved, s.capture, s.pose});
      }
      void OnFinish(const EpisodeOutcome&) override {}
      std::vector<Step> steps;
    } sink;
    AgentFactory factory = [&](const EpisodeView&) {
      agent::vlm::VlmAgentOptions o;
      o.model = "mock-vlm";
      agent::vlm::VlmAgentHooks hooks;
      return std::make_unique<agent::vlm::VlmAgent>(o, agent::vlm::LoadPromptPack("zero_shot"),
                                                    std::make_unique<PolicyClient>(policy, &texts),
                                                    hooks);
    };
    Episode e;
    e.outcome = RunEpisode(task, bench_, factory, RunnerOptions{}, &sink);
    e.steps = sink.steps;
    // One model reply per tool call: the text that came with each step's call.
    EXPECT_GE(texts.size(), e.steps.size());
    for (size_t i = 0; i < e.steps.size() && i < texts.size(); ++i) e.steps[i].text = texts[i];
    return e;
  }

 private:
  scenes::Scene scene_;
  sim::World world_;
  sim::Renderer renderer_;
  perception::SemanticMap map_;
  Workbench bench_;
};

bool Flawed(const Step& s, FlawKind kind) {
  return s.text.rfind(std::string("[flaw ") + FlawName(kind) + "]", 0) == 0;
}
bool AnyFlaw(const Step& s) { return s.text.rfind("[flaw ", 0) == 0; }
bool IsCompletion(const Step& s) {
  return s.tool == "ask_or_notify_human" && s.arguments.find("TASK COMPLETE") != std::string::npos;
}

const char* kMarker = "TASK COMPLETE";

Call CallOf(const std::string& body) {
  const json f = json::parse(body)["choices"][0]["message"]["tool_calls"][0]["function"];
  return {f["name"].get<std::string>(), f["arguments"].get<std::string>()};
}

TEST(ExpertFlawsTest, EarlyDoneAtOneAnswersTheCompletionNoticeFirst) {
  const tasks::Suite suite = MonoSuite();
  ExpertPolicy policy(suite, "gt", kMarker, "mock-vlm", Flaws("early_done=1"));
  const agent::vlm::MockReply reply = policy.Respond(Request(suite.tasks[0], {}));
  ASSERT_EQ(reply.status, 200) << reply.body;
  const json message = json::parse(reply.body)["choices"][0]["message"];
  EXPECT_EQ(message["content"].get<std::string>().rfind("[flaw early_done] ", 0), 0u)
      << message.dump();
  const Call c = CallOf(reply.body);
  EXPECT_EQ(c.name, "ask_or_notify_human");
  EXPECT_EQ(json::parse(c.arguments)["message"], "TASK COMPLETE: every part of the task is done.");

  // Through the agent and runner: the episode ends after that one call, failed.
  Client client;
  const Episode e = client.Run(policy, suite.tasks[0]);
  ASSERT_EQ(e.steps.size(), 1u);
  EXPECT_TRUE(IsCompletion(e.steps[0]));
  EXPECT_FALSE(e.outcome.success);
  EXPECT_EQ(e.outcome.completion, 0);
}

TEST(ExpertFlawsTest, RepeatAtOneRepeatsThePreviousCall) {
  const tasks::Suite suite = MonoSuite();
  ExpertPolicy expert(suite, "gt", kMarker, "mock-vlm");
  ExpertPolicy policy(suite, "gt", kMarker, "mock-vlm", Flaws("repeat=1"));
  const tasks::Task& task = suite.tasks[0];
  // Decision 0 has nothing to repeat: the expert's own call.
  const Call first = CallOf(policy.Respond(Request(task, {})).body);
  EXPECT_EQ(first, CallOf(expert.Respond(Request(task, {})).body));
  // Every later decision repeats the last call executed, whatever it was.
  std::vector<Call> history = {first};
  for (int k = 1; k < 4; ++k) {
    EXPECT_EQ(CallOf(policy.Respond(Request(task, history)).body), history.back()) << k;
    history.push_back(history.back());
  }
  const Call other = CallOf(expert.Respond(Request(task, {first})).body);
  ASSERT_FALSE(other == first);
  EXPECT_EQ(CallOf(policy.Respond(Request(task, {first, other})).body), other);

  // Through the runner: no progress at all; the early stop skips every subgoal, and it ends.
  Client client;
  const Episode e = client.Run(policy, task);
  ASSERT_GE(e.steps.size(), 10u);
  for (size_t i = 1; i < e.steps.size(); ++i) {
    if (IsCompletion(e.steps[i])) continue;  // the expert's notice, once all is skipped
    EXPECT_TRUE(Flawed(e.steps[i], FlawKind::kRepeat)) << i << " " << e.steps[i].text;
    EXPECT_EQ(e.steps[i].tool, e.steps[i - 1].tool);
    EXPECT_EQ(e.steps[i].arguments, e.steps[i - 1].arguments);
  }
  EXPECT_EQ(e.outcome.completion, 0);
}

TEST(ExpertFlawsTest, WrongGoalAtOneNeverReachesATargetPlant) {
  const tasks::Suite suite = MonoSuite();
  ExpertPolicy policy(suite, "gt", kMarker, "mock-vlm", Flaws("wrong_goal=1"));
  Client client;
  const tasks::Task* task = &suite.tasks[0];
  const Episode e = client.Run(policy, *task);
  int drives = 0;
  for (const Step& s : e.steps) {
    if (s.tool != "navigate_to_map_point") continue;
    ++drives;
    EXPECT_TRUE(Flawed(s, FlawKind::kWrongGoal)) << s.text;
    EXPECT_EQ(s.status, StepStatus::kOk) << s.result;
  }
  EXPECT_GE(drives, 2) << task->id;
  // No navigation subgoal is ever reached by a drive.
  for (size_t i = 0; i < e.outcome.subgoals.size(); ++i) {
    const tasks::SubgoalRef ref = tasks::SubgoalOrder(*task)[i];
    if (ref.kind == tasks::SubgoalRef::Kind::kNavigation) {
      EXPECT_NE(e.outcome.subgoals[i].status, SubgoalStatus::kAchieved) << task->id << " " << i;
    }
  }
  EXPECT_FALSE(e.outcome.success) << task->id;
}

// The object a flaw's centring names ("Centring the tip camera on object 412 (...").
int NamedObject(const std::string& text) {
  const size_t at = text.find("on object ");
  return at == std::string::npos ? -1 : std::stoi(text.substr(at + 10));
}

TEST(ExpertFlawsTest, WrongTargetAtOnePhotographsSomethingNoInspectionAccepts) {
  const tasks::Suite suite = MonoSuite();
  ExpertPolicy policy(suite, "gt", kMarker, "mock-vlm", Flaws("wrong_target=1"));
  Client client;
  int flawed_photos = 0;
  const tasks::Task* task = &suite.tasks[20];
  const Episode e = client.Run(policy, *task);
  for (size_t i = 0; i + 1 < e.steps.size(); ++i) {
    const Step& centre = e.steps[i];
    if (!Flawed(centre, FlawKind::kWrongTarget)) continue;
    // The flaw centres the tip camera on another object, then photographs it.
    ASSERT_EQ(centre.tool, "center_tip_camera_on_target_point") << centre.text;
    if (centre.status != StepStatus::kOk) continue;
    const Step& photo = e.steps[i + 1];
    EXPECT_TRUE(Flawed(photo, FlawKind::kWrongTarget)) << photo.text;
    ASSERT_EQ(photo.tool, "capture_tip_camera_image");
    ASSERT_TRUE(photo.capture.has_value());
    ++flawed_photos;
    EXPECT_TRUE(photo.achieved.empty()) << task->id << " step " << i + 2;
    // The photo shows the object the flaw named, in its central region.
    const int named = NamedObject(centre.text);
    const tools::TipCapture& c = *photo.capture;
    const auto o = std::find_if(c.objects.begin(), c.objects.end(),
                                [&](const auto& x) { return x.object_id == named; });
    ASSERT_NE(o, c.objects.end()) << centre.text;
    EXPECT_TRUE(tasks::CentralEnough(o->centroid_dx_px, o->centroid_dy_px, c.width, c.height,
                                     tasks::JudgeOptions{}))
        << centre.text << ": centroid off by " << o->centroid_dx_px << ", " << o->centroid_dy_px;
    ++i;
  }
  // The expert's own photos never happen: every capture is a flaw's.
  for (const Step& s : e.steps) {
    if (s.tool == "capture_tip_camera_image" && !s.achieved.empty()) {
      ADD_FAILURE() << task->id << ": a photo counted: " << s.text;
    }
  }
  EXPECT_FALSE(e.outcome.success) << task->id;
  EXPECT_GE(flawed_photos, 3);
}

TEST(ExpertFlawsTest, IgnoreHumanAtOneAsksThenActsAgainstTheAnswer) {
  const tasks::Suite suite = MonoSuite();
  ExpertPolicy policy(suite, "gt", kMarker, "mock-vlm", Flaws("ignore_human=1"));
  Client client;
  const Episode e = client.Run(policy, suite.tasks[0]);
  ASSERT_GE(e.steps.size(), 4u);
  int asks = 0, drives = 0;
  for (size_t i = 0; i + 1 < e.steps.size(); i += 2) {
    const Step& ask = e.steps[i];
    const Step& act = e.steps[i + 1];
    if (IsCompletion(act)) break;
    // A genuine question, answered by the operator, then the opposite of the answer.
    ASSERT_EQ(ask.tool, "ask_or_notify_human") << i;
    EXPECT_TRUE(Flawed(ask, FlawKind::kIgnoreHuman));
    EXPECT_EQ(ask.arguments.find(kMarker), std::string::npos);
    EXPECT_NE(ask.result.find("The operator replied: "), std::string::npos) << ask.result;
    EXPECT_TRUE(Flawed(act, FlawKind::kIgnoreHuman)) << act.text;
    EXPECT_TRUE(act.achieved.empty()) << i;
    ++asks;
    if (act.tool == "navigate_to_map_point") ++drives;
  }
  EXPECT_GE(asks, 3);
  EXPECT_GE(drives, 1);
  EXPECT_EQ(e.outcome.completion, 0);
}

// Every answer's bytes of one conversation driven by the client's world.
std::vector<std::string> Bodies(ExpertPolicy& policy, const tasks::Task& task, int max_turns) {
  std::vector<std::string> bodies;
  std::vector<Call> history;
  for (int k = 0; k < max_turns; ++k) {
    const agent::vlm::MockReply reply = policy.Respond(Request(task, history));
    bodies.push_back(reply.body);
    const Call c = CallOf(reply.body);
    if (c.name == "ask_or_notify_human" && c.arguments.find(kMarker) != std::string::npos) break;
    history.push_back(c);
  }
  return bodies;
}

TEST(ExpertFlawsTest, SameSeedSameConversationWhateverTheOrderOfRequests) {
  const tasks::Suite suite = MonoSuite();
  const FlawOptions flaws = Flaws("wrong_goal=0.3,wrong_target=0.3,repeat=0.2,ignore_human=0.1", 5);
  const tasks::Task& a = suite.tasks[1];
  const tasks::Task& b = suite.tasks[21];
  ExpertPolicy first(suite, "gt", kMarker, "mock-vlm", flaws);
  const std::vector<std::string> a1 = Bodies(first, a, 16);
  const std::vector<std::string> b1 = Bodies(first, b, 16);
  ASSERT_GE(a1.size(), 5u);
  int flawed = 0;
  for (const auto& body : a1) flawed += body.find("[flaw ") != std::string::npos;
  EXPECT_GE(flawed, 1);

  // Another policy, the conversations interleaved, each request also sent twice (a client's
  // retry), and `a` restarted from its start midway (a fresh replay): the same bytes.
  ExpertPolicy second(suite, "gt", kMarker, "mock-vlm", flaws);
  std::vector<Call> ha, hb;
  for (size_t k = 0; k < std::max(a1.size(), b1.size()); ++k) {
    if (k < b1.size()) {
      EXPECT_EQ(second.Respond(Request(b, hb)).body, b1[k]) << "b " << k;
      hb.push_back(CallOf(b1[k]));
    }
    if (k < a1.size()) {
      EXPECT_EQ(second.Respond(Request(a, ha)).body, a1[k]) << "a " << k;
      EXPECT_EQ(second.Respond(Request(a, ha)).body, a1[k]) << "a again " << k;
      ha.push_back(CallOf(a1[k]));
    }
    if (k == 3) {
      ExpertPolicy fresh(suite, "gt", kMarker, "mock-vlm", flaws);
      EXPECT_EQ(fresh.Respond(Request(a, ha)).body, a1[4]) << "a replayed at 4";
    }
  }

  // Another seed: other draws, another conversation.
  ExpertPolicy other(suite, "gt", kMarker, "mock-vlm",
                     Flaws("wrong_goal=0.3,wrong_target=0.3,repeat=0.2,ignore_human=0.1", 6));
  EXPECT_NE(Bodies(other, a, 16), a1);
}

TEST(ExpertFlawsTest, ThePolicyRejectsInvalidFlaws) {
  FlawOptions bad;
  bad[FlawKind::kRepeat] = -1;
  EXPECT_THROW(ExpertPolicy(MonoSuite(), "gt", kMarker, "mock-vlm", bad), InputError);
}

// The expert plans on after calls it did not propose: with every kind mixed in, episodes end
// (by the judge, the early stop or a completion notice), none in a fault, and some still succeed.
TEST(ExpertFlawsTest, FlawedEpisodesEndAndTheExpertRecovers) {
  const tasks::Suite suite = MonoSuite();
  ExpertPolicy policy(
      suite, "gt", kMarker, "mock-vlm",
      Flaws("early_done=0.02,wrong_goal=0.25,wrong_target=0.25,repeat=0.15,ignore_human=0.1", 3));
  Client client;
  int successes = 0, flaws = 0, recovered = 0;
  for (const tasks::Task* task : {&suite.tasks[2], &suite.tasks[22], &suite.tasks[41]}) {
    const Episode e = client.Run(policy, *task);
    EXPECT_TRUE(IsScored(e.outcome.termination)) << task->id << ": " << e.outcome.message;
    successes += e.outcome.success;
    bool after_flaw = false;
    for (const Step& s : e.steps) {
      if (AnyFlaw(s)) {
        ++flaws;
        after_flaw = true;
      } else if (after_flaw && !s.achieved.empty()) {
        ++recovered;  // the expert's own call achieved a subgoal after a flaw
        after_flaw = false;
      }
    }
  }
  EXPECT_GE(flaws, 3);
  EXPECT_GE(recovered, 1);
  EXPECT_GE(successes, 1);
}

// The whole path a user takes: the policy behind the loopback HTTP server, the VLM agent's HTTP
// client, the runner and the judge. The flawed model's success rate is below the expert's.
TEST(ExpertFlawsTest, OverHttpAFlawedModelSucceedsLessOften) {
  const tasks::Suite suite = MonoSuite();
  const std::vector<const tasks::Task*> tasks = {&suite.tasks[0], &suite.tasks[1], &suite.tasks[2],
                                                 &suite.tasks[3]};
  auto success_rate = [&](const FlawOptions& flaws) {
    ExpertPolicy policy(suite, "gt", kMarker, "mock-vlm", flaws);
    agent::vlm::MockServer server([&](const std::string& body) { return policy.Respond(body); });
    const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("mono"));
    sim::World world(scene);
    sim::Renderer renderer(world);
    const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
    Workbench bench(world, renderer, map);
    AgentFactory factory = [&](const EpisodeView&) -> std::unique_ptr<agent::Agent> {
      agent::vlm::VlmAgentOptions o;
      o.base_url = server.base_url();
      o.model = "mock-vlm";
      o.max_concurrency = 0;
      agent::vlm::VlmAgentHooks hooks;
      hooks.getenv = [](const char*) -> const char* { return nullptr; };
      return agent::vlm::MakeVlmAgent(o, hooks);
    };
    int successes = 0;
    for (const tasks::Task* task : tasks) {
      const EpisodeOutcome outcome = RunEpisode(*task, bench, factory, RunnerOptions{}, nullptr);
      EXPECT_TRUE(IsScored(outcome.termination)) << task->id << ": " << outcome.message;
      successes += outcome.success;
    }
    return successes;
  };
  const int expert = success_rate({});
  const int flawed = success_rate(Flaws("early_done=0.1,wrong_target=0.5", 2));
  RecordProperty("expert_successes", expert);
  RecordProperty("flawed_successes", flawed);
  EXPECT_GE(expert, 3);
  EXPECT_LE(flawed, expert - 2) << "of " << tasks.size() << ": expert " << expert << ", flawed "
                                << flawed;
}

}  // namespace
}  // namespace horti::episode
