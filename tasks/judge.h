#pragma once

#include <optional>
#include <string>
#include <vector>

#include "scenes/scene.h"
#include "tasks/task.h"

namespace horti::tasks {

// Thresholds of the automatic judge. Defaults follow the paper's notion of "a close-up photo of
// the target": the target fills a visible share of the image near its centre.
struct JudgeOptions {
  double reach_radius_m = 1.0;       // base centre to plant stem, in the floor plane
  double front_half_angle_deg = 45;  // the plant must lie within this angle of the heading
  double min_area_fraction = 0.03;   // target pixels / image pixels
  double central_fraction = 0.6;     // the target's centroid must lie in the middle 60% (w and h)
  // Throws InputError naming `source` and the field for a value out of range.
  void Validate(const std::string& source) const;
};

// One object seen in a tip-camera capture, from the segmentation (ground truth).
struct CaptureObject {
  int object_id = -1;
  int plant_id = -1;
  std::string part;  // scenes::PartName
  std::string color, ripeness;
  int cluster_id = -1;
  int pixels = 0;
  double centroid_dx_px = 0, centroid_dy_px = 0;  // mask centroid minus image centre
};

struct CaptureTruth {
  int width = 0, height = 0;
  std::vector<CaptureObject> objects;
};

struct BasePose {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

struct SubgoalState {
  enum class Status { kPending, kAchieved, kSkipped };
  Status status = Status::kPending;
  int step = -1;       // the step that achieved or skipped it
  int plant_id = -1;   // navigation: the bound plant; inspection: the plant photographed
  std::string target;  // inspection: the object that achieved it ("object 412", "cluster 17")
};
const char* SubgoalStatusName(SubgoalState::Status status);

// What one step changed.
struct StepVerdict {
  std::vector<int> achieved;   // indices into Judge::order()
  std::optional<int> current;  // the first pending subgoal after this step, if any
};

// Judges one episode online, from ground truth, deterministically:
// - navigation subgoal: reached at a step whose final base pose is within reach of a plant of the
//   required crop that the selector accepts and no other subgoal has bound, with the plant in
//   front; the nearest such plant binds. At most one navigation subgoal binds per step (the first
//   pending one in order that has a candidate).
// - inspection subgoal: achieved by a tip capture, taken while its plant is bound, in which a
//   target of the required part and attribute on that plant covers at least min_area_fraction of
//   the image with its centroid in the central region. Fruit, leaves and stems are single objects;
//   a fruit cluster is the union of its fruits, a lettuce head the union of its core and leaves.
//   A target counts once, and a capture achieves at most one inspection (the current subgoal
//   first, then in order). The inspections of a skipped navigation subgoal can still be achieved
//   on any plant that subgoal would have accepted; that plant then binds to it.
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

  // Plants a navigation subgoal accepts (crop and selector; ignores bindings), by plant id.
  std::vector<int> AcceptedPlants(int navigation) const;
  // Why a capture does or does not achieve inspection `inspection` on plant `plant_id`: "" when
  // it would (ignoring whether the target was used before), else the reason. For documentation and
  // diagnostics.
  std::string Assess(const CaptureTruth& capture, int inspection, int plant_id) const;

 private:
  struct Target {
    std::string key;
    int pixels = 0;
    double dx = 0, dy = 0;
    std::string color, ripeness;
  };
  std::vector<Target> TargetsOf(const CaptureTruth& capture, const std::string& part,
                                int plant_id) const;
  bool TryBindNavigation(int step, const BasePose& base, std::vector<int>& achieved);
  bool TryInspection(int step, const CaptureTruth& capture, std::vector<int>& achieved);
  bool PlantFree(int plant_id, int except_navigation) const;
  bool RowFree(int plant_id, int navigation) const;
  int OrderIndexOf(SubgoalRef::Kind kind, int index) const;

  Task task_;
  const scenes::SceneMetadata& metadata_;
  JudgeOptions options_;
  std::vector<SubgoalRef> order_;
  std::vector<SubgoalState> states_;
  std::vector<std::vector<int>> accepted_;  // per navigation subgoal
  std::vector<int> nav_plant_;              // bound plant per navigation subgoal (-1: none)
  std::vector<std::string> used_targets_;
};

}  // namespace horti::tasks
