#include "harness/episode/shortest_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "harness/control/planning_grid.h"
#include "harness/perception/map_builder.h"
#include "harness/perception/occupancy_grid.h"
#include "scenes/builtin_scenes.h"
#include "tasks/judge.h"
#include "tasks/plant_selection.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

using perception::Cell;

// A 10 m x 4 m free floor of 10 cm cells; plants are points, reach 1 m, front cone +-45 deg.
perception::OccupancyGrid Floor() { return perception::MakeGrid(0, 0, 100, 40, 0.1, Cell::kFree); }

scenes::PlantInfo Plant(int id, double x, double y, int row) {
  scenes::PlantInfo p;
  p.id = id;
  p.name = "tomato_" + std::to_string(id);
  p.crop = "tomato";
  p.position_W = {x, y, 0};
  p.row_id = row;
  return p;
}

tasks::Task TaskOf(int navigations, bool different_row = false) {
  tasks::Task t;
  t.id = "t";
  for (int i = 0; i < navigations; ++i) {
    tasks::NavigationSubgoal n;
    n.crop = "tomato";
    n.selector.different_row = different_row;
    t.navigation.push_back(n);
  }
  return t;
}

NavigationState Pending(std::vector<std::vector<int>> accepted) {
  NavigationState s;
  s.bound.assign(accepted.size(), -1);
  s.pending.assign(accepted.size(), 1);
  s.accepted = std::move(accepted);
  return s;
}

// On the 2x lattice (5 cm nodes) a straight run is exact along the axes; the stop is the first
// node within reach, at most one node short of the exact boundary.
constexpr double kLattice = 0.05;

TEST(ShortestReferenceTest, OnePlantStraightAhead) {
  const control::GridDistance d(Floor(), 2);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 5.0, 2.0, 0)};
  const auto r = ShortestNavigationPath(d, TaskOf(1), scene, Pending({{1}}), {1.0, 2.0}, {});
  ASSERT_TRUE(r);
  // 4 m to the stem, less the 1 m reach.
  EXPECT_NEAR(r->length_m, 3.0, kLattice);
  EXPECT_GE(r->length_m, 3.0 - 1e-9);
  ASSERT_EQ(r->bindings.size(), 1u);
  EXPECT_EQ(r->bindings[0].plant_id, 1);
}

TEST(ShortestReferenceTest, BestOrderOfTwoPlants) {
  const control::GridDistance d(Floor(), 2);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 3.0, 2.0, 0), Plant(2, 8.0, 2.0, 0)};
  // From x = 5: west first (1 m to reach plant 1, then 3 m to reach plant 2) = 4 m; east first
  // would be 2 + 3 = 5 m. Subgoal 0 takes plant 2, subgoal 1 plant 1: the order of the task is not
  // the order of the visit.
  const auto r = ShortestNavigationPath(d, TaskOf(2), scene, Pending({{2}, {1}}), {5.0, 2.0}, {});
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->length_m, 4.0, 2 * kLattice);
  EXPECT_GE(r->length_m, 4.0 - 1e-9);
  ASSERT_EQ(r->bindings.size(), 2u);
  EXPECT_EQ(r->bindings[0].plant_id, 1);
  EXPECT_EQ(r->bindings[0].navigation, 1);
  EXPECT_EQ(r->bindings[1].plant_id, 2);
}

TEST(ShortestReferenceTest, AnOrderedTaskVisitsInTheListedOrder) {
  const control::GridDistance d(Floor(), 2);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 3.0, 2.0, 0), Plant(2, 8.0, 2.0, 0)};
  // As above, but "first the plant at x = 8, then the one at x = 3": east first, 2 + 3 = 5 m.
  tasks::Task t = TaskOf(2);
  t.ordered = true;
  const auto r = ShortestNavigationPath(d, t, scene, Pending({{2}, {1}}), {5.0, 2.0}, {});
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->length_m, 5.0, 2 * kLattice);
  EXPECT_GE(r->length_m, 5.0 - 1e-9);
  ASSERT_EQ(r->bindings.size(), 2u);
  EXPECT_EQ(r->bindings[0].plant_id, 2);
  EXPECT_EQ(r->bindings[1].plant_id, 1);
}

TEST(ShortestReferenceTest, TurningInPlaceBindsTheSecondPlantForFree) {
  const control::GridDistance d(Floor(), 2);
  scenes::SceneMetadata scene;
  // Both within reach of the start, on opposite sides: one stop facing each.
  scene.plants = {Plant(1, 2.2, 2.0, 0), Plant(2, 2.8, 2.0, 0), Plant(3, 9.0, 2.0, 1)};
  const auto r =
      ShortestNavigationPath(d, TaskOf(2), scene, Pending({{1, 2, 3}, {1, 2, 3}}), {2.5, 2.0}, {});
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->length_m, 0.0, 1e-9);
  ASSERT_EQ(r->bindings.size(), 2u);
  EXPECT_NE(r->bindings[0].plant_id, 3);
  EXPECT_NE(r->bindings[1].plant_id, 3);
}

TEST(ShortestReferenceTest, DifferentRowsForceTheFarPlant) {
  const control::GridDistance d(Floor(), 2);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 2.2, 2.0, 0), Plant(2, 2.8, 2.0, 0), Plant(3, 9.0, 2.0, 1)};
  const auto r = ShortestNavigationPath(d, TaskOf(2, /*different_row=*/true), scene,
                                        Pending({{1, 2, 3}, {1, 2, 3}}), {2.5, 2.0}, {});
  ASSERT_TRUE(r);
  // Plants 1 and 2 share row 0, so the second stop must reach plant 3: 6.5 m, less the reach.
  EXPECT_NEAR(r->length_m, 5.5, kLattice);
  ASSERT_EQ(r->bindings.size(), 2u);
  EXPECT_EQ(r->bindings[1].plant_id, 3);
}

TEST(ShortestReferenceTest, AroundAWall) {
  // A wall at x in [5.0, 5.1) from the floor's south edge to y = 3 m, open above.
  perception::OccupancyGrid g = Floor();
  for (int iy = 0; iy < 30; ++iy) g.Set(50, iy, Cell::kOccupied);
  const control::GridDistance d(g, 2);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 7.0, 1.0, 0)};
  const auto r = ShortestNavigationPath(d, TaskOf(1), scene, Pending({{1}}), {3.0, 1.0}, {});
  ASSERT_TRUE(r);
  // Up to the wall's corner (5.0, 3.0), along its top, then straight towards the stem until 1 m
  // from it.
  const double exact = std::hypot(2.0, 2.0) + 0.1 + (std::hypot(1.9, 2.0) - 1.0);
  EXPECT_GE(r->length_m, exact - 1e-9);
  EXPECT_LE(r->length_m, 1.013 * exact + kLattice);
}

TEST(ShortestReferenceTest, BoundPlantsAndAchievedSubgoalsCount) {
  const control::GridDistance d(Floor(), 2);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 2.2, 2.0, 0), Plant(2, 6.0, 2.0, 0)};
  // Subgoal 0 was achieved at the start with plant 1: only subgoal 1 is left, and plant 1 is
  // taken.
  NavigationState s = Pending({{1, 2}, {1, 2}});
  s.bound[0] = 1;
  s.pending[0] = 0;
  const auto r = ShortestNavigationPath(d, TaskOf(2), scene, s, {2.5, 2.0}, {});
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->length_m, 2.5, kLattice);
  ASSERT_EQ(r->bindings.size(), 1u);
  EXPECT_EQ(r->bindings[0].navigation, 1);
  EXPECT_EQ(r->bindings[0].plant_id, 2);
  // Nothing pending: nothing to drive.
  s.pending[1] = 0;
  const auto none = ShortestNavigationPath(d, TaskOf(2), scene, s, {2.5, 2.0}, {});
  ASSERT_TRUE(none);
  EXPECT_EQ(none->length_m, 0);
}

TEST(ShortestReferenceTest, EnclosedPlantHasNoPath) {
  // A closed box around plant 1, more than the reach wide.
  perception::OccupancyGrid g = Floor();
  for (int i = 60; i <= 90; ++i) {
    g.Set(i, 5, Cell::kOccupied);
    g.Set(i, 35, Cell::kOccupied);
  }
  for (int j = 5; j <= 35; ++j) {
    g.Set(60, j, Cell::kOccupied);
    g.Set(90, j, Cell::kOccupied);
  }
  const control::GridDistance d(g, 1);
  scenes::SceneMetadata scene;
  scene.plants = {Plant(1, 7.5, 2.0, 0)};
  EXPECT_FALSE(ShortestNavigationPath(d, TaskOf(1), scene, Pending({{1}}), {1.0, 2.0}, {}));
  // Every stop of a three-plant task on a two-plant floor is taken by the first two.
  scenes::SceneMetadata two;
  two.plants = {Plant(1, 2.0, 2.0, 0), Plant(2, 4.0, 2.0, 0)};
  EXPECT_FALSE(
      ShortestNavigationPath(d, TaskOf(3), two, Pending({{1, 2}, {1, 2}, {1, 2}}), {1.0, 2.0}, {}));
}

// Every task of the shipped suites has a reference, at least as long as the straight line to
// within reach of its first plant, and the same inputs give the same length.
class ShippedSuiteTest : public testing::TestWithParam<std::string> {};

TEST_P(ShippedSuiteTest, EveryTaskHasAShortestPath) {
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(GetParam()));
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  const control::GridDistance d(control::PlanningGrid(map.inflated, scene), 2);
  const tasks::Suite suite =
      tasks::LoadSuite(std::string(HORTI_SOURCE_DIR) + "/tasks/suites/" + GetParam() + ".json");
  int positive = 0;
  for (const tasks::Task& task : suite.tasks) {
    SCOPED_TRACE(task.id);
    tasks::Judge judge(task, scene.metadata);
    judge.Observe(0, {task.start.x_m, task.start.y_m, task.start.yaw_deg}, nullptr);
    NavigationState state;
    state.bound = judge.bound_plants();
    for (size_t n = 0; n < task.navigation.size(); ++n) {
      state.accepted.push_back(judge.AcceptedPlants(static_cast<int>(n)));
      state.pending.push_back(state.bound[n] < 0);
    }
    const Eigen::Vector2d start(task.start.x_m, task.start.y_m);
    const auto r = ShortestNavigationPath(d, task, scene.metadata, state, start, {});
    ASSERT_TRUE(r);
    if (&task == &suite.tasks.back()) {
      const auto again = ShortestNavigationPath(d, task, scene.metadata, state, start, {});
      EXPECT_EQ(r->length_m, again->length_m);
    }
    // Each binding is made within reach of its plant, so the path is at least as long as the
    // straight line to within reach of the first plant.
    if (!r->bindings.empty()) {
      const scenes::PlantInfo* first = tasks::FindPlant(scene.metadata, r->bindings[0].plant_id);
      EXPECT_GE(r->length_m + 1e-9, (first->position_W.head<2>() - start).norm() - 1.0);
    }
    positive += r->length_m > 0;
  }
  EXPECT_GT(positive, static_cast<int>(suite.tasks.size()) / 2);
}

INSTANTIATE_TEST_SUITE_P(Envs, ShippedSuiteTest, testing::ValuesIn(scenes::BuiltinSceneNames()),
                         [](const testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace horti::episode
