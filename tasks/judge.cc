#include "tasks/judge.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/text_format.h"
#include "tasks/plant_selection.h"

namespace horti::tasks {
namespace {

using Status = SubgoalState::Status;

double WrapDeg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

}  // namespace

void JudgeOptions::Validate(const std::string& source) const {
  auto check = [&](bool ok, const char* field, double value, const char* range) {
    if (!ok) {
      throw InputError(source, field,
                       std::string("must be ") + range + ", got " + FormatNumber(value));
    }
  };
  check(reach_radius_m > 0 && reach_radius_m <= 5, "reach_radius_m", reach_radius_m, "in (0, 5]");
  check(front_half_angle_deg > 0 && front_half_angle_deg <= 180, "front_half_angle_deg",
        front_half_angle_deg, "in (0, 180]");
  check(min_area_fraction >= 0 && min_area_fraction < 1, "min_area_fraction", min_area_fraction,
        "in [0, 1)");
  check(central_fraction > 0 && central_fraction <= 1, "central_fraction", central_fraction,
        "in (0, 1]");
}

const char* SubgoalStatusName(SubgoalState::Status status) {
  switch (status) {
    case Status::kPending:
      return "pending";
    case Status::kAchieved:
      return "achieved";
    case Status::kSkipped:
      return "skipped";
  }
  HORTI_UNREACHABLE("bad subgoal status");
}

Judge::Judge(Task task, const scenes::SceneMetadata& metadata, JudgeOptions options)
    : task_(std::move(task)), metadata_(metadata), options_(options) {
  order_ = SubgoalOrder(task_);
  states_.resize(order_.size());
  for (const auto& nav : task_.navigation)
    accepted_.push_back(tasks::AcceptedPlants(nav, metadata));
  nav_plant_.assign(task_.navigation.size(), -1);
}

std::optional<int> Judge::Current() const {
  for (int i = 0; i < static_cast<int>(states_.size()); ++i) {
    if (states_[i].status == Status::kPending) return i;
  }
  return std::nullopt;
}

int Judge::achieved_count() const {
  return static_cast<int>(std::count_if(states_.begin(), states_.end(), [](const SubgoalState& s) {
    return s.status == Status::kAchieved;
  }));
}

double Judge::Completion() const {
  return order_.empty() ? 0.0 : static_cast<double>(achieved_count()) / order_.size();
}

std::vector<int> Judge::AcceptedPlants(int navigation) const { return accepted_.at(navigation); }

int Judge::OrderIndexOf(SubgoalRef::Kind kind, int index) const {
  for (int i = 0; i < static_cast<int>(order_.size()); ++i) {
    if (order_[i].kind == kind && order_[i].index == index) return i;
  }
  HORTI_UNREACHABLE("subgoal not in order");
}

void Judge::Skip(int index, int step) {
  HORTI_CHECK(index >= 0 && index < static_cast<int>(states_.size()), "subgoal out of range");
  HORTI_CHECK(states_[index].status == Status::kPending, "only a pending subgoal can be skipped");
  states_[index].status = Status::kSkipped;
  states_[index].step = step;
}

bool Judge::PlantFree(int plant_id, int except_navigation) const {
  for (int n = 0; n < static_cast<int>(nav_plant_.size()); ++n) {
    if (n != except_navigation && nav_plant_[n] == plant_id) return false;
  }
  return true;
}

bool Judge::RowFree(int plant_id, int navigation) const {
  if (!task_.navigation[navigation].selector.different_row) return true;
  const scenes::PlantInfo* plant = FindPlant(metadata_, plant_id);
  for (int n = 0; n < static_cast<int>(nav_plant_.size()); ++n) {
    if (n == navigation || nav_plant_[n] < 0 || !task_.navigation[n].selector.different_row) {
      continue;
    }
    if (FindPlant(metadata_, nav_plant_[n])->row_id == plant->row_id) return false;
  }
  return true;
}

bool Judge::TryBindNavigation(int step, const BasePose& base, std::vector<int>& achieved) {
  for (int n = 0; n < static_cast<int>(task_.navigation.size()); ++n) {
    const int idx = OrderIndexOf(SubgoalRef::Kind::kNavigation, n);
    if (states_[idx].status != Status::kPending) continue;
    int best = -1;
    double best_d = 1e9;
    for (int plant_id : accepted_[n]) {
      if (!PlantFree(plant_id, n) || !RowFree(plant_id, n)) continue;
      const scenes::PlantInfo* p = FindPlant(metadata_, plant_id);
      const double dx = p->position_W.x() - base.x_m, dy = p->position_W.y() - base.y_m;
      const double d = std::hypot(dx, dy);
      if (d > options_.reach_radius_m) continue;
      const double bearing = std::atan2(dy, dx) * 180.0 / M_PI;
      if (std::abs(WrapDeg(bearing - base.yaw_deg)) > options_.front_half_angle_deg) continue;
      if (d < best_d) {
        best_d = d;
        best = plant_id;
      }
    }
    if (best < 0) continue;
    nav_plant_[n] = best;
    states_[idx] = {Status::kAchieved, step, best, ""};
    achieved.push_back(idx);
    return true;
  }
  return false;
}

std::vector<Judge::Target> Judge::TargetsOf(const CaptureTruth& capture, const std::string& part,
                                            int plant_id) const {
  std::vector<Target> out;
  if (part == "fruit_cluster" || part == "lettuce_head") {
    // Union of the cluster's members: fruits for a cluster, core and leaves for a lettuce head.
    struct Acc {
      int pixels = 0, largest = 0;
      double sx = 0, sy = 0;
      bool has_core = false;
      std::string color, ripeness;
    };
    std::map<int, Acc> clusters;
    for (const auto& o : capture.objects) {
      if (o.plant_id != plant_id || o.cluster_id < 0) continue;
      const bool member = part == "fruit_cluster" ? o.part == "fruit"
                                                  : (o.part == "lettuce_head" || o.part == "leaf");
      if (!member) continue;
      Acc& a = clusters[o.cluster_id];
      a.pixels += o.pixels;
      a.sx += o.centroid_dx_px * o.pixels;
      a.sy += o.centroid_dy_px * o.pixels;
      if (o.part == "lettuce_head") a.has_core = true;
      if (o.part == "fruit" && o.pixels > a.largest) {
        // A cluster takes the colour and ripeness of its most visible fruit.
        a.largest = o.pixels;
        a.color = o.color;
        a.ripeness = o.ripeness;
      }
    }
    for (const auto& [id, a] : clusters) {
      if (part == "lettuce_head" && !a.has_core) continue;
      out.push_back({"cluster " + std::to_string(id), a.pixels, a.sx / a.pixels, a.sy / a.pixels,
                     a.color, a.ripeness});
    }
  } else {
    for (const auto& o : capture.objects) {
      if (o.plant_id != plant_id || o.part != part) continue;
      out.push_back({"object " + std::to_string(o.object_id), o.pixels, o.centroid_dx_px,
                     o.centroid_dy_px, o.color, o.ripeness});
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Target& a, const Target& b) { return a.pixels > b.pixels; });
  return out;
}

std::string Judge::Assess(const CaptureTruth& capture, int inspection, int plant_id) const {
  const InspectionSubgoal& insp = task_.inspection.at(inspection);
  const std::vector<Target> targets = TargetsOf(capture, insp.part, plant_id);
  std::string part = insp.part;
  std::replace(part.begin(), part.end(), '_', ' ');
  if (targets.empty()) return "no " + part + " of plant " + std::to_string(plant_id) + " in view";
  const double image_px = static_cast<double>(capture.width) * capture.height;
  const double half_w = 0.5 * options_.central_fraction * capture.width;
  const double half_h = 0.5 * options_.central_fraction * capture.height;
  std::string reason;
  for (const Target& t : targets) {
    if (!AttributeMatches(insp.attribute, t.color, t.ripeness)) {
      if (reason.empty()) {
        reason = "the " + part + " in view is " + (t.color.empty() ? "?" : t.color) + "/" +
                 (t.ripeness.empty() ? "?" : t.ripeness) + ", not " + insp.attribute;
      }
      continue;
    }
    const double share = t.pixels / image_px;
    if (share < options_.min_area_fraction) {
      return "the " + part + " covers " + FormatNumber(100 * share, 1) + "% of the image (needs " +
             FormatNumber(100 * options_.min_area_fraction, 1) + "%)";
    }
    if (std::abs(t.dx) > half_w || std::abs(t.dy) > half_h) {
      return "the " + part + " is off-centre (centroid " + FormatNumber(t.dx, 0) + ", " +
             FormatNumber(t.dy, 0) + " px from the centre)";
    }
    return "";
  }
  return reason;
}

bool Judge::TryInspection(int step, const CaptureTruth& capture, std::vector<int>& achieved) {
  if (capture.width <= 0 || capture.height <= 0) return false;
  // Candidates: the current subgoal first, then every other pending inspection in order.
  std::vector<int> candidates;
  if (auto cur = Current(); cur && order_[*cur].kind == SubgoalRef::Kind::kInspection) {
    candidates.push_back(*cur);
  }
  for (int i = 0; i < static_cast<int>(order_.size()); ++i) {
    if (order_[i].kind == SubgoalRef::Kind::kInspection && states_[i].status == Status::kPending &&
        (candidates.empty() || candidates.front() != i)) {
      candidates.push_back(i);
    }
  }
  const double image_px = static_cast<double>(capture.width) * capture.height;
  const double half_w = 0.5 * options_.central_fraction * capture.width;
  const double half_h = 0.5 * options_.central_fraction * capture.height;
  for (int idx : candidates) {
    const InspectionSubgoal& insp = task_.inspection[order_[idx].index];
    const int n = insp.navigation;
    const int nav_idx = OrderIndexOf(SubgoalRef::Kind::kNavigation, n);
    std::vector<int> plants;
    if (states_[nav_idx].status == Status::kAchieved) {
      plants = {nav_plant_[n]};
    } else if (states_[nav_idx].status == Status::kSkipped) {
      if (nav_plant_[n] >= 0) {
        plants = {nav_plant_[n]};
      } else {
        for (int p : accepted_[n]) {
          if (PlantFree(p, n) && RowFree(p, n)) plants.push_back(p);
        }
      }
    }
    for (int plant_id : plants) {
      for (const Target& t : TargetsOf(capture, insp.part, plant_id)) {
        if (std::find(used_targets_.begin(), used_targets_.end(), t.key) != used_targets_.end()) {
          continue;
        }
        if (!AttributeMatches(insp.attribute, t.color, t.ripeness)) continue;
        if (t.pixels / image_px < options_.min_area_fraction) continue;
        if (std::abs(t.dx) > half_w || std::abs(t.dy) > half_h) continue;
        used_targets_.push_back(t.key);
        nav_plant_[n] = plant_id;
        states_[idx] = {Status::kAchieved, step, plant_id, t.key};
        achieved.push_back(idx);
        return true;
      }
    }
  }
  return false;
}

StepVerdict Judge::Observe(int step, const BasePose& base, const CaptureTruth* capture) {
  StepVerdict verdict;
  TryBindNavigation(step, base, verdict.achieved);
  if (capture != nullptr) TryInspection(step, *capture, verdict.achieved);
  verdict.current = Current();
  return verdict;
}

}  // namespace horti::tasks
