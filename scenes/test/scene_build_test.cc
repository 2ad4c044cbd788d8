#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "scenes/builtin_scenes.h"
#include "scenes/plant_generator.h"
#include "scenes/scene.h"

namespace horti::scenes {
namespace {

Scene Build(const std::string& env) { return BuildScene(LoadBuiltinScene(env)); }

TEST(SceneBuildTest, SameSpecGivesByteIdenticalMjcfAndMetadata) {
  for (const std::string& env : BuiltinSceneNames()) {
    const Scene a = Build(env), b = Build(env);
    EXPECT_EQ(a.mjcf, b.mjcf) << env;
    EXPECT_EQ(MetadataJson(a.metadata), MetadataJson(b.metadata)) << env;
  }
}

TEST(SceneBuildTest, DifferentSeedChangesPlantsButNotLayout) {
  SceneSpec spec = LoadBuiltinScene("mono");
  const Scene a = BuildScene(spec);
  spec.seed += 1;
  const Scene b = BuildScene(spec);
  EXPECT_NE(a.mjcf, b.mjcf);
  ASSERT_EQ(a.metadata.plants.size(), b.metadata.plants.size());
  for (size_t i = 0; i < a.metadata.plants.size(); ++i) {
    EXPECT_EQ(a.metadata.plants[i].position_W, b.metadata.plants[i].position_W);
  }
}

TEST(SceneBuildTest, PlantInstancesVary) {
  const PlantModel a = GeneratePlant("tomato", "", 1), b = GeneratePlant("tomato", "", 2);
  EXPECT_NE(a.height_m, b.height_m);
  ASSERT_GT(a.geoms.size(), 5u);
  ASSERT_GT(b.geoms.size(), 5u);
  EXPECT_FALSE(a.geoms[5].pos.isApprox(b.geoms[5].pos));
}

TEST(SceneBuildTest, CountsPerEnvironment) {
  auto count = [](const Scene& s) {
    std::map<std::string, int> n;
    for (const auto& p : s.metadata.plants) ++n[p.crop];
    return n;
  };
  EXPECT_EQ(count(Build("mono")), (std::map<std::string, int>{{"tomato", 44}}));
  EXPECT_EQ(count(Build("simple_poly")),
            (std::map<std::string, int>{{"bell_pepper", 22}, {"eggplant", 11}, {"tomato", 11}}));
  EXPECT_EQ(
      count(Build("complex_poly")),
      (std::map<std::string, int>{
          {"bell_pepper", 15}, {"eggplant", 5}, {"lettuce", 2}, {"strawberry", 5}, {"tomato", 5}}));
}

TEST(SceneBuildTest, RowsAreOnePointFiveMetresApart) {
  const Scene s = Build("mono");
  ASSERT_EQ(s.metadata.rows.size(), 4u);
  for (size_t i = 1; i < 4; ++i) {
    EXPECT_NEAR(s.metadata.rows[i].center_W.y() - s.metadata.rows[i - 1].center_W.y(), 1.5, 1e-9);
  }
}

TEST(SceneBuildTest, EveryGeomHasCompleteSemantics) {
  for (const std::string& env : BuiltinSceneNames()) {
    const Scene s = Build(env);
    std::set<std::string> names;
    for (const GeomInfo& g : s.metadata.geoms) {
      EXPECT_TRUE(names.insert(g.name).second) << "duplicate geom name " << g.name;
      EXPECT_GE(g.object_id, 0) << g.name;
      EXPECT_LT(g.object_id, s.metadata.object_count) << g.name;
      const bool plant_part = g.part == Part::kFruit || g.part == Part::kLeaf ||
                              g.part == Part::kStem || g.part == Part::kFlower ||
                              g.part == Part::kLettuceHead;
      EXPECT_EQ(plant_part, g.plant_id >= 0) << g.name;
      if (g.plant_id >= 0) {
        EXPECT_EQ(g.plant_type, s.metadata.plants[g.plant_id].crop) << g.name;
      }
      if (g.part == Part::kFruit) {
        EXPECT_FALSE(g.color.empty()) << g.name;
        EXPECT_FALSE(g.ripeness.empty()) << g.name;
        if (g.plant_type == "tomato" || g.plant_type == "strawberry") {
          EXPECT_GE(g.cluster_id, 0) << g.name;
        }
      }
    }
    // Every MJCF geom element appears in the metadata, in order.
    size_t pos = 0, n = 0;
    while ((pos = s.mjcf.find("<geom name=\"", pos)) != std::string::npos) {
      pos += 12;
      const std::string name = s.mjcf.substr(pos, s.mjcf.find('"', pos) - pos);
      ASSERT_LT(n, s.metadata.geoms.size());
      EXPECT_EQ(name, s.metadata.geoms[n].name);
      ++n;
    }
    EXPECT_EQ(n, s.metadata.geoms.size()) << env;
  }
}

TEST(SceneBuildTest, SpeciesHaveRealisticSizesAndParts) {
  struct Expect {
    const char* crop;
    double min_h, max_h;
    std::set<std::string> colors;
  };
  const Expect cases[] = {{"tomato", 1.3, 2.0, {"red", "yellow", "green"}},
                          {"bell_pepper", 0.6, 1.1, {"red", "green"}},
                          {"eggplant", 0.6, 1.2, {"purple"}},
                          {"strawberry", 0.1, 0.3, {"red", "white"}},
                          {"lettuce", 0.08, 0.25, {}}};
  for (const Expect& c : cases) {
    std::set<std::string> colors;
    std::set<Part> parts;
    for (uint64_t seed = 1; seed <= 12; ++seed) {
      const PlantModel m = GeneratePlant(c.crop, "", seed);
      EXPECT_GE(m.height_m, c.min_h) << c.crop;
      EXPECT_LE(m.height_m, c.max_h) << c.crop;
      for (const GeomSpec& g : m.geoms) {
        parts.insert(g.semantics.part);
        if (g.semantics.part == Part::kFruit) colors.insert(g.semantics.color);
      }
    }
    EXPECT_EQ(colors, c.colors) << c.crop;
    if (std::string(c.crop) == "lettuce") {
      EXPECT_TRUE(parts.count(Part::kLettuceHead));
    } else {
      EXPECT_TRUE(parts.count(Part::kFruit) && parts.count(Part::kStem) && parts.count(Part::kLeaf))
          << c.crop;
    }
  }
}

TEST(SceneBuildTest, BellPepperVarietiesSetFruitColour) {
  for (const char* variety : {"red", "orange", "yellow", "green"}) {
    std::set<std::string> colors;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      for (const GeomSpec& g : GeneratePlant("bell_pepper", variety, seed).geoms)
        if (g.semantics.part == Part::kFruit) colors.insert(g.semantics.color);
    }
    EXPECT_TRUE(colors.count(variety)) << variety;
    for (const auto& c : colors)
      EXPECT_TRUE(c == variety || c == "green") << variety << " got " << c;
  }
}

TEST(SceneBuildTest, StrawberriesStandOnTheTable) {
  const Scene s = Build("complex_poly");
  int strawberries = 0;
  for (const PlantInfo& p : s.metadata.plants) {
    if (p.crop != "strawberry") continue;
    ++strawberries;
    EXPECT_EQ(p.table, "strawberry_table");
    EXPECT_NEAR(p.position_W.z(), 0.35, 1e-9);
  }
  EXPECT_EQ(strawberries, 5);
}

TEST(SceneBuildTest, MetadataJsonCarriesEveryGeomAndPlant) {
  const Scene s = Build("complex_poly");
  const auto j = nlohmann::json::parse(MetadataJson(s.metadata));
  EXPECT_EQ(j["scene"], "complex_poly");
  EXPECT_EQ(j["geoms"].size(), s.metadata.geoms.size());
  EXPECT_EQ(j["plants"].size(), s.metadata.plants.size());
  const auto& p0 = j["plants"][0];
  for (const char* key : {"id", "type", "position", "row", "footprint_radius_m", "height_m"})
    EXPECT_TRUE(p0.contains(key)) << key;
}

TEST(SceneBuildTest, PoseConflicts) {
  const Scene s = Build("complex_poly");
  EXPECT_FALSE(PoseConflict(s, 0, 0, 90).has_value());
  const auto outside = PoseConflict(s, 10, 0, 0);
  ASSERT_TRUE(outside.has_value());
  EXPECT_NE(outside->find("outside the greenhouse"), std::string::npos);
  const auto plant = PoseConflict(s, -2, 0.5, 0);
  ASSERT_TRUE(plant.has_value());
  EXPECT_NE(plant->find("inside plant eggplant_03"), std::string::npos) << *plant;
  const auto table = PoseConflict(s, 2, -2.5, 0);
  ASSERT_TRUE(table.has_value());
  EXPECT_NE(table->find("strawberry_table"), std::string::npos);
  for (const std::string& env : BuiltinSceneNames()) {
    const Scene e = Build(env);
    const auto& st = e.spec.robot_start;
    EXPECT_FALSE(PoseConflict(e, st.x_m, st.y_m, st.yaw_deg).has_value()) << env;
  }
}

}  // namespace
}  // namespace horti::scenes
