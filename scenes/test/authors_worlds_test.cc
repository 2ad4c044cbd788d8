// Checks that the built-in greenhouses reproduce the authors' released Gazebo worlds: the same
// plant types and counts, every plant within 1 cm of its model's pose, the same walls and the
// strawberry table. The worlds are read from ../shared/seed/authors-release/ and never copied into
// the repo.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "scenes/builtin_scenes.h"
#include "scenes/scene.h"

namespace horti::scenes {
namespace {

const std::filesystem::path kSeedDir =
    std::filesystem::path(HORTI_SHARED_DIR) / "seed" / "authors-release";

struct Pose {
  double x = 0, y = 0, z = 0, yaw = 0;
};

struct AuthorsWorld {
  std::map<std::string, Pose> poses;                 // model name -> pose from the world's <state>
  std::map<std::string, std::array<double, 3>> box;  // model name -> first box geometry size
};

Pose ParsePose(const char* text) {
  std::istringstream in(text ? text : "");
  double roll, pitch;
  Pose p;
  in >> p.x >> p.y >> p.z >> roll >> pitch >> p.yaw;
  return p;
}

AuthorsWorld LoadWorld(const std::filesystem::path& path) {
  tinyxml2::XMLDocument doc;
  EXPECT_EQ(doc.LoadFile(path.c_str()), tinyxml2::XML_SUCCESS) << path;
  AuthorsWorld w;
  const auto* world = doc.FirstChildElement("sdf")->FirstChildElement("world");
  // Gazebo applies the <state> poses when it loads a world, so they are where the plants stand.
  const auto* state = world->FirstChildElement("state");
  for (const auto* m = state->FirstChildElement("model"); m; m = m->NextSiblingElement("model")) {
    w.poses[m->Attribute("name")] = ParsePose(m->FirstChildElement("pose")->GetText());
  }
  for (const auto* m = world->FirstChildElement("model"); m; m = m->NextSiblingElement("model")) {
    const auto* link = m->FirstChildElement("link");
    for (const auto* v = link ? link->FirstChildElement("visual") : nullptr; v;
         v = v->NextSiblingElement("visual")) {
      const auto* box = v->FirstChildElement("geometry")->FirstChildElement("box");
      if (!box) continue;
      std::istringstream in(box->FirstChildElement("size")->GetText());
      std::array<double, 3> size{};
      in >> size[0] >> size[1] >> size[2];
      w.box[m->Attribute("name")] = size;
      break;
    }
  }
  return w;
}

// Crop and variety of an authors' model, from its name; empty crop for non-plants.
std::pair<std::string, std::string> CropOf(const std::string& model) {
  auto starts = [&](const char* prefix) { return model.rfind(prefix, 0) == 0; };
  if (starts("tomato_plant")) return {"tomato", ""};
  if (starts("eggplant")) return {"eggplant", "purple"};
  if (starts("capsicum_plant")) return {"bell_pepper", "green"};
  if (starts("bell_pepper1") || starts("bell_pepper4")) return {"bell_pepper", "red"};
  if (starts("bell_pepper2") || starts("bell_pepper3")) return {"bell_pepper", "orange"};
  if (starts("strawberry")) return {"strawberry", ""};
  if (starts("lettuce")) return {"lettuce", ""};
  return {"", ""};
}

void CompareWithAuthors(const std::string& env, const std::string& world_file) {
  const std::filesystem::path path = kSeedDir / world_file;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "authors' world not available: " << path;
  const AuthorsWorld theirs = LoadWorld(path);
  const Scene ours = BuildScene(LoadBuiltinScene(env));

  std::map<std::string, int> their_counts, our_counts;
  for (const PlantInfo& p : ours.metadata.plants) ++our_counts[p.crop];
  std::vector<bool> matched(ours.metadata.plants.size(), false);
  for (const auto& [name, pose] : theirs.poses) {
    const auto [crop, variety] = CropOf(name);
    if (crop.empty()) continue;
    ++their_counts[crop];
    int best = -1;
    double best_d = 1e9;
    for (const PlantInfo& p : ours.metadata.plants) {
      const double d = std::hypot(p.position_W.x() - pose.x, p.position_W.y() - pose.y);
      if (p.crop == crop && !matched[p.id] && d < best_d) {
        best = p.id;
        best_d = d;
      }
    }
    ASSERT_GE(best, 0) << env << ": no " << crop << " left for " << name;
    EXPECT_LT(best_d, 0.01) << env << ": " << name << " at (" << pose.x << ", " << pose.y
                            << ") nearest " << ours.metadata.plants[best].name << " " << best_d
                            << " m away";
    matched[best] = true;
    if (!variety.empty()) {
      EXPECT_EQ(ours.metadata.plants[best].variety, variety) << name;
    }
    if (crop == "strawberry") {
      // Their strawberry models stand in the table's top; ours stand on its surface.
      const auto& table = theirs.box.at("table_strawberries");
      EXPECT_NEAR(ours.metadata.plants[best].position_W.z(), 0.3 + table[2] / 2, 1e-6) << name;
    }
  }
  EXPECT_EQ(our_counts, their_counts) << env;

  // Walls: same centre (1 cm), length, thickness, height and orientation.
  int walls = 0;
  for (const auto& [name, pose] : theirs.poses) {
    if (name.rfind("grey_wall", 0) != 0) continue;
    ++walls;
    const auto& size = theirs.box.at(name);
    bool found = false;
    for (const WallSpec& w : ours.spec.walls) {
      const double yaw_diff = std::remainder(w.yaw_deg * M_PI / 180 - pose.yaw, M_PI);
      if (std::hypot(w.x_m - pose.x, w.y_m - pose.y) < 0.01 && std::abs(yaw_diff) < 0.01) {
        found = true;
        EXPECT_NEAR(w.length_m, size[0], 1e-9) << name;
        EXPECT_NEAR(w.thickness_m, size[1], 1e-9) << name;
        EXPECT_NEAR(w.height_m, size[2], 1e-9) << name;
      }
    }
    EXPECT_TRUE(found) << env << ": no wall matches " << name;
  }
  EXPECT_EQ(walls, static_cast<int>(ours.spec.walls.size())) << env;

  if (theirs.poses.count("table_strawberries")) {
    const Pose& p = theirs.poses.at("table_strawberries");
    const auto& size = theirs.box.at("table_strawberries");
    bool found = false;
    for (const TableSpec& t : ours.spec.tables) {
      if (std::hypot(t.x_m - p.x, t.y_m - p.y) < 0.01) {
        found = true;
        EXPECT_NEAR(t.length_m, size[0], 1e-9);
        EXPECT_NEAR(t.width_m, size[1], 1e-9);
        EXPECT_NEAR(t.top_thickness_m, size[2], 1e-9);
        EXPECT_NEAR(t.top_height_m, 0.3 + size[2] / 2, 1e-9);  // their top box is centred at 0.3 m
      }
    }
    EXPECT_TRUE(found) << "no table at the strawberry table's pose";
  }
}

TEST(AuthorsWorldsTest, ComplexPolycultureMatchesGreenhouse10) {
  CompareWithAuthors("complex_poly", "greenhouse10.world");
}
TEST(AuthorsWorldsTest, MonocultureMatchesGreenhouse11) {
  CompareWithAuthors("mono", "greenhouse11.world");
}
TEST(AuthorsWorldsTest, SimplePolycultureMatchesGreenhouse12) {
  CompareWithAuthors("simple_poly", "greenhouse12.world");
}

}  // namespace
}  // namespace horti::scenes
