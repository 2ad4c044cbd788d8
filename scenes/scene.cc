#include "scenes/scene.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "core/text_format.h"
#include "scenes/internal/mjcf_number.h"
#include "scenes/plant_generator.h"

namespace horti::scenes {
namespace {

using internal::kDeg;
using internal::N;

std::string Vec(const Eigen::Vector3d& v) { return N(v.x()) + " " + N(v.y()) + " " + N(v.z()); }

std::string Quat(const Eigen::Quaterniond& q) {
  // Canonical sign (w >= 0) so equal rotations print identically.
  Eigen::Quaterniond c = q.w() < 0 ? Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()) : q;
  return N(c.w()) + " " + N(c.x()) + " " + N(c.y()) + " " + N(c.z());
}

std::string RgbaText(const std::array<double, 4>& c) {
  return FormatNumber(c[0], 3) + " " + FormatNumber(c[1], 3) + " " + FormatNumber(c[2], 3) + " " +
         FormatNumber(c[3], 3);
}

// Materials shared by all geoms; per-geom rgba overrides their colour. Low specularity everywhere
// except fruit skin, so the single light does not wash colours out.
constexpr const char* kAssets =
    R"(    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.80 0.87 0.95" rgb2="0.55 0.68 0.85" width="64" height="64"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.56 0.54 0.50" rgb2="0.50 0.48 0.45" width="64" height="64"/>
    <material name="floor" texture="floor_tex" texrepeat="1 1" texuniform="true" specular="0.05" shininess="0.1"/>
    <material name="wall" specular="0.05" shininess="0.1" rgba="0.80 0.82 0.84 1"/>
    <material name="table" specular="0.2" shininess="0.3" rgba="0.72 0.73 0.75 1"/>
    <material name="soil" specular="0" shininess="0" rgba="0.26 0.18 0.11 1"/>
    <material name="stem" specular="0.05" shininess="0.1"/>
    <material name="leaf" specular="0.08" shininess="0.15"/>
    <material name="fruit" specular="0.35" shininess="0.5"/>
    <material name="glossy" specular="0.55" shininess="0.7"/>
    <material name="robot" specular="0.3" shininess="0.4" rgba="0.90 0.45 0.08 1"/>
    <material name="robot_dark" specular="0.2" shininess="0.3" rgba="0.18 0.18 0.20 1"/>
    <material name="tyre" specular="0.05" shininess="0.1" rgba="0.08 0.08 0.08 1"/>
    <material name="arm" specular="0.3" shininess="0.4" rgba="0.78 0.80 0.84 1"/>
    <material name="arm_joint" specular="0.3" shininess="0.4" rgba="0.25 0.38 0.62 1"/>
)";

// The robot moves kinematically and tools check collisions explicitly, so MuJoCo's contact
// pipeline is off: with collidable foliage it dominated every mj_step.
constexpr const char* kCompilerAndOptions =
    R"(  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 -9.81">
    <flag contact="disable" gravity="disable"/>
  </option>
)";

constexpr const char* kDefaults =
    R"(  <default>
    <geom contype="0" conaffinity="0" density="500"/>
  </default>
)";

// Leaf blades share mesh assets, one per size quantised to 5 mm (and 0.5 mm thickness).
struct LeafMeshKey {
  int length_mm, width_mm, thickness_tenth_mm;
  auto operator<=>(const LeafMeshKey&) const = default;
  std::string Name() const {
    return "leaf_" + std::to_string(length_mm) + "x" + std::to_string(width_mm) + "x" +
           std::to_string(thickness_tenth_mm);
  }
};

LeafMeshKey LeafKey(const Eigen::Vector3d& size) {
  auto q = [](double v, double step) {
    return std::max(1, static_cast<int>(std::lround(v / step)));
  };
  return {5 * q(size.x() * 1000, 5), 5 * q(size.y() * 1000, 5), 5 * q(size.z() * 10000, 5)};
}

// A lens-shaped blade: a pointed outline of kRim vertices at z = 0 and two centre vertices at
// +-thickness, fanned into 2 * kRim triangles. Convex, so MuJoCo's hull is the mesh itself.
std::string LeafMeshAsset(const LeafMeshKey& key) {
  constexpr int kRim = 10;
  const double l = key.length_mm / 1000.0, w = key.width_mm / 1000.0,
               h = key.thickness_tenth_mm / 10000.0;
  std::ostringstream v, f;
  for (int i = 0; i < kRim; ++i) {
    const double t = 2 * M_PI * i / kRim;
    // Narrowing the width near the tips gives the blade its pointed ends.
    const double y = w * std::sin(t) * (0.75 + 0.25 * std::abs(std::sin(t)));
    v << N(l * std::cos(t)) << " " << N(y) << " 0  ";
  }
  v << "0 0 " << N(h) << "  0 0 " << N(-h);
  for (int i = 0; i < kRim; ++i) {
    const int j = (i + 1) % kRim;
    f << i << " " << j << " " << kRim << "  " << j << " " << i << " " << kRim + 1
      << (i + 1 < kRim ? "  " : "");
  }
  return "    <mesh name=\"" + key.Name() + "\" vertex=\"" + v.str() + "\" face=\"" + f.str() +
         "\"/>\n";
}

// Rods share hexagonal-prism meshes, one per length (5 mm steps) and radius (0.5 mm steps).
struct RodMeshKey {
  int length_mm, radius_tenth_mm;
  auto operator<=>(const RodMeshKey&) const = default;
  std::string Name() const {
    return "rod_" + std::to_string(length_mm) + "x" + std::to_string(radius_tenth_mm);
  }
};

RodMeshKey RodKey(const Eigen::Vector3d& size) {
  auto q = [](double v, double step) {
    return std::max(1, static_cast<int>(std::lround(v / step)));
  };
  return {5 * q(2 * size.y() * 1000, 5), 5 * q(size.x() * 10000, 5)};
}

std::string RodMeshAsset(const RodMeshKey& key) {
  constexpr int kSides = 6;
  const double h = key.length_mm / 2000.0, r = key.radius_tenth_mm / 10000.0;
  std::ostringstream v, f;
  for (int end = 0; end < 2; ++end) {
    for (int i = 0; i < kSides; ++i) {
      const double t = 2 * M_PI * i / kSides;
      v << N(r * std::cos(t)) << " " << N(r * std::sin(t)) << " " << N(end == 0 ? -h : h) << "  ";
    }
  }
  std::string vs = v.str();
  vs.erase(vs.find_last_not_of(' ') + 1);
  for (int i = 0; i < kSides; ++i) {
    const int j = (i + 1) % kSides;
    f << i << " " << j << " " << kSides + j << "  " << i << " " << kSides + j << " " << kSides + i
      << "  ";
  }
  for (int i = 1; i + 1 < kSides; ++i) {
    f << 0 << " " << i + 1 << " " << i << "  " << kSides << " " << kSides + i << " "
      << kSides + i + 1 << (i + 2 < kSides ? "  " : "");
  }
  return "    <mesh name=\"" + key.Name() + "\" vertex=\"" + vs + "\" face=\"" + f.str() + "\"/>\n";
}

class MjcfBuilder {
 public:
  void Geom(const GeomInfo& info, const GeomSpec& g, int indent) {
    out_ << std::string(indent, ' ') << "<geom name=\"" << info.name << "\" type=\""
         << ShapeName(g.shape) << "\"";
    switch (g.shape) {
      case Shape::kSphere:
        out_ << " size=\"" << N(g.size.x()) << "\"";
        break;
      case Shape::kCapsule:
      case Shape::kCylinder:
        out_ << " size=\"" << N(g.size.x()) << " " << N(g.size.y()) << "\"";
        break;
      case Shape::kLeaf: {
        const LeafMeshKey key = LeafKey(g.size);
        leaf_meshes_.insert(key);
        out_ << " mesh=\"" << key.Name() << "\"";
        break;
      }
      case Shape::kRod: {
        const RodMeshKey key = RodKey(g.size);
        rod_meshes_.insert(key);
        out_ << " mesh=\"" << key.Name() << "\"";
        break;
      }
      default:
        out_ << " size=\"" << Vec(g.size) << "\"";
        break;
    }
    out_ << " pos=\"" << Vec(g.pos) << "\"";
    if (!g.quat.isApprox(Eigen::Quaterniond::Identity(), 1e-12))
      out_ << " quat=\"" << Quat(g.quat) << "\"";
    if (!g.material.empty()) out_ << " material=\"" << g.material << "\"";
    if (g.material != "floor" && g.material != "wall" && g.material != "table" &&
        g.material != "soil") {
      out_ << " rgba=\"" << RgbaText(g.rgba) << "\"";
    }
    out_ << "/>\n";
  }
  std::ostringstream& out() { return out_; }
  const std::set<LeafMeshKey>& leaf_meshes() const { return leaf_meshes_; }
  const std::set<RodMeshKey>& rod_meshes() const { return rod_meshes_; }

 private:
  std::ostringstream out_;
  std::set<LeafMeshKey> leaf_meshes_;
  std::set<RodMeshKey> rod_meshes_;
};

Eigen::Vector3d ToWorld(const Eigen::Vector3d& p_local, const Eigen::Vector3d& origin,
                        double yaw_rad) {
  return origin + Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * p_local;
}

GeomSpec BoxGeom(const Eigen::Vector3d& half, const Eigen::Vector3d& pos, double yaw_rad,
                 const char* material) {
  GeomSpec g;
  g.shape = Shape::kBox;
  g.size = half;
  g.pos = pos;
  g.quat = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  g.material = material;
  return g;
}

// An oriented rectangle; its axes' cosine and sine are computed once (PoseConflict runs thousands
// of times per route search).
struct Rect {
  Rect(const Eigen::Vector2d& c, double hx, double hy, double yaw_rad)
      : center(c),
        half_x(hx),
        half_y(hy),
        ux(std::cos(yaw_rad), std::sin(yaw_rad)),
        uy(-std::sin(yaw_rad), std::cos(yaw_rad)),
        circumradius(std::hypot(hx, hy)) {}
  Eigen::Vector2d center;
  double half_x, half_y;
  Eigen::Vector2d ux, uy;  // the rectangle's x and y axes in the world
  double circumradius;
};

// Separating-axis overlap test between two oriented rectangles.
bool RectsOverlap(const Rect& a, const Rect& b) {
  const Eigen::Vector2d axes[4] = {a.ux, a.uy, b.ux, b.uy};
  const Eigen::Vector2d d = b.center - a.center;
  for (const Eigen::Vector2d& axis : axes) {
    auto extent = [&](const Rect& r) {
      return r.half_x * std::abs(r.ux.dot(axis)) + r.half_y * std::abs(r.uy.dot(axis));
    };
    if (std::abs(d.dot(axis)) > extent(a) + extent(b)) return false;
  }
  return true;
}

bool RectCircleOverlap(const Rect& r, const Eigen::Vector2d& c, double radius) {
  const Eigen::Vector2d d = c - r.center;
  // Far apart: the circle cannot reach the rectangle's circumcircle (most plants, most poses).
  const double far = r.circumradius + radius;
  if (std::abs(d.x()) > far || std::abs(d.y()) > far) return false;
  const double lx = r.ux.x() * d.x() + r.ux.y() * d.y();
  const double ly = r.uy.x() * d.x() + r.uy.y() * d.y();
  const double qx = std::clamp(lx, -r.half_x, r.half_x), qy = std::clamp(ly, -r.half_y, r.half_y);
  return std::hypot(lx - qx, ly - qy) < radius;
}

// Stem zone: the part of a plant that a robot base can never occupy.
constexpr double kStemZoneRadius = 0.15;

// Outer faces of the walls' boxes; zero when there are no walls.
Bounds WallBounds(const std::vector<WallSpec>& walls) {
  Bounds b;
  bool first = true;
  for (const WallSpec& w : walls) {
    const double yaw = w.yaw_deg * kDeg;
    const double hx = w.length_m / 2, hy = w.thickness_m / 2;
    for (int sx = -1; sx <= 1; sx += 2) {
      for (int sy = -1; sy <= 1; sy += 2) {
        const double x = w.x_m + std::cos(yaw) * sx * hx - std::sin(yaw) * sy * hy;
        const double y = w.y_m + std::sin(yaw) * sx * hx + std::cos(yaw) * sy * hy;
        if (first) {
          b = {x, x, y, y};
          first = false;
        }
        b.min_x = std::min(b.min_x, x);
        b.max_x = std::max(b.max_x, x);
        b.min_y = std::min(b.min_y, y);
        b.max_y = std::max(b.max_y, y);
      }
    }
  }
  return b;
}

// The free floor: the bounds less the thickest wall on every side.
Bounds Interior(const Bounds& b, const std::vector<WallSpec>& walls) {
  double max_thickness = 0;
  for (const WallSpec& w : walls) max_thickness = std::max(max_thickness, w.thickness_m);
  return {b.min_x + max_thickness, b.max_x - max_thickness, b.min_y + max_thickness,
          b.max_y - max_thickness};
}

// Everything of the MJCF before the assets: model name, compiler and options, statistic, visual
// settings and defaults.
std::string MjcfPreamble(const std::string& name, const Eigen::Vector3d& center, bool fast) {
  std::ostringstream header;
  const double extent = 10.0;  // fixed so znear/zfar (relative to extent) are known: 1 cm .. 50 m
  header << "<mujoco model=\"" << name << "\">\n";
  header << kCompilerAndOptions;
  header << "  <statistic extent=\"" << N(extent) << "\" center=\""
         << Vec(center + Eigen::Vector3d(0, 0, 1)) << "\"/>\n";
  header << "  <visual>\n";
  header << "    <global offwidth=\"1280\" offheight=\"960\" fovy=\"60\"/>\n";
  if (fast) {
    header << "    <quality shadowsize=\"0\" offsamples=\"0\" numslices=\"10\" numstacks=\"6\" "
              "numquads=\"1\"/>\n";
  } else {
    header << "    <quality shadowsize=\"4096\" offsamples=\"4\" numslices=\"28\" numstacks=\"16\" "
              "numquads=\"4\"/>\n";
  }
  header << "    <headlight active=\"1\" ambient=\"0.4 0.4 0.4\" diffuse=\"0.3 0.3 0.3\" "
            "specular=\"0.05 0.05 0.05\"/>\n";
  header << "    <map znear=\"0.001\" zfar=\"5\"/>\n";
  header << "  </visual>\n";
  header << kDefaults;
  return header.str();
}

// Writes a scene's worldbody and the metadata of every geom in it, in MJCF order: object and
// cluster ids are numbered as the geoms are written.
class WorldbodyWriter {
 public:
  explicit WorldbodyWriter(SceneMetadata& meta) : meta_(meta) { mjcf_.out() << "  <worldbody>\n"; }

  void Sun(const Eigen::Vector3d& center, bool fast) {
    mjcf_.out() << "    <light name=\"sun\" directional=\"true\" castshadow=\""
                << (fast ? "false" : "true") << "\" pos=\""
                << Vec(center + Eigen::Vector3d(0, 0, 10))
                << "\" dir=\"-0.4 0.25 -0.88\" diffuse=\"0.62 0.62 0.6\" specular=\"0.15 0.15 "
                   "0.15\" ambient=\"0.1 0.1 0.1\"/>\n";
  }

  void Floor(const Eigen::Vector3d& center, double span_x, double span_y) {
    GeomSpec floor;
    floor.shape = Shape::kPlane;
    floor.size = {span_x / 2 + 1, span_y / 2 + 1, 0.1};
    floor.pos = center;
    floor.material = "floor";
    Structure("floor", floor, Part::kFloor);
  }

  void Wall(const WallSpec& w) {
    Structure("wall/" + w.name,
              BoxGeom({w.length_m / 2, w.thickness_m / 2, w.height_m / 2},
                      {w.x_m, w.y_m, w.height_m / 2}, w.yaw_deg * kDeg, "wall"),
              Part::kWall);
  }

  void Table(const TableSpec& t) {
    const double yaw = t.yaw_deg * kDeg;
    const Eigen::Vector3d origin(t.x_m, t.y_m, 0);
    const double top_z = t.top_height_m - t.top_thickness_m / 2;
    Structure("table/" + t.name + "/top",
              BoxGeom({t.length_m / 2, t.width_m / 2, t.top_thickness_m / 2}, {t.x_m, t.y_m, top_z},
                      yaw, "table"),
              Part::kTable);
    Structure("table/" + t.name + "/soil",
              BoxGeom({t.length_m / 2 - 0.03, t.width_m / 2 - 0.03, 0.004},
                      {t.x_m, t.y_m, t.top_height_m + 0.002}, yaw, "soil"),
              Part::kTable);
    const double leg_h = t.top_height_m - t.top_thickness_m;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d local((i < 2 ? 1 : -1) * (t.length_m / 2 - 0.06),
                                  (i % 2 ? 1 : -1) * (t.width_m / 2 - 0.05), leg_h / 2);
      GeomSpec leg;
      leg.shape = Shape::kCylinder;
      leg.size = {0.025, leg_h / 2, 0};
      leg.pos = ToWorld(local, origin, yaw);
      leg.material = "table";
      Structure("table/" + t.name + "/leg" + std::to_string(i), leg, Part::kTable);
    }
  }

  // South of the greenhouse, high, looking at its centre; steep enough that the south wall hides
  // only a sliver of floor behind it.
  void OverviewCamera(const Bounds& b) {
    const double span_x = b.max_x - b.min_x, span_y = b.max_y - b.min_y;
    const Eigen::Vector3d center((b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2, 0);
    const Eigen::Vector3d eye(center.x(), b.min_y - 0.12 * span_y, 1.12 * std::max(span_x, span_y));
    const Eigen::Vector3d target(center.x(), center.y() + 0.04 * span_y, 0);
    const Eigen::Vector3d f = (target - eye).normalized();
    const Eigen::Vector3d right = f.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d up = right.cross(f);
    mjcf_.out() << "    <camera name=\"overview\" pos=\"" << Vec(eye) << "\" xyaxes=\""
                << Vec(right) << " " << Vec(up) << "\" fovy=\"55\"/>\n";
  }

  // One body per plant, its geoms in the plant's frame; `info` gains its geom-derived counts.
  void Plant(PlantInfo& info, const PlantModel& model) {
    const double yaw = info.yaw_deg * kDeg;
    std::ostringstream& o = mjcf_.out();
    o << "    <body name=\"" << info.name << "\" pos=\"" << Vec(info.position_W) << "\"";
    if (yaw != 0)
      o << " quat=\"" << Quat(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())))
        << "\"";
    o << ">\n";
    std::map<int, int> object_map, cluster_map;
    std::map<std::string, int> part_counter;
    for (const GeomSpec& g : model.geoms) {
      GeomInfo gi;
      const std::string part = PartName(g.semantics.part);
      gi.name = info.name + "/" + part + "_" + std::to_string(part_counter[part]++);
      auto [oit, new_object] = object_map.emplace(g.semantics.object, next_object_);
      if (new_object) ++next_object_;
      gi.object_id = oit->second;
      if (g.semantics.cluster >= 0) {
        auto [cit, new_cluster] = cluster_map.emplace(g.semantics.cluster, next_cluster_);
        if (new_cluster) ++next_cluster_;
        gi.cluster_id = cit->second;
      }
      gi.plant_id = info.id;
      gi.plant_type = info.crop;
      gi.part = g.semantics.part;
      gi.color = g.semantics.color;
      gi.ripeness = g.semantics.ripeness;
      gi.position_W = ToWorld(g.pos, info.position_W, yaw);
      mjcf_.Geom(gi, g, 6);
      meta_.geoms.push_back(gi);
    }
    std::set<int> fruit_objects;
    for (const auto& gi : meta_.geoms)
      if (gi.plant_id == info.id && gi.part == Part::kFruit) fruit_objects.insert(gi.object_id);
    info.fruit_count = static_cast<int>(fruit_objects.size());
    o << "    </body>\n";
  }

  // The robot, parked at the origin (worlds place it).
  void Robot(const RobotSpec& robot) {
    mjcf_.out() << RobotMjcf(robot, 4);
    for (const std::string& name : RobotGeomNames()) {
      GeomInfo gi;
      gi.name = name;
      gi.object_id = next_object_++;
      gi.part = Part::kRobot;
      meta_.geoms.push_back(gi);
    }
  }

  // The whole document: `preamble`, the assets (with the meshes the geoms used), the worldbody.
  std::string Finish(const std::string& preamble) {
    mjcf_.out() << "  </worldbody>\n</mujoco>\n";
    meta_.object_count = next_object_;
    std::ostringstream assets;
    assets << "  <asset>\n" << kAssets;
    for (const LeafMeshKey& key : mjcf_.leaf_meshes()) assets << LeafMeshAsset(key);
    for (const RodMeshKey& key : mjcf_.rod_meshes()) assets << RodMeshAsset(key);
    assets << "  </asset>\n";
    return preamble + assets.str() + mjcf_.out().str();
  }

 private:
  void Structure(const std::string& name, const GeomSpec& g, Part part) {
    GeomInfo info;
    info.name = name;
    info.object_id = next_object_++;
    info.part = part;
    info.position_W = g.pos;
    mjcf_.Geom(info, g, 4);
    meta_.geoms.push_back(info);
  }

  MjcfBuilder mjcf_;
  SceneMetadata& meta_;
  int next_object_ = 0;
  int next_cluster_ = 0;
};

// A plant's metadata from its placement and generated model (geom counts excepted; see
// WorldbodyWriter::Plant). `index` numbers the plant among those of its crop, from 1.
PlantInfo PlantInfoOf(const SceneSpec& spec, const PlantSpec& p, int id, int index,
                      const PlantModel& model, uint64_t seed) {
  PlantInfo info;
  info.id = id;
  info.crop = p.crop;
  info.name = p.crop + (index < 10 ? "_0" : "_") + std::to_string(index);
  info.seed = seed;
  info.table = p.table;
  double base_z = 0;
  for (const TableSpec& t : spec.tables) {
    if (t.name == p.table) base_z = t.top_height_m;
  }
  info.position_W = {p.x_m, p.y_m, base_z};
  info.yaw_deg = p.yaw_deg;
  info.variety = model.variety;
  info.footprint_radius_m = model.footprint_radius_m;
  info.height_m = base_z + model.height_m;
  info.geom_count = static_cast<int>(model.geoms.size());
  return info;
}

// Puts the plant in its row, creating the row on its first plant. Unnamed explicit placements join
// the row of plants at (about) the same y.
void JoinRow(const PlantSpec& p, PlantInfo& info, std::map<std::string, int>& row_ids,
             std::vector<RowInfo>& rows) {
  const std::string row_name =
      p.row.empty() ? "row_y" + FormatNumber(std::round(p.y_m * 2) / 2, 1) : p.row;
  auto [it, inserted] = row_ids.emplace(row_name, static_cast<int>(rows.size()));
  if (inserted) {
    RowInfo row;
    row.id = it->second;
    row.name = row_name;
    row.crop = p.crop;
    rows.push_back(row);
  }
  RowInfo& row = rows[it->second];
  if (row.crop != p.crop) row.crop = "mixed";
  row.plant_ids.push_back(info.id);
  info.row_id = row.id;
  info.row = row.name;
}

// Generates every plant of the spec into the worldbody and the metadata (plants and rows).
void AddPlants(const SceneSpec& spec, WorldbodyWriter& writer, SceneMetadata& meta) {
  const std::vector<PlantSpec> placements = ExpandPlants(spec);
  std::map<std::string, int> row_ids;
  std::map<std::string, int> crop_counter;
  for (size_t i = 0; i < placements.size(); ++i) {
    const PlantSpec& p = placements[i];
    const int index = ++crop_counter[p.crop];
    const uint64_t seed =
        p.seed ? *p.seed : Rng::Derive(spec.seed, "plant/" + std::to_string(i)).NextU64();
    const PlantModel model = GeneratePlant(p.crop, p.variety, seed);
    PlantInfo info = PlantInfoOf(spec, p, static_cast<int>(i), index, model, seed);
    JoinRow(p, info, row_ids, meta.rows);
    writer.Plant(info, model);
    meta.plants.push_back(info);
  }
  for (RowInfo& row : meta.rows) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int id : row.plant_ids) sum += meta.plants[id].position_W.head<2>();
    row.center_W = sum / static_cast<double>(row.plant_ids.size());
  }
}

}  // namespace

Scene BuildScene(const SceneSpec& spec, const BuildOptions& options) {
  const bool fast = options.visual == VisualProfile::kFast;
  Scene scene;
  scene.spec = spec;
  scene.robot = options.robot;
  SceneMetadata& meta = scene.metadata;
  meta.scene = spec.name;
  meta.seed = spec.seed;
  meta.bounds = WallBounds(spec.walls);
  meta.interior = Interior(meta.bounds, spec.walls);
  const Bounds& b = meta.bounds;
  const Eigen::Vector3d center((b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2, 0);

  WorldbodyWriter writer(meta);
  writer.Sun(center, fast);
  writer.Floor(center, b.max_x - b.min_x, b.max_y - b.min_y);
  for (const WallSpec& w : spec.walls) writer.Wall(w);
  for (const TableSpec& t : spec.tables) writer.Table(t);
  writer.OverviewCamera(b);
  AddPlants(spec, writer, meta);
  writer.Robot(options.robot);
  scene.mjcf = writer.Finish(MjcfPreamble(spec.name, center, fast));
  return scene;
}

std::string RobotOnlyMjcf(const RobotSpec& robot) {
  std::ostringstream o;
  o << "<mujoco model=\"robot\">\n"
    << kCompilerAndOptions << "  <asset>\n"
    << kAssets << "  </asset>\n"
    << kDefaults << "  <worldbody>\n"
    << RobotMjcf(robot, 4) << "  </worldbody>\n</mujoco>\n";
  return o.str();
}

std::string MetadataJson(const SceneMetadata& m) {
  using nlohmann::ordered_json;
  auto round = [](double v) { return std::stod(FormatNumber(v, 5)); };
  auto vec3 = [&](const Eigen::Vector3d& v) {
    return ordered_json::array({round(v.x()), round(v.y()), round(v.z())});
  };
  auto bounds = [&](const Bounds& b) {
    return ordered_json{{"min_x", round(b.min_x)},
                        {"max_x", round(b.max_x)},
                        {"min_y", round(b.min_y)},
                        {"max_y", round(b.max_y)}};
  };
  ordered_json j;
  j["format"] = "horti-bench scene metadata";
  j["version"] = 1;
  j["scene"] = m.scene;
  j["seed"] = m.seed;
  j["bounds"] = bounds(m.bounds);
  j["interior"] = bounds(m.interior);
  j["object_count"] = m.object_count;
  ordered_json rows = ordered_json::array();
  for (const RowInfo& r : m.rows) {
    rows.push_back({{"id", r.id},
                    {"name", r.name},
                    {"crop", r.crop},
                    {"center", {round(r.center_W.x()), round(r.center_W.y())}},
                    {"plant_ids", r.plant_ids}});
  }
  j["rows"] = rows;
  ordered_json plants = ordered_json::array();
  for (const PlantInfo& p : m.plants) {
    plants.push_back({{"id", p.id},
                      {"name", p.name},
                      {"type", p.crop},
                      {"variety", p.variety},
                      {"position", vec3(p.position_W)},
                      {"yaw_deg", round(p.yaw_deg)},
                      {"row_id", p.row_id},
                      {"row", p.row},
                      {"table", p.table},
                      {"seed", p.seed},
                      {"footprint_radius_m", round(p.footprint_radius_m)},
                      {"height_m", round(p.height_m)},
                      {"geom_count", p.geom_count},
                      {"fruit_count", p.fruit_count}});
  }
  j["plants"] = plants;
  ordered_json geoms = ordered_json::array();
  for (const GeomInfo& g : m.geoms) {
    ordered_json e{{"name", g.name},
                   {"object_id", g.object_id},
                   {"plant_id", g.plant_id},
                   {"plant_type", g.plant_type},
                   {"part", PartName(g.part)}};
    if (!g.color.empty()) e["color"] = g.color;
    if (!g.ripeness.empty()) e["ripeness"] = g.ripeness;
    if (g.cluster_id >= 0) e["cluster_id"] = g.cluster_id;
    if (g.part != Part::kRobot) e["position"] = vec3(g.position_W);
    geoms.push_back(e);
  }
  j["geoms"] = geoms;
  return j.dump(1) + "\n";
}

std::optional<std::string> PoseConflict(const Scene& scene, double x_m, double y_m,
                                        double yaw_deg) {
  const SceneMetadata& m = scene.metadata;
  const RobotSpec& r = scene.robot;
  const Rect base{{x_m, y_m}, r.chassis_length_m / 2, r.chassis_width_m / 2, yaw_deg * kDeg};
  const double reach = std::hypot(base.half_x, base.half_y);
  if (x_m - reach < m.interior.min_x || x_m + reach > m.interior.max_x ||
      y_m - reach < m.interior.min_y || y_m + reach > m.interior.max_y) {
    return "outside the greenhouse (interior x " + FormatNumber(m.interior.min_x, 2) + ".." +
           FormatNumber(m.interior.max_x, 2) + ", y " + FormatNumber(m.interior.min_y, 2) + ".." +
           FormatNumber(m.interior.max_y, 2) + " m, robot radius " + FormatNumber(reach, 2) + " m)";
  }
  for (const WallSpec& w : scene.spec.walls) {
    if (RectsOverlap(base, {{w.x_m, w.y_m}, w.length_m / 2, w.thickness_m / 2, w.yaw_deg * kDeg})) {
      return "overlaps wall '" + w.name + "'";
    }
  }
  for (const TableSpec& t : scene.spec.tables) {
    if (RectsOverlap(base, {{t.x_m, t.y_m}, t.length_m / 2, t.width_m / 2, t.yaw_deg * kDeg})) {
      return "overlaps table '" + t.name + "'";
    }
  }
  for (const PlantInfo& p : m.plants) {
    if (p.table.empty() && RectCircleOverlap(base, p.position_W.head<2>(), kStemZoneRadius)) {
      return "inside plant " + p.name + " at (" + FormatNumber(p.position_W.x(), 2) + ", " +
             FormatNumber(p.position_W.y(), 2) + ")";
    }
  }
  return std::nullopt;
}

}  // namespace horti::scenes
