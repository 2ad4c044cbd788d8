#include "harness/episode/episode_runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <functional>

#include "core/error.h"
#include "harness/episode/store_sink.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::episode {
namespace {

// An agent whose turns come from a function of the step number; it records what it was told.
class FunctionAgent : public agent::Agent {
 public:
  using Script = std::function<agent::Turn(int step, const EpisodeView& view)>;
  FunctionAgent(Script script, const EpisodeView& view, std::vector<std::string>* notes)
      : script_(std::move(script)), view_(view), notes_(notes) {}
  void Begin(const agent::EpisodeStart& start) override {
    if (notes_)
      notes_->push_back(std::string("begin ") + ToString(start.mode) + " " +
                        std::to_string(start.tools.size()));
  }
  agent::Turn Next() override { return script_(++step_, view_); }
  void Observe(const agent::ToolCall& call, const agent::Observation& o) override {
    if (notes_) {
      notes_->push_back("observe " + call.name + " " + ToString(o.status) +
                        (o.image ? " image " + std::to_string(o.image->width) + "x" +
                                       std::to_string(o.image->height)
                                 : ""));
    }
  }
  void Notify(const std::string& message) override {
    if (notes_) notes_->push_back("notify " + message);
  }

 private:
  Script script_;
  EpisodeView view_;
  int step_ = 0;
  std::vector<std::string>* notes_;
};

agent::Turn Call(const std::string& name, const std::string& args) {
  agent::Turn t;
  t.call = {"", name, args, ""};
  return t;
}

agent::Turn LookAtMap(int, const EpisodeView&) {
  return Call("get_occupancy_map_with_objects", R"({"reasoning": "look"})");
}

class RecordingSink : public EpisodeSink {
 public:
  void OnStep(const StepRecord& step) override { steps.push_back(step); }
  void OnFinish(const EpisodeOutcome& outcome) override { finished.push_back(outcome); }
  std::vector<StepRecord> steps;
  std::vector<EpisodeOutcome> finished;
};

class EpisodeRunnerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    world_ = new sim::World(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
    renderer_ = new sim::Renderer(*world_);
    map_ = new perception::SemanticMap(perception::BuildGroundTruthMap(world_->scene()));
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete map_;
    delete world_;
  }
  static tasks::Task OneTomato() {
    tasks::Task t;
    t.id = "one-tomato";
    t.env = "complex_poly";
    t.prompt = "Go to a tomato plant and photograph a ripe tomato.";
    t.start = {0, -3.2, 180};
    t.navigation = {{"tomato", {}}};
    t.inspection = {{0, "fruit", "ripe"}};
    return t;
  }
  EpisodeOutcome Run(const tasks::Task& task, FunctionAgent::Script script,
                     RunnerOptions options = {}, std::vector<std::string>* notes = nullptr) {
    Workbench bench{*world_, *renderer_, *map_};
    return RunEpisode(
        task, bench,
        [&](const EpisodeView& view) {
          return std::make_unique<FunctionAgent>(script, view, notes);
        },
        options, &sink_);
  }
  RecordingSink sink_;
  static sim::World* world_;
  static sim::Renderer* renderer_;
  static perception::SemanticMap* map_;
};
sim::World* EpisodeRunnerTest::world_ = nullptr;
sim::Renderer* EpisodeRunnerTest::renderer_ = nullptr;
perception::SemanticMap* EpisodeRunnerTest::map_ = nullptr;

TEST_F(EpisodeRunnerTest, EarlyStopFiresExactlyAtTheNinthCallWithoutProgress) {
  std::vector<std::string> notes;
  const EpisodeOutcome out = Run(OneTomato(), LookAtMap, {}, &notes);
  ASSERT_EQ(sink_.steps.size(), 18u);
  for (size_t i = 0; i < sink_.steps.size(); ++i) {
    const bool skip_here = i == 8 || i == 17;
    EXPECT_EQ(sink_.steps[i].skipped.has_value(), skip_here) << "step " << i + 1;
  }
  EXPECT_EQ(*sink_.steps[8].skipped, 0);   // the navigation subgoal
  EXPECT_EQ(*sink_.steps[17].skipped, 1);  // then the inspection
  EXPECT_EQ(out.termination, Termination::kAllSkipped);
  EXPECT_EQ(out.tool_calls, 18);
  EXPECT_FALSE(out.success);
  EXPECT_DOUBLE_EQ(out.completion, 0.0);
  // The agent heard about the first skip (the second leaves nothing to do).
  int notified = 0;
  for (const auto& n : notes) {
    notified += n ==
                "notify 9 tool calls have passed without completing the current part of the "
                "task (go to a tomato plant). Skip it and continue with the next part of the "
                "task; do not come back to it.";
  }
  EXPECT_EQ(notified, 1);
  EXPECT_EQ(notes.front(), "begin robot_centric 10");  // the paper's main setting
  ASSERT_EQ(sink_.finished.size(), 1u);
  EXPECT_EQ(sink_.finished[0].termination, Termination::kAllSkipped);
}

TEST_F(EpisodeRunnerTest, TheSkipMessageSaysTheConfiguredCount) {
  RunnerOptions options;
  options.early_stop_calls = 4;
  std::vector<std::string> notes;
  Run(OneTomato(), LookAtMap, options, &notes);
  ASSERT_FALSE(sink_.steps.empty());
  EXPECT_EQ(*sink_.steps[3].skipped, 0);
  int notified = 0;
  for (const auto& n : notes) notified += n.rfind("notify 4 tool calls have passed", 0) == 0;
  EXPECT_EQ(notified, 1);
}

// ask_or_notify_human is answered by the supervisor the options name: by default one that
// answers from the judge's state, or today's plain acknowledgement.
TEST_F(EpisodeRunnerTest, TheSupervisorAnswersFromTheJudgesState) {
  auto ask = [](int, const EpisodeView&) {
    return Call("ask_or_notify_human", R"({"message": "Where do I go?", "reasoning": "ask"})");
  };
  RunnerOptions options;
  options.early_stop_calls = 0;
  options.step_cap_extra = 0;
  options.step_cap_per_subgoal = 1;
  Run(OneTomato(), ask, options);
  ASSERT_FALSE(sink_.steps.empty());
  EXPECT_EQ(sink_.steps[0].result_text,
            "The operator replied: Done: 0 of 2 parts of the task. Now: go to a tomato plant. Not "
            "reached yet: the robot has to stand close to such a plant, facing it.");
  sink_.steps.clear();
  options.supervisor = SupervisorKind::kAcknowledge;
  Run(OneTomato(), ask, options);
  ASSERT_FALSE(sink_.steps.empty());
  EXPECT_EQ(sink_.steps[0].result_text,
            "The operator replied: Message received. Continue with the task; if it is complete, "
            "no further action is needed.");
}

TEST_F(EpisodeRunnerTest, StepCapIsNineTimesSubgoalsPlusNine) {
  RunnerOptions options;
  options.early_stop_calls = 0;
  const EpisodeOutcome out = Run(OneTomato(), LookAtMap, options);
  EXPECT_EQ(out.termination, Termination::kStepCap);
  EXPECT_EQ(out.steps, 9 * 2 + 9);
}

TEST_F(EpisodeRunnerTest, ProgressResetsTheCountAndSuccessStopsTheEpisode) {
  // Drive next to tomato_03 at (-2, -2.5), face it, then wait: the navigation subgoal completes
  // at step 2 and the early stop counts from there.
  auto script = [](int step, const EpisodeView& view) -> agent::Turn {
    if (step == 1) {
      return Call("navigate_to_map_point",
                  R"({"x": -2.0, "y": -3.3, "object_name": "tomato plant", "reasoning": "go"})");
    }
    if (step == 2) {
      const double yaw = view.tools.world.base_pose().yaw_deg;
      double turn = std::remainder(90.0 - yaw, 360.0);
      char args[160];
      std::snprintf(args, sizeof(args),
                    R"({"angle": %.3f, "direction": "%s", "reasoning": "face the plant"})",
                    std::max(20.0, std::abs(turn)), turn >= 0 ? "left" : "right");
      return Call("rotate_robot", args);
    }
    return LookAtMap(step, view);
  };
  RunnerOptions polar;  // rotate_robot is a polar-mode tool
  polar.mode = Mode::kPolar;
  const EpisodeOutcome out = Run(OneTomato(), script, polar);
  ASSERT_GE(sink_.steps.size(), 2u);
  int nav_step = -1;
  for (const auto& s : sink_.steps) {
    if (!s.achieved.empty()) nav_step = s.index;
  }
  ASSERT_GT(nav_step, 0) << sink_.steps[0].result_text << " / " << sink_.steps[1].result_text;
  EXPECT_GT(sink_.steps[0].traveled_m, 0.5);
  // The skip comes nine calls after the navigation subgoal.
  for (const auto& s : sink_.steps) {
    if (s.skipped) {
      EXPECT_EQ(s.index, nav_step + 9);
    }
  }
  EXPECT_EQ(out.termination, Termination::kAllSkipped);
  EXPECT_DOUBLE_EQ(out.completion, 0.5);
  EXPECT_GT(out.traveled_m, 0.5);
}

TEST_F(EpisodeRunnerTest, UnknownToolsAndBadArgumentsAreToolCallsWithErrorResults) {
  auto script = [](int step, const EpisodeView&) -> agent::Turn {
    if (step == 1) return Call("fly_to_the_moon", "{}");
    if (step == 2) return Call("rotate_robot", R"({"angle": "ninety"})");
    if (step == 3) return Call("get_robot_centric_map_with_objects", R"({"reasoning": "x"})");
    agent::Turn done;
    done.kind = agent::Turn::Kind::kDone;
    done.message = "finished";
    return done;
  };
  RunnerOptions polar;
  polar.mode = Mode::kPolar;
  const EpisodeOutcome out = Run(OneTomato(), script, polar);
  ASSERT_EQ(sink_.steps.size(), 3u);
  EXPECT_EQ(sink_.steps[0].status, StepStatus::kUnknownTool);
  EXPECT_EQ(sink_.steps[1].status, StepStatus::kInvalidArguments);
  // Not served in polar mode.
  EXPECT_EQ(sink_.steps[2].status, StepStatus::kUnknownTool);
  EXPECT_EQ(out.tool_calls, 3);
  EXPECT_EQ(out.termination, Termination::kAgentDeclaredDone);
  EXPECT_EQ(out.message, "finished");
}

TEST_F(EpisodeRunnerTest, InfrastructureFaultsEndTheEpisodeAsSuch) {
  auto script = [](int step, const EpisodeView& view) -> agent::Turn {
    if (step < 3) return LookAtMap(step, view);
    agent::Turn t;
    t.kind = agent::Turn::Kind::kInfraError;
    t.message = "model server returned 503 five times";
    return t;
  };
  const EpisodeOutcome out = Run(OneTomato(), script);
  EXPECT_EQ(out.termination, Termination::kInfraError);
  EXPECT_FALSE(IsScored(out.termination));
  EXPECT_EQ(out.message, "model server returned 503 five times");
  EXPECT_EQ(out.tool_calls, 2);
  // An agent that throws is an infrastructure fault too.
  const EpisodeOutcome thrown = Run(OneTomato(), [](int, const EpisodeView&) -> agent::Turn {
    throw std::runtime_error("boom");
  });
  EXPECT_EQ(thrown.termination, Termination::kInfraError);
}

TEST_F(EpisodeRunnerTest, RepliesWithoutAToolCallAreStepsButNotToolCalls) {
  auto script = [](int step, const EpisodeView&) -> agent::Turn {
    agent::Turn t;
    t.kind = step < 5 ? agent::Turn::Kind::kNoToolCall : agent::Turn::Kind::kDone;
    t.message = "I think I should look around.";
    return t;
  };
  const EpisodeOutcome out = Run(OneTomato(), script);
  EXPECT_EQ(out.steps, 4);
  EXPECT_EQ(out.tool_calls, 0);
  EXPECT_EQ(sink_.steps[0].status, StepStatus::kNoToolCall);
}

TEST_F(EpisodeRunnerTest, ImagesAreEncodedOnlyWhenAsked) {
  RunnerOptions options;
  options.encode_images = true;
  auto script = [](int step, const EpisodeView& view) -> agent::Turn {
    if (step == 1) return Call("capture_tip_camera_image", R"({"reasoning": "look"})");
    agent::Turn t;
    t.kind = agent::Turn::Kind::kDone;
    return t;
    (void)view;
  };
  Run(OneTomato(), script, options);
  ASSERT_EQ(sink_.steps.size(), 1u);
  ASSERT_TRUE(sink_.steps[0].image.has_value());
  EXPECT_EQ(sink_.steps[0].image->mime, "image/jpeg");
  EXPECT_GT(sink_.steps[0].image->bytes.size(), 1000u);
  ASSERT_TRUE(sink_.steps[0].capture.has_value());
}

TEST_F(EpisodeRunnerTest, ImagesOfMotionsReachTheAgentAndTheStepButAreNoCaptures) {
  RunnerOptions options;
  options.encode_images = true;
  options.mode = Mode::kPolar;  // rotate_robot is a polar-mode tool
  auto script = [](int step, const EpisodeView&) -> agent::Turn {
    switch (step) {
      case 1:
        return Call("rotate_robot", R"({"angle": 30, "direction": "left", "reasoning": "turn"})");
      case 2:
        return Call("set_joint_configuration",
                    R"({"configuration_mode": "scanning_position", "reasoning": "arm out"})");
      case 3:
        return Call("move_tip_camera", R"({"direction": "backward", "reasoning": "step back"})");
      case 4:
        return Call("capture_tip_camera_image", R"({"reasoning": "photo"})");
      default: {
        agent::Turn t;
        t.kind = agent::Turn::Kind::kDone;
        return t;
      }
    }
  };
  std::vector<std::string> notes;
  Run(OneTomato(), script, options, &notes);
  ASSERT_EQ(sink_.steps.size(), 4u);
  const std::vector<std::string> observed(notes.begin() + 1, notes.begin() + 5);
  EXPECT_EQ(observed,
            (std::vector<std::string>{"observe rotate_robot ok image 640x480",
                                      "observe set_joint_configuration ok",
                                      "observe move_tip_camera ok image 640x480",
                                      "observe capture_tip_camera_image ok image 640x480"}));
  EXPECT_TRUE(sink_.steps[0].image.has_value());
  EXPECT_FALSE(sink_.steps[1].image.has_value());
  EXPECT_TRUE(sink_.steps[2].image.has_value());
  EXPECT_FALSE(sink_.steps[0].capture.has_value()) << "a front view is no photograph";
  EXPECT_FALSE(sink_.steps[2].capture.has_value()) << "nor is the view a tip move returns";
  EXPECT_TRUE(sink_.steps[3].capture.has_value()) << "only the capture is";
}

TEST(CaptureTruthTest, TheJudgeSeesWhereAPhotoWasTakenFrom) {
  tools::TipCapture capture;
  capture.base = {1.5, -2.0, 90.0};
  capture.arm_joints = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  capture.width = 640;
  capture.height = 480;
  const tasks::CaptureTruth truth = ToCaptureTruth(capture);
  ASSERT_TRUE(truth.pose.has_value()) << "without a pose no capture could be a repeat";
  EXPECT_EQ(truth.pose->base.x_m, 1.5);
  EXPECT_EQ(truth.pose->base.y_m, -2.0);
  EXPECT_EQ(truth.pose->base.yaw_deg, 90.0);
  EXPECT_EQ(truth.pose->arm_joints_rad, (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5, 0.6}));
  EXPECT_EQ(truth.width, 640);
  // The stored ground truth keeps the pose, so that a re-scoring sees repeats too.
  const std::string json = CaptureTruthJson(capture);
  EXPECT_NE(json.find(R"("base":[1.5,-2.0,90.0])"), std::string::npos) << json;
  EXPECT_NE(json.find(R"("arm_joints_rad":[0.1,0.2,0.3,0.4,0.5,0.6])"), std::string::npos) << json;
}

TEST_F(EpisodeRunnerTest, RejectsAStartPoseTheRobotCannotTake) {
  tasks::Task t = OneTomato();
  t.start = {-2.0, -2.5, 0};  // on a tomato stem
  EXPECT_THROW(Run(t, LookAtMap), InputError);
}

}  // namespace
}  // namespace horti::episode
