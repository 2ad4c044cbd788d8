#include "tasks/judge.h"

#include <algorithm>

#include "core/error.h"
#include "core/text_format.h"
#include "tasks/plant_selection.h"

namespace horti::tasks {

using Status = SubgoalState::Status;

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

bool Judge::GroupOpen(int navigation) const {
  std::vector<char> resolved(states_.size());
  for (size_t i = 0; i < states_.size(); ++i) resolved[i] = states_[i].status != Status::kPending;
  return tasks::GroupOpen(task_, resolved, navigation);
}

bool Judge::RepeatsCountedCapture(const CapturePose& pose) const {
  return std::any_of(counted_poses_.begin(), counted_poses_.end(),
                     [&](const CapturePose& p) { return SameCapturePose(p, pose, options_); });
}

bool Judge::TryBindNavigation(int step, const BasePose& base, std::vector<int>& achieved) {
  std::vector<char> pending(task_.navigation.size());
  for (int n = 0; n < static_cast<int>(pending.size()); ++n) {
    pending[n] =
        states_[OrderIndexOf(SubgoalRef::Kind::kNavigation, n)].status == Status::kPending &&
        GroupOpen(n);
  }
  const std::optional<Binding> binding =
      BindingAt(task_, metadata_, accepted_, nav_plant_, pending, base, options_);
  if (!binding) return false;
  const int idx = OrderIndexOf(SubgoalRef::Kind::kNavigation, binding->navigation);
  nav_plant_[binding->navigation] = binding->plant_id;
  states_[idx] = {Status::kAchieved, step, binding->plant_id, ""};
  achieved.push_back(idx);
  return true;
}

std::string Judge::Assess(const CaptureTruth& capture, int inspection, int plant_id) const {
  const InspectionSubgoal& insp = task_.inspection.at(inspection);
  const std::vector<CaptureTarget> targets = CaptureTargets(capture, insp.part, plant_id);
  std::string part = insp.part;
  std::replace(part.begin(), part.end(), '_', ' ');
  if (targets.empty()) return "no " + part + " of plant " + std::to_string(plant_id) + " in view";
  std::string reason;
  for (const CaptureTarget& t : targets) {
    const TargetFault fault =
        AssessTarget(t, insp.attribute, capture.width, capture.height, options_);
    if (fault == TargetFault::kNone) return "";
    if (fault == TargetFault::kAttribute) {
      if (reason.empty()) {
        reason = "the " + part + " in view is " + (t.color.empty() ? "?" : t.color) + "/" +
                 (t.ripeness.empty() ? "?" : t.ripeness) + ", not " + insp.attribute;
      }
      continue;
    }
    const Framing f = FramingOf(t, capture.width, capture.height);
    return "the " + part + " is " + TargetFaultText(fault) + " (" +
           FormatNumber(100 * f.in_frame, 0) + "% of it in the frame, " +
           FormatNumber(100 * f.unoccluded, 0) + "% of that unhidden, " +
           FormatNumber(100 * f.extent, 0) + "% of the image's side, centroid " +
           FormatNumber(t.dx, 0) + ", " + FormatNumber(t.dy, 0) + " px from the centre)";
  }
  return reason;
}

std::vector<int> Judge::InspectablePlants(int idx) const {
  const int n = task_.inspection[order_[idx].index].navigation;
  const Status nav_status = states_[OrderIndexOf(SubgoalRef::Kind::kNavigation, n)].status;
  if (nav_status == Status::kPending) return {};
  if (nav_status == Status::kAchieved || nav_plant_[n] >= 0) return {nav_plant_[n]};
  // A skipped navigation subgoal that bound nothing: any free plant it would have accepted.
  std::vector<int> plants;
  for (int p : accepted_[n]) {
    if (PlantFree(nav_plant_, p, n) && RowFree(task_, metadata_, nav_plant_, p, n)) {
      plants.push_back(p);
    }
  }
  return plants;
}

bool Judge::TryInspection(int step, const CaptureTruth& capture, std::vector<int>& achieved) {
  if (capture.width <= 0 || capture.height <= 0) return false;
  if (capture.pose && RepeatsCountedCapture(*capture.pose)) return false;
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
  for (int idx : candidates) {
    const InspectionSubgoal& insp = task_.inspection[order_[idx].index];
    if (!GroupOpen(insp.navigation)) continue;
    for (int plant_id : InspectablePlants(idx)) {
      for (const CaptureTarget& t : CaptureTargets(capture, insp.part, plant_id)) {
        if (std::find(used_targets_.begin(), used_targets_.end(), t.key) != used_targets_.end()) {
          continue;
        }
        if (AssessTarget(t, insp.attribute, capture.width, capture.height, options_) !=
            TargetFault::kNone) {
          continue;
        }
        used_targets_.push_back(t.key);
        if (capture.pose) counted_poses_.push_back(*capture.pose);
        nav_plant_[insp.navigation] = plant_id;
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
