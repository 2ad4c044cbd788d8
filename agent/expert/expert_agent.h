#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "harness/perception/occupancy_grid.h"
#include "harness/tools/tool_registry.h"
#include "tasks/judge.h"
#include "tasks/task.h"

namespace horti::control {
class ArmController;
}
namespace horti::sim {
class World;
}

namespace horti::expert {

// Settings of the scripted expert. Distances are from the base centre to a plant's stem, in the
// floor plane.
struct ExpertOptions {
  // Where the expert stops to photograph a plant: the free, conflict-free pose facing the stem
  // whose distance is nearest to `preferred_stem_distance_m` (the tip camera then starts about
  // 0.4 m from the stem, in front of the near side of the canopy), searched between the limits.
  double preferred_stem_distance_m = 0.65;
  double min_stem_distance_m = 0.45;
  double max_stem_distance_m = 0.95;  // must stay below the judge's reach radius
  // Close-up distance of the tip camera to a target: the farthest (within the limits) at which its
  // silhouette, estimated from its geoms' shapes, meets this many times the judge's minimum span
  // and visible share of the image, and covers at least `closeup_share` of it (a close-up well
  // inside every framing rule, as an operator frames one).
  double standoff_margin = 2.0;
  double closeup_share = 0.06;
  double min_standoff_m = 0.07;
  double max_standoff_m = 0.35;
  // Photos of one target that fail the judge before the expert picks another target.
  int captures_per_target = 2;
  // Runs in every dry run at another base pose, with the scratch robot moved there. For tests: it
  // may throw, to show that a failed trial leaves the episode's world as it was.
  std::function<void()> on_trial;
  // The judge's thresholds, which the expert's plans rely on: give it the runner's.
  tasks::JudgeOptions judge;
  // Throws InputError naming the first bad field and its value.
  void Validate() const;
};

// What the expert reads during an episode: the task, the judge's state (privileged: the expert is
// the reference operator) and the tool context (the world's ground truth, the map, the last tip
// frame and the captures). All owned by the episode runner.
struct ExpertView {
  const tasks::Task& task;
  const tasks::Judge& judge;
  const tools::ToolContext& tools;
};

// The expert's planning copy of one worker's world: a scratch world (sharing the compiled model
// with the episode's) and an arm controller on it over the map's octree. Kept across episodes,
// like the episode's own arm controller, because parsing the octree is the costliest part of
// setting one up; rebuilt when the world or map it copies changes. Not thread-safe.
class ExpertWorkspace {
 public:
  ExpertWorkspace();
  ~ExpertWorkspace();
  ExpertWorkspace(const ExpertWorkspace&) = delete;
  ExpertWorkspace& operator=(const ExpertWorkspace&) = delete;

  // The scratch world, its state set to `view`'s world now, and its arm controller.
  sim::World& SyncedWorld(const ExpertView& view);
  control::ArmController& Arm();
  // Sets the scratch world's state back to the episode's world.
  void Resync();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One stop of the expert's route: the base pose from which it photographs one plant.
struct ExpertStop {
  int navigation = -1;  // the navigation subgoal (index into Task::navigation) the stop serves
  int plant_id = -1;
  double x_m = 0, y_m = 0, yaw_deg = 0;  // base pose, facing the stem
  double grid_path_m = 0;                // grid shortest path from the previous stop (or the start)
};

struct ExpertRoute {
  std::vector<ExpertStop> stops;  // in visiting order
  double grid_path_m = 0;         // sum of the stops' grid paths
  int unserved = 0;  // navigation subgoals no stop serves (0 when the task is feasible)
};

// The route the expert drives from the robot's current pose, given the judge's current state: one
// stop per navigation subgoal still to serve (pending, or skipped with inspections pending), on
// distinct plants that the judge accepts for it and that carry enough distinct targets of every
// pending inspection (tasks::TargetInventory). Among all assignments of plants and approach poses
// (up to four per plant, one per side) and all visiting orders it returns the one with the
// shortest total path on `planning_grid` (8-connected grid distances plus knight moves, cutting
// no occupied corner), where at every stop the judge's own binding rule (the first pending
// navigation subgoal in order with an accepted, unbound plant within reach and in front; the
// nearest such plant) binds the stop's plant to the stop's subgoal. With `exhaustive` false the
// search prunes with bounds (same result, faster). Serves as many subgoals as possible when not
// all can be served. Deterministic.
ExpertRoute PlanExpertRoute(const ExpertView& view, const perception::OccupancyGrid& planning_grid,
                            const ExpertOptions& options = {}, bool exhaustive = false);

// The privileged reference operator (the paper's human baseline, and the reference path for SPL):
// it reads the task, the judge's state, the world's ground truth and the tip-camera frames of
// `view`, and acts only through tool calls (each with a `reasoning` argument, valid for the
// schemas of the episode's mode, "polar" or "robot_centric"). It drives along PlanExpertRoute,
// turns to face each plant, and for each inspection picks an unused target of the right part and
// attribute that a ray test shows unoccluded from a close-up camera pose, then takes the arm to
// scanning, captures, centres the tip camera on it (center_tip_camera_on_target_point at a pixel
// whose depth point has the target's image-plane offset), steps forward or backward to the
// close-up distance and captures again; a capture the judge rejects is corrected once, then
// another target is tried. It follows skip notices (the judge's state tells it what is left) and
// declares done when nothing is left. Every arm sequence it sends is first dry-run on a scratch
// copy of the world with its own arm controller (same octree, same planning budget as the tool) and
// the tip camera's view ray-cast, and so is the route's next stop before it drives there (a stop
// without a predicted photo of its plant's first inspection, or a plant whose further inspections
// have none, is replaced by the next best); stops are poses where the base can turn a full circle,
// so it can always leave them. Planning and trial moves run on the workspace's scratch world only:
// the episode's world, arm controller and warnings see only the calls the agent makes.
// A call it observes that is not the one it proposed (a client that overrode it: the flawed mock
// models of harness/episode/expert_flaws.h) drops the plans in progress, and it plans again from
// the world and the judge's state as they are. Deterministic. `view` must outlive the agent.
// `workspace` may be shared by the agents of consecutive episodes of one worker (nullptr: the
// agent makes its own).
std::unique_ptr<agent::Agent> MakeExpertAgent(const ExpertView& view, ExpertOptions options = {},
                                              std::shared_ptr<ExpertWorkspace> workspace = nullptr);

}  // namespace horti::expert
