#include "harness/perception/semantic_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/error.h"
#include "harness/perception/camera_geometry.h"
#include "harness/perception/detector.h"
#include "harness/perception/map_builder.h"
#include "harness/sim/renderer.h"
#include "scenes/builtin_scenes.h"

namespace horti::perception {
namespace {

scenes::Scene Build(const std::string& env) {
  return scenes::BuildScene(scenes::LoadBuiltinScene(env));
}

void ExpectInputError(const std::function<void()>& fn,
                      std::initializer_list<const char*> fragments) {
  try {
    fn();
    FAIL() << "no error";
  } catch (const InputError& e) {
    for (const char* f : fragments)
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos)
          << "'" << f << "' not in: " << e.what();
  }
}

// A fresh directory under the system's temporary directory, removed with the object.
class TempDir {
 public:
  explicit TempDir(const std::string& name) : path_(std::filesystem::temp_directory_path() / name) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(SemanticMapTest, JsonRoundTripIsExact) {
  const scenes::Scene scene = Build("complex_poly");
  const SemanticMap map = BuildGroundTruthMap(scene);
  TempDir dir("horti_map_roundtrip");
  SaveSemanticMap(dir.path() / "m.json", map);
  const std::string json = ReadAll(dir.path() / "m.json");
  EXPECT_EQ(json, SemanticMapToJson(map, "m.bt"));
  const SemanticMap back = SemanticMapFromJson(json, "m.json", dir.path());
  EXPECT_EQ(SemanticMapToJson(back, "m.bt"), json);
  EXPECT_EQ(back.grid.cells, map.grid.cells);
  EXPECT_EQ(back.inflated.cells, map.inflated.cells) << "the inflated grid is recomputed on load";
  ASSERT_EQ(back.objects.size(), map.objects.size());
  EXPECT_EQ(back.objects[3].label, map.objects[3].label);
  // The octree comes back byte for byte, with the same voxels.
  EXPECT_EQ(ReadAll(dir.path() / "m.bt"), map.octree.binary());
  EXPECT_EQ(back.octree.binary(), map.octree.binary());
  EXPECT_EQ(back.octree.Hash(), map.octree.Hash());
  EXPECT_EQ(back.octree.OccupiedVoxelCount(), map.octree.OccupiedVoxelCount());
  for (const auto& w : scene.spec.walls) {
    EXPECT_EQ(back.octree.At({w.x_m, w.y_m, 1.0}), OccupancyOctree::Voxel::kOccupied) << w.name;
  }
}

TEST(SemanticMapTest, AMissingOrForeignOctreeFileIsAnError) {
  const scenes::Scene scene = Build("complex_poly");
  TempDir dir("horti_map_octree");
  const std::filesystem::path json = dir.path() / "m.json";
  SaveSemanticMap(json, BuildGroundTruthMap(scene));
  EXPECT_NO_THROW(LoadSemanticMap(json, scene));
  // Another map's octree under this map's name: the hash differs.
  const OccupancyOctree other = OccupancyOctree::FromOccupiedPoints({{0, 0, 1}}, 0.05);
  std::ofstream(dir.path() / "m.bt", std::ios::binary) << other.binary();
  ExpectInputError(
      [&] { LoadSemanticMap(json, scene); },
      {"m.json: octree.hash: ", "m.bt' has", "the octree file does not belong to this map"});
  // Truncated: still the wrong hash, and FromBinary alone names the corruption.
  const std::string good = BuildGroundTruthMap(scene).octree.binary();
  ExpectInputError([&] { OccupancyOctree::FromBinary(good.substr(0, good.size() - 7), "t.bt"); },
                   {"t.bt: corrupted OctoMap binary tree"});
  ExpectInputError([&] { OccupancyOctree::FromBinary("not an octree", "t.bt"); },
                   {"t.bt: not an OctoMap binary tree"});
  std::filesystem::remove(dir.path() / "m.bt");
  ExpectInputError([&] { LoadSemanticMap(json, scene); },
                   {"m.json: octree.file: ", "m.bt: cannot read octree file"});
}

TEST(SemanticMapTest, OctreeFromPointsIsOrderIndependent) {
  std::vector<Eigen::Vector3d> points = {{0.01, 0.02, 0.5}, {1.0, -2.0, 0.3}, {0.03, 0.04, 0.51}};
  const OccupancyOctree a = OccupancyOctree::FromOccupiedPoints(points, 0.05);
  std::reverse(points.begin(), points.end());
  const OccupancyOctree b = OccupancyOctree::FromOccupiedPoints(points, 0.05);
  EXPECT_EQ(a.binary(), b.binary());
  EXPECT_EQ(a.OccupiedVoxelCount(), 2u) << "two of the points share a voxel";
  EXPECT_EQ(a.At({0.02, 0.03, 0.52}), OccupancyOctree::Voxel::kOccupied);
  EXPECT_EQ(a.At({0.5, 0.5, 0.5}), OccupancyOctree::Voxel::kUnknown);
  EXPECT_DOUBLE_EQ(a.resolution_m(), 0.05);
  EXPECT_TRUE(OccupancyOctree().empty());
  EXPECT_EQ(OccupancyOctree::FromOccupiedPoints({}, 0.05).OccupiedVoxelCount(), 0u);
}

TEST(SemanticMapTest, MapForAnotherSceneIsRejected) {
  const scenes::Scene complex = Build("complex_poly");
  TempDir dir("horti_map_scene");
  const auto path = dir.path() / "horti_map_test.json";
  SaveSemanticMap(path, BuildGroundTruthMap(complex));
  EXPECT_NO_THROW(LoadSemanticMap(path, complex));
  ExpectInputError([&] { LoadSemanticMap(path, Build("mono")); },
                   {"horti_map_test.json: scene: ", "complex_poly", "not 'mono'"});
  scenes::SceneSpec changed = scenes::LoadBuiltinScene("complex_poly");
  changed.seed += 1;  // same name, different plants
  ExpectInputError([&] { LoadSemanticMap(path, scenes::BuildScene(changed)); },
                   {"scene_hash", "rebuild it"});
}

TEST(SemanticMapTest, CorruptedFilesNameTheProblem) {
  const std::string good = SemanticMapToJson(BuildGroundTruthMap(Build("complex_poly")), "m.bt");
  // Every problem below is in the JSON itself and reported before the octree file is looked for.
  auto SemanticMapFromJson = [](const std::string& text, const std::string& source) {
    return perception::SemanticMapFromJson(text, source, "/nonexistent");
  };
  ExpectInputError([&] { SemanticMapFromJson(good.substr(0, good.size() / 2), "m.json"); },
                   {"m.json: malformed JSON"});
  auto variant = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  ExpectInputError(
      [&] { SemanticMapFromJson(variant("\"mode\": \"gt\"", "\"mode\": \"fuzzy\""), "m.json"); },
      {"m.json: mode: must be \"gt\" or \"noisy\", got \"fuzzy\""});
  ExpectInputError(
      [&] {
        SemanticMapFromJson(variant("\"label\": \"tomato plant\"", "\"label\": \"banana\""),
                            "m.json");
      },
      {"objects[", "].label: unknown label \"banana\""});
  ExpectInputError(
      [&] { SemanticMapFromJson(variant("\"seed\": 0", "\"seed\": 0, \"colour\": 1"), "m.json"); },
      {"m.json: colour: unknown key"});
  ExpectInputError(
      [&] { SemanticMapFromJson(variant("\"width\": 186", "\"width\": 185"), "m.json"); },
      {"grid.rows[0]: has 186 cells, expected 185"});
  ExpectInputError(
      [&] { SemanticMapFromJson(variant("\"confidence\": 1", "\"confidence\": 2"), "m.json"); },
      {"confidence: must be in [0, 1], got 2"});
  ExpectInputError(
      [&] { SemanticMapFromJson(variant("\"version\": 2", "\"version\": 1"), "m.json"); },
      {"version: unsupported version 1", "rebuild the map"});
  ExpectInputError(
      [&] {
        SemanticMapFromJson(variant("\"file\": \"m.bt\"", "\"file\": \"../m.bt\""), "m.json");
      },
      {"m.json: octree.file: must be a file name beside the map file"});
}

TEST(SemanticMapTest, DetectorFilesAreChecked) {
  EXPECT_EQ(ParseDetectorConfig("", "d.yaml").Canonical(), DetectorConfig::Defaults().Canonical());
  const DetectorConfig c = ParseDetectorConfig(
      "miss_probability: 0.3\nconfusion:\n  tomato: {eggplant: 0.1}\n", "d.yaml");
  EXPECT_DOUBLE_EQ(c.miss_probability, 0.3);
  EXPECT_DOUBLE_EQ(c.confusion.at("tomato").at("eggplant"), 0.1);
  EXPECT_EQ(c.confusion.count("eggplant"), 0u) << "a confusion block replaces the defaults";
  ExpectInputError([] { ParseDetectorConfig("miss_probabilty: 0.3\n", "d.yaml"); },
                   {"d.yaml: miss_probabilty: unknown key"});
  ExpectInputError([] { ParseDetectorConfig("miss_probability: 1.5\n", "d.yaml"); },
                   {"must be a probability in [0, 1], got 1.5"});
  ExpectInputError([] { ParseDetectorConfig("confusion:\n  banana: {tomato: 0.1}\n", "d.yaml"); },
                   {"confusion.banana", "unknown crop"});
  ExpectInputError(
      [] {
        ParseDetectorConfig("confusion:\n  tomato: {eggplant: 0.7, lettuce: 0.6}\n", "d.yaml");
      },
      {"confusion.tomato", "sum to 1.3"});
  ExpectInputError([] { ParseDetectorConfig("min_observations: 0\n", "d.yaml"); },
                   {"min_observations", "integer >= 1"});
  const std::filesystem::path shipped =
      std::filesystem::path(HORTI_SOURCE_DIR) / "maps" / "detector.yaml";
  EXPECT_EQ(LoadDetectorConfig(shipped).Canonical(), DetectorConfig::Defaults().Canonical())
      << "maps/detector.yaml documents the defaults";
}

TEST(CameraGeometryTest, PixelAndWorldRoundTrip) {
  sim::CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 415.0;
  k.cx = 319.5;
  k.cy = 239.5;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_WC.translation() = Eigen::Vector3d(1, 2, 0.5);
  const Eigen::Vector3d p = PixelToWorld(k, X_WC, 100.25, 400.5, 1.7);
  const auto back = WorldToPixel(k, X_WC, p);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR(back->x(), 100.25, 1e-9);
  EXPECT_NEAR(back->y(), 400.5, 1e-9);
  EXPECT_NEAR(back->z(), 1.7, 1e-9);
  EXPECT_FALSE(WorldToPixel(k, X_WC, X_WC * Eigen::Vector3d(0, 0, -1)).has_value())
      << "behind the camera";
}

TEST(CameraGeometryTest, TipPixelMapsOntoTheSurface) {
  // The tip camera 0.3 m in front of a wall: the centre pixel lands on the wall's face.
  const scenes::SceneSpec spec = scenes::ParseSceneSpec(R"(name: wall
walls:
  - {name: east, center: [1.0, 0], yaw_deg: 90, length_m: 4, thickness_m: 0.2}
  - {name: west, center: [-2.0, 0], yaw_deg: 90, length_m: 4, thickness_m: 0.2}
)",
                                                        "wall.yaml");
  sim::World world(scenes::BuildScene(spec));
  world.SetArmConfiguration("scanning");
  sim::Renderer renderer(world);
  // The scanning camera sits 0.334 m ahead of the base centre; the wall's face is at x = 0.9.
  world.SetBasePose({0.9 - 0.334 - 0.3, 0, 0});
  const sim::Frame f = renderer.Render(world, {"tip", 640, 480, false, true, false});
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{{320, 240}, {50, 60}, {600, 420}}) {
    const Eigen::Vector3d p = FramePixelToWorld(f, u, v);
    EXPECT_NEAR(p.x(), 0.9, 0.02) << u << "," << v;
  }
  ExpectInputError([&] { FramePixelToWorld(f, 640, 10); },
                   {"(640, 10) is outside the 640x480 image"});
  ExpectInputError([&] { FramePixelToWorld(f, -1, 10); }, {"outside"});
  sim::Frame no_depth = f;
  no_depth.depth_m.clear();
  ExpectInputError([&] { FramePixelToWorld(no_depth, 10, 10); }, {"has no depth"});
  sim::Frame sky = f;
  sky.depth_m[10 * 640 + 10] = 0;
  ExpectInputError([&] { FramePixelToWorld(sky, 10, 10); }, {"(10, 10)", "no depth"});
}

}  // namespace
}  // namespace horti::perception
