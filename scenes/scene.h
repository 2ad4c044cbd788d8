#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenes/geometry.h"
#include "scenes/robot_model.h"
#include "scenes/scene_spec.h"

namespace horti::scenes {

// Semantic metadata of one MuJoCo geom, keyed by its unique MJCF name.
struct GeomInfo {
  std::string name;
  // Unique over the scene; several geoms may share one: a fruit and its calyx, the segments of one
  // stem (a main stem, a branch).
  int object_id = -1;
  int plant_id = -1;  // -1 for structures, floor and robot
  std::string plant_type;
  Part part = Part::kStem;
  std::string color;
  std::string ripeness;
  int cluster_id = -1;  // unique over the scene: a truss, a lettuce head; -1 for none
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  // geom centre in the world frame (m)
};

struct PlantInfo {
  int id = 0;
  std::string name;  // "tomato_07"
  std::string crop;
  std::string variety;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  // stem base (m); z > 0 on a table
  double yaw_deg = 0;
  int row_id = 0;
  std::string row;
  std::string table;
  uint64_t seed = 0;
  double footprint_radius_m = 0;
  double height_m = 0;  // of the plant's top above the floor
  int geom_count = 0;
  int fruit_count = 0;
};

struct RowInfo {
  int id = 0;
  std::string name;
  std::string crop;  // "mixed" if several
  std::vector<int> plant_ids;
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();
};

// Axis-aligned box in the world frame (m).
struct Bounds {
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
};

struct SceneMetadata {
  std::string scene;
  uint64_t seed = 0;
  Bounds bounds;    // outer faces of the walls
  Bounds interior;  // free floor inside the walls
  std::vector<PlantInfo> plants;
  std::vector<RowInfo> rows;
  std::vector<GeomInfo> geoms;  // every geom of the MJCF, in MJCF order
  int object_count = 0;
};

// A greenhouse ready to load: the MJCF text (self-contained, no external files) and its metadata.
struct Scene {
  SceneSpec spec;
  RobotSpec robot;
  std::string mjcf;
  SceneMetadata metadata;
};

// Visual settings written into the MJCF. kFast: coarse sphere/capsule tessellation, no
// multisampling, no shadow map; what every benchmark and tool uses. kMujocoDefault: MuJoCo's own
// defaults (fine tessellation, 4x multisampling, 4096 shadow map, shadow-casting sun), kept to show
// and measure the difference.
enum class VisualProfile { kFast, kMujocoDefault };

struct BuildOptions {
  RobotSpec robot;
  VisualProfile visual = VisualProfile::kFast;
};

// Generates plants, structures and the robot. Deterministic: the same spec gives byte-identical
// MJCF and metadata. `spec` must have passed Validate().
Scene BuildScene(const SceneSpec& spec, const BuildOptions& options = {});

// The robot alone as a standalone MJCF document, compiled with the same settings and defaults as
// BuildScene's scenes, so its kinematics match the robot's in any scene to the last bit.
std::string RobotOnlyMjcf(const RobotSpec& robot);

// The metadata as pretty-printed JSON (stable key order and number formatting).
std::string MetadataJson(const SceneMetadata& metadata);

// Why the robot base cannot stand at (x, y, yaw): outside the greenhouse, or overlapping a wall, a
// table or a plant's stem zone. nullopt when the pose is free. Uses the chassis rectangle.
std::optional<std::string> PoseConflict(const Scene& scene, double x_m, double y_m, double yaw_deg);

}  // namespace horti::scenes
