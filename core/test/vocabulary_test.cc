#include "core/vocabulary.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.h"

namespace horti {
namespace {

// Every value prints to its stored name and parses back to itself.
template <typename Enum, typename Parse>
void ExpectRoundTrips(const std::vector<std::pair<Enum, std::string>>& names, Parse parse) {
  for (const auto& [value, name] : names) {
    EXPECT_EQ(ToString(value), name);
    EXPECT_EQ(parse(name, "src", "field"), value) << name;
  }
}

TEST(VocabularyTest, EveryValueRoundTripsThroughItsStoredName) {
  ExpectRoundTrips<Mode>({{Mode::kPolar, "polar"}, {Mode::kRobotCentric, "robot_centric"}},
                         ParseMode);
  ExpectRoundTrips<MapKind>({{MapKind::kGroundTruth, "gt"}, {MapKind::kNoisy, "noisy"}},
                            ParseMapKind);
  ExpectRoundTrips<AgentKind>({{AgentKind::kExpert, "expert"},
                               {AgentKind::kRandom, "random"},
                               {AgentKind::kVlm, "vlm"},
                               {AgentKind::kHuman, "human"}},
                              ParseAgentKind);
  ExpectRoundTrips<SupervisorKind>(
      {{SupervisorKind::kJudge, "judge"}, {SupervisorKind::kAcknowledge, "acknowledge"}},
      ParseSupervisorKind);
  ExpectRoundTrips<Termination>({{Termination::kSuccess, "success"},
                                 {Termination::kAgentDeclaredDone, "agent_declared_done"},
                                 {Termination::kStepCap, "step_cap"},
                                 {Termination::kAllSkipped, "all_skipped"},
                                 {Termination::kBudgetExhausted, "budget_exhausted"},
                                 {Termination::kOperatorStopped, "operator_stopped"},
                                 {Termination::kInfraError, "infra_error"},
                                 {Termination::kSimError, "sim_error"},
                                 {Termination::kCostCap, "cost_cap"}},
                                ParseTermination);
  ExpectRoundTrips<StepStatus>({{StepStatus::kOk, "ok"},
                                {StepStatus::kFailed, "failed"},
                                {StepStatus::kInvalidArguments, "invalid_arguments"},
                                {StepStatus::kUnknownTool, "unknown_tool"},
                                {StepStatus::kInternalError, "internal_error"},
                                {StepStatus::kNoToolCall, "no_tool_call"}},
                               ParseStepStatus);
  ExpectRoundTrips<SubgoalStatus>({{SubgoalStatus::kPending, "pending"},
                                   {SubgoalStatus::kAchieved, "achieved"},
                                   {SubgoalStatus::kSkipped, "skipped"}},
                                  ParseSubgoalStatus);
  ExpectRoundTrips<ImageFormat>({{ImageFormat::kJpeg, "jpeg"}, {ImageFormat::kPng, "png"}},
                                ParseImageFormat);
}

std::string ErrorOf(void (*parse)()) {
  try {
    parse();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(VocabularyTest, ABadValueNamesSourceFieldValueAndTheValidOnes) {
  EXPECT_EQ(ErrorOf([] { ParseMode("v3", "--mode"); }),
            "--mode: unknown mode 'v3' (known: polar, robot_centric)");
  EXPECT_EQ(ErrorOf([] { ParseMapKind("exact", "run.yaml", "map"); }),
            "run.yaml: map: unknown map kind 'exact' (known: gt, noisy)");
  EXPECT_EQ(ErrorOf([] { ParseAgentKind("robot", "--agent"); }),
            "--agent: unknown agent 'robot' (known: expert, random, vlm, human)");
  EXPECT_EQ(ErrorOf([] { ParseTermination("crashed", "r.sqlite", "episodes[4].termination"); }),
            "r.sqlite: episodes[4].termination: unknown termination 'crashed' (known: success, "
            "agent_declared_done, step_cap, all_skipped, budget_exhausted, operator_stopped, "
            "infra_error, sim_error, cost_cap)");
  EXPECT_EQ(ErrorOf([] { ParseStepStatus("OK", "r.sqlite", "steps.status"); }),
            "r.sqlite: steps.status: unknown step status 'OK' (known: ok, failed, "
            "invalid_arguments, unknown_tool, internal_error, no_tool_call)");
  EXPECT_EQ(ErrorOf([] { ParseSubgoalStatus("done", "r.sqlite", "subgoals.state"); }),
            "r.sqlite: subgoals.state: unknown subgoal status 'done' (known: pending, achieved, "
            "skipped)");
  EXPECT_EQ(ErrorOf([] { ParseImageFormat("gif", "--image-format"); }),
            "--image-format: unknown image format 'gif' (known: jpeg, png)");
}

TEST(VocabularyTest, OnlyHarnessFaultsAndTheCostCapAreUnscored) {
  EXPECT_TRUE(IsScored(Termination::kSuccess));
  EXPECT_TRUE(IsScored(Termination::kStepCap));
  EXPECT_TRUE(IsScored(Termination::kOperatorStopped));
  EXPECT_FALSE(IsScored(Termination::kInfraError));
  EXPECT_FALSE(IsScored(Termination::kSimError));
  EXPECT_FALSE(IsScored(Termination::kCostCap));
}

TEST(VocabularyTest, MimeTypes) {
  EXPECT_STREQ(MimeType(ImageFormat::kJpeg), "image/jpeg");
  EXPECT_STREQ(MimeType(ImageFormat::kPng), "image/png");
}

}  // namespace
}  // namespace horti
