#include "harness/tools/tool_registry.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/rng.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::tools {
namespace {

class ToolRegistryTest : public ::testing::Test {
 protected:
  ToolRegistryTest()
      : scene_(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"))),
        world_(scene_),
        renderer_(world_),
        map_(perception::BuildGroundTruthMap(scene_)),
        arm_(world_, control::ArmObstacles::Octree(map_.octree)),
        context_{world_, renderer_, map_, supervisor_} {
    context_.arm = &arm_;
    RegisterObservationTools(registry_);
    RegisterArmTools(registry_);
    RegisterBaseTools(registry_);
    world_.SetBasePose({0, 0, 90});
  }

  ToolResult Call(const std::string& name, const std::string& args = R"({"reasoning": "test"})") {
    return registry_.Execute(context_, name, args);
  }

  scenes::Scene scene_;
  sim::World world_;
  sim::Renderer renderer_;
  perception::SemanticMap map_;
  ScriptedSupervisor supervisor_;
  control::ArmController arm_;
  ToolContext context_;
  ToolRegistry registry_;
};

TEST_F(ToolRegistryTest, MapToolsReturnImageAndText) {
  const ToolResult global = Call("get_occupancy_map_with_objects");
  ASSERT_TRUE(global.ok()) << global.text;
  ASSERT_TRUE(global.image.has_value());
  EXPECT_GT(global.image->width, 400);
  EXPECT_NE(global.text.find("tomato plant"), std::string::npos);
  const ToolResult local = Call("get_robot_centric_map_with_objects");
  ASSERT_TRUE(local.ok());
  ASSERT_TRUE(local.image.has_value());
}

TEST_F(ToolRegistryTest, PotentialActionsAreRememberedForExecuteActionId) {
  EXPECT_FALSE(context_.last_polar_actions.has_value());
  const ToolResult r = Call("capture_front_camera_with_potential_actions");
  ASSERT_TRUE(r.ok()) << r.text;
  ASSERT_TRUE(context_.last_polar_actions.has_value());
  EXPECT_FALSE(context_.last_polar_actions->empty()) << "the central aisle leaves room to move";
  EXPECT_NE(r.text.find("id 1:"), std::string::npos) << r.text;
  EXPECT_EQ(r.image->width, 640);
}

TEST_F(ToolRegistryTest, TipCaptureRecordsWhatTheCameraSees) {
  // Facing an eggplant from the aisle with the arm scanning: the capture lists that plant's parts.
  world_.SetBasePose({-2.0, -0.27, 90});
  world_.SetArmConfiguration("scanning");
  const ToolResult r = Call("capture_tip_camera_image");
  ASSERT_TRUE(r.ok()) << r.text;
  ASSERT_EQ(context_.captures.size(), 1u);
  const TipCapture& c = context_.captures[0];
  ASSERT_FALSE(c.objects.empty());
  EXPECT_EQ(c.objects[0].plant_type, "eggplant");
  int total = 0;
  for (const VisibleObject& o : c.objects) {
    EXPECT_GT(o.pixels, 0);
    EXPECT_GE(o.plant_id, 0);
    total += o.pixels;
  }
  EXPECT_LE(total, 640 * 480);
  EXPECT_EQ(c.call_index, 1);
  EXPECT_NE(r.text.find("Photo 1"), std::string::npos);
}

TEST_F(ToolRegistryTest, ArmToolsMoveTheTipCamera) {
  ToolResult r =
      Call("center_tip_camera_on_target_point", R"({"x": 320, "y": 240, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed) << "no tip image yet";
  r = Call("set_joint_configuration",
           R"({"configuration_mode": "scanning_position", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  const Eigen::Vector3d before = world_.CameraPose(world_.CameraId("tip")).translation();
  r = Call("move_tip_camera", R"({"direction": "up", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_NEAR(world_.CameraPose(world_.CameraId("tip")).translation().z() - before.z(), 0.05,
              0.005);
  ASSERT_TRUE(Call("capture_tip_camera_image").ok());
  r = Call("center_tip_camera_on_target_point", R"({"x": 9000, "y": 240, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed);
  EXPECT_NE(r.text.find("outside"), std::string::npos) << r.text;
}

TEST_F(ToolRegistryTest, BaseToolsDriveAndCountTheDistance) {
  ToolResult r = Call("execute_action_id", R"({"action_id": 1, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed) << "no potential-actions image yet";
  ASSERT_TRUE(Call("capture_front_camera_with_potential_actions").ok());
  const perception::PolarAction action = context_.last_polar_actions->front();
  r = Call("execute_action_id",
           R"({"action_id": )" + std::to_string(action.id) + R"(, "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_NEAR(world_.base_pose().x_m, action.end_W.x(), 0.03) << r.text;
  EXPECT_NEAR(world_.base_pose().y_m, action.end_W.y(), 0.03);
  EXPECT_NEAR(context_.traveled_m, action.distance_m, 0.03);
  r = Call("execute_action_id", R"({"action_id": 1, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed) << "the numbers expire with their image";

  r = Call("rotate_robot", R"({"angle": 90, "direction": "right", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  r = Call("navigate_to_map_point", R"({"x": 0, "y": -1.75, "object_name": "", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_NEAR(world_.base_pose().x_m, 0, 0.05);
  EXPECT_NEAR(world_.base_pose().y_m, -1.75, 0.05);
  // Driving with the arm out is refused and drives nothing.
  ASSERT_TRUE(Call("set_joint_configuration",
                   R"({"configuration_mode": "scanning_position", "reasoning": "r"})")
                  .ok());
  const double traveled = context_.traveled_m;
  r = Call("rotate_robot_and_move_forward",
           R"({"angle": 0, "direction": "clockwise", "distance": 1, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed);
  EXPECT_DOUBLE_EQ(context_.traveled_m, traveled);
}

TEST_F(ToolRegistryTest, HumanChannelGoesThroughTheSupervisor) {
  const ToolResult r =
      Call("ask_or_notify_human", R"({"reasoning": "done", "message": "Task complete."})");
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(supervisor_.messages().size(), 1u);
  EXPECT_EQ(supervisor_.messages()[0], "Task complete.");
  EXPECT_NE(r.text.find("The operator replied"), std::string::npos);
}

TEST_F(ToolRegistryTest, BadCallsAreResultsNotExceptions) {
  ToolResult r = Call("capture_tip_camera_image", R"({"reasoning": 5})");
  EXPECT_EQ(r.status, ToolResult::Status::kInvalidArguments);
  EXPECT_EQ(r.field, "reasoning");
  r = Call("fly_to_the_moon");
  EXPECT_EQ(r.status, ToolResult::Status::kUnknownTool);
  EXPECT_NE(r.text.find("Available tools"), std::string::npos);
  ToolRegistry throwing;
  throwing.Register("rotate_robot", [](ToolContext&, const std::string&) -> ToolResult {
    throw std::runtime_error("boom");
  });
  r = throwing.Execute(context_, "rotate_robot",
                       R"({"angle": 30, "direction": "left", "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kInternalError);
  EXPECT_NE(r.text.find("boom"), std::string::npos);
}

TEST_F(ToolRegistryTest, FuzzedCallsNeverEscape) {
  Rng rng(7);
  const auto names = registry_.Names();
  const char* values[] = {"1", "\"x\"", "null", "[]", "{}", "true", "-1e9", "\"test\""};
  for (int i = 0; i < 1000; ++i) {
    const std::string& name = names[rng.UniformInt(0, static_cast<int>(names.size()) - 1)];
    std::string args = "{";
    const int keys = rng.UniformInt(0, 3);
    for (int k = 0; k < keys; ++k) {
      const char* key =
          rng.Bernoulli(0.7) ? (rng.Bernoulli(0.5) ? "reasoning" : "message") : "other";
      args += std::string(k ? "," : "") + "\"" + key + "\": " + values[rng.UniformInt(0, 7)];
    }
    args += rng.Bernoulli(0.05) ? "" : "}";
    ToolResult r;
    ASSERT_NO_THROW(r = Call(name, args)) << name << " " << args;
    EXPECT_NE(r.status, ToolResult::Status::kInternalError)
        << name << " " << args << ": " << r.text;
    if (r.status == ToolResult::Status::kInvalidArguments) {
      EXPECT_FALSE(r.field.empty());
    }
  }
}

}  // namespace
}  // namespace horti::tools
