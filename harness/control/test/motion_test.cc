#include "harness/control/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "harness/perception/occupancy_grid.h"
#include "scenes/scene.h"
#include "scenes/scene_spec.h"

namespace horti::control {
namespace {

using perception::Cell;

// A 6 m x 4 m greenhouse (interior x -3..3, y -2..2) with one tomato plant at (1.5, 0).
constexpr const char* kTinyScene = R"(name: tiny
seed: 3
robot_start:
  position: [-2, 0]
  yaw_deg: 0
walls:
  - {name: north, center: [0, 2.1], length_m: 6, thickness_m: 0.2, height_m: 2.8}
  - {name: south, center: [0, -2.1], length_m: 6, thickness_m: 0.2, height_m: 2.8}
  - {name: east, center: [3.1, 0], yaw_deg: 90, length_m: 4.4, thickness_m: 0.2, height_m: 2.8}
  - {name: west, center: [-3.1, 0], yaw_deg: 90, length_m: 4.4, thickness_m: 0.2, height_m: 2.8}
rows:
  - {name: row_1, crop: tomato, start: [1.5, 0], spacing_m: 1, count: 1}
)";

const scenes::Scene& TinyScene() {
  static const auto* scene =
      new scenes::Scene(scenes::BuildScene(scenes::ParseSceneSpec(kTinyScene, "tiny.yaml")));
  return *scene;
}

sim::World WorldAt(double x, double y, double yaw_deg) {
  sim::World world(TinyScene());
  world.SetBasePose({x, y, yaw_deg});
  return world;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(MotionTest, DrivesForwardAndBackwardAlongTheHeading) {
  sim::World world = WorldAt(-2, 0, 90);
  const MotionResult r = DriveForward(world, 1.2);
  EXPECT_EQ(r.status, MotionStatus::kOk);
  EXPECT_TRUE(r.ok());
  EXPECT_NEAR(r.final_pose.x_m, -2, 1e-12);
  EXPECT_NEAR(r.final_pose.y_m, 1.2, 1e-12);
  EXPECT_EQ(r.final_pose.yaw_deg, 90);
  EXPECT_NEAR(r.traveled_m, 1.2, 1e-12);
  EXPECT_EQ(r.rotated_deg, 0);
  EXPECT_EQ(r.message, "drove 1.2 m forward; now at (-2, 1.2), heading 90 deg");
  // The world is where the result says.
  EXPECT_NEAR(world.base_pose().y_m, 1.2, 1e-12);

  const MotionResult back = DriveForward(world, -0.7);
  EXPECT_EQ(back.status, MotionStatus::kOk);
  EXPECT_NEAR(back.final_pose.y_m, 0.5, 1e-12);
  EXPECT_NEAR(back.traveled_m, 0.7, 1e-12);  // a distance, never negative
  EXPECT_TRUE(Contains(back.message, "drove 0.7 m backward"));
}

TEST(MotionTest, ABlockedDriveStopsAtTheLastFreePose) {
  sim::World world = WorldAt(-1, 0, 0);
  ExecutionOptions options;
  options.step_m = 0.02;
  const MotionResult r = DriveForward(world, 3, options);
  EXPECT_EQ(r.status, MotionStatus::kBlocked);
  EXPECT_FALSE(r.ok());
  // The chassis front (0.25 m ahead of the centre) stops at the plant's 0.15 m stem zone.
  const scenes::Scene& scene = TinyScene();
  EXPECT_FALSE(scenes::PoseConflict(scene, r.final_pose.x_m, r.final_pose.y_m, 0));
  EXPECT_TRUE(scenes::PoseConflict(scene, r.final_pose.x_m + options.step_m, 0, 0));
  EXPECT_NEAR(r.final_pose.x_m, 1.5 - 0.15 - 0.25, options.step_m + 1e-9);
  EXPECT_NEAR(r.traveled_m, r.final_pose.x_m + 1, 1e-9);
  EXPECT_EQ(world.base_pose().x_m, r.final_pose.x_m);
  EXPECT_TRUE(Contains(r.message, "blocked after driving ")) << r.message;
  EXPECT_TRUE(Contains(r.message, "driving further would put the robot inside plant tomato_01"))
      << r.message;
  EXPECT_TRUE(Contains(r.message, "stopped at (")) << r.message;
}

TEST(MotionTest, RotatesInPlaceAndWrapsTheHeading) {
  sim::World world = WorldAt(-2, 0, 0);
  MotionResult r = RotateInPlace(world, 90);
  EXPECT_EQ(r.status, MotionStatus::kOk);
  EXPECT_EQ(r.final_pose.yaw_deg, 90);
  EXPECT_NEAR(r.rotated_deg, 90, 1e-9);
  EXPECT_EQ(r.traveled_m, 0);
  EXPECT_EQ(r.final_pose.x_m, -2);
  EXPECT_EQ(r.message, "turned 90 deg left; now at (-2, 0), heading 90 deg");
  // Headings stay in (-180, 180].
  r = RotateInPlace(world, 180);
  EXPECT_EQ(r.final_pose.yaw_deg, -90);
  r = RotateInPlace(world, -90);
  EXPECT_EQ(r.final_pose.yaw_deg, 180);
  EXPECT_TRUE(Contains(r.message, "turned 90 deg right"));
  r = RotateInPlace(world, 720);
  EXPECT_EQ(r.final_pose.yaw_deg, 180);
  EXPECT_NEAR(r.rotated_deg, 720, 1e-9);
}

TEST(MotionTest, ARotationThatSweepsACornerIntoAStemIsBlocked) {
  // Facing the plant with the chassis front 5 cm from its stem zone: a quarter turn left swings the
  // front-right corner (0.31 m from the centre) into it.
  sim::World world = WorldAt(1.05, 0, 0);
  ASSERT_FALSE(scenes::PoseConflict(TinyScene(), 1.05, 0, 0));
  ASSERT_FALSE(scenes::PoseConflict(TinyScene(), 1.05, 0, 90));
  const MotionResult r = RotateInPlace(world, 90);
  EXPECT_EQ(r.status, MotionStatus::kBlocked);
  EXPECT_GT(r.rotated_deg, 0);
  EXPECT_LT(r.rotated_deg, 45);
  EXPECT_NEAR(r.final_pose.yaw_deg, r.rotated_deg, 1e-9);
  EXPECT_FALSE(
      scenes::PoseConflict(TinyScene(), r.final_pose.x_m, r.final_pose.y_m, r.final_pose.yaw_deg));
  EXPECT_TRUE(Contains(r.message, "turning further would put the robot inside plant tomato_01"))
      << r.message;
}

TEST(MotionTest, FollowsAPathTurningThenDrivingToEachWaypoint) {
  sim::World world = WorldAt(-2, 0, 0);
  // The first point is the robot's own position (within 1 mm): skipped, not turned to.
  const std::vector<Eigen::Vector2d> path = {{-2.0005, 0}, {-2, 1}, {0, 1}};
  const MotionResult r = FollowPath(world, path);
  EXPECT_EQ(r.status, MotionStatus::kOk);
  // It lands exactly on the last waypoint, facing along the last segment.
  EXPECT_EQ(r.final_pose.x_m, 0);
  EXPECT_EQ(r.final_pose.y_m, 1);
  EXPECT_NEAR(r.final_pose.yaw_deg, 0, 1e-9);
  EXPECT_NEAR(r.traveled_m, 3, 1e-9);
  EXPECT_NEAR(r.rotated_deg, 180, 1e-9);  // +90 to face north, -90 to face east
  EXPECT_EQ(r.message,
            "followed the path of 3 waypoints, driving 3 m; now at (0, 1), heading 0 deg");
}

TEST(MotionTest, TurnsTheShorterWayAndEndsAtTheRequestedHeading) {
  sim::World world = WorldAt(-2, 0, 170);
  ExecutionOptions options;
  options.final_yaw_deg = -100;
  // Facing 170 deg, a point due south: -90 deg is 100 deg to the left (through 180), not 260 right.
  const MotionResult r = FollowPath(world, {{-2, -1}}, options);
  EXPECT_EQ(r.status, MotionStatus::kOk);
  EXPECT_NEAR(r.final_pose.yaw_deg, -100, 1e-9);
  EXPECT_NEAR(r.rotated_deg, 100 + 10, 1e-9);
  EXPECT_NEAR(r.final_pose.y_m, -1, 1e-12);
}

TEST(MotionTest, ABlockedPathSaysHowManyWaypointsWereReached) {
  sim::World world = WorldAt(-2, 0, 0);
  const MotionResult r = FollowPath(world, {{-1, 0}, {2.5, 0}, {2.5, 1}});
  EXPECT_EQ(r.status, MotionStatus::kBlocked);
  EXPECT_TRUE(Contains(r.message, "(reached 1 of 3 waypoints)")) << r.message;
  EXPECT_LT(r.final_pose.x_m, 1.5);
  EXPECT_GT(r.final_pose.x_m, -1);
}

TEST(MotionTest, NoBaseMotionUnlessTheArmIsHome) {
  sim::World world = WorldAt(-2, 0, 0);
  EXPECT_TRUE(ArmIsHome(world));
  world.SetArmConfiguration("scanning");
  EXPECT_FALSE(ArmIsHome(world));
  const std::vector<MotionResult> results = {
      DriveForward(world, 1), RotateInPlace(world, 30), FollowPath(world, {{-1, 0}}),
      Navigate(world, perception::MakeGrid(-3, -2, 120, 80, 0.05, Cell::kFree), {-1, 0})};
  for (const MotionResult& r : results) {
    EXPECT_EQ(r.status, MotionStatus::kRefused);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.final_pose.x_m, -2);
    EXPECT_EQ(r.traveled_m, 0);
    EXPECT_EQ(r.message,
              "the base did not move: the arm is not in its home configuration; call "
              "set_joint_configuration with home_position first");
  }
  EXPECT_EQ(world.base_pose().x_m, -2);
  world.SetArmConfiguration("home");
  EXPECT_TRUE(ArmIsHome(world));
  EXPECT_TRUE(DriveForward(world, 0.5).ok());
}

// The tiny greenhouse's interior, less the robot's radius at the walls, as a free grid with the
// cells within 0.5 m of the plant occupied (what an inflated map would hold).
perception::OccupancyGrid InflatedTinyGrid() {
  perception::OccupancyGrid grid = perception::MakeGrid(-2.6, -1.6, 104, 64, 0.05, Cell::kFree);
  for (int iy = 0; iy < grid.height; ++iy) {
    for (int ix = 0; ix < grid.width; ++ix) {
      if ((grid.CenterOf(ix, iy) - Eigen::Vector2d(1.5, 0)).norm() < 0.5)
        grid.Set(ix, iy, Cell::kOccupied);
    }
  }
  return grid;
}

TEST(MotionTest, NavigatesToAGoalOrSaysWhyNot) {
  const perception::OccupancyGrid grid = InflatedTinyGrid();
  sim::World world = WorldAt(-2, 0, 0);
  MotionResult r = Navigate(world, grid, {2.3, 1.2});
  EXPECT_EQ(r.status, MotionStatus::kOk) << r.message;
  EXPECT_NEAR(r.final_pose.x_m, 2.3, 1e-9);
  EXPECT_NEAR(r.final_pose.y_m, 1.2, 1e-9);
  EXPECT_GE(r.traveled_m, std::hypot(4.3, 1.2) - 1e-9);
  EXPECT_EQ(r.message.rfind("planned a ", 0), 0u) << r.message;
  EXPECT_TRUE(Contains(r.message, "; followed the path of ")) << r.message;

  // A goal on the plant: driven to the nearest reachable free point instead.
  r = Navigate(world, grid, {1.5, 0});
  EXPECT_EQ(r.status, MotionStatus::kGoalSnapped) << r.message;
  EXPECT_TRUE(r.ok());
  EXPECT_NEAR(std::hypot(r.final_pose.x_m - 1.5, r.final_pose.y_m), 0.5, 0.1);

  // Off the grid: unreachable, and the robot stays where it is.
  const sim::BasePose before = world.base_pose();
  r = Navigate(world, grid, {10, 0});
  EXPECT_EQ(r.status, MotionStatus::kUnreachable);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.message.rfind("the base did not move: ", 0), 0u) << r.message;
  EXPECT_EQ(r.final_pose.x_m, before.x_m);
  EXPECT_EQ(world.base_pose().x_m, before.x_m);
  EXPECT_EQ(world.base_pose().y_m, before.y_m);
  EXPECT_EQ(r.traveled_m, 0);
}

TEST(MotionTest, BadOptionsNameTheFieldAndValue) {
  auto error = [](const ExecutionOptions& o) {
    try {
      o.Validate();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  ExecutionOptions o;
  EXPECT_EQ(error(o), "accepted");
  o.step_m = 0;
  EXPECT_EQ(error(o), "execution: step_m: must be in (0, 0.5], got 0");
  o.step_m = 0.6;
  EXPECT_EQ(error(o), "execution: step_m: must be in (0, 0.5], got 0.6");
  o = {};
  o.turn_step_deg = 50;
  EXPECT_EQ(error(o), "execution: turn_step_deg: must be in (0, 45], got 50");
  o = {};
  o.final_yaw_deg = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error(o), "execution: final_yaw_deg: must be finite");
  // Every motion checks its options before moving.
  sim::World world = WorldAt(-2, 0, 0);
  ExecutionOptions bad;
  bad.step_m = -1;
  EXPECT_THROW(DriveForward(world, 1, bad), InputError);
  EXPECT_THROW(RotateInPlace(world, 10, bad), InputError);
  EXPECT_THROW(FollowPath(world, {{-1, 0}}, bad), InputError);
  EXPECT_EQ(world.base_pose().x_m, -2);
}

TEST(MotionTest, StatusNames) {
  EXPECT_STREQ(MotionStatusName(MotionStatus::kOk), "ok");
  EXPECT_STREQ(MotionStatusName(MotionStatus::kGoalSnapped), "goal_snapped");
  EXPECT_STREQ(MotionStatusName(MotionStatus::kBlocked), "blocked");
  EXPECT_STREQ(MotionStatusName(MotionStatus::kRefused), "refused");
  EXPECT_STREQ(MotionStatusName(MotionStatus::kUnreachable), "unreachable");
}

}  // namespace
}  // namespace horti::control
