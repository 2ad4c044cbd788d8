#include "harness/tools/tool_registry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/rng.h"
#include "harness/perception/camera_geometry.h"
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
  EXPECT_FALSE(r.image.has_value()) << "the authors' set_joint_configuration returns no image";
  const Eigen::Vector3d before = world_.CameraPose(world_.CameraId("tip")).translation();
  r = Call("move_tip_camera", R"({"direction": "up", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_NEAR(world_.CameraPose(world_.CameraId("tip")).translation().z() - before.z(), 0.10, 0.005)
      << "the authors' fixed step of about 0.1 m";
  EXPECT_NE(r.text.find("moved 10 cm"), std::string::npos) << r.text;
  ASSERT_TRUE(Call("capture_tip_camera_image").ok());
  r = Call("center_tip_camera_on_target_point", R"({"x": 9000, "y": 240, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed);
  EXPECT_NE(r.text.find("outside"), std::string::npos) << r.text;
  EXPECT_FALSE(r.image.has_value()) << "a refused pixel moves nothing";
}

// The first pixel (scanning rows from the centre outwards) of `f` with a depth reading at least
// `min_offset_px` from the image centre.
std::pair<int, int> PixelWithDepth(const sim::Frame& f, int min_offset_px) {
  const int w = f.intrinsics.width, h = f.intrinsics.height;
  for (int v = h / 2; v < h; v += 7) {
    for (int u = w / 2 + min_offset_px; u < w; u += 7) {
      if (f.depth_m[static_cast<size_t>(v) * w + u] > 0) return {u, v};
    }
  }
  ADD_FAILURE() << "no pixel with depth";
  return {w / 2, h / 2};
}

// Whether `frame` was rendered by `camera` at its pose now.
::testing::AssertionResult TakenNowBy(const sim::World& world, const sim::Frame& frame,
                                      const std::string& camera) {
  if (frame.camera != camera) return ::testing::AssertionFailure() << "camera " << frame.camera;
  const Eigen::Isometry3d X_WC = world.CameraPose(world.CameraId(camera));
  const double d = (frame.X_WC.translation() - X_WC.translation()).norm();
  if (d > 1e-9) return ::testing::AssertionFailure() << "taken " << d << " m from here";
  return ::testing::AssertionSuccess();
}

TEST_F(ToolRegistryTest, TipMovesReturnTheNewTipImageThatTheNextCentringPointsAt) {
  // Facing an eggplant from the aisle: every move and centring returns the tip camera's new view,
  // with its pixel grid, and the next centring points at that view's pixels. None of them is a
  // photograph for the judge.
  world_.SetBasePose({-2.0, -0.27, 90});
  ASSERT_TRUE(Call("set_joint_configuration",
                   R"({"configuration_mode": "scanning_position", "reasoning": "r"})")
                  .ok());
  ToolResult r = Call("move_tip_camera", R"({"direction": "backward", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  ASSERT_TRUE(r.image.has_value());
  EXPECT_EQ(r.image->width, 640);
  EXPECT_EQ(r.image->height, 480);
  EXPECT_NE(r.text.find("grid lines every 80 px"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("a view only"), std::string::npos) << r.text;
  ASSERT_TRUE(context_.last_tip_frame.has_value());
  EXPECT_TRUE(TakenNowBy(world_, *context_.last_tip_frame, "tip"));
  const perception::ViewImage same = perception::RenderTipGrid(*context_.last_tip_frame);
  EXPECT_EQ(r.image->rgb, same.rgb) << "the image returned is the frame centring points at";

  // Centre on a pixel of the image move_tip_camera returned, with no capture in between.
  const auto [u, v] = PixelWithDepth(*context_.last_tip_frame, 60);
  const Eigen::Vector3d p_W = perception::FramePixelToWorld(*context_.last_tip_frame, u, v);
  r = Call("center_tip_camera_on_target_point", R"({"x": )" + std::to_string(u) + R"(, "y": )" +
                                                    std::to_string(v) + R"(, "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  ASSERT_TRUE(r.image.has_value());
  EXPECT_EQ(r.image->width, 640);
  const Eigen::Isometry3d X_WC = world_.CameraPose(world_.CameraId("tip"));
  const auto px = perception::WorldToPixel(context_.last_tip_frame->intrinsics, X_WC, p_W);
  ASSERT_TRUE(px.has_value());
  EXPECT_NEAR(px->x(), 319.5, 6) << "the point at (" << u << ", " << v << ") is now centred";
  EXPECT_NEAR(px->y(), 239.5, 6);
  EXPECT_TRUE(TakenNowBy(world_, *context_.last_tip_frame, "tip")) << "and is the new image";
  EXPECT_TRUE(context_.captures.empty()) << "views are not photographs";

  // A blocked or partial move still shows where the camera ended up.
  for (int k = 0; k < 12; ++k) {
    r = Call("move_tip_camera", R"({"direction": "forward", "reasoning": "r"})");
    if (!r.ok()) break;
  }
  EXPECT_EQ(r.status, ToolResult::Status::kFailed) << "the arm's reach ends within 1.2 m";
  EXPECT_TRUE(r.image.has_value());
  EXPECT_TRUE(TakenNowBy(world_, *context_.last_tip_frame, "tip"));

  // Only capture_tip_camera_image takes the photographs the judge scores.
  ASSERT_TRUE(Call("capture_tip_camera_image").ok());
  EXPECT_EQ(context_.captures.size(), 1u);

  // The arm's stored poses return no image, and the old one no longer matches the camera.
  r = Call("set_joint_configuration",
           R"({"configuration_mode": "home_position", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_FALSE(context_.last_tip_frame.has_value());
  r = Call("center_tip_camera_on_target_point", R"({"x": 320, "y": 240, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed);
}

TEST_F(ToolRegistryTest, RotateRobotReturnsTheFrontImageThatNavigateToImagePointUses) {
  ToolResult r = Call("rotate_robot", R"({"angle": 90, "direction": "right", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  ASSERT_TRUE(r.image.has_value());
  EXPECT_EQ(r.image->width, 640);
  EXPECT_EQ(r.image->height, 480);
  EXPECT_NE(r.text.find("Front camera image"), std::string::npos) << r.text;
  ASSERT_TRUE(context_.last_front_frame.has_value());
  EXPECT_TRUE(TakenNowBy(world_, *context_.last_front_frame, "front"));
  EXPECT_EQ(r.image->rgb, context_.last_front_frame->rgb) << "the plain image, no overlay";
  EXPECT_FALSE(context_.last_polar_actions.has_value()) << "no numbered moves drawn";

  // Drive to the floor point at the bottom centre of the returned image.
  const Eigen::Vector3d p_W = perception::FramePixelToWorld(*context_.last_front_frame, 320, 440);
  r = Call("navigate_to_image_point", R"({"x": 320, "y": 440, "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_FALSE(r.image.has_value()) << "the authors' navigation tools return no image";
  EXPECT_NEAR(world_.base_pose().x_m, p_W.x(), 0.05);
  EXPECT_NEAR(world_.base_pose().y_m, p_W.y(), 0.05);
}

TEST_F(ToolRegistryTest, ExecuteActionIdReturnsTheImageWithTheNextActions) {
  ASSERT_TRUE(Call("capture_front_camera_with_potential_actions").ok());
  const perception::PolarAction first = context_.last_polar_actions->front();
  ToolResult r = Call("execute_action_id",
                      R"({"action_id": )" + std::to_string(first.id) + R"(, "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  ASSERT_TRUE(r.image.has_value());
  EXPECT_EQ(r.image->width, 640);
  EXPECT_NE(r.text.find("id 1:"), std::string::npos) << "the new moves are listed: " << r.text;
  ASSERT_TRUE(context_.last_front_frame.has_value());
  EXPECT_TRUE(TakenNowBy(world_, *context_.last_front_frame, "front"));
  ASSERT_TRUE(context_.last_polar_actions.has_value());
  ASSERT_FALSE(context_.last_polar_actions->empty());
  // The returned numbers are moves from the new pose, and the next call runs them.
  const perception::PolarAction next = context_.last_polar_actions->back();
  const sim::BasePose at = world_.base_pose();
  const double yaw = (at.yaw_deg + next.angle_deg) * M_PI / 180;
  EXPECT_NEAR(next.end_W.x(), at.x_m + next.distance_m * std::cos(yaw), 0.02);
  EXPECT_NEAR(next.end_W.y(), at.y_m + next.distance_m * std::sin(yaw), 0.02);
  r = Call("execute_action_id",
           R"({"action_id": )" + std::to_string(next.id) + R"(, "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_NEAR(world_.base_pose().x_m, next.end_W.x(), 0.03) << r.text;
  EXPECT_NEAR(world_.base_pose().y_m, next.end_W.y(), 0.03);
  // A base motion without an image lets the numbers expire: they were moves from the old pose.
  r = Call("navigate_to_map_point", R"({"x": 0, "y": 0, "object_name": "", "reasoning": "r"})");
  ASSERT_TRUE(r.ok()) << r.text;
  EXPECT_FALSE(r.image.has_value());
  EXPECT_FALSE(context_.last_polar_actions.has_value());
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
  r = Call("execute_action_id", R"({"action_id": 99, "reasoning": "r"})");
  EXPECT_EQ(r.status, ToolResult::Status::kFailed) << "no such number in the returned image";
  EXPECT_FALSE(r.image.has_value()) << "nothing moved";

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
  EXPECT_FALSE(r.image.has_value()) << "the authors' rotate_robot_and_move_forward returns none";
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
