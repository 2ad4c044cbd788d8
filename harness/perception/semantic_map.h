#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "harness/perception/occupancy_grid.h"
#include "harness/perception/occupancy_octree.h"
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

// The semantic occupancy map the agent, the planner and the arm use. `grid` is the occupancy
// projected over the robot's height band; `inflated` is `grid` dilated by `inflation_radius_m` for
// planning; `octree` is the 3D occupancy at the grid's resolution that the arm's collision checks
// use (noisy maps: the OctoMap fused while mapping; ground-truth maps: the scene's voxelised
// geometry).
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
  OccupancyOctree octree;
};

// The label the map and the agent use for a crop: "tomato plant", "bell pepper plant",
// "eggplant plant", "strawberry plant", "lettuce plant".
std::string LabelOfCrop(const std::string& crop);
// The inverse; empty for an unknown label.
std::string CropOfLabel(const std::string& label);

// A short stable hash of a scene's generated MJCF (16 hex digits): maps record it so a map is never
// used with a different scene.
std::string SceneHash(const scenes::Scene& scene);

// A map is stored as two files side by side: the JSON (a documented format, see the README) and
// the octree as OctoMap's binary stream (`.bt`), which the JSON names with its size and hash.

// Serialises a map to JSON, naming `octree_file` (a file name beside the JSON) as its octree.
// Deterministic.
std::string SemanticMapToJson(const SemanticMap& map, const std::string& octree_file);
// Parses a map's JSON and reads the octree file it names from `octree_dir`. Throws InputError
// naming `source`, the key and the value on malformed input, and the octree file when it is
// missing, malformed or not the one the JSON recorded (size, hash or resolution differ).
SemanticMap SemanticMapFromJson(const std::string& text, const std::string& source,
                                const std::filesystem::path& octree_dir);
// The octree file that goes with the map file `json_path`: the same name with `.bt`.
std::filesystem::path OctreePathFor(const std::filesystem::path& json_path);
// Writes the map to `json_path` and its octree to OctreePathFor(json_path), each atomically (the
// octree first, so that a JSON never names a file that was not written). InputError naming the
// path when a file cannot be written.
void SaveSemanticMap(const std::filesystem::path& json_path, const SemanticMap& map);
// Reads a map file and its octree, and checks that it was built from `scene` (same name and
// hash); InputError if not.
SemanticMap LoadSemanticMap(const std::filesystem::path& path, const scenes::Scene& scene);

}  // namespace horti::perception
