#include "harness/perception/semantic_map.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

TEST(SemanticMapTest, JsonRoundTripIsExact) {
  const scenes::Scene scene = Build("complex_poly");
  const SemanticMap map = BuildGroundTruthMap(scene);
  const std::string json = SemanticMapToJson(map);
  const SemanticMap back = SemanticMapFromJson(json, "m.json");
  EXPECT_EQ(SemanticMapToJson(back), json);
  EXPECT_EQ(back.grid.cells, map.grid.cells);
  EXPECT_EQ(back.inflated.cells, map.inflated.cells) << "the inflated grid is recomputed on load";
  ASSERT_EQ(back.objects.size(), map.objects.size());
  EXPECT_EQ(back.objects[3].label, map.objects[3].label);
}

TEST(SemanticMapTest, MapForAnotherSceneIsRejected) {
  const scenes::Scene complex = Build("complex_poly");
  const auto path = std::filesystem::temp_directory_path() / "horti_map_test.json";
  std::ofstream(path) << SemanticMapToJson(BuildGroundTruthMap(complex));
  EXPECT_NO_THROW(LoadSemanticMap(path, complex));
  ExpectInputError([&] { LoadSemanticMap(path, Build("mono")); },
                   {"horti_map_test.json: scene: ", "complex_poly", "not 'mono'"});
  scenes::SceneSpec changed = scenes::LoadBuiltinScene("complex_poly");
  changed.seed += 1;  // same name, different plants
  ExpectInputError([&] { LoadSemanticMap(path, scenes::BuildScene(changed)); },
                   {"scene_hash", "rebuild it"});
  std::filesystem::remove(path);
}

TEST(SemanticMapTest, CorruptedFilesNameTheProblem) {
  const std::string good = SemanticMapToJson(BuildGroundTruthMap(Build("complex_poly")));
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
      [&] { SemanticMapFromJson(variant("\"version\": 1", "\"version\": 7"), "m.json"); },
      {"version: unsupported version 7"});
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
