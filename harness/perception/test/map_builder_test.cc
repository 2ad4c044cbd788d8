#include "harness/perception/map_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "harness/perception/map_stats.h"
#include "scenes/builtin_scenes.h"

namespace horti::perception {
namespace {

const scenes::Scene& Complex() {
  static const auto* scene =
      new scenes::Scene(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
  return *scene;
}

// Built once for the whole binary: a noisy build takes tens of seconds.
const SemanticMap& NoiselessComplex() {
  static const auto* map =
      new SemanticMap(BuildNoisyMap(Complex(), 1, DetectorConfig::Noiseless()));
  return *map;
}

std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(MapBuilderTest, GroundTruthObjectsEqualTheMetadata) {
  for (const std::string& env : scenes::BuiltinSceneNames()) {
    const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(env));
    const SemanticMap map = BuildGroundTruthMap(scene);
    ASSERT_EQ(map.objects.size(), scene.metadata.plants.size()) << env;
    for (size_t i = 0; i < map.objects.size(); ++i) {
      const MapObject& o = map.objects[i];
      const scenes::PlantInfo& p = scene.metadata.plants[i];
      EXPECT_EQ(o.label, LabelOfCrop(p.crop));
      EXPECT_DOUBLE_EQ(o.position_W.x(), p.position_W.x());
      EXPECT_DOUBLE_EQ(o.position_W.y(), p.position_W.y());
      EXPECT_DOUBLE_EQ(o.radius_m, p.footprint_radius_m);
      EXPECT_EQ(o.confidence, 1.0);
    }
    EXPECT_EQ(map.mode, "gt");
    EXPECT_EQ(map.scene_hash, SceneHash(scene));
  }
}

TEST(MapBuilderTest, GroundTruthGridMarksPlantsWallsAndFreeAisles) {
  const SemanticMap map = BuildGroundTruthMap(Complex());
  for (const auto& p : Complex().metadata.plants) {
    EXPECT_EQ(map.grid.AtWorld(p.position_W.x(), p.position_W.y()), Cell::kOccupied) << p.name;
  }
  for (const auto& w : Complex().spec.walls)
    EXPECT_EQ(map.grid.AtWorld(w.x_m, w.y_m), Cell::kOccupied) << w.name;
  EXPECT_EQ(map.grid.AtWorld(0, 0), Cell::kFree) << "the central aisle";
  EXPECT_EQ(map.inflated.AtWorld(0, 0), Cell::kFree);
  EXPECT_EQ(map.grid.Count(Cell::kUnknown), 0);
  // Inflation grows obstacles by the robot radius and never frees anything.
  EXPECT_GT(map.inflated.Count(Cell::kOccupied), map.grid.Count(Cell::kOccupied));
  for (size_t i = 0; i < map.grid.cells.size(); ++i) {
    if (map.grid.cells[i] == Cell::kOccupied) {
      ASSERT_EQ(map.inflated.cells[i], Cell::kOccupied);
    }
  }
}

TEST(MapBuilderTest, GroundTruthOctreeHoldsTheSceneGeometryAndNotTheAisles) {
  const SemanticMap map = BuildGroundTruthMap(Complex());
  const OccupancyOctree& t = map.octree;
  EXPECT_DOUBLE_EQ(t.resolution_m(), MapBuildOptions{}.gt_octree_resolution_m);
  EXPECT_DOUBLE_EQ(t.resolution_m(), 0.025);
  using V = OccupancyOctree::Voxel;
  // Walls through their whole height, tables at their tops.
  for (const auto& w : Complex().spec.walls) {
    for (double z = 0.05; z < w.height_m; z += 0.25)
      EXPECT_EQ(t.At({w.x_m, w.y_m, z}), V::kOccupied) << w.name << " at z " << z;
    EXPECT_EQ(t.At({w.x_m, w.y_m, w.height_m + 0.06}), V::kUnknown) << w.name << " above";
  }
  for (const auto& table : Complex().spec.tables) {
    EXPECT_EQ(t.At({table.x_m, table.y_m, table.top_height_m - 0.01}), V::kOccupied) << table.name;
    EXPECT_EQ(t.At({table.x_m, table.y_m, table.top_height_m + 0.3}), V::kUnknown) << table.name;
  }
  // Every plant: occupied voxels around its stem between its base and its top.
  for (const auto& p : Complex().metadata.plants) {
    int occupied = 0;
    for (double z = p.position_W.z() + 0.05; z < p.height_m; z += 0.05)
      for (double dx = -0.1; dx <= 0.1 + 1e-9; dx += 0.05)
        for (double dy = -0.1; dy <= 0.1 + 1e-9; dy += 0.05)
          occupied += t.At({p.position_W.x() + dx, p.position_W.y() + dy, z}) == V::kOccupied;
    EXPECT_GE(occupied, 3) << p.name;
  }
  // The floor is the layer just below z = 0; the aisles above it are empty up to the roof.
  for (double y = -3.0; y <= 3.0; y += 0.5) {
    EXPECT_EQ(t.At({0.02, y, -0.02}), V::kOccupied) << "floor at y " << y;
    for (double z = 0.02; z < 3.0; z += 0.1)
      ASSERT_NE(t.At({0.02, y, z}), V::kOccupied) << "central aisle at y " << y << ", z " << z;
  }
  // Deterministic.
  EXPECT_EQ(BuildGroundTruthMap(Complex()).octree.binary(), t.binary());
}

TEST(MapBuilderTest, MappingRouteDrivesEveryAisle) {
  const auto route = MappingRoute(Complex());
  ASSERT_GT(route.size(), 100u);
  // Every aisle between two rows of the same column has mapping poses near its midline.
  for (double y : {-1.75, -0.25}) {
    for (double x : {-2.0, 2.0}) {
      const bool covered = std::any_of(route.begin(), route.end(), [&](const MappingPose& p) {
        return std::abs(p.y_m - y) < 0.2 && std::abs(p.x_m - x) < 0.5;
      });
      EXPECT_TRUE(covered) << "no mapping pose near (" << x << ", " << y << ")";
    }
  }
  for (const auto& p : route) {
    EXPECT_FALSE(scenes::PoseConflict(Complex(), p.x_m, p.y_m, p.yaw_deg).has_value());
  }
}

TEST(MapBuilderTest, OctomapGridMarksEveryPlantAndFreesTheAisles) {
  const SemanticMap& map = NoiselessComplex();
  for (const auto& p : Complex().metadata.plants) {
    // The plant's footprint: some cell within its stem zone is occupied.
    bool occupied = false;
    for (double dx = -0.15; dx <= 0.15 + 1e-9; dx += 0.05)
      for (double dy = -0.15; dy <= 0.15 + 1e-9; dy += 0.05)
        occupied |=
            map.grid.AtWorld(p.position_W.x() + dx, p.position_W.y() + dy) == Cell::kOccupied;
    EXPECT_TRUE(occupied) << p.name;
  }
  // Aisle midlines between the rows of each column, and the central aisle.
  int free = 0, total = 0;
  auto count = [&](double x, double y) {
    ++total;
    free += map.grid.AtWorld(x, y) == Cell::kFree;
  };
  for (double y : {-1.75, -0.25}) {
    for (double x = -3.0; x <= -1.0 + 1e-9; x += 0.05) count(x, y);
    for (double x = 1.0; x <= 3.0 + 1e-9; x += 0.05) count(x, y);
  }
  for (double y = -3.0; y <= 3.0 + 1e-9; y += 0.05) count(0, y);
  EXPECT_GE(free, 0.95 * total) << free << " of " << total << " aisle cells free";
}

TEST(MapBuilderTest, NoiselessDetectorReproducesGroundTruth) {
  const SemanticMap& map = NoiselessComplex();
  const auto& plants = Complex().metadata.plants;
  ASSERT_EQ(map.objects.size(), plants.size());
  for (const auto& p : plants) {
    int matches = 0;
    for (const auto& o : map.objects) {
      const double d =
          std::hypot(o.position_W.x() - p.position_W.x(), o.position_W.y() - p.position_W.y());
      if (d < 0.05 && o.label == LabelOfCrop(p.crop)) ++matches;
    }
    EXPECT_EQ(matches, 1) << p.name;
  }
}

TEST(MapBuilderTest, ShippedNoisyMapIsReproducedByteForByte) {
  const std::filesystem::path shipped =
      std::filesystem::path(HORTI_SOURCE_DIR) / "maps" / "complex_poly_noisy.json";
  ASSERT_TRUE(std::filesystem::exists(shipped)) << shipped;
  const SemanticMap map = BuildNoisyMap(Complex(), 1, DetectorConfig::Defaults());
  EXPECT_EQ(SemanticMapToJson(map, "complex_poly_noisy.bt"), ReadFile(shipped))
      << "regenerate with: horti-bench map build --env complex_poly --mode noisy --seed 1 --out "
      << shipped;
  EXPECT_TRUE(map.octree.binary() == ReadFile(OctreePathFor(shipped)))
      << "the octree differs from " << OctreePathFor(shipped) << "; regenerate as above";
  // The fused octree holds the walls and the plants it saw, not the aisles it drove.
  // The north wall's inner face is at y = 4.35, a voxel boundary: its hits fall on either side.
  EXPECT_TRUE(map.octree.At({0, 4.325, 1.0}) == OccupancyOctree::Voxel::kOccupied ||
              map.octree.At({0, 4.375, 1.0}) == OccupancyOctree::Voxel::kOccupied)
      << "north wall";
  EXPECT_NE(map.octree.At({0, 0, 1.0}), OccupancyOctree::Voxel::kOccupied) << "central aisle";
  const MapStats stats = ComputeMapStats(map, Complex());
  EXPECT_GE(stats.false_positives, 1);
  EXPECT_GE(stats.confusions, 1);
  EXPECT_GE(stats.recall, 0.8);
}

}  // namespace
}  // namespace horti::perception
