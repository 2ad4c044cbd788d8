#include "harness/control/internal/arm_collision.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::control::internal {
namespace {

struct Counts {
  int map_hits = 0, other_hits = 0, free = 0;
};

// Random arm poses at three bases beside plants: the checker with the coarse bitmap must say
// exactly what the one without says.
Counts CompareWithAndWithoutBitmap(const scenes::Scene& scene, const perception::SemanticMap& map) {
  sim::World world(scene);
  ArmCollisionChecker filtered(world, ArmObstacles::Octree(map.octree));
  ArmCollisionChecker unfiltered(world, ArmObstacles::Octree(map.octree), /*coarse_filter=*/false);
  const scenes::RobotSpec& robot = scene.robot;
  std::mt19937 rng(7);
  Counts n;
  const sim::BasePose bases[] = {{-2.0, -1.73, -90}, {0, 0, 90}, {1.5, 1.6, 90}};
  for (const sim::BasePose& base : bases) {
    world.SetBasePose(base);
    for (int i = 0; i < 600; ++i) {
      std::array<double, 6> q;
      for (int j = 0; j < 6; ++j)
        q[j] = std::uniform_real_distribution<double>(robot.lower[j], robot.upper[j])(rng);
      world.SetArmJoints(q);
      const std::string a = filtered.Check(), b = unfiltered.Check();
      EXPECT_EQ(a, b) << "base (" << base.x_m << ", " << base.y_m << ") pose " << i;
      EXPECT_EQ(filtered.Collides(), !a.empty());
      ++(a.empty()                                       ? n.free
         : a.find("occupied space of the map") != a.npos ? n.map_hits
                                                         : n.other_hits);
    }
  }
  std::printf("map hits %d, other hits %d, free %d\n", n.map_hits, n.other_hits, n.free);
  return n;
}

// The coarse bitmap only skips FCL's octree traversal where it cannot find anything.
TEST(ArmCollisionCheckerTest, CoarseFilterNeverChangesAnAnswerOnTheGroundTruthOctree) {
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"));
  const Counts n = CompareWithAndWithoutBitmap(scene, perception::BuildGroundTruthMap(scene));
  EXPECT_GT(n.map_hits, 100);
  EXPECT_GT(n.free, 100);
}

// The same on a noisy map's 5 cm octree, whose free and unknown leaves the bitmap must leave out.
TEST(ArmCollisionCheckerTest, CoarseFilterNeverChangesAnAnswerOnANoisyOctree) {
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"));
  const Counts n = CompareWithAndWithoutBitmap(
      scene, perception::LoadSemanticMap(
                 std::string(HORTI_SOURCE_DIR) + "/maps/complex_poly_noisy.json", scene));
  EXPECT_GT(n.map_hits, 50);
  EXPECT_GT(n.free, 100);
}

}  // namespace
}  // namespace horti::control::internal
