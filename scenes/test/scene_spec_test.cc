#include "scenes/scene_spec.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "scenes/builtin_scenes.h"

namespace horti::scenes {
namespace {

constexpr const char* kValid = R"(name: tiny
seed: 3
walls:
  - {name: north, center: [0, 2], length_m: 4}
  - {name: south, center: [0, -2], length_m: 4}
tables:
  - {name: bench, center: [1, 0], length_m: 1, width_m: 0.5, top_height_m: 0.4}
rows:
  - {name: r1, crop: tomato, start: [-1, -1], spacing_m: 0.5, count: 3}
plants:
  - {crop: strawberry, position: [1, 0], table: bench}
)";

// Replaces the first occurrence of `from` in the valid document.
std::string Variant(const std::string& from, const std::string& to) {
  std::string text = kValid;
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  return text;
}

// Expects ParseSceneSpec to throw an InputError whose message contains every fragment.
void ExpectError(const std::string& text, std::initializer_list<const char*> fragments) {
  try {
    ParseSceneSpec(text, "my.yaml");
    FAIL() << "no error for:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("my.yaml: ", 0), 0u) << msg;
    for (const char* f : fragments)
      EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

TEST(SceneSpecTest, ParsesValidDocument) {
  const SceneSpec spec = ParseSceneSpec(kValid, "my.yaml");
  EXPECT_EQ(spec.name, "tiny");
  EXPECT_EQ(spec.seed, 3u);
  ASSERT_EQ(spec.walls.size(), 2u);
  EXPECT_DOUBLE_EQ(spec.walls[0].thickness_m, 0.2);  // default
  const auto plants = ExpandPlants(spec);
  ASSERT_EQ(plants.size(), 4u);
  EXPECT_DOUBLE_EQ(plants[2].x_m, 0.0);
  EXPECT_EQ(plants[2].row, "r1");
  EXPECT_EQ(plants[3].table, "bench");
}

TEST(SceneSpecTest, MissingKeyIsNamed) {
  ExpectError(Variant("name: tiny\n", ""), {"name", "missing required key"});
}

TEST(SceneSpecTest, MissingNestedKeyIsNamed) {
  ExpectError(Variant("{name: r1, crop: tomato, start: [-1, -1], spacing_m: 0.5, count: 3}",
                      "{name: r1, crop: tomato, start: [-1, -1], count: 3}"),
              {"rows[0].spacing_m", "missing required key"});
}

TEST(SceneSpecTest, UnknownKeyIsRejected) {
  ExpectError(Variant("seed: 3", "seed: 3\ncolour: blue"), {"colour", "unknown key"});
  ExpectError(Variant("length_m: 4}", "length_m: 4, hieght_m: 2}"),
              {"walls[0].hieght_m", "unknown key", "(line 4)"});
}

TEST(SceneSpecTest, UnknownCropIsRejected) {
  ExpectError(Variant("crop: tomato", "crop: banana"), {"rows[0].crop", "unknown crop 'banana'"});
}

TEST(SceneSpecTest, UnknownVarietyIsRejected) {
  ExpectError(Variant("crop: tomato,", "crop: tomato, variety: blue,"),
              {"rows[0].variety", "unknown variety 'blue'"});
}

TEST(SceneSpecTest, NegativeSpacingIsRejected) {
  ExpectError(Variant("spacing_m: 0.5", "spacing_m: -1.5"),
              {"rows[0].spacing_m", "must be > 0, got -1.5 (line 9)"});
}

TEST(SceneSpecTest, WrongTypeIsRejected) {
  ExpectError(Variant("spacing_m: 0.5", "spacing_m: wide"),
              {"rows[0].spacing_m", "must be a number, got 'wide' (line 9)"});
  ExpectError(Variant("count: 3", "count: many"), {"rows[0].count", "must be an integer"});
}

TEST(SceneSpecTest, OverlappingPlantsAreRejected) {
  ExpectError(Variant("plants:\n", "plants:\n  - {crop: tomato, position: [-0.45, -1.02]}\n"),
              {"plants[0].position", "overlaps rows[0] plant 1", "(line 11)"});
}

TEST(SceneSpecTest, PlantOffItsTableIsRejected) {
  ExpectError(Variant("position: [1, 0], table: bench", "position: [3, 0], table: bench"),
              {"plants[0]", "is not on table 'bench'"});
}

TEST(SceneSpecTest, UnknownTableIsRejected) {
  ExpectError(Variant("table: bench}", "table: shelf}"),
              {"plants[0].table", "no table named 'shelf'"});
}

TEST(SceneSpecTest, MalformedYamlNamesLine) {
  ExpectError("name: x\nwalls: [\n  {name: a", {"malformed YAML at line"});
}

TEST(SceneSpecTest, PerPlantListMustMatchCount) {
  ExpectError(Variant("count: 3}", "count: 3, yaws_deg: [0, 90]}"),
              {"rows[0].yaws_deg", "must have count (3) entries, got 2"});
}

TEST(SceneSpecTest, UnreadableFileNamesPath) {
  try {
    LoadSceneSpec("/nonexistent/dir/scene.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/scene.yaml: cannot read scene file"),
              std::string::npos);
  }
}

TEST(SceneSpecTest, LoadsFileFromDisk) {
  const auto path = std::filesystem::temp_directory_path() / "horti_scene_spec_test.yaml";
  { std::ofstream(path) << kValid; }
  const SceneSpec spec = LoadSceneSpec(path);
  EXPECT_EQ(spec.source, path.string());
  EXPECT_EQ(spec.rows.size(), 1u);
  std::filesystem::remove(path);
}

TEST(SceneSpecTest, BuiltinScenesParse) {
  const auto names = BuiltinSceneNames();
  EXPECT_EQ(names, (std::vector<std::string>{"complex_poly", "mono", "simple_poly"}));
  for (const auto& name : names) EXPECT_EQ(LoadBuiltinScene(name).name, name);
}

TEST(SceneSpecTest, UnknownEnvListsKnownOnes) {
  try {
    LoadBuiltinScene("jungle");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "--env: unknown environment 'jungle' (known: complex_poly, mono, simple_poly)");
  }
}

}  // namespace
}  // namespace horti::scenes
