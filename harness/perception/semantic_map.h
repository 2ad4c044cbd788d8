#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "harness/perception/occupancy_grid.h"
#include "scenes/scene.h"

namespace horti::perception {

// One object of the semantic map: a plant as the mapping pipeline knows it (position and radius in
// the world frame, metres). `label` is a plant label such as "tomato plant" (see LabelOfCrop).
struct MapObject {
  int id = 0;
  std::string label;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  double radius_m = 0;
  double confidence = 1.0;  // 0..1
  int observations = 0;     // detections fused into it (0 for ground truth)
};

// The 2D semantic occupancy map the agent and the planner use. `grid` is the occupancy projected
// over the robot's height band; `inflated` is `grid` dilated by `inflation_radius_m` for planning.
struct SemanticMap {
  std::string scene;       // scene name
  std::string scene_hash;  // SceneHash() of the scene it was built from
  std::string mode;        // "gt" or "noisy"
  uint64_t seed = 0;
  std::string detector;  // canonical text of the detector settings (noisy maps), else empty
  double inflation_radius_m = 0;
  OccupancyGrid grid;
  OccupancyGrid inflated;
  std::vector<MapObject> objects;
};

// The label the map and the agent use for a crop: "tomato plant", "bell pepper plant",
// "eggplant plant", "strawberry plant", "lettuce plant".
std::string LabelOfCrop(const std::string& crop);
// The inverse; empty for an unknown label.
std::string CropOfLabel(const std::string& label);

// A short stable hash of a scene's generated MJCF (16 hex digits): maps record it so a map is never
// used with a different scene.
std::string SceneHash(const scenes::Scene& scene);

// Serialises a map (a documented JSON format, see harness/perception/README.md). Deterministic.
std::string SemanticMapToJson(const SemanticMap& map);
// Parses a map; throws InputError naming `source`, the key and the value on malformed input.
SemanticMap SemanticMapFromJson(const std::string& text, const std::string& source);
// Reads a map file and checks that it was built from `scene` (same name and hash); InputError if
// not.
SemanticMap LoadSemanticMap(const std::filesystem::path& path, const scenes::Scene& scene);

}  // namespace horti::perception
