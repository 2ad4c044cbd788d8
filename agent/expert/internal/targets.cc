#include "agent/expert/internal/targets.h"

#include <algorithm>
#include <array>
#include <map>

#include "agent/expert/internal/geometry.h"
#include "tasks/judge_rules.h"
#include "tasks/plant_selection.h"

namespace horti::expert::internal {
namespace {

// Sorted half-extents of a mesh geom's vertices (in the mesh's own frame).
std::array<double, 3> MeshExtents(const sim::World& world, int geom) {
  const sim::MeshBox box = world.GeomMeshBox(geom);
  std::array<double, 3> e{};
  for (int k = 0; k < 3; ++k) e[k] = 0.5 * (box.hi[k] - box.lo[k]);
  std::sort(e.begin(), e.end());
  return e;
}

}  // namespace

double GeomPixels(const sim::World& world, int g, double z_m, double f_px, double height_px) {
  const Eigen::Vector3d s = world.GeomSize(g);
  const double k = f_px / z_m;
  auto rod = [&](double r, double half_length) {
    return 2 * r * k * std::min(2 * half_length * k, height_px) + kPi * r * r * k * k;
  };
  switch (world.geom_shape(g)) {
    case sim::GeomShape::kSphere:
      return kPi * s[0] * s[0] * k * k;
    case sim::GeomShape::kEllipsoid: {
      double a[3] = {s[0], s[1], s[2]};
      std::sort(a, a + 3);
      return 0.7 * kPi * a[1] * a[2] * k * k;
    }
    case sim::GeomShape::kCapsule:
    case sim::GeomShape::kCylinder:
      return rod(s[0], s[1]);
    case sim::GeomShape::kMesh: {
      const std::array<double, 3> e = MeshExtents(world, g);
      if (e[0] > 0.5 * e[1]) return rod(e[1], e[2]);  // round section: a rod
      return 0.5 * kPi * e[1] * e[2] * k * k;         // a flat blade
    }
    default:
      return kPi * world.GeomBoundingRadius(g) * world.GeomBoundingRadius(g) * k * k;
  }
}

std::vector<Target> TargetsOf(const sim::World& world, int plant_id, const std::string& part,
                              const std::string& attribute) {
  struct Object {
    std::vector<int> geoms;
    int main = -1;
    int cluster = -1;
    scenes::Part part = scenes::Part::kStem;
    std::string color, ripeness;
  };
  std::map<int, Object> objects;
  for (int g = 0; g < world.geom_count(); ++g) {
    const scenes::GeomInfo& info = world.GeomSemantics(g);
    if (info.plant_id != plant_id) continue;
    Object& o = objects[info.object_id];
    o.geoms.push_back(g);
    if (o.main < 0 || info.part == scenes::Part::kFruit) {
      o.main = g;
      o.part = info.part;
      o.cluster = info.cluster_id;
      o.color = info.color;
      o.ripeness = info.ripeness;
    }
  }
  auto pos = [&world](int g) { return world.GeomPosition(g); };
  std::vector<Target> out;
  if (tasks::IsUnionPart(part)) {
    struct Union {
      std::vector<int> geoms;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double weight = 0;
      std::vector<int> shape;
      bool has_core = false, all_match = true;
    };
    std::map<int, Union> unions;
    for (const auto& [id, o] : objects) {
      if (o.cluster < 0 || !tasks::IsUnionMember(part, scenes::PartName(o.part))) continue;
      Union& u = unions[o.cluster];
      u.geoms.insert(u.geoms.end(), o.geoms.begin(), o.geoms.end());
      u.shape.push_back(o.main);
      if (o.part == scenes::Part::kLettuceHead) {
        u.has_core = true;
        u.sum += 10 * pos(o.main);  // aim at the head's core
        u.weight += 10;
      } else {
        u.sum += pos(o.main);
        u.weight += 1;
      }
      if (o.part == scenes::Part::kFruit &&
          !tasks::AttributeMatches(attribute, o.color, o.ripeness)) {
        u.all_match = false;
      }
    }
    for (const auto& [id, u] : unions) {
      if (tasks::UnionNeedsCore(part) && !u.has_core) continue;
      if (!u.all_match) continue;
      out.push_back({tasks::ClusterTargetKey(id), u.geoms, u.sum / u.weight, 0.03, u.shape, part});
    }
    return out;
  }
  for (const auto& [id, o] : objects) {
    if (scenes::PartName(o.part) != part) continue;
    if (!tasks::AttributeMatches(attribute, o.color, o.ripeness)) continue;
    out.push_back({tasks::ObjectTargetKey(id),
                   o.geoms,
                   pos(o.main),
                   std::min(0.05, world.GeomBoundingRadius(o.main)),
                   {o.main},
                   part});
  }
  return out;
}

}  // namespace horti::expert::internal
