#include "tasks/judge_rules.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/text_format.h"
#include "tasks/plant_selection.h"

namespace horti::tasks {

std::map<std::string, FramingRule> DefaultFraming() {
  std::map<std::string, FramingRule> f;
  // in frame, unhidden, extent, area, visible, subject ratio: calibrated against the labelled
  // set (tasks/calibration/captures.json, `horti-bench judge check`).
  f["fruit"] = {0.85, 0.6, 0.12, 0.45, 0.01, 3};
  f["fruit_cluster"] = {0.7, 0.5, 0.2, 0.8, 0, 0};
  f["leaf"] = {0.7, 0.5, 0.18, 0.8, 0.012, 4};
  f["stem"] = {0.0, 0.6, 0.3, 1.0, 0.005, 0};
  f["lettuce_head"] = {0.7, 0.5, 0.3, 0.4, 0, 0};
  return f;
}

JudgeOptions::JudgeOptions() : framing(DefaultFraming()) {}

const FramingRule& JudgeOptions::FramingFor(const std::string& part) const {
  auto it = framing.find(part);
  if (it != framing.end()) return it->second;
  it = framing.find("fruit");
  HORTI_CHECK(it != framing.end(), "judge options without a fruit framing rule");
  return it->second;
}

void JudgeOptions::Validate(const std::string& source) const {
  auto check = [&](bool ok, const std::string& field, double value, const char* range) {
    if (!ok) {
      throw InputError(source, field,
                       std::string("must be ") + range + ", got " + FormatNumber(value));
    }
  };
  check(reach_radius_m > 0 && reach_radius_m <= 5, "reach_radius_m", reach_radius_m, "in (0, 5]");
  check(front_half_angle_deg > 0 && front_half_angle_deg <= 180, "front_half_angle_deg",
        front_half_angle_deg, "in (0, 180]");
  check(central_fraction > 0 && central_fraction <= 1, "central_fraction", central_fraction,
        "in (0, 1]");
  if (framing.find("fruit") == framing.end()) {
    throw InputError(source, "framing", "needs a rule for fruit (the default for other parts)");
  }
  for (const auto& [part, r] : framing) {
    const std::string at = "framing." + part + ".";
    check(r.min_in_frame >= 0 && r.min_in_frame <= 1, at + "min_in_frame", r.min_in_frame,
          "in [0, 1]");
    check(r.min_unoccluded >= 0 && r.min_unoccluded <= 1, at + "min_unoccluded", r.min_unoccluded,
          "in [0, 1]");
    check(r.min_extent >= 0 && r.min_extent <= 1, at + "min_extent", r.min_extent, "in [0, 1]");
    check(r.max_area > 0 && r.max_area <= 1, at + "max_area", r.max_area, "in (0, 1]");
    check(r.min_visible >= 0 && r.min_visible <= 1, at + "min_visible", r.min_visible, "in [0, 1]");
    check(r.subject_ratio == 0 || (r.subject_ratio >= 1 && r.subject_ratio <= 100),
          at + "subject_ratio", r.subject_ratio, "0 (off) or in [1, 100]");
  }
  check(repeat_position_m >= 0 && repeat_position_m <= 0.05, "repeat_position_m", repeat_position_m,
        "in [0, 0.05]");
  check(repeat_yaw_deg >= 0 && repeat_yaw_deg <= 5, "repeat_yaw_deg", repeat_yaw_deg, "in [0, 5]");
  check(repeat_joint_rad >= 0 && repeat_joint_rad <= 0.1, "repeat_joint_rad", repeat_joint_rad,
        "in [0, 0.1]");
}

bool SameCapturePose(const CapturePose& a, const CapturePose& b, const JudgeOptions& options) {
  if (std::hypot(a.base.x_m - b.base.x_m, a.base.y_m - b.base.y_m) > options.repeat_position_m ||
      std::abs(WrapDeg(a.base.yaw_deg - b.base.yaw_deg)) > options.repeat_yaw_deg ||
      a.arm_joints_rad.size() != b.arm_joints_rad.size()) {
    return false;
  }
  for (size_t j = 0; j < a.arm_joints_rad.size(); ++j) {
    if (std::abs(a.arm_joints_rad[j] - b.arm_joints_rad[j]) > options.repeat_joint_rad) {
      return false;
    }
  }
  return true;
}

double WrapDeg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

bool PlantFree(const std::vector<int>& bound, int plant_id, int except_navigation) {
  for (int n = 0; n < static_cast<int>(bound.size()); ++n) {
    if (n != except_navigation && bound[n] == plant_id) return false;
  }
  return true;
}

bool RowFree(const Task& task, const scenes::SceneMetadata& scene, const std::vector<int>& bound,
             int plant_id, int navigation) {
  if (!task.navigation[navigation].selector.different_row) return true;
  const int row = FindPlant(scene, plant_id)->row_id;
  for (int n = 0; n < static_cast<int>(bound.size()); ++n) {
    if (n == navigation || bound[n] < 0 || !task.navigation[n].selector.different_row) continue;
    if (FindPlant(scene, bound[n])->row_id == row) return false;
  }
  return true;
}

std::optional<double> BindingDistance(const scenes::PlantInfo& plant, const BasePose& base,
                                      const JudgeOptions& options) {
  const double dx = plant.position_W.x() - base.x_m, dy = plant.position_W.y() - base.y_m;
  const double d = std::hypot(dx, dy);
  if (d > options.reach_radius_m) return std::nullopt;
  const double bearing = std::atan2(dy, dx) * 180.0 / M_PI;
  if (std::abs(WrapDeg(bearing - base.yaw_deg)) > options.front_half_angle_deg) {
    return std::nullopt;
  }
  return d;
}

std::optional<int> FacedPlant(const scenes::SceneMetadata& scene, const BasePose& base,
                              const JudgeOptions& options) {
  std::optional<int> faced;
  double nearest_m = 0;
  for (const scenes::PlantInfo& plant : scene.plants) {
    const std::optional<double> d = BindingDistance(plant, base, options);
    if (d && (!faced || *d < nearest_m)) {
      faced = plant.id;
      nearest_m = *d;
    }
  }
  return faced;
}

std::optional<Binding> BindingAt(const Task& task, const scenes::SceneMetadata& scene,
                                 const std::vector<std::vector<int>>& accepted,
                                 const std::vector<int>& bound, const std::vector<char>& pending,
                                 const BasePose& base, const JudgeOptions& options) {
  const std::optional<int> faced = FacedPlant(scene, base, options);
  if (!faced) return std::nullopt;
  for (int n = 0; n < static_cast<int>(pending.size()); ++n) {
    if (!pending[n]) continue;
    if (std::find(accepted[n].begin(), accepted[n].end(), *faced) == accepted[n].end()) continue;
    if (!PlantFree(bound, *faced, n) || !RowFree(task, scene, bound, *faced, n)) continue;
    return Binding{n, *faced};
  }
  return std::nullopt;
}

bool GroupOpen(const Task& task, const std::vector<char>& resolved, int navigation) {
  if (!task.ordered) return true;
  const std::vector<SubgoalRef> order = SubgoalOrder(task);
  HORTI_CHECK(resolved.size() == order.size(), "one resolved flag per subgoal");
  for (size_t i = 0; i < order.size(); ++i) {
    if (order[i].kind == SubgoalRef::Kind::kNavigation && order[i].index == navigation) return true;
    if (!resolved[i]) return false;
  }
  HORTI_UNREACHABLE("navigation subgoal not in the order");
}

bool IsUnionPart(const std::string& part) {
  return part == "fruit_cluster" || part == "lettuce_head";
}

bool IsUnionMember(const std::string& part, const std::string& member_part) {
  if (part == "fruit_cluster") return member_part == "fruit";
  if (part == "lettuce_head") return member_part == "lettuce_head" || member_part == "leaf";
  return false;
}

bool UnionNeedsCore(const std::string& part) { return part == "lettuce_head"; }

std::string ObjectTargetKey(int object_id) { return "object " + std::to_string(object_id); }
std::string ClusterTargetKey(int cluster_id) { return "cluster " + std::to_string(cluster_id); }

namespace {

// The targets of `part` on plant `plant_id`, unsorted, without rivals.
std::vector<CaptureTarget> PlantTargetsIn(const CaptureTruth& capture, const std::string& part,
                                          int plant_id) {
  std::vector<CaptureTarget> out;
  if (IsUnionPart(part)) {
    struct Acc {
      int pixels = 0, largest = 0;
      double sx = 0, sy = 0;
      bool has_core = false;
      std::string color, ripeness;
    };
    std::map<int, Acc> clusters;
    for (const auto& o : capture.objects) {
      if (o.plant_id != plant_id || o.cluster_id < 0 || !IsUnionMember(part, o.part)) continue;
      Acc& a = clusters[o.cluster_id];
      a.pixels += o.pixels;
      a.sx += o.centroid_dx_px * o.pixels;
      a.sy += o.centroid_dy_px * o.pixels;
      if (o.part == part) a.has_core = true;
      if (o.part == "fruit" && o.pixels > a.largest) {
        // A cluster takes the colour and ripeness of its most visible fruit.
        a.largest = o.pixels;
        a.color = o.color;
        a.ripeness = o.ripeness;
      }
    }
    for (const auto& [id, a] : clusters) {
      if (UnionNeedsCore(part) && !a.has_core) continue;
      Outline outline;
      for (const CaptureCluster& c : capture.clusters) {
        if (c.cluster_id == id) outline = c.outline;
      }
      out.push_back({ClusterTargetKey(id), part, a.pixels, a.sx / a.pixels, a.sy / a.pixels,
                     a.color, a.ripeness, outline});
    }
  } else {
    for (const auto& o : capture.objects) {
      if (o.plant_id != plant_id || o.part != part) continue;
      out.push_back({ObjectTargetKey(o.object_id), part, o.pixels, o.centroid_dx_px,
                     o.centroid_dy_px, o.color, o.ripeness, o.outline});
    }
  }
  return out;
}

}  // namespace

std::vector<CaptureTarget> CaptureTargets(const CaptureTruth& capture, const std::string& part,
                                          int plant_id) {
  std::vector<CaptureTarget> out = PlantTargetsIn(capture, part, plant_id);
  if (out.empty()) return out;
  // Every target of the part in view, of any plant: the rivals for the photo's subject.
  std::set<int> plants;
  for (const auto& o : capture.objects) plants.insert(o.plant_id);
  std::vector<std::pair<std::string, int>> seen;  // key, pixels
  for (int p : plants) {
    for (const CaptureTarget& t : p == plant_id ? out : PlantTargetsIn(capture, part, p)) {
      seen.emplace_back(t.key, t.pixels);
    }
  }
  for (CaptureTarget& t : out) {
    for (const auto& [key, pixels] : seen) {
      if (key != t.key) t.rival_pixels = std::max(t.rival_pixels, pixels);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const CaptureTarget& a, const CaptureTarget& b) {
    return a.pixels > b.pixels;
  });
  return out;
}

bool CentralEnough(double dx_px, double dy_px, int width, int height, const JudgeOptions& options) {
  const double half_w = 0.5 * options.central_fraction * width;
  const double half_h = 0.5 * options.central_fraction * height;
  return std::abs(dx_px) <= half_w && std::abs(dy_px) <= half_h;
}

const char* TargetFaultText(TargetFault fault) {
  switch (fault) {
    case TargetFault::kNone:
      return "a good close-up";
    case TargetFault::kAttribute:
      return "not the colour or ripeness asked for";
    case TargetFault::kCropped:
      return "cut off by the image border";
    case TargetFault::kHidden:
      return "mostly hidden behind other parts";
    case TargetFault::kTooSmall:
      return "too small in the image";
    case TargetFault::kTooClose:
      return "so close that it fills the frame";
    case TargetFault::kOffCentre:
      return "not in the middle of the image";
    case TargetFault::kNotSubject:
      return "not the photo's subject (another of its kind in view is far larger)";
  }
  HORTI_UNREACHABLE("target fault");
}

Framing FramingOf(const CaptureTarget& target, int width, int height) {
  Framing f;
  const Outline& o = target.outline;
  if (!o.known()) return f;
  f.in_frame = std::min(1.0, o.in_frame_px / o.full_px);
  f.unoccluded = o.in_frame_px > 0 ? std::min(1.0, target.pixels / o.in_frame_px) : 0;
  const double w = std::min(o.x1, width - 0.5) - std::max(o.x0, -0.5);
  const double h = std::min(o.y1, height - 0.5) - std::max(o.y0, -0.5);
  f.extent = std::max(0.0, std::max(w / width, h / height));
  f.area = o.full_px / (static_cast<double>(width) * height);
  f.visible = target.pixels / (static_cast<double>(width) * height);
  return f;
}

TargetFault AssessTarget(const CaptureTarget& target, const std::string& attribute, int width,
                         int height, const JudgeOptions& options) {
  if (!AttributeMatches(attribute, target.color, target.ripeness)) return TargetFault::kAttribute;
  if (!target.outline.known()) return TargetFault::kTooSmall;  // a speck: never drawn alone
  const FramingRule& rule = options.FramingFor(target.part);
  const Framing f = FramingOf(target, width, height);
  if (rule.min_in_frame > 0 && (target.outline.clipped || f.in_frame < rule.min_in_frame)) {
    return TargetFault::kCropped;
  }
  if (f.unoccluded < rule.min_unoccluded) return TargetFault::kHidden;
  if (f.area > rule.max_area) return TargetFault::kTooClose;
  if (f.extent < rule.min_extent || f.visible < rule.min_visible) return TargetFault::kTooSmall;
  if (!CentralEnough(target.dx, target.dy, width, height, options)) {
    return TargetFault::kOffCentre;
  }
  if (rule.subject_ratio > 0 && target.rival_pixels > rule.subject_ratio * target.pixels) {
    return TargetFault::kNotSubject;
  }
  return TargetFault::kNone;
}

std::string TargetKindKey(const std::string& part, const std::string& attribute) {
  return attribute.empty() ? part : part + "/" + attribute;
}

int PlantTargets::Count(const std::string& part, const std::string& attribute) const {
  const std::string key = TargetKindKey(part, attribute);
  for (const auto& [k, n] : counts) {
    if (k == key) return n;
  }
  return 0;
}

std::vector<PlantTargets> TargetInventory(const scenes::SceneMetadata& scene) {
  struct Object {
    std::string part, color, ripeness;
    int cluster = -1;
  };
  std::map<int, std::map<int, Object>> objects;  // plant -> object -> what it is
  for (const auto& g : scene.geoms) {
    if (g.plant_id < 0) continue;
    Object& o = objects[g.plant_id][g.object_id];
    // The fruit geom names an object that also has a calyx.
    if (o.part.empty() || g.part == scenes::Part::kFruit) {
      o.part = scenes::PartName(g.part);
      o.color = g.color;
      o.ripeness = g.ripeness;
      o.cluster = g.cluster_id;
    }
  }
  std::vector<PlantTargets> out;
  for (const auto& [plant, objs] : objects) {
    std::map<std::string, int> counts;
    std::set<int> fruit_clusters, heads;
    for (const auto& [id, o] : objs) {
      if (o.part == "fruit") {
        ++counts["fruit"];
        for (const auto& a : AttributeNames()) {
          if (AttributeMatches(a, o.color, o.ripeness)) ++counts[TargetKindKey("fruit", a)];
        }
        if (o.cluster >= 0) fruit_clusters.insert(o.cluster);
      } else if (o.part == "leaf" || o.part == "stem") {
        ++counts[o.part];
      } else if (o.part == "lettuce_head") {
        heads.insert(o.cluster);
      }
    }
    if (!fruit_clusters.empty()) counts["fruit_cluster"] = static_cast<int>(fruit_clusters.size());
    for (const auto& a : AttributeNames()) {
      std::set<int> matching;
      for (const auto& [id, o] : objs) {
        if (o.part == "fruit" && o.cluster >= 0 && AttributeMatches(a, o.color, o.ripeness)) {
          matching.insert(o.cluster);
        }
      }
      if (!matching.empty()) {
        counts[TargetKindKey("fruit_cluster", a)] = static_cast<int>(matching.size());
      }
    }
    if (!heads.empty()) counts["lettuce_head"] = static_cast<int>(heads.size());
    PlantTargets p;
    p.plant_id = plant;
    p.counts.assign(counts.begin(), counts.end());
    out.push_back(std::move(p));
  }
  return out;
}

TargetDemand DemandOf(const std::vector<const InspectionSubgoal*>& inspections) {
  TargetDemand demand;
  for (const InspectionSubgoal* insp : inspections) {
    ++demand[TargetKindKey(insp->part, insp->attribute)];
  }
  return demand;
}

bool Offers(const PlantTargets* plant, const TargetDemand& demand) {
  for (const auto& [key, count] : demand) {
    const size_t slash = key.find('/');
    const std::string part = key.substr(0, slash);
    const std::string attribute = slash == std::string::npos ? "" : key.substr(slash + 1);
    if (plant == nullptr || plant->Count(part, attribute) < count) return false;
  }
  return true;
}

}  // namespace horti::tasks
