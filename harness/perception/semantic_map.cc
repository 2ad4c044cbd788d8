#include "harness/perception/semantic_map.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "core/text_format.h"
#include "harness/sim/image_io.h"

namespace horti::perception {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr int kVersion = 2;  // 2: the octree file

const std::map<std::string, std::string>& CropLabels() {
  static const auto* labels =
      new std::map<std::string, std::string>{{"tomato", "tomato plant"},
                                             {"bell_pepper", "bell pepper plant"},
                                             {"eggplant", "eggplant plant"},
                                             {"strawberry", "strawberry plant"},
                                             {"lettuce", "lettuce plant"}};
  return *labels;
}

double Round(double v, int decimals) { return std::stod(FormatNumber(v, decimals)); }

char CellChar(Cell c) {
  switch (c) {
    case Cell::kFree:
      return '.';
    case Cell::kOccupied:
      return '#';
    case Cell::kUnknown:
      return '?';
  }
  HORTI_UNREACHABLE("bad cell");
}

// Strict reader of one JSON object: remembers the keys it read and rejects the rest.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string source, std::string path)
      : j_(j), source_(std::move(source)), path_(std::move(path)) {
    if (!j_.is_object()) Fail(path_, "must be an object");
  }
  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(source_, field, problem);
  }
  std::string Field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const json& Get(const std::string& key) {
    seen_.insert(key);
    auto it = j_.find(key);
    if (it == j_.end()) Fail(Field(key), "missing required key");
    return *it;
  }
  double Number(const std::string& key) {
    const json& v = Get(key);
    if (!v.is_number()) Fail(Field(key), "must be a number, got " + v.dump());
    return v.get<double>();
  }
  int64_t Integer(const std::string& key) {
    const json& v = Get(key);
    if (!v.is_number_integer()) Fail(Field(key), "must be an integer, got " + v.dump());
    return v.get<int64_t>();
  }
  std::string String(const std::string& key) {
    const json& v = Get(key);
    if (!v.is_string()) Fail(Field(key), "must be a string, got " + v.dump());
    return v.get<std::string>();
  }
  Eigen::VectorXd Numbers(const std::string& key, int n) {
    const json& v = Get(key);
    if (!v.is_array() || static_cast<int>(v.size()) != n)
      Fail(Field(key), "must be a list of " + std::to_string(n) + " numbers");
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) {
      if (!v[i].is_number())
        Fail(Field(key), "must be a list of " + std::to_string(n) + " numbers");
      out[i] = v[i].get<double>();
    }
    return out;
  }
  void Finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!seen_.count(it.key())) Fail(Field(it.key()), "unknown key");
    }
  }

 private:
  const json& j_;
  std::string source_, path_;
  std::set<std::string> seen_;
};

}  // namespace

std::string LabelOfCrop(const std::string& crop) {
  auto it = CropLabels().find(crop);
  HORTI_CHECK(it != CropLabels().end(), "no label for crop " + crop);
  return it->second;
}

std::string CropOfLabel(const std::string& label) {
  for (const auto& [crop, l] : CropLabels())
    if (l == label) return crop;
  return "";
}

std::string SceneHash(const scenes::Scene& scene) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx",
                static_cast<unsigned long long>(StableHash(scene.mjcf)));
  return buf;
}

std::string SemanticMapToJson(const SemanticMap& m, const std::string& octree_file) {
  ordered_json j;
  j["format"] = "horti-bench semantic map";
  j["version"] = kVersion;
  j["scene"] = m.scene;
  j["scene_hash"] = m.scene_hash;
  j["mode"] = m.mode;
  j["seed"] = m.seed;
  j["detector"] = m.detector;
  j["octree"] = {{"file", octree_file},
                 {"resolution_m", Round(m.octree.resolution_m(), 6)},
                 {"bytes", m.octree.binary().size()},
                 {"hash", m.octree.Hash()}};
  ordered_json grid;
  grid["resolution_m"] = Round(m.grid.resolution_m, 6);
  grid["origin"] = {Round(m.grid.origin_x_m, 6), Round(m.grid.origin_y_m, 6)};
  grid["width"] = m.grid.width;
  grid["height"] = m.grid.height;
  grid["inflation_radius_m"] = Round(m.inflation_radius_m, 6);
  ordered_json rows = ordered_json::array();
  for (int iy = 0; iy < m.grid.height; ++iy) {
    std::string row(m.grid.width, '?');
    for (int ix = 0; ix < m.grid.width; ++ix) row[ix] = CellChar(m.grid.At(ix, iy));
    rows.push_back(row);
  }
  grid["rows"] = rows;
  j["grid"] = grid;
  ordered_json objects = ordered_json::array();
  for (const MapObject& o : m.objects) {
    objects.push_back(
        {{"id", o.id},
         {"label", o.label},
         {"position",
          {Round(o.position_W.x(), 4), Round(o.position_W.y(), 4), Round(o.position_W.z(), 4)}},
         {"radius_m", Round(o.radius_m, 4)},
         {"confidence", Round(o.confidence, 4)},
         {"observations", o.observations}});
  }
  j["objects"] = objects;
  return j.dump(1) + "\n";
}

SemanticMap SemanticMapFromJson(const std::string& text, const std::string& source,
                                const std::filesystem::path& octree_dir) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(source, "", std::string("malformed JSON: ") + e.what());
  }
  ObjectReader r(root, source, "");
  if (r.String("format") != "horti-bench semantic map")
    r.Fail("format", "not a horti-bench semantic map");
  const int64_t version = r.Integer("version");
  if (version != kVersion) {
    r.Fail("version", "unsupported version " + std::to_string(version) + " (this build reads " +
                          std::to_string(kVersion) +
                          "; rebuild the map with `horti-bench map build`)");
  }
  SemanticMap m;
  m.scene = r.String("scene");
  m.scene_hash = r.String("scene_hash");
  m.mode = r.String("mode");
  if (m.mode != "gt" && m.mode != "noisy")
    r.Fail("mode", "must be \"gt\" or \"noisy\", got \"" + m.mode + "\"");
  const int64_t seed = r.Integer("seed");
  if (seed < 0) r.Fail("seed", "must be >= 0");
  m.seed = static_cast<uint64_t>(seed);
  m.detector = r.String("detector");

  ObjectReader g(r.Get("grid"), source, "grid");
  const double res = g.Number("resolution_m");
  if (!(res > 0)) g.Fail("grid.resolution_m", "must be > 0, got " + FormatNumber(res));
  const Eigen::VectorXd origin = g.Numbers("origin", 2);
  const int64_t width = g.Integer("width"), height = g.Integer("height");
  if (width < 1 || height < 1 || width * height > 100000000)
    g.Fail("grid.width", "grid size out of range");
  m.inflation_radius_m = g.Number("inflation_radius_m");
  if (m.inflation_radius_m < 0) g.Fail("grid.inflation_radius_m", "must be >= 0");
  m.grid = MakeGrid(origin[0], origin[1], static_cast<int>(width), static_cast<int>(height), res,
                    Cell::kUnknown);
  const json& rows = g.Get("rows");
  if (!rows.is_array() || static_cast<int64_t>(rows.size()) != height) {
    g.Fail("grid.rows", "must be a list of " + std::to_string(height) + " strings");
  }
  for (int iy = 0; iy < height; ++iy) {
    const std::string field = "grid.rows[" + std::to_string(iy) + "]";
    if (!rows[iy].is_string()) g.Fail(field, "must be a string");
    const std::string row = rows[iy].get<std::string>();
    if (static_cast<int64_t>(row.size()) != width) {
      g.Fail(field,
             "has " + std::to_string(row.size()) + " cells, expected " + std::to_string(width));
    }
    for (int ix = 0; ix < width; ++ix) {
      const char c = row[ix];
      if (c == '.')
        m.grid.Set(ix, iy, Cell::kFree);
      else if (c == '#')
        m.grid.Set(ix, iy, Cell::kOccupied);
      else if (c == '?')
        m.grid.Set(ix, iy, Cell::kUnknown);
      else
        g.Fail(field, std::string("unknown cell character '") + c + "' at column " +
                          std::to_string(ix) + " (use . # ?)");
    }
  }
  g.Finish();
  m.inflated = Inflate(m.grid, m.inflation_radius_m);

  const json& objects = r.Get("objects");
  if (!objects.is_array()) r.Fail("objects", "must be a list");
  std::set<int> ids;
  for (size_t i = 0; i < objects.size(); ++i) {
    const std::string path = "objects[" + std::to_string(i) + "]";
    ObjectReader o(objects[i], source, path);
    MapObject obj;
    obj.id = static_cast<int>(o.Integer("id"));
    if (!ids.insert(obj.id).second) o.Fail(path + ".id", "duplicate id " + std::to_string(obj.id));
    obj.label = o.String("label");
    if (CropOfLabel(obj.label).empty())
      o.Fail(path + ".label", "unknown label \"" + obj.label + "\"");
    const Eigen::VectorXd p = o.Numbers("position", 3);
    obj.position_W = {p[0], p[1], p[2]};
    obj.radius_m = o.Number("radius_m");
    if (!(obj.radius_m > 0))
      o.Fail(path + ".radius_m", "must be > 0, got " + FormatNumber(obj.radius_m));
    obj.confidence = o.Number("confidence");
    if (obj.confidence < 0 || obj.confidence > 1)
      o.Fail(path + ".confidence", "must be in [0, 1], got " + FormatNumber(obj.confidence));
    obj.observations = static_cast<int>(o.Integer("observations"));
    o.Finish();
    m.objects.push_back(obj);
  }
  ObjectReader t(r.Get("octree"), source, "octree");
  const std::string file = t.String("file");
  const double octree_res = t.Number("resolution_m");
  const int64_t bytes = t.Integer("bytes");
  const std::string hash = t.String("hash");
  t.Finish();
  r.Finish();
  // Read last, so that a malformed JSON is reported as such before any file is opened.
  if (file.empty() || file.find('/') != std::string::npos || file == "." || file == "..")
    t.Fail("octree.file", "must be a file name beside the map file, got \"" + file + "\"");
  const std::filesystem::path octree_path = octree_dir / file;
  std::string binary;
  try {
    binary = ReadFileOrThrow(octree_path, "octree file");
  } catch (const InputError& e) {
    t.Fail("octree.file", std::string(e.what()) + " (a map needs the octree file it names)");
  }
  // The recorded size and hash first: a file from another map is named as such, not as corrupt.
  const std::string actual_hash = OccupancyOctree::HashOf(binary);
  if (static_cast<int64_t>(binary.size()) != bytes || actual_hash != hash) {
    t.Fail("octree.hash", "'" + octree_path.string() + "' has " + std::to_string(binary.size()) +
                              " bytes and hash " + actual_hash + ", the map expects " +
                              std::to_string(bytes) + " bytes and hash " + hash +
                              ": the octree file does not belong to this map; rebuild both with "
                              "`horti-bench map build`");
  }
  m.octree = OccupancyOctree::FromBinary(std::move(binary), octree_path.string());
  if (std::abs(m.octree.resolution_m() - octree_res) > 1e-9)
    t.Fail("octree.resolution_m", "is " + FormatNumber(octree_res, 6) + " but '" +
                                      octree_path.string() + "' has " +
                                      FormatNumber(m.octree.resolution_m(), 6));
  return m;
}

std::filesystem::path OctreePathFor(const std::filesystem::path& json_path) {
  std::filesystem::path p = json_path;
  return p.replace_extension(".bt");
}

void SaveSemanticMap(const std::filesystem::path& json_path, const SemanticMap& map) {
  const std::filesystem::path octree = OctreePathFor(json_path);
  if (octree == json_path) {
    throw InputError(json_path.string(), "",
                     "a map file must not end in .bt: that name is its octree's (use .json)");
  }
  const std::string json = SemanticMapToJson(map, octree.filename().string());
  sim::WriteFileAtomically(octree, map.octree.binary());
  sim::WriteFileAtomically(json_path, json);
}

SemanticMap LoadSemanticMap(const std::filesystem::path& path, const scenes::Scene& scene) {
  SemanticMap m = SemanticMapFromJson(ReadFileOrThrow(path, "map file"), path.string(),
                                      path.has_parent_path() ? path.parent_path() : ".");
  if (m.scene != scene.spec.name) {
    throw InputError(path.string(), "scene",
                     "map was built for scene '" + m.scene + "', not '" + scene.spec.name + "'");
  }
  const std::string hash = SceneHash(scene);
  if (m.scene_hash != hash) {
    throw InputError(path.string(), "scene_hash",
                     m.scene_hash + " does not match scene '" + scene.spec.name + "' (" + hash +
                         "): the scene changed since the map was built; rebuild it with "
                         "`horti-bench map build`");
  }
  return m;
}

}  // namespace horti::perception
