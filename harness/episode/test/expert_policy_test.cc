#include "harness/episode/expert_policy.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/episode/expert_factory.h"
#include "harness/episode/test/mock_request.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

using nlohmann::json;
using test::Call;
using test::Request;

tasks::Suite ComplexSuite() {
  return tasks::LoadSuite(std::string(HORTI_SOURCE_DIR) + "/tasks/suites/complex_poly.json");
}

const tasks::Task& TaskNamed(const tasks::Suite& suite, const std::string& id) {
  for (const auto& t : suite.tasks) {
    if (t.id == id) return t;
  }
  throw std::runtime_error("no task " + id);
}

// The expert's own calls on `task`, run directly (no HTTP, no replay).
std::vector<Call> DirectCalls(const tasks::Task& task) {
  struct Sink : EpisodeSink {
    void OnStep(const StepRecord& s) override {
      calls.push_back({s.call.name, s.call.arguments_json});
    }
    void OnFinish(const EpisodeOutcome&) override {}
    std::vector<Call> calls;
  } sink;
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(task.env));
  sim::World world(scene);
  sim::Renderer renderer(world);
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  Workbench bench{world, renderer, map};
  RunEpisode(task, bench, MakeExpertFactory(), RunnerOptions{}, &sink);
  return sink.calls;
}

Call Answer(ExpertPolicy& policy, const tasks::Task& task, const std::vector<Call>& history) {
  const agent::vlm::MockReply reply = policy.Respond(Request(task, history));
  EXPECT_EQ(reply.status, 200) << reply.body;
  const json f = json::parse(reply.body)["choices"][0]["message"]["tool_calls"][0]["function"];
  return {f["name"].get<std::string>(), f["arguments"].get<std::string>()};
}

bool IsDone(const Call& c) {
  return c.name == "ask_or_notify_human" && c.arguments.find("DONE-MARK") != std::string::npos;
}

// Drives one conversation to its end, feeding each answer back as executed.
std::vector<Call> Converse(ExpertPolicy& policy, const tasks::Task& task) {
  std::vector<Call> history;
  for (int turn = 0; turn < 60; ++turn) {
    const Call next = Answer(policy, task, history);
    if (IsDone(next)) return history;
    history.push_back(next);
  }
  ADD_FAILURE() << "the conversation did not end";
  return history;
}

TEST(ExpertPolicyTest, AnswersAreTheExpertsOwnCallsWhateverTheOrderOfRequests) {
  const tasks::Suite suite = ComplexSuite();
  const tasks::Task& a = TaskNamed(suite, "complex_poly-c0-03");
  const tasks::Task& b = TaskNamed(suite, "complex_poly-c0-02");
  const std::vector<Call> direct_a = DirectCalls(a), direct_b = DirectCalls(b);
  ASSERT_GE(direct_a.size(), 3u);
  ASSERT_GE(direct_b.size(), 3u);

  ExpertPolicy policy(suite, "gt", "DONE-MARK", "mock");
  // One conversation, each request continuing the last: the direct episode's calls, then done.
  EXPECT_EQ(Converse(policy, a), direct_a);

  // Two conversations interleaved, a request repeated (a client retrying a lost reply) and one
  // restarted from an earlier turn (a fresh replay): every answer is still the expert's call.
  std::vector<Call> ha, hb;
  for (size_t turn = 0; turn < std::max(direct_a.size(), direct_b.size()); ++turn) {
    if (turn < direct_a.size()) {
      EXPECT_EQ(Answer(policy, a, ha), direct_a[turn]) << "a, turn " << turn;
      ha.push_back(direct_a[turn]);
    }
    if (turn < direct_b.size()) {
      const Call first = Answer(policy, b, hb);
      EXPECT_EQ(first, direct_b[turn]) << "b, turn " << turn;
      EXPECT_EQ(Answer(policy, b, hb), first) << "b repeated, turn " << turn;
      hb.push_back(direct_b[turn]);
    }
  }
  EXPECT_TRUE(IsDone(Answer(policy, a, ha)));
  EXPECT_TRUE(IsDone(Answer(policy, a, ha))) << "asked again after the end";
  const std::vector<Call> early(direct_b.begin(), direct_b.begin() + 2);
  EXPECT_EQ(Answer(policy, b, early), direct_b[2]) << "restarted at turn 2";
  EXPECT_TRUE(IsDone(Answer(policy, b, hb)));
}

TEST(ExpertPolicyTest, RejectsARequestWithoutATaskOfTheSuite) {
  tasks::Suite suite = ComplexSuite();
  ExpertPolicy policy(suite, "gt", "DONE-MARK", "mock");
  tasks::Task other = suite.tasks.front();
  other.prompt = "Photograph the moon.";
  const agent::vlm::MockReply reply = policy.Respond(Request(other, {}));
  EXPECT_EQ(reply.status, 400);
  EXPECT_NE(reply.body.find("no task of suite"), std::string::npos) << reply.body;
  EXPECT_EQ(policy.Respond("not json").status, 400);
}

}  // namespace
}  // namespace horti::episode
