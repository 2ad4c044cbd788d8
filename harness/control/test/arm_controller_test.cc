#include "harness/control/arm_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "harness/perception/map_builder.h"
#include "harness/sim/renderer.h"
#include "scenes/builtin_scenes.h"

namespace horti::control {
namespace {

// The controller's step in these tests (the tool's is tools::kTipStepM, tested with the tools).
constexpr double kStepM = 0.05;

using Joints = std::array<double, 6>;

const scenes::Scene& Complex() {
  static const auto* scene =
      new scenes::Scene(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
  return *scene;
}

// The ground-truth map's octree of complex_poly (the scene's voxelised geometry), built once.
const perception::OccupancyOctree& GroundTruthOctree() {
  static const auto* map = new perception::SemanticMap(perception::BuildGroundTruthMap(Complex()));
  return map->octree;
}

// Runs every test against both collision worlds: the map's octree and the true scene.
class ArmControllerTest : public ::testing::TestWithParam<ArmObstacles::Kind> {
 protected:
  ArmControllerTest() : world_(Complex()) {
    world_.SetBasePose({0, 0, 90});  // the central aisle, nothing within reach
  }
  bool octree() const { return GetParam() == ArmObstacles::Kind::kOctree; }
  ArmObstacles Obstacles() const {
    return octree() ? ArmObstacles::Octree(GroundTruthOctree()) : ArmObstacles::TrueScene();
  }
  Eigen::Vector3d TipPosition() { return world_.CameraPose(world_.CameraId("tip")).translation(); }
  sim::World world_;
};

INSTANTIATE_TEST_SUITE_P(BothWorlds, ArmControllerTest,
                         ::testing::Values(ArmObstacles::Kind::kOctree,
                                           ArmObstacles::Kind::kTrueScene),
                         [](const auto& info) {
                           return info.param == ArmObstacles::Kind::kOctree ? "Octree"
                                                                            : "TrueScene";
                         });

TEST_P(ArmControllerTest, NamedConfigurationsAreCollisionFreeAndReachable) {
  ArmController arm(world_, Obstacles());
  world_.SetArmConfiguration("home");
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "");
  ArmResult r = arm.GoToConfiguration("scanning");
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_FALSE(r.planned) << "nothing in the way in the central aisle";
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "");
  r = arm.GoToConfiguration("home");
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_THROW(arm.GoToConfiguration("dancing"), InputError);
}

TEST_P(ArmControllerTest, MoveTipStepsFiveCentimetresInTheCameraFrame) {
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_, Obstacles());
  const std::pair<TipDirection, int> cases[] = {
      {TipDirection::kUp, -1},   {TipDirection::kDown, 1},    {TipDirection::kLeft, -1},
      {TipDirection::kRight, 1}, {TipDirection::kForward, 1}, {TipDirection::kBackward, -1}};
  for (const auto& [dir, sign] : cases) {
    const Eigen::Isometry3d before = world_.CameraPose(world_.CameraId("tip"));
    const int axis = (dir == TipDirection::kUp || dir == TipDirection::kDown)      ? 1
                     : (dir == TipDirection::kLeft || dir == TipDirection::kRight) ? 0
                                                                                   : 2;
    const ArmResult r = arm.MoveTip(dir, kStepM);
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
    r = arm.MoveTip(TipDirection::kForward, kStepM);
    if (!r.ok()) break;
  }
  return r;
}

TEST_P(ArmControllerTest, FullForwardReachReturnsFalseAsCloseAsPossible) {
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_, Obstacles());
  const ArmResult r = ForwardUntilRefused(arm);
  EXPECT_FALSE(r.ok()) << "the arm never ran out of reach";
  EXPECT_NE(r.message.find("false"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("reach"), std::string::npos) << r.message;
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "");
}

TEST_P(ArmControllerTest, StopsBeforeHittingAWall) {
  // Facing the north wall (inner face at y = 4.35) from 0.9 m: the tip camera (0.33 m ahead)
  // would reach it.
  world_.SetBasePose({0, 4.35 - 0.9, 90});
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_, Obstacles());
  const ArmResult r = ForwardUntilRefused(arm);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(
      r.message.find(octree() ? "would hit occupied space of the map" : "would hit wall/north"),
      std::string::npos)
      << r.message;
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "") << "left at the last safe pose";
  // Stopped within a voxel and a check step of the wall, never in it.
  const double gap = 4.35 - TipPosition().y();
  EXPECT_GT(gap, 0.0);
  EXPECT_LT(gap, octree() ? 0.05 + 0.06 : 0.06) << "as close as it can get";
}

TEST_P(ArmControllerTest, CentringOnAFruitPixelBringsItToTheCentre) {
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
  ArmController arm(world_, Obstacles());
  const ArmResult r = arm.CenterOn(tip, best_u, best_v);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_LE(r.remaining_error_px, 20) << r.message;
  EXPECT_THROW(arm.CenterOn(tip, 700, 10), InputError);
}

TEST_P(ArmControllerTest, SameInputsGiveTheSameTrajectory) {
  world_.SetBasePose({-2.0, -1.73, -90});
  world_.SetArmConfiguration("home");
  std::vector<std::vector<Joints>> runs;
  for (int run = 0; run < 2; ++run) {
    world_.SetArmConfiguration("home");
    ArmController arm(world_, Obstacles());
    std::vector<Joints> all;
    for (const ArmResult& r :
         {arm.GoToConfiguration("scanning"), arm.MoveTip(TipDirection::kLeft, kStepM),
          arm.MoveTip(TipDirection::kForward, kStepM)}) {
      all.insert(all.end(), r.trajectory.begin(), r.trajectory.end());
    }
    runs.push_back(all);
  }
  ASSERT_FALSE(runs[0].empty());
  EXPECT_EQ(runs[0], runs[1]);
}

// The octree alone, where the true-scene world does not apply.
class ArmOctreeTest : public ::testing::Test {
 protected:
  ArmOctreeTest() : world_(Complex()) {}
  Eigen::Vector3d TipPosition() { return world_.CameraPose(world_.CameraId("tip")).translation(); }
  sim::World world_;
};

// A solid box of occupied voxels (centres every `res` from lo to hi).
std::vector<Eigen::Vector3d> Block(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                   double res = 0.05) {
  std::vector<Eigen::Vector3d> out;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += res / 2)
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += res / 2)
      for (double z = lo.z(); z <= hi.z() + 1e-9; z += res / 2) out.emplace_back(x, y, z);
  return out;
}

// Scanning, then the tip camera lowered to the height of the tomato plant's trusses (about
// 0.92 m), where its foliage is dense (the top of the canopy is sparse enough for the camera to
// pass between the 2.5 cm voxels of its leaves).
void ToTrussHeight(sim::World& world, ArmController& arm) {
  world.SetArmConfiguration("scanning");
  for (int k = 0; k < 7; ++k) arm.MoveTip(TipDirection::kDown, kStepM);
}

TEST_F(ArmOctreeTest, RefusesAMoveIntoAPlantThatTheTrueSceneLetsThrough) {
  // Facing a tomato plant: the octree holds its leaves, which the true-scene check lets the arm
  // brush; with the map's octree the camera stops before the foliage.
  world_.SetBasePose({-2.0, -1.73, -90});
  ArmController octree_arm(world_, ArmObstacles::Octree(GroundTruthOctree()));
  ToTrussHeight(world_, octree_arm);
  const ArmResult r = ForwardUntilRefused(octree_arm);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message.find("would hit occupied space of the map"), std::string::npos) << r.message;
  const double octree_reach = TipPosition().y();
  ArmController scene_arm(world_, ArmObstacles::TrueScene());
  ToTrussHeight(world_, scene_arm);
  ForwardUntilRefused(scene_arm);
  EXPECT_LT(TipPosition().y(), octree_reach - 0.05) << "the true scene lets it go deeper";
}

TEST_F(ArmOctreeTest, CloseUpStandoffIsAchievable) {
  // Stepping forward toward the tomato plant's trusses until refused leaves the nearest surface
  // ahead (the central third of the tip image) within 10 cm: close-ups at 10-25 cm are possible.
  world_.SetBasePose({-2.0, -1.73, -90});
  ArmController arm(world_, ArmObstacles::Octree(GroundTruthOctree()));
  ToTrussHeight(world_, arm);
  ForwardUntilRefused(arm);
  sim::Renderer renderer(world_);
  const sim::Frame tip = renderer.Render(world_, {"tip", 160, 120, false, true, false});
  float nearest = 1e9;
  for (int v = 40; v < 80; ++v) {
    for (int u = 53; u < 107; ++u) {
      const float d = tip.depth_m[static_cast<size_t>(v) * 160 + u];
      if (d > 0) nearest = std::min(nearest, d);
    }
  }
  EXPECT_GT(nearest, 0.0f) << "never inside the plant";
  EXPECT_LT(nearest, 0.10f) << "the octree keeps the camera too far from the plant";
}

TEST_F(ArmOctreeTest, VoxelsInsideTheRobotsBodyAreIgnored) {
  // An octree with voxels where the robot stands (around the mast and the folded arm) and one
  // block elsewhere: the first are the robot's own space, the block is a real obstacle.
  world_.SetBasePose({0, 0, 90});
  world_.SetArmConfiguration("home");
  std::vector<Eigen::Vector3d> points = Block({-0.15, -0.2, 0.3}, {0.15, 0.2, 0.9});
  const auto block = Block({-0.1, 0.5, 1.1}, {0.1, 0.7, 1.4});
  points.insert(points.end(), block.begin(), block.end());
  const perception::OccupancyOctree tree =
      perception::OccupancyOctree::FromOccupiedPoints(points, 0.05);
  ArmController arm(world_, ArmObstacles::Octree(tree));
  EXPECT_EQ(arm.CollisionAtCurrentPose(), "") << "the robot's own space is not an obstacle";
  // Scanning puts the camera 0.33 m ahead at 1.26 m, short of the block; stepping forward runs
  // into it.
  ArmResult r = arm.GoToConfiguration("scanning");
  ASSERT_TRUE(r.ok()) << r.message;
  r = ForwardUntilRefused(arm);
  EXPECT_NE(r.message.find("would hit occupied space of the map"), std::string::npos) << r.message;
  EXPECT_LT(TipPosition().y(), 0.5);
}

// Scanning with the shoulder panned: the tip camera sweeps sideways on a circle around the mast.
Joints Panned(double pan_rad) {
  Joints q = scenes::FindArmConfiguration("scanning", "test").joints;
  q[0] += pan_rad;
  return q;
}

// An octree with a block of voxels where the tip camera passes halfway between scanning and
// scanning panned by 1.4 rad (outside the robot's own space): the straight joint motion collides,
// going over or under does not.
perception::OccupancyOctree BlockBetweenPans(sim::World& world) {
  world.SetArmJoints(Panned(0.7));
  const Eigen::Vector3d mid = world.CameraPose(world.CameraId("tip")).translation();
  world.SetArmConfiguration("scanning");
  return perception::OccupancyOctree::FromOccupiedPoints(
      Block(mid - Eigen::Vector3d(0.05, 0.05, 0.1), mid + Eigen::Vector3d(0.05, 0.05, 0.1)), 0.05);
}

TEST_F(ArmOctreeTest, PlansAroundAnObstacleWhenTheStraightMotionCollides) {
  world_.SetBasePose({0, 0, 90});
  world_.SetArmConfiguration("scanning");
  const perception::OccupancyOctree tree = BlockBetweenPans(world_);
  const Joints goal = Panned(1.4);
  {
    ArmOptions straight;
    straight.plan_around_obstacles = false;
    ArmController arm(world_, ArmObstacles::Octree(tree), straight);
    const ArmResult r = arm.GoToJoints(goal, "the panned pose");
    EXPECT_FALSE(r.ok()) << "the straight motion must collide for this test: " << r.message;
    EXPECT_NE(r.message.find("occupied space"), std::string::npos) << r.message;
  }
  world_.SetArmConfiguration("scanning");
  ArmController arm(world_, ArmObstacles::Octree(tree));
  const ArmResult r = arm.GoToJoints(goal, "the panned pose");
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.planned);
  EXPECT_NE(r.message.find("planned path"), std::string::npos) << r.message;
  const Joints at = world_.arm_joints();
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(at[i], goal[i], 1e-9) << "joint " << i;
  // Every executed pose is collision-free and consecutive poses are close.
  ASSERT_GT(r.trajectory.size(), 10u);
  for (size_t k = 0; k < r.trajectory.size(); ++k) {
    world_.SetArmJoints(r.trajectory[k]);
    ASSERT_EQ(arm.CollisionAtCurrentPose(), "") << "pose " << k;
    if (k > 0) {
      for (int i = 0; i < 6; ++i) {
        ASSERT_LE(std::abs(r.trajectory[k][i] - r.trajectory[k - 1][i]), 0.02 + 1e-9);
      }
    }
  }
  // Determinism: the same request plans the same path, in a new controller and in this one (which
  // remembers the plan), also after other motions in between.
  world_.SetArmConfiguration("scanning");
  ArmController again(world_, ArmObstacles::Octree(tree));
  EXPECT_EQ(again.GoToJoints(goal, "the panned pose").trajectory, r.trajectory);
  world_.SetArmConfiguration("scanning");
  ASSERT_TRUE(arm.GoToJoints(Panned(-0.5), "another pose").ok());
  world_.SetArmConfiguration("scanning");
  const ArmResult repeated = arm.GoToJoints(goal, "the panned pose");
  EXPECT_TRUE(repeated.planned);
  EXPECT_EQ(repeated.trajectory, r.trajectory);
  EXPECT_EQ(repeated.message, r.message);
}

TEST(ArmPlanningTest, SearchesFromTheGoalWhenTheSearchFromTheStartFails) {
  // A close-up pose among the foliage of a mono tomato plant (where an expert episode left the
  // arm): the straight way home collides and RRT-Connect from here does not find a way within its
  // budget, while the search from home does.
  const scenes::Scene mono = scenes::BuildScene(scenes::LoadBuiltinScene("mono"));
  const perception::SemanticMap map = perception::BuildGroundTruthMap(mono);
  sim::World world(mono);
  world.SetBasePose({2.1789999999999998, -2.6099999999999999, 119.99999999999999});
  const Joints close_up = {-0.73197875437403648, 1.6528759630808758, 2.1773665135087388,
                           -2.2594465793160765,  -0.731979300265855, 4.4036861213125889e-07};
  const Joints home = scenes::FindArmConfiguration("home", "test").joints;
  world.SetArmJoints(close_up);
  ArmOptions straight;
  straight.plan_around_obstacles = false;
  ArmController line(world, ArmObstacles::Octree(map.octree), straight);
  ASSERT_EQ(line.CollisionAtCurrentPose(), "") << "the close-up pose itself is free";
  EXPECT_FALSE(line.GoToConfiguration("home").ok()) << "the straight way home must collide";
  world.SetArmJoints(close_up);
  ArmController arm(world, ArmObstacles::Octree(map.octree));
  const ArmResult r = arm.GoToConfiguration("home");
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.planned);
  EXPECT_EQ(world.arm_joints(), home);
  ASSERT_FALSE(r.trajectory.empty());
  for (const Joints& q : r.trajectory) {
    world.SetArmJoints(q);
    ASSERT_EQ(arm.CollisionAtCurrentPose(), "");
  }
  // And back: the path found the other way round serves both directions.
  world.SetArmJoints(home);
  EXPECT_TRUE(arm.GoToJoints(close_up, "the close-up").ok());
}

TEST_F(ArmOctreeTest, CentringPlansAroundAnObstacle) {
  // Facing the north wall from 1 m; centring on a point to the right moves the camera sideways
  // through a block of voxels that the image does not show.
  world_.SetBasePose({0, 4.35 - 1.0, 90});
  world_.SetArmConfiguration("scanning");
  sim::Renderer renderer(world_);
  const sim::Frame tip = renderer.Render(world_, {"tip", 640, 480, false, true, false});
  const Eigen::Vector3d c0 = TipPosition();
  const Eigen::Vector3d right = tip.X_WC.linear().col(0);
  // Pixel 200 px right of the centre at the wall's depth (about 0.67 m): a shift of about 0.3 m.
  const double u = 519.5, v = 239.5;
  const Eigen::Vector3d mid = c0 + 0.15 * right;
  const perception::OccupancyOctree tree = perception::OccupancyOctree::FromOccupiedPoints(
      Block(mid - Eigen::Vector3d(0.05, 0.05, 0.1), mid + Eigen::Vector3d(0.05, 0.05, 0.1)), 0.05);
  ArmController arm(world_, ArmObstacles::Octree(tree));
  const ArmResult r = arm.CenterOn(tip, u, v);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.planned) << r.message;
  EXPECT_NE(r.message.find("planned path"), std::string::npos) << r.message;
  EXPECT_LE(r.remaining_error_px, 20) << r.message;
  for (const Joints& q : r.trajectory) {
    world_.SetArmJoints(q);
    ASSERT_EQ(arm.CollisionAtCurrentPose(), "");
  }
}

TEST(ArmOptionsTest, BadOptionsNameTheField) {
  sim::World world(Complex());
  ArmOptions o;
  o.planner_iterations = 0;
  try {
    ArmController arm(world, ArmObstacles::TrueScene(), o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("planner_iterations: must be >= 1, got 0"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace horti::control
