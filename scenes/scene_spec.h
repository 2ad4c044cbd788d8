#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace horti::scenes {

// The plant species horti-bench can generate. Names are the ones scene files use.
inline constexpr const char* kCrops[] = {"tomato", "bell_pepper", "eggplant", "strawberry",
                                         "lettuce"};

// A straight wall, centred at (x_m, y_m), running along its local x axis rotated by yaw_deg.
struct WallSpec {
  std::string name;
  double x_m = 0, y_m = 0, yaw_deg = 0;
  double length_m = 0, thickness_m = 0.2, height_m = 2.8;
};

// A raised table or planter: a top (trough) of length_m x width_m whose upper surface is at
// top_height_m, standing on four legs. Plants placed "on" it stand on that surface.
struct TableSpec {
  std::string name;
  double x_m = 0, y_m = 0, yaw_deg = 0;
  double length_m = 0, width_m = 0, top_height_m = 0, top_thickness_m = 0.1;
};

// One plant placement. `variety` refines the crop (bell_pepper: red|orange|yellow|green; tomato:
// mixed|ripe|unripe; strawberry: mixed; eggplant: purple; lettuce: green); empty means the crop's
// default. `seed` defaults to a value derived from the scene seed and the plant's index.
struct PlantSpec {
  std::string crop;
  std::string variety;
  double x_m = 0, y_m = 0, yaw_deg = 0;
  std::optional<uint64_t> seed;
  std::string table;  // name of a TableSpec the plant stands on, or empty for the floor
  std::string row;    // row name (filled for row-generated plants; optional for explicit ones)
};

// A row of `count` plants from (start_x_m, start_y_m) every spacing_m along direction_deg
// (0 = +x, east). Per-plant lists, when given, must have exactly `count` entries.
struct RowSpec {
  std::string name;
  std::string crop;
  std::string variety;
  double start_x_m = 0, start_y_m = 0, direction_deg = 0, spacing_m = 0;
  int count = 0;
  std::vector<double> yaws_deg;
  std::vector<std::string> varieties;
  std::string table;
};

// Where the robot starts by default (scene render, demos): base position and heading.
struct StartPose {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

struct SceneSpec {
  std::string name;
  std::string description;
  uint64_t seed = 0;
  StartPose robot_start;
  std::vector<WallSpec> walls;
  std::vector<TableSpec> tables;
  std::vector<RowSpec> rows;
  std::vector<PlantSpec> plants;
  // Where the spec came from, used in error messages ("scenes/mono.yaml" or "<builtin mono>").
  std::string source;
};

// Parses a scene YAML document. Throws InputError naming `source`, the field path, the value and
// its line for a malformed document, a missing or unknown key, or a value of the wrong type. Also
// runs Validate()'s checks, whose errors then name the field's line too.
SceneSpec ParseSceneSpec(const std::string& yaml_text, const std::string& source);

// Reads and parses a scene file; an unreadable file is an InputError naming the path.
SceneSpec LoadSceneSpec(const std::filesystem::path& path);

// Checks ranges and consistency (positive sizes and spacing, known crops and varieties, unique
// names, tables that exist, plants that do not overlap). Throws InputError naming the first bad
// field.
void Validate(const SceneSpec& spec);

// All placements, rows expanded in order (rows first, then explicit plants), with `row` filled.
std::vector<PlantSpec> ExpandPlants(const SceneSpec& spec);

// Varieties accepted for a crop, the first being the default. Empty when the crop is unknown.
std::vector<std::string> VarietiesOf(const std::string& crop);

}  // namespace horti::scenes
