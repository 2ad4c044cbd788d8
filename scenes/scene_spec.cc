#include "scenes/scene_spec.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"
#include "core/yaml_reader.h"

namespace horti::scenes {
namespace {

// A two-element [x, y] list in metres.
std::pair<double, double> Point(const YamlNode& map, const char* key) {
  const YamlNode point = map.At(key);
  const std::vector<YamlNode> xy = point.IsSequence() ? point.Items() : std::vector<YamlNode>{};
  if (xy.size() != 2) point.Fail("must be a list [x, y] in metres, got " + point.Quoted());
  return {xy[0].As<double>(), xy[1].As<double>()};
}

WallSpec ReadWall(const YamlNode& node) {
  node.ForbidUnknownKeys({"name", "center", "yaw_deg", "length_m", "thickness_m", "height_m"});
  WallSpec w;
  w.name = node.Get<std::string>("name");
  std::tie(w.x_m, w.y_m) = Point(node, "center");
  w.yaw_deg = node.Get<double>("yaw_deg", 0.0);
  w.length_m = node.Get<double>("length_m");
  w.thickness_m = node.Get<double>("thickness_m", 0.2);
  w.height_m = node.Get<double>("height_m", 2.8);
  return w;
}

TableSpec ReadTable(const YamlNode& node) {
  node.ForbidUnknownKeys(
      {"name", "center", "yaw_deg", "length_m", "width_m", "top_height_m", "top_thickness_m"});
  TableSpec t;
  t.name = node.Get<std::string>("name");
  std::tie(t.x_m, t.y_m) = Point(node, "center");
  t.yaw_deg = node.Get<double>("yaw_deg", 0.0);
  t.length_m = node.Get<double>("length_m");
  t.width_m = node.Get<double>("width_m");
  t.top_height_m = node.Get<double>("top_height_m");
  t.top_thickness_m = node.Get<double>("top_thickness_m", 0.1);
  return t;
}

RowSpec ReadRow(const YamlNode& node) {
  node.ForbidUnknownKeys({"name", "crop", "variety", "start", "direction_deg", "spacing_m", "count",
                          "table", "yaws_deg", "varieties"});
  RowSpec row;
  row.name = node.Get<std::string>("name");
  row.crop = node.Get<std::string>("crop");
  row.variety = node.Get<std::string>("variety", "");
  std::tie(row.start_x_m, row.start_y_m) = Point(node, "start");
  row.direction_deg = node.Get<double>("direction_deg", 0.0);
  row.spacing_m = node.Get<double>("spacing_m");
  row.count = node.Get<int>("count");
  row.table = node.Get<std::string>("table", "");
  if (const auto yaws = node.Find("yaws_deg")) {
    for (const YamlNode& yaw : yaws->Items()) row.yaws_deg.push_back(yaw.As<double>());
  }
  if (const auto vars = node.Find("varieties")) {
    for (const YamlNode& v : vars->Items()) row.varieties.push_back(v.As<std::string>());
  }
  return row;
}

PlantSpec ReadPlant(const YamlNode& node) {
  node.ForbidUnknownKeys({"crop", "variety", "position", "yaw_deg", "seed", "table", "row"});
  PlantSpec p;
  p.crop = node.Get<std::string>("crop");
  p.variety = node.Get<std::string>("variety", "");
  std::tie(p.x_m, p.y_m) = Point(node, "position");
  p.yaw_deg = node.Get<double>("yaw_deg", 0.0);
  p.seed = node.Optional<uint64_t>("seed");
  p.table = node.Get<std::string>("table", "");
  p.row = node.Get<std::string>("row", "");
  return p;
}

// Each item of `list` (absent: none) read with `read_one`.
template <typename Spec>
std::vector<Spec> ReadList(const std::optional<YamlNode>& list, Spec (*read_one)(const YamlNode&)) {
  std::vector<Spec> out;
  if (!list) return out;
  for (const YamlNode& item : list->Items()) out.push_back(read_one(item));
  return out;
}

std::string Indexed(const std::string& list, size_t i) {
  return list + "[" + std::to_string(i) + "]";
}

// Reports a bad field: throws InputError naming the field path (and, when the spec came from a
// document, the field's line there).
using FailFn = std::function<void(const std::string& field, const std::string& problem)>;

// Validate(), reporting through `fail`.
void ValidateSpec(const SceneSpec& spec, const FailFn& fail);

// Radius around a plant's stem that no other plant's stem may enter (metres).
double CoreRadius(const std::string& crop) {
  if (crop == "strawberry") return 0.08;
  return 0.12;
}

void CheckPositive(const FailFn& fail, const std::string& field, double value) {
  if (!(value > 0)) fail(field, "must be > 0, got " + FormatNumber(value));
}

bool OnTableTop(const TableSpec& t, double x, double y) {
  const double yaw = t.yaw_deg * M_PI / 180.0;
  const double dx = x - t.x_m, dy = y - t.y_m;
  const double lx = std::cos(yaw) * dx + std::sin(yaw) * dy;
  const double ly = -std::sin(yaw) * dx + std::cos(yaw) * dy;
  return std::abs(lx) <= t.length_m / 2 + 1e-9 && std::abs(ly) <= t.width_m / 2 + 1e-9;
}

}  // namespace

std::vector<std::string> VarietiesOf(const std::string& crop) {
  if (crop == "tomato") return {"mixed", "ripe", "unripe"};
  if (crop == "bell_pepper") return {"red", "orange", "yellow", "green"};
  if (crop == "eggplant") return {"purple"};
  if (crop == "strawberry") return {"mixed"};
  if (crop == "lettuce") return {"green"};
  return {};
}

SceneSpec ParseSceneSpec(const std::string& yaml_text, const std::string& source) {
  const YamlNode root = ParseYaml(yaml_text, source);
  if (root.IsNull()) throw InputError(source, "", "empty scene file");
  root.ForbidUnknownKeys(
      {"name", "description", "seed", "robot_start", "walls", "tables", "rows", "plants"});
  SceneSpec spec;
  spec.source = source;
  spec.name = root.Get<std::string>("name");
  spec.description = root.Get<std::string>("description", "");
  spec.seed = root.Get<uint64_t>("seed", 0);
  if (const auto start = root.Find("robot_start")) {
    start->ForbidUnknownKeys({"position", "yaw_deg"});
    std::tie(spec.robot_start.x_m, spec.robot_start.y_m) = Point(*start, "position");
    spec.robot_start.yaw_deg = start->Get<double>("yaw_deg", 0.0);
  }
  spec.walls = ReadList(root.At("walls"), ReadWall);
  spec.tables = ReadList(root.Find("tables"), ReadTable);
  spec.rows = ReadList(root.Find("rows"), ReadRow);
  spec.plants = ReadList(root.Find("plants"), ReadPlant);
  ValidateSpec(spec, [&](const std::string& field, const std::string& problem) {
    root.FailAt(field, problem);
  });
  return spec;
}

SceneSpec LoadSceneSpec(const std::filesystem::path& path) {
  return ParseSceneSpec(ReadFileOrThrow(path, "scene file"), path.string());
}

std::vector<PlantSpec> ExpandPlants(const SceneSpec& spec) {
  std::vector<PlantSpec> out;
  for (const RowSpec& row : spec.rows) {
    const double dir = row.direction_deg * M_PI / 180.0;
    for (int i = 0; i < row.count; ++i) {
      PlantSpec p;
      p.crop = row.crop;
      p.variety = row.varieties.empty() ? row.variety : row.varieties[i];
      p.x_m = row.start_x_m + i * row.spacing_m * std::cos(dir);
      p.y_m = row.start_y_m + i * row.spacing_m * std::sin(dir);
      p.yaw_deg = row.yaws_deg.empty() ? 0.0 : row.yaws_deg[i];
      p.table = row.table;
      p.row = row.name;
      out.push_back(p);
    }
  }
  for (const PlantSpec& p : spec.plants) out.push_back(p);
  return out;
}

namespace {

void ValidateSpec(const SceneSpec& spec, const FailFn& fail) {
  if (spec.name.empty()) fail("name", "must not be empty");
  if (spec.walls.empty()) fail("walls", "a scene needs at least one wall");
  std::set<std::string> names;
  auto unique_name = [&](const std::string& field, const std::string& name) {
    if (name.empty()) fail(field, "must not be empty");
    if (!names.insert(name).second) fail(field, "duplicate name '" + name + "'");
  };
  for (size_t i = 0; i < spec.walls.size(); ++i) {
    const WallSpec& w = spec.walls[i];
    const std::string f = Indexed("walls", i);
    unique_name(f + ".name", w.name);
    CheckPositive(fail, f + ".length_m", w.length_m);
    CheckPositive(fail, f + ".thickness_m", w.thickness_m);
    CheckPositive(fail, f + ".height_m", w.height_m);
  }
  for (size_t i = 0; i < spec.tables.size(); ++i) {
    const TableSpec& t = spec.tables[i];
    const std::string f = Indexed("tables", i);
    unique_name(f + ".name", t.name);
    CheckPositive(fail, f + ".length_m", t.length_m);
    CheckPositive(fail, f + ".width_m", t.width_m);
    CheckPositive(fail, f + ".top_height_m", t.top_height_m);
    CheckPositive(fail, f + ".top_thickness_m", t.top_thickness_m);
    if (t.top_thickness_m >= t.top_height_m) {
      fail(f + ".top_thickness_m",
           "must be smaller than top_height_m, got " + FormatNumber(t.top_thickness_m));
    }
  }
  auto find_table = [&](const std::string& name) -> const TableSpec* {
    for (const TableSpec& t : spec.tables)
      if (t.name == name) return &t;
    return nullptr;
  };
  auto check_crop = [&](const std::string& field, const std::string& crop,
                        const std::string& variety, const std::string& variety_field) {
    if (VarietiesOf(crop).empty()) {
      fail(field, "unknown crop '" + crop +
                      "' (known: tomato, bell_pepper, eggplant, strawberry, lettuce)");
    }
    if (variety.empty()) return;
    const auto vars = VarietiesOf(crop);
    if (std::find(vars.begin(), vars.end(), variety) == vars.end()) {
      std::string known;
      for (const auto& v : vars) known += (known.empty() ? "" : ", ") + v;
      fail(variety_field,
           "unknown variety '" + variety + "' for " + crop + " (known: " + known + ")");
    }
  };
  auto check_table = [&](const std::string& field, const std::string& table) {
    if (!table.empty() && !find_table(table)) {
      fail(field, "no table named '" + table + "'");
    }
  };
  for (size_t i = 0; i < spec.rows.size(); ++i) {
    const RowSpec& row = spec.rows[i];
    const std::string f = Indexed("rows", i);
    unique_name(f + ".name", row.name);
    check_crop(f + ".crop", row.crop, row.variety, f + ".variety");
    CheckPositive(fail, f + ".spacing_m", row.spacing_m);
    if (row.count < 1) fail(f + ".count", "must be >= 1, got " + std::to_string(row.count));
    if (!row.yaws_deg.empty() && static_cast<int>(row.yaws_deg.size()) != row.count) {
      fail(f + ".yaws_deg", "must have count (" + std::to_string(row.count) + ") entries, got " +
                                std::to_string(row.yaws_deg.size()));
    }
    if (!row.varieties.empty() && static_cast<int>(row.varieties.size()) != row.count) {
      fail(f + ".varieties", "must have count (" + std::to_string(row.count) + ") entries, got " +
                                 std::to_string(row.varieties.size()));
    }
    for (size_t k = 0; k < row.varieties.size(); ++k) {
      check_crop(f + ".crop", row.crop, row.varieties[k], f + "." + Indexed("varieties", k));
    }
    check_table(f + ".table", row.table);
  }
  for (size_t i = 0; i < spec.plants.size(); ++i) {
    const PlantSpec& p = spec.plants[i];
    const std::string f = Indexed("plants", i);
    check_crop(f + ".crop", p.crop, p.variety, f + ".variety");
    check_table(f + ".table", p.table);
  }

  // Field names for expanded plants, so an overlap names where each plant came from.
  std::vector<std::string> origin;
  for (size_t i = 0; i < spec.rows.size(); ++i)
    for (int k = 0; k < spec.rows[i].count; ++k)
      origin.push_back(Indexed("rows", i) + " plant " + std::to_string(k));
  for (size_t i = 0; i < spec.plants.size(); ++i)
    origin.push_back(Indexed("plants", i) + ".position");
  const std::vector<PlantSpec> plants = ExpandPlants(spec);
  for (size_t i = 0; i < plants.size(); ++i) {
    const PlantSpec& p = plants[i];
    if (!p.table.empty()) {
      const TableSpec* t = find_table(p.table);
      if (!OnTableTop(*t, p.x_m, p.y_m)) {
        fail(origin[i], "(" + FormatNumber(p.x_m) + ", " + FormatNumber(p.y_m) +
                            ") is not on table '" + p.table + "'");
      }
    }
    for (size_t j = 0; j < i; ++j) {
      const PlantSpec& q = plants[j];
      const double d = std::hypot(p.x_m - q.x_m, p.y_m - q.y_m);
      if (d < CoreRadius(p.crop) + CoreRadius(q.crop)) {
        fail(origin[i], "overlaps " + origin[j] + " (stems " + FormatNumber(d, 3) +
                            " m apart at (" + FormatNumber(p.x_m) + ", " + FormatNumber(p.y_m) +
                            "))");
      }
    }
  }
}

}  // namespace

void Validate(const SceneSpec& spec) {
  ValidateSpec(spec, [&](const std::string& field, const std::string& problem) {
    throw InputError(spec.source, field, problem);
  });
}

}  // namespace horti::scenes
