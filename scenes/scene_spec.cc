#include "scenes/scene_spec.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"

namespace horti::scenes {
namespace {

// Strict access to one YAML mapping: every key read is remembered, and Finish() rejects the rest.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string source, std::string path)
      : node_(node), source_(std::move(source)), path_(std::move(path)) {
    if (!node_.IsMap()) Fail(path_, "must be a mapping");
  }

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(source_, field, problem);
  }

  std::string Field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  bool Has(const std::string& key) {
    seen_.insert(key);
    return static_cast<bool>(node_[key]);
  }

  YAML::Node Get(const std::string& key, bool required) {
    seen_.insert(key);
    YAML::Node child = node_[key];
    if (!child && required) Fail(Field(key), "missing required key");
    return child;
  }

  double Number(const std::string& key, std::optional<double> fallback = std::nullopt) {
    YAML::Node child = Get(key, !fallback.has_value());
    if (!child) return *fallback;
    if (!child.IsScalar()) Fail(Field(key), "must be a number");
    try {
      const double value = child.as<double>();
      if (!std::isfinite(value)) Fail(Field(key), "must be finite, got " + child.Scalar());
      return value;
    } catch (const YAML::BadConversion&) {
      Fail(Field(key), "must be a number, got '" + child.Scalar() + "'");
    }
  }

  int Integer(const std::string& key) {
    YAML::Node child = Get(key, true);
    try {
      return child.as<int>();
    } catch (const YAML::BadConversion&) {
      Fail(Field(key),
           "must be an integer, got '" + (child.IsScalar() ? child.Scalar() : "?") + "'");
    }
  }

  uint64_t Seed(const std::string& key, uint64_t fallback) {
    YAML::Node child = Get(key, false);
    if (!child) return fallback;
    try {
      return child.as<uint64_t>();
    } catch (const YAML::BadConversion&) {
      Fail(Field(key), "must be a non-negative integer, got '" +
                           (child.IsScalar() ? child.Scalar() : "?") + "'");
    }
  }

  std::string String(const std::string& key, std::optional<std::string> fallback = std::nullopt) {
    YAML::Node child = Get(key, !fallback.has_value());
    if (!child) return *fallback;
    if (!child.IsScalar()) Fail(Field(key), "must be a string");
    return child.Scalar();
  }

  // A two-element [x, y] list.
  std::pair<double, double> Point(const std::string& key) {
    YAML::Node child = Get(key, true);
    if (!child.IsSequence() || child.size() != 2)
      Fail(Field(key), "must be a list [x, y] in metres");
    try {
      return {child[0].as<double>(), child[1].as<double>()};
    } catch (const YAML::BadConversion&) {
      Fail(Field(key), "must be a list of two numbers");
    }
  }

  YAML::Node List(const std::string& key) {
    YAML::Node child = Get(key, false);
    if (child && !child.IsSequence()) Fail(Field(key), "must be a list");
    return child;
  }

  void Finish() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!seen_.count(key)) Fail(Field(key), "unknown key");
    }
  }

 private:
  YAML::Node node_;
  std::string source_;
  std::string path_;
  std::set<std::string> seen_;
};

std::string Indexed(const std::string& list, size_t i) {
  return list + "[" + std::to_string(i) + "]";
}

WallSpec ReadWall(const YAML::Node& node, const std::string& source, const std::string& path) {
  MapReader r(node, source, path);
  WallSpec w;
  w.name = r.String("name");
  std::tie(w.x_m, w.y_m) = r.Point("center");
  w.yaw_deg = r.Number("yaw_deg", 0.0);
  w.length_m = r.Number("length_m");
  w.thickness_m = r.Number("thickness_m", 0.2);
  w.height_m = r.Number("height_m", 2.8);
  r.Finish();
  return w;
}

TableSpec ReadTable(const YAML::Node& node, const std::string& source, const std::string& path) {
  MapReader r(node, source, path);
  TableSpec t;
  t.name = r.String("name");
  std::tie(t.x_m, t.y_m) = r.Point("center");
  t.yaw_deg = r.Number("yaw_deg", 0.0);
  t.length_m = r.Number("length_m");
  t.width_m = r.Number("width_m");
  t.top_height_m = r.Number("top_height_m");
  t.top_thickness_m = r.Number("top_thickness_m", 0.1);
  r.Finish();
  return t;
}

RowSpec ReadRow(const YAML::Node& node, const std::string& source, const std::string& path) {
  MapReader r(node, source, path);
  RowSpec row;
  row.name = r.String("name");
  row.crop = r.String("crop");
  row.variety = r.String("variety", "");
  std::tie(row.start_x_m, row.start_y_m) = r.Point("start");
  row.direction_deg = r.Number("direction_deg", 0.0);
  row.spacing_m = r.Number("spacing_m");
  row.count = r.Integer("count");
  row.table = r.String("table", "");
  if (YAML::Node yaws = r.List("yaws_deg")) {
    for (size_t i = 0; i < yaws.size(); ++i) {
      try {
        row.yaws_deg.push_back(yaws[i].as<double>());
      } catch (const YAML::BadConversion&) {
        r.Fail(r.Field(Indexed("yaws_deg", i)), "must be a number");
      }
    }
  }
  if (YAML::Node vars = r.List("varieties")) {
    for (size_t i = 0; i < vars.size(); ++i) {
      if (!vars[i].IsScalar()) r.Fail(r.Field(Indexed("varieties", i)), "must be a string");
      row.varieties.push_back(vars[i].Scalar());
    }
  }
  r.Finish();
  return row;
}

PlantSpec ReadPlant(const YAML::Node& node, const std::string& source, const std::string& path) {
  MapReader r(node, source, path);
  PlantSpec p;
  p.crop = r.String("crop");
  p.variety = r.String("variety", "");
  std::tie(p.x_m, p.y_m) = r.Point("position");
  p.yaw_deg = r.Number("yaw_deg", 0.0);
  if (r.Has("seed")) p.seed = r.Seed("seed", 0);
  p.table = r.String("table", "");
  p.row = r.String("row", "");
  r.Finish();
  return p;
}

// Radius around a plant's stem that no other plant's stem may enter (metres).
double CoreRadius(const std::string& crop) {
  if (crop == "strawberry") return 0.08;
  return 0.12;
}

void CheckPositive(const std::string& source, const std::string& field, double value) {
  if (!(value > 0)) throw InputError(source, field, "must be > 0, got " + FormatNumber(value));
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
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "",
                     "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(source, "", "empty scene file");
  SceneSpec spec;
  spec.source = source;
  MapReader r(root, source, "");
  spec.name = r.String("name");
  spec.description = r.String("description", "");
  spec.seed = r.Seed("seed", 0);
  if (r.Has("robot_start")) {
    MapReader start(r.Get("robot_start", true), source, "robot_start");
    std::tie(spec.robot_start.x_m, spec.robot_start.y_m) = start.Point("position");
    spec.robot_start.yaw_deg = start.Number("yaw_deg", 0.0);
    start.Finish();
  }
  auto read_list = [&](const std::string& key, auto&& read_one, auto& out, bool required) {
    YAML::Node list = r.List(key);
    if (!list) {
      if (required) r.Fail(key, "missing required key");
      return;
    }
    for (size_t i = 0; i < list.size(); ++i)
      out.push_back(read_one(list[i], source, Indexed(key, i)));
  };
  read_list("walls", ReadWall, spec.walls, true);
  read_list("tables", ReadTable, spec.tables, false);
  read_list("rows", ReadRow, spec.rows, false);
  read_list("plants", ReadPlant, spec.plants, false);
  r.Finish();
  Validate(spec);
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

void Validate(const SceneSpec& spec) {
  const std::string& src = spec.source;
  if (spec.name.empty()) throw InputError(src, "name", "must not be empty");
  if (spec.walls.empty()) throw InputError(src, "walls", "a scene needs at least one wall");
  std::set<std::string> names;
  auto unique_name = [&](const std::string& field, const std::string& name) {
    if (name.empty()) throw InputError(src, field, "must not be empty");
    if (!names.insert(name).second) throw InputError(src, field, "duplicate name '" + name + "'");
  };
  for (size_t i = 0; i < spec.walls.size(); ++i) {
    const WallSpec& w = spec.walls[i];
    const std::string f = Indexed("walls", i);
    unique_name(f + ".name", w.name);
    CheckPositive(src, f + ".length_m", w.length_m);
    CheckPositive(src, f + ".thickness_m", w.thickness_m);
    CheckPositive(src, f + ".height_m", w.height_m);
  }
  for (size_t i = 0; i < spec.tables.size(); ++i) {
    const TableSpec& t = spec.tables[i];
    const std::string f = Indexed("tables", i);
    unique_name(f + ".name", t.name);
    CheckPositive(src, f + ".length_m", t.length_m);
    CheckPositive(src, f + ".width_m", t.width_m);
    CheckPositive(src, f + ".top_height_m", t.top_height_m);
    CheckPositive(src, f + ".top_thickness_m", t.top_thickness_m);
    if (t.top_thickness_m >= t.top_height_m) {
      throw InputError(src, f + ".top_thickness_m",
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
      throw InputError(src, field,
                       "unknown crop '" + crop +
                           "' (known: tomato, bell_pepper, eggplant, strawberry, lettuce)");
    }
    if (variety.empty()) return;
    const auto vars = VarietiesOf(crop);
    if (std::find(vars.begin(), vars.end(), variety) == vars.end()) {
      std::string known;
      for (const auto& v : vars) known += (known.empty() ? "" : ", ") + v;
      throw InputError(src, variety_field,
                       "unknown variety '" + variety + "' for " + crop + " (known: " + known + ")");
    }
  };
  auto check_table = [&](const std::string& field, const std::string& table) {
    if (!table.empty() && !find_table(table)) {
      throw InputError(src, field, "no table named '" + table + "'");
    }
  };
  for (size_t i = 0; i < spec.rows.size(); ++i) {
    const RowSpec& row = spec.rows[i];
    const std::string f = Indexed("rows", i);
    unique_name(f + ".name", row.name);
    check_crop(f + ".crop", row.crop, row.variety, f + ".variety");
    CheckPositive(src, f + ".spacing_m", row.spacing_m);
    if (row.count < 1)
      throw InputError(src, f + ".count", "must be >= 1, got " + std::to_string(row.count));
    if (!row.yaws_deg.empty() && static_cast<int>(row.yaws_deg.size()) != row.count) {
      throw InputError(src, f + ".yaws_deg",
                       "must have count (" + std::to_string(row.count) + ") entries, got " +
                           std::to_string(row.yaws_deg.size()));
    }
    if (!row.varieties.empty() && static_cast<int>(row.varieties.size()) != row.count) {
      throw InputError(src, f + ".varieties",
                       "must have count (" + std::to_string(row.count) + ") entries, got " +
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
        throw InputError(src, origin[i],
                         "(" + FormatNumber(p.x_m) + ", " + FormatNumber(p.y_m) +
                             ") is not on table '" + p.table + "'");
      }
    }
    for (size_t j = 0; j < i; ++j) {
      const PlantSpec& q = plants[j];
      const double d = std::hypot(p.x_m - q.x_m, p.y_m - q.y_m);
      if (d < CoreRadius(p.crop) + CoreRadius(q.crop)) {
        throw InputError(src, origin[i],
                         "overlaps " + origin[j] + " (stems " + FormatNumber(d, 3) +
                             " m apart at (" + FormatNumber(p.x_m) + ", " + FormatNumber(p.y_m) +
                             "))");
      }
    }
  }
}

}  // namespace horti::scenes
