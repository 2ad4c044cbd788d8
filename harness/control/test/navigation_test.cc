#include "harness/control/navigation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "core/error.h"
#include "harness/control/grid_distance.h"
#include "harness/control/motion.h"
#include "harness/control/planning_grid.h"
#include "harness/perception/map_builder.h"
#include "harness/sim/world.h"
#include "scenes/builtin_scenes.h"
#include "scenes/scene.h"

namespace horti::control {
namespace {

using perception::Cell;
using perception::OccupancyGrid;

struct Env {
  scenes::Scene scene;
  perception::SemanticMap map;
  OccupancyGrid planning;  // PlanningGrid of map.inflated
};

// Scenes and maps are deterministic and immutable, so each is built once per test binary.
const Env& LoadEnv(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Env>> cache;
  auto& env = cache[name];
  if (!env) {
    env = std::make_unique<Env>();
    env->scene = scenes::BuildScene(scenes::LoadBuiltinScene(name));
    env->map = perception::BuildGroundTruthMap(env->scene);
    env->planning = PlanningGrid(env->map.inflated, env->scene);
  }
  return *env;
}

sim::BasePose StartOf(const scenes::Scene& scene) {
  const auto& s = scene.spec.robot_start;
  return {s.x_m, s.y_m, s.yaw_deg};
}

// Samples every segment every 5 mm (independently of the planner's exact cell walk).
void ExpectOnlyFreeCells(const OccupancyGrid& grid, const PlanResult& plan) {
  const size_t first = plan.start_escaped ? 2 : 1;
  for (size_t i = first; i < plan.waypoints.size(); ++i) {
    const Eigen::Vector2d a = plan.waypoints[i - 1], b = plan.waypoints[i];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.005)));
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
      ASSERT_EQ(grid.AtWorld(p.x(), p.y()), Cell::kFree)
          << "segment " << i << " at (" << p.x() << ", " << p.y() << ")";
    }
  }
}

// A free point in the aisle beside a plant: 0.75 m north of it, else south; nullopt if neither.
std::optional<Eigen::Vector2d> BesidePlant(const OccupancyGrid& inflated,
                                           const scenes::PlantInfo& plant) {
  for (double dy : {0.75, -0.75}) {
    const Eigen::Vector2d p(plant.position_W.x(), plant.position_W.y() + dy);
    if (inflated.AtWorld(p.x(), p.y()) == Cell::kFree) return p;
  }
  return std::nullopt;
}

class BuiltinEnvTest : public testing::TestWithParam<std::string> {};

TEST_P(BuiltinEnvTest, NavigatesFromStartToEveryPlant) {
  const Env& env = LoadEnv(GetParam());
  const OccupancyGrid& inflated = env.planning;
  sim::World world(env.scene);
  const sim::BasePose start = StartOf(env.scene);
  int goals = 0;
  for (const scenes::PlantInfo& plant : env.scene.metadata.plants) {
    // Free on the map; the planning grid may snap it away from a wall.
    const auto goal = BesidePlant(env.map.inflated, plant);
    if (!goal) continue;
    ++goals;
    SCOPED_TRACE(plant.name);
    const PlanResult plan = PlanPath(inflated, {start.x_m, start.y_m}, *goal);
    ASSERT_TRUE(plan.ok()) << plan.message;
    ASSERT_GE(plan.waypoints.size(), 2u);
    EXPECT_EQ(plan.waypoints.front(), Eigen::Vector2d(start.x_m, start.y_m));
    EXPECT_EQ(plan.waypoints.back(), plan.goal_used);
    EXPECT_NEAR(plan.length_m, PathLength(plan.waypoints), 1e-9);
    ExpectOnlyFreeCells(inflated, plan);

    world.SetBasePose(start);
    const MotionResult motion = FollowPath(world, plan.waypoints);
    ASSERT_EQ(motion.status, MotionStatus::kOk) << motion.message;
    EXPECT_NEAR(motion.traveled_m, plan.length_m, 0.01);
    EXPECT_NEAR(motion.final_pose.x_m, plan.goal_used.x(), 1e-9);
    EXPECT_NEAR(motion.final_pose.y_m, plan.goal_used.y(), 1e-9);
    const sim::BasePose now = world.base_pose();
    EXPECT_NEAR(now.x_m, plan.goal_used.x(), 1e-6);
    EXPECT_NEAR(now.y_m, plan.goal_used.y(), 1e-6);
    EXPECT_FALSE(scenes::PoseConflict(env.scene, now.x_m, now.y_m, now.yaw_deg));
  }
  // Every built-in scene has aisles beside most plants; a test that checks none is no test.
  EXPECT_GE(goals, static_cast<int>(env.scene.metadata.plants.size()) / 2);
}

// The paths an agent gets from navigate_to_map_point: from the start and from beside one plant to
// beside another, each within 1.1 times (in practice 1.02 times) the shortest path on the same
// grid.
TEST_P(BuiltinEnvTest, PathsAreNearShortest) {
  const Env& env = LoadEnv(GetParam());
  const GridDistance reference(env.planning, 2);
  const sim::BasePose start = StartOf(env.scene);
  std::vector<Eigen::Vector2d> points{{start.x_m, start.y_m}};
  for (const scenes::PlantInfo& plant : env.scene.metadata.plants) {
    const auto p = BesidePlant(env.planning, plant);
    if (p) points.push_back(*p);
  }
  ASSERT_GE(points.size(), 6u);
  int checked = 0;
  double worst = 0;
  // From the start and from every fifth stop, to every stop.
  for (size_t i = 0; i < points.size(); i += 5) {
    const std::vector<double> field = reference.FieldFrom(reference.SeedsAt(points[i]));
    for (size_t j = 0; j < points.size(); ++j) {
      if (j == i) continue;
      const PlanResult plan = PlanPath(env.planning, points[i], points[j]);
      ASSERT_EQ(plan.status, PlanStatus::kOk) << plan.message;
      double best = reference.DistanceTo(field, points[j]);
      if (SegmentIsFree(env.planning, points[i], points[j])) {
        best = (points[j] - points[i]).norm();
      }
      ASSERT_TRUE(std::isfinite(best));
      if (best < 0.05) continue;
      ++checked;
      worst = std::max(worst, plan.length_m / best);
      EXPECT_LE(plan.length_m, 1.1 * best)
          << "from (" << points[i].x() << ", " << points[i].y() << ") to (" << points[j].x() << ", "
          << points[j].y() << ")";
    }
  }
  EXPECT_GT(checked, 50);
  EXPECT_LT(worst, 1.05) << "worst ratio";
}

TEST_P(BuiltinEnvTest, PlanningIsDeterministic) {
  const Env& env = LoadEnv(GetParam());
  const sim::BasePose start = StartOf(env.scene);
  const scenes::PlantInfo& plant = env.scene.metadata.plants.back();
  const auto goal = BesidePlant(env.map.inflated, plant);
  ASSERT_TRUE(goal);
  const PlanResult a = PlanPath(env.planning, {start.x_m, start.y_m}, *goal);
  const PlanResult b = PlanPath(env.planning, {start.x_m, start.y_m}, *goal);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
  for (size_t i = 0; i < a.waypoints.size(); ++i) {
    EXPECT_EQ(a.waypoints[i].x(), b.waypoints[i].x());
    EXPECT_EQ(a.waypoints[i].y(), b.waypoints[i].y());
  }
  EXPECT_EQ(a.message, b.message);
}

TEST_P(BuiltinEnvTest, GoalOutsideTheWallsIsUnreachable) {
  const Env& env = LoadEnv(GetParam());
  const sim::BasePose start = StartOf(env.scene);
  const PlanResult plan =
      PlanPath(env.planning, {start.x_m, start.y_m}, {env.scene.metadata.bounds.max_x + 5, 0});
  EXPECT_EQ(plan.status, PlanStatus::kUnreachable);
  EXPECT_TRUE(plan.waypoints.empty());
  EXPECT_NE(plan.message.find("not free space"), std::string::npos) << plan.message;

  sim::World world(env.scene);
  world.SetBasePose(start);
  const MotionResult r = Navigate(world, env.planning, {env.scene.metadata.bounds.max_x + 5, 0});
  EXPECT_EQ(r.status, MotionStatus::kUnreachable);
  EXPECT_EQ(r.traveled_m, 0);
  EXPECT_EQ(world.base_pose().x_m, start.x_m);
}

INSTANTIATE_TEST_SUITE_P(AllScenes, BuiltinEnvTest, testing::ValuesIn(scenes::BuiltinSceneNames()),
                         [](const testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

TEST_P(BuiltinEnvTest, PlanningGridLeavesRoomToTurnAwayFromStructure) {
  const Env& env = LoadEnv(GetParam());
  const OccupancyGrid& g = env.planning;
  int free = 0;
  for (int iy = 0; iy < g.height; iy += 3) {
    for (int ix = 0; ix < g.width; ix += 3) {
      if (g.At(ix, iy) != Cell::kFree) continue;
      ++free;
      const Eigen::Vector2d p = g.CenterOf(ix, iy);
      for (double yaw = 0; yaw < 180; yaw += 15) {
        const auto c = scenes::PoseConflict(env.scene, p.x(), p.y(), yaw);
        // Plants are the map's business; walls and tables must never be hit.
        if (c) {
          EXPECT_EQ(c->find("inside plant"), 0u) << *c;
        }
      }
    }
  }
  EXPECT_GT(free, 100);
}

TEST(MotionTest, DrivingIntoARowIsBlockedConflictFree) {
  const Env& env = LoadEnv("mono");
  sim::World world(env.scene);
  // Face a plant from the aisle beside it and drive at it.
  const scenes::PlantInfo* plant = nullptr;
  sim::BasePose pose;
  for (const scenes::PlantInfo& p : env.scene.metadata.plants) {
    pose = {p.position_W.x(), p.position_W.y() + 0.75, -90};
    if (!scenes::PoseConflict(env.scene, pose.x_m, pose.y_m, pose.yaw_deg)) {
      plant = &p;
      break;
    }
  }
  ASSERT_NE(plant, nullptr);
  world.SetBasePose(pose);
  const MotionResult r = DriveForward(world, 1.5);
  EXPECT_EQ(r.status, MotionStatus::kBlocked) << r.message;
  EXPECT_GT(r.traveled_m, 0);
  EXPECT_LT(r.traveled_m, 0.75);
  EXPECT_NE(r.message.find("inside plant"), std::string::npos) << r.message;
  const sim::BasePose now = world.base_pose();
  EXPECT_NEAR(now.y_m, pose.y_m - r.traveled_m, 1e-9);
  EXPECT_FALSE(scenes::PoseConflict(env.scene, now.x_m, now.y_m, now.yaw_deg));
  // One more step of the same size would collide: it stopped at the last safe pose.
  EXPECT_TRUE(scenes::PoseConflict(env.scene, now.x_m, now.y_m - 0.03, now.yaw_deg));
}

TEST(MotionTest, RotateAndDriveInTheOpen) {
  const Env& env = LoadEnv("mono");
  sim::World world(env.scene);
  const sim::BasePose start = StartOf(env.scene);
  world.SetBasePose(start);
  MotionResult r = RotateInPlace(world, 90);
  ASSERT_EQ(r.status, MotionStatus::kOk) << r.message;
  EXPECT_NEAR(world.base_pose().yaw_deg, start.yaw_deg + 90, 1e-9);
  EXPECT_EQ(r.traveled_m, 0);
  EXPECT_NEAR(r.rotated_deg, 90, 1e-9);
  r = RotateInPlace(world, -90);
  ASSERT_EQ(r.status, MotionStatus::kOk) << r.message;
  r = DriveForward(world, 0.2);
  ASSERT_EQ(r.status, MotionStatus::kOk) << r.message;
  EXPECT_NEAR(r.traveled_m, 0.2, 1e-9);
  EXPECT_NEAR(world.base_pose().x_m, start.x_m + 0.2 * std::cos(start.yaw_deg * M_PI / 180), 1e-9);
}

TEST(MotionTest, RefusedUnlessArmIsHome) {
  const Env& env = LoadEnv("mono");
  sim::World world(env.scene);
  const sim::BasePose start = StartOf(env.scene);
  world.SetBasePose(start);
  world.SetArmConfiguration("home");
  EXPECT_TRUE(ArmIsHome(world));
  world.SetArmConfiguration("scanning");
  EXPECT_FALSE(ArmIsHome(world));
  for (const MotionResult& r : {DriveForward(world, 0.5), RotateInPlace(world, 30),
                                FollowPath(world, {{start.x_m + 0.5, start.y_m}})}) {
    EXPECT_EQ(r.status, MotionStatus::kRefused);
    EXPECT_NE(r.message.find("set_joint_configuration with home_position"), std::string::npos);
    EXPECT_EQ(r.traveled_m, 0);
  }
  EXPECT_EQ(world.base_pose().x_m, start.x_m);
  EXPECT_EQ(world.base_pose().y_m, start.y_m);
  EXPECT_EQ(world.base_pose().yaw_deg, start.yaw_deg);
}

// A 4 x 4 m grid of 5 cm cells with a wall at x = 2 m that has a gap at y in [3.0, 3.4], and a
// walled 1 m box (a free pocket inside) in the lower right.
OccupancyGrid TestGrid() {
  OccupancyGrid g = perception::MakeGrid(0, 0, 80, 80, 0.05, Cell::kFree);
  for (int iy = 0; iy < 80; ++iy) {
    if (iy < 60 || iy >= 68) g.Set(40, iy, Cell::kOccupied);
  }
  for (int i = 50; i <= 70; ++i) {
    g.Set(i, 5, Cell::kOccupied);
    g.Set(i, 25, Cell::kOccupied);
    g.Set(50, i - 45, Cell::kOccupied);
    g.Set(70, i - 45, Cell::kOccupied);
  }
  return g;
}

// The shortest path from (0.5, 0.5) to (3, 2) in TestGrid: up to the gap's lower-left corner
// (2.0, 3.0), along the wall's 5 cm thickness, then down to the goal.
const double kGapPathM = std::hypot(1.5, 2.5) + 0.05 + std::hypot(0.95, 1.0);

TEST(PlannerTest, PlansTheShortestPathThroughTheGapDeterministically) {
  const OccupancyGrid g = TestGrid();
  const PlanResult a = PlanPath(g, {0.5, 0.5}, {3.0, 2.0});
  ASSERT_EQ(a.status, PlanStatus::kOk) << a.message;
  ExpectOnlyFreeCells(g, a);
  // Never shorter than the true shortest path, and within 1% of it: corners are passed a few
  // millimetres off, where an RRT path wanders by metres.
  EXPECT_GE(a.length_m, kGapPathM - 1e-9);
  EXPECT_LE(a.length_m, 1.01 * kGapPathM);
  EXPECT_LE(a.waypoints.size(), 5u);
  const PlanResult b = PlanPath(g, {0.5, 0.5}, {3.0, 2.0});
  EXPECT_EQ(a.waypoints, b.waypoints);
  EXPECT_EQ(a.message, b.message);
}

TEST(PlannerTest, StraightWhenTheSegmentIsFree) {
  const OccupancyGrid g = TestGrid();
  const PlanResult r = PlanPath(g, {0.5, 0.5}, {1.7, 3.9});
  ASSERT_EQ(r.status, PlanStatus::kOk) << r.message;
  ASSERT_EQ(r.waypoints.size(), 2u);
  EXPECT_NEAR(r.length_m, std::hypot(1.2, 3.4), 1e-12);
}

TEST(GridDistanceTest, ShortestLengthThroughTheGap) {
  const OccupancyGrid g = TestGrid();
  for (int subdivision : {1, 2}) {
    const GridDistance reference(g, subdivision);
    const double d = reference.Between({0.5, 0.5}, {3.0, 2.0});
    EXPECT_GE(d, kGapPathM - 1e-9) << subdivision;
    // 32 directions overestimate a straight line by at most 1.3%; the lattice passes the corner
    // within a quarter cell (subdivision 2) or half a cell.
    EXPECT_LE(d, 1.013 * kGapPathM + 0.05 / subdivision) << subdivision;
    // Open space: the straight line, exactly.
    EXPECT_NEAR(reference.Between({0.5, 0.5}, {1.7, 3.9}), std::hypot(1.2, 3.4), 1e-12);
    // Enclosed, blocked or off the grid: no path.
    EXPECT_TRUE(std::isinf(reference.Between({0.5, 0.5}, {3.0, 0.75})));
    EXPECT_TRUE(std::isinf(reference.Between({0.5, 0.5}, {2.02, 1.0})));
    EXPECT_TRUE(std::isinf(reference.Between({0.5, 0.5}, {9.0, 1.0})));
  }
}

TEST(GridDistanceTest, FieldFromSeedsAndLimit) {
  const OccupancyGrid g = perception::MakeGrid(0, 0, 20, 4, 0.1, Cell::kFree);
  const GridDistance d(g, 1);
  // A seed at the first node of row 0 with a head start of 0.5 m.
  const std::vector<double> field = d.FieldFrom({{0, 0.5}});
  EXPECT_NEAR(field[19], 0.5 + 1.9, 1e-9);  // along the row
  EXPECT_NEAR(d.DistanceTo(field, {1.95, 0.05}), 0.5 + 1.9, 1e-9);
  const std::vector<double> near = d.FieldFrom({{0, 0.5}}, 1.0);
  EXPECT_NEAR(near[5], 1.0, 1e-9);
  EXPECT_TRUE(std::isinf(near[6]));  // 1.1 m: past the limit
}

TEST(PlannerTest, EnclosedGoalIsUnreachable) {
  const OccupancyGrid g = TestGrid();
  const PlanResult r = PlanPath(g, {0.5, 0.5}, {3.0, 0.75});
  EXPECT_EQ(r.status, PlanStatus::kUnreachable);
  EXPECT_NE(r.message.find("cannot be reached"), std::string::npos) << r.message;
}

TEST(PlannerTest, OccupiedGoalSnapsToNearestReachableFreeCell) {
  const OccupancyGrid g = TestGrid();
  // On the box's top wall (y = 1.25..1.30): the free cell just outside, not the pocket inside.
  const PlanResult r = PlanPath(g, {0.5, 0.5}, {3.0, 1.27});
  ASSERT_EQ(r.status, PlanStatus::kGoalSnapped) << r.message;
  EXPECT_GT(r.goal_used.y(), 1.3);
  EXPECT_NEAR(r.goal_snap_m, (r.goal_used - Eigen::Vector2d(3.0, 1.27)).norm(), 1e-12);
  EXPECT_LT(r.goal_snap_m, 0.1);
  EXPECT_EQ(r.waypoints.back(), r.goal_used);
  EXPECT_NE(r.message.find("nearest reachable free point"), std::string::npos) << r.message;
  ExpectOnlyFreeCells(g, r);
}

TEST(PlannerTest, StartInsideObstacleEscapesOrFails) {
  OccupancyGrid g = TestGrid();
  const PlanResult escaped = PlanPath(g, {2.02, 1.0}, {0.5, 0.5});
  ASSERT_TRUE(escaped.ok()) << escaped.message;
  EXPECT_TRUE(escaped.start_escaped);
  EXPECT_LE(escaped.start_escape_m, 0.3);
  EXPECT_EQ(escaped.waypoints.front(), Eigen::Vector2d(2.02, 1.0));
  ExpectOnlyFreeCells(g, escaped);

  for (int iy = 0; iy < 40; ++iy) {
    for (int ix = 0; ix < 30; ++ix) g.Set(ix, iy, Cell::kOccupied);
  }
  const PlanResult blocked = PlanPath(g, {0.5, 0.5}, {1.0, 3.0});
  EXPECT_EQ(blocked.status, PlanStatus::kStartBlocked);
  EXPECT_TRUE(blocked.waypoints.empty());
}

TEST(PlannerTest, RejectsBadOptions) {
  PlannerOptions o;
  o.max_goal_snap_m = -1;
  EXPECT_THROW(PlanPath(TestGrid(), {0.5, 0.5}, {1, 1}, o), InputError);
}

}  // namespace
}  // namespace horti::control
