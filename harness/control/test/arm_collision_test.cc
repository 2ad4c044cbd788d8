#include "harness/control/internal/arm_collision.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::control::internal {
namespace {

// The coarse bitmap only skips FCL's octree traversal where it cannot find anything: over random
// arm poses beside plants (many colliding, many free) both checkers say exactly the same.
TEST(ArmCollisionCheckerTest, CoarseFilterNeverChangesAnAnswer) {
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"));
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  sim::World world(scene);
  ArmCollisionChecker filtered(world, ArmObstacles::Octree(map.octree));
  ArmCollisionChecker unfiltered(world, ArmObstacles::Octree(map.octree), /*coarse_filter=*/false);
  const scenes::RobotSpec& robot = scene.robot;
  std::mt19937 rng(7);
  int map_hits = 0, other_hits = 0, free = 0;
  const sim::BasePose bases[] = {{-2.0, -1.73, -90}, {0, 0, 90}, {1.5, 1.6, 90}};
  for (const sim::BasePose& base : bases) {
    world.SetBasePose(base);
    for (int i = 0; i < 600; ++i) {
      std::array<double, 6> q;
      for (int j = 0; j < 6; ++j)
        q[j] = std::uniform_real_distribution<double>(robot.lower[j], robot.upper[j])(rng);
      world.SetArmJoints(q);
      const std::string a = filtered.Check(), b = unfiltered.Check();
      ASSERT_EQ(a, b) << "base (" << base.x_m << ", " << base.y_m << ") pose " << i;
      ASSERT_EQ(filtered.Collides(), !a.empty());
      ++(a.empty() ? free : a.find("occupied space of the map") != a.npos ? map_hits : other_hits);
    }
  }
  std::printf("map hits %d, other hits %d, free %d\n", map_hits, other_hits, free);
  EXPECT_GT(map_hits, 100);
  EXPECT_GT(free, 100);
}

}  // namespace
}  // namespace horti::control::internal
