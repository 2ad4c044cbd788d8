#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/vocabulary.h"
#include "scenes/scene.h"
#include "tasks/judge_rules.h"
#include "tasks/task.h"

namespace horti::tasks {

struct SubgoalState {
  using Status = SubgoalStatus;  // one name for the concept: core/vocabulary.h
  Status status = Status::kPending;
  int step = -1;       // the step that achieved or skipped it
  int plant_id = -1;   // navigation: the bound plant; inspection: the plant photographed
  std::string target;  // inspection: the object that achieved it ("object 412", "cluster 17")
};

// What one step changed.
struct StepVerdict {
  std::vector<int> achieved;   // indices into Judge::order()
  std::optional<int> current;  // the first pending subgoal after this step, if any
};

// Judges one episode online, from ground truth, deterministically:
// - navigation subgoal: reached at one plant at a time, the plant the robot faces at the end of a
//   step (FacedPlant: the nearest plant of any crop within reach and in front). It binds to the
//   first pending navigation subgoal in order that accepts it (crop and selector) and for which
//   it is free (no other subgoal holds it, rows stay distinct where asked); no other plant binds
//   at that pose, so a pose whose faced plant is bound already, or of another crop, binds nothing.
//   At most one navigation subgoal binds per step.
// - inspection subgoal: achieved by a tip capture, taken while its plant is bound, in which a
//   target of the required part and attribute on that plant is the photo's subject by the
//   framing rule of its part (JudgeOptions::framing, AssessTarget): drawn alone from the same
//   pose, enough of it lies inside the image and is not hidden, it spans enough of the image
//   without filling it, and its centroid lies in the central region. Fruit, leaves and stems are
//   single objects (a stem is all its segments); a fruit cluster is the union of its fruits, a
//   lettuce head the union of its core and leaves. A target counts once, and a capture achieves
//   at most one inspection (the current subgoal first, then in order). An image counts once too:
//   a capture taken from the pose of an earlier capture that achieved an inspection
//   (SameCapturePose: the same image again) achieves nothing. The inspections of a skipped
//   navigation subgoal can still be achieved on any plant that subgoal would have accepted; that
//   plant then binds to it.
// - order: in an ordered task (Task::ordered) a subgoal of navigation subgoal k's group (k and
//   its inspections) is achieved only once every subgoal before that group is resolved (achieved
//   or skipped); in an unordered task any pending subgoal may be achieved at any step.
class Judge {
 public:
  // `metadata` must outlive the judge. The task must have passed Validate().
  Judge(Task task, const scenes::SceneMetadata& metadata, JudgeOptions options = {});

  // Feeds the outcome of step `step` (1-based tool-call count): the base pose after the call and
  // the capture it took, if it was a tip capture.
  StepVerdict Observe(int step, const BasePose& base, const CaptureTruth* capture);

  // Marks subgoal order()[index] skipped (the early stop). Programmer error if it is not pending.
  void Skip(int index, int step);

  const Task& task() const { return task_; }
  const JudgeOptions& options() const { return options_; }
  const std::vector<SubgoalRef>& order() const { return order_; }
  const std::vector<SubgoalState>& states() const { return states_; }
  std::optional<int> Current() const;
  int achieved_count() const;
  bool AllAchieved() const { return achieved_count() == static_cast<int>(order_.size()); }
  bool AllResolved() const { return !Current().has_value(); }
  // Fraction of subgoals achieved (the paper's task completion, 0..1).
  double Completion() const;

  // Per navigation subgoal, the plant bound to it (-1: none): by reaching it, or by an achieved
  // inspection of a skipped one.
  const std::vector<int>& bound_plants() const { return nav_plant_; }
  // Plants a navigation subgoal accepts (crop and selector; ignores bindings), by plant id.
  std::vector<int> AcceptedPlants(int navigation) const;
  // Why a capture does or does not achieve inspection `inspection` on plant `plant_id`: "" when
  // it would (ignoring whether the target was used before), else the reason. For documentation and
  // diagnostics.
  std::string Assess(const CaptureTruth& capture, int inspection, int plant_id) const;
  // Whether the subgoals of navigation subgoal `navigation`'s group may be achieved now
  // (GroupOpen; always in an unordered task).
  bool GroupOpen(int navigation) const;
  // Whether a capture from `pose` would repeat one that achieved an inspection, and so achieve
  // nothing.
  bool RepeatsCountedCapture(const CapturePose& pose) const;

 private:
  bool TryBindNavigation(int step, const BasePose& base, std::vector<int>& achieved);
  bool TryInspection(int step, const CaptureTruth& capture, std::vector<int>& achieved);
  // Plants inspection `idx` (an index into order_) may be photographed on now.
  std::vector<int> InspectablePlants(int idx) const;
  int OrderIndexOf(SubgoalRef::Kind kind, int index) const;

  Task task_;
  const scenes::SceneMetadata& metadata_;
  JudgeOptions options_;
  std::vector<SubgoalRef> order_;
  std::vector<SubgoalState> states_;
  std::vector<std::vector<int>> accepted_;  // per navigation subgoal
  std::vector<int> nav_plant_;              // bound plant per navigation subgoal (-1: none)
  std::vector<std::string> used_targets_;
  std::vector<CapturePose> counted_poses_;  // of the captures that achieved an inspection
};

}  // namespace horti::tasks
