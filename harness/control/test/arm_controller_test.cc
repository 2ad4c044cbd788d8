#include "harness/control/arm_controller.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "harness/sim/renderer.h"
#include "scenes/builtin_scenes.h"

namespace horti::control {
namespace {

class ArmControllerTest : public ::testing::Test {
 protected:
  ArmControllerTest() : world_(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"))) {
    world_.SetBasePose({0, 0, 90});  // the central aisle, nothing within reach
  }
  Eigen::Vector3d TipPosition() { return world_.CameraPose(world_.CameraId("tip")).translation(); }
  sim::World world_;
};

TEST_F(ArmControllerTest, NamedConfigurationsAreCollisionFreeAndReachable) {
  ArmController arm(world_);
  world_.SetArmConfiguration("home");
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "");
  ArmResult r = arm.GoToConfiguration("scanning");
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "");
  r = arm.GoToConfiguration("home");
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_THROW(arm.GoToConfiguration("dancing"), InputError);
}

TEST_F(ArmControllerTest, MoveTipStepsFiveCentimetresInTheCameraFrame) {
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_);
  const std::pair<TipDirection, int> cases[] = {
      {TipDirection::kUp, -1},   {TipDirection::kDown, 1},    {TipDirection::kLeft, -1},
      {TipDirection::kRight, 1}, {TipDirection::kForward, 1}, {TipDirection::kBackward, -1}};
  for (const auto& [dir, sign] : cases) {
    const Eigen::Isometry3d before = world_.CameraPose(world_.CameraId("tip"));
    const int axis = (dir == TipDirection::kUp || dir == TipDirection::kDown)      ? 1
                     : (dir == TipDirection::kLeft || dir == TipDirection::kRight) ? 0
                                                                                   : 2;
    const ArmResult r = arm.MoveTip(dir);
    ASSERT_TRUE(r.ok()) << r.message;
    const Eigen::Isometry3d after = world_.CameraPose(world_.CameraId("tip"));
    const Eigen::Vector3d moved_C =
        before.linear().transpose() * (after.translation() - before.translation());
    EXPECT_NEAR(sign * moved_C[axis], 0.05, 0.005) << "axis " << axis;
    EXPECT_LT((moved_C - moved_C[axis] * Eigen::Vector3d::Unit(axis)).norm(), 0.005) << "straight";
    EXPECT_LT((after.linear() - before.linear()).norm(), 0.01) << "orientation kept";
  }
}

// Steps the tip camera forward until a step is refused (at most 40 steps, 2 m); the last result.
ArmResult ForwardUntilRefused(ArmController& arm) {
  ArmResult r;
  for (int steps = 0; steps < 40; ++steps) {
    r = arm.MoveTip(TipDirection::kForward);
    if (!r.ok()) break;
  }
  return r;
}

TEST_F(ArmControllerTest, FullForwardReachReturnsFalseAsCloseAsPossible) {
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_);
  const ArmResult r = ForwardUntilRefused(arm);
  EXPECT_FALSE(r.ok()) << "the arm never ran out of reach";
  EXPECT_NE(r.message.find("false"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("reach"), std::string::npos) << r.message;
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "");
}

TEST_F(ArmControllerTest, StopsBeforeHittingAWall) {
  // Facing the north wall from 0.9 m: the tip camera (0.33 m ahead) would reach it.
  world_.SetBasePose({0, 4.35 - 0.9, 90});
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_);
  const ArmResult r = ForwardUntilRefused(arm);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message.find("would hit wall/north"), std::string::npos) << r.message;
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "") << "left at the last safe pose";
}

TEST_F(ArmControllerTest, CentringOnAFruitPixelBringsItToTheCentre) {
  world_.SetBasePose({-2.0, -1.73, -90});  // facing a tomato plant, trusses at camera height
  world_.SetArmConfiguration("scanning");
  sim::Renderer renderer(world_);
  const sim::Frame tip = renderer.Render(world_, {"tip", 640, 480, false, true, true});
  // The fruit pixel farthest from the centre that is still well inside the image.
  int best_u = -1, best_v = -1;
  double best = 0;
  for (int v = 40; v < 440; v += 4) {
    for (int u = 40; u < 600; u += 4) {
      const int g = tip.geom_ids[static_cast<size_t>(v) * 640 + u];
      if (g < 0 || world_.GeomSemantics(g).part != scenes::Part::kFruit) continue;
      const double d = std::hypot(u - 319.5, v - 239.5);
      if (d > best && d < 200) {
        best = d;
        best_u = u;
        best_v = v;
      }
    }
  }
  ASSERT_GE(best_u, 0) << "no fruit in the tip image";
  ArmController arm(world_);
  const ArmResult r = arm.CenterOn(tip, best_u, best_v);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_LE(r.remaining_error_px, 20) << r.message;
  EXPECT_THROW(arm.CenterOn(tip, 700, 10), InputError);
}

}  // namespace
}  // namespace horti::control
