#include "agent/random_agent.h"

#include <gtest/gtest.h>

#include <set>

#include "harness/tools/argument_validation.h"
#include "harness/tools/tool_schema.h"

namespace horti::agent {
namespace {

EpisodeStart Start(const std::string& mode, uint64_t seed) {
  EpisodeStart s;
  s.mode = ParseMode(mode, "test");
  s.seed = seed;
  for (const std::string& name : tools::ModeToolNames(s.mode)) {
    s.tools.push_back(*tools::FindToolSchema(name));
  }
  return s;
}

std::vector<ToolCall> Calls(RandomAgent& agent, const EpisodeStart& start, int n) {
  agent.Begin(start);
  std::vector<ToolCall> calls;
  for (int i = 0; i < n; ++i) {
    const Turn t = agent.Next();
    if (t.kind != Turn::Kind::kToolCall) break;
    calls.push_back(t.call);
    agent.Observe(t.call, {StepStatus::kOk, "", std::nullopt});
  }
  return calls;
}

TEST(RandomAgent, EveryCallValidatesAndEveryToolIsUsed) {
  for (const std::string mode : {"polar", "robot_centric"}) {
    RandomAgent agent;
    const std::vector<ToolCall> calls = Calls(agent, Start(mode, 11), 400);
    ASSERT_EQ(calls.size(), 400u);
    std::set<std::string> used;
    for (const ToolCall& c : calls) {
      const tools::ToolSchema* schema = tools::FindToolSchema(c.name);
      ASSERT_NE(schema, nullptr);
      const tools::Validation v = tools::ValidateArguments(*schema, c.arguments_json);
      EXPECT_TRUE(v.ok) << c.name << " " << c.arguments_json << ": " << v.field << " " << v.message;
      used.insert(c.name);
    }
    EXPECT_EQ(used.size(), tools::ModeToolNames(ParseMode(mode, "test")).size()) << mode;
  }
}

TEST(RandomAgent, SameSeedSameCalls) {
  RandomAgent a, b, c;
  const auto first = Calls(a, Start("polar", 5), 30);
  const auto second = Calls(b, Start("polar", 5), 30);
  const auto other = Calls(c, Start("polar", 6), 30);
  ASSERT_EQ(first.size(), second.size());
  bool differs = false;
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].name, second[i].name);
    EXPECT_EQ(first[i].arguments_json, second[i].arguments_json);
    differs |= first[i].arguments_json != other[i].arguments_json;
  }
  EXPECT_TRUE(differs);
}

TEST(RandomAgent, DeclaresDoneAfterItsCap) {
  RandomAgent agent({3});
  agent.Begin(Start("polar", 1));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(agent.Next().kind, Turn::Kind::kToolCall);
  const Turn done = agent.Next();
  EXPECT_EQ(done.kind, Turn::Kind::kDone);
  EXPECT_NE(done.message.find("3 calls"), std::string::npos);
}

}  // namespace
}  // namespace horti::agent
