#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "harness/perception/occupancy_grid.h"

namespace horti::control {

// How PlanPath searches. Every limit is a count, never a wall-clock time, so that a plan depends
// only on its inputs.
struct PlannerOptions {
  uint64_t seed = 1;             // seeds OMPL's random generators (0 is mapped to 1, as OMPL does)
  int max_iterations = 20000;    // RRT-Connect iterations before giving up
  double start_escape_m = 0.3;   // a start that is not free may move this far to a free cell
  double max_goal_snap_m = 1.5;  // a goal that is not free may move this far to a free cell
  int shortcut_attempts = 200;   // PathSimplifier::shortcutPath attempts
  int smoothing_steps = 3;       // PathSimplifier::smoothBSpline steps (0: no smoothing)

  // Throws InputError naming the first bad field and its value.
  void Validate() const;
};

enum class PlanStatus {
  kOk,            // a path from start to the goal
  kGoalSnapped,   // the goal was not free: a path to the nearest reachable free point (goal_used)
  kUnreachable,   // no path: the goal is off the grid, enclosed, too far from free space, or the
                  // planner ran out of iterations
  kStartBlocked,  // the start is not free and no free cell lies within start_escape_m
};

// "ok", "goal_snapped", "unreachable", "start_blocked".
const char* PlanStatusName(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kUnreachable;
  std::string message;  // plain English with the numbers, for logs and for an agent to read
  // World-frame x-y points (m): the start as given, then the path, ending at goal_used. Empty when
  // no path was found.
  std::vector<Eigen::Vector2d> waypoints;
  double length_m = 0;                                  // polyline length of `waypoints`
  Eigen::Vector2d goal_used = Eigen::Vector2d::Zero();  // the goal the path ends at
  double goal_snap_m = 0;      // distance from the requested goal to goal_used
  bool start_escaped = false;  // the start was not free; waypoints[1] is the free cell escaped to
  double start_escape_m = 0;   // distance of that escape

  bool ok() const { return status == PlanStatus::kOk || status == PlanStatus::kGoalSnapped; }
};

// Plans a collision-free path for the robot's centre over `inflated` (an occupancy grid already
// dilated by the robot's radius, e.g. SemanticMap::inflated): only kFree cells are valid, unknown
// cells count as blocked. OMPL RRT-Connect in R^2 over the grid's bounds, then shortcutting and
// B-spline smoothing, then a dense check that every segment crosses only free cells (a segment from
// an escaped start is exempt, since it leaves an occupied cell by design). A goal whose cell is not
// free is replaced by the nearest free cell (centre) that is connected to the start (kGoalSnapped);
// a free goal that is not connected to the start is kUnreachable without running the planner.
// Deterministic: the same inputs give the same waypoints, bit for bit. Reseeds OMPL's process-wide
// seed generator and silences its console log, so it must not run concurrently with other OMPL
// users in the process. Throws InputError when `options` is invalid.
PlanResult PlanPath(const perception::OccupancyGrid& inflated, const Eigen::Vector2d& start,
                    const Eigen::Vector2d& goal, const PlannerOptions& options = {});

// Whether the straight segment a-b crosses only kFree cells of `grid`. Exact: walks every cell the
// segment passes through (not samples along it). The planner and the simplifier check motions with
// this, so their resolution is finer than any sampling.
bool SegmentIsFree(const perception::OccupancyGrid& grid, const Eigen::Vector2d& a,
                   const Eigen::Vector2d& b);

// Polyline length (m).
double PathLength(const std::vector<Eigen::Vector2d>& points);

}  // namespace horti::control
