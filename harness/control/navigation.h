#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "harness/perception/occupancy_grid.h"

namespace horti::control {

// How PlanPath treats a start or goal that is not free space.
struct PlannerOptions {
  double start_escape_m = 0.3;   // a start that is not free may move this far to a free cell
  double max_goal_snap_m = 1.5;  // a goal that is not free may move this far to a free cell

  // Throws InputError naming the first bad field and its value.
  void Validate() const;
};

enum class PlanStatus {
  kOk,            // a path from start to the goal
  kGoalSnapped,   // the goal was not free: a path to the nearest reachable free point (goal_used)
  kUnreachable,   // no path: the goal is off the grid, enclosed, or too far from free space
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

// Plans a near-shortest collision-free path for the robot's centre over `inflated` (an occupancy
// grid already dilated by the robot's radius, e.g. SemanticMap::inflated): only kFree cells are
// valid, unknown cells count as blocked. The straight segment when it is free; otherwise A* over
// the cells with 16 moves (the 8 neighbours and the 8 knight's moves, each allowed only when every
// cell its segment touches is free), whose shortest cell path is at most 2.7% longer than a
// straight line; then the cell centres are shortened greedily to the farthest point each kept
// point sees, and each corner is pulled towards the obstacle it wraps (within its own cell). Every
// segment crosses only free cells (SegmentIsFree; a segment from an escaped start is exempt, since
// it leaves an occupied cell by design). Measured within 2% of the shortest path on the same grid
// (`horti-bench nav bench`, docs/performance.md). A goal whose cell is not free is replaced by the
// nearest free cell (centre) connected to the start (kGoalSnapped); a free goal that is not
// connected to the start is kUnreachable. Uses no randomness: the same inputs give the same
// waypoints, bit for bit; thread-safe. Throws InputError when `options` is invalid.
PlanResult PlanPath(const perception::OccupancyGrid& inflated, const Eigen::Vector2d& start,
                    const Eigen::Vector2d& goal, const PlannerOptions& options = {});

// Whether the straight segment a-b crosses only kFree cells of `grid`. Exact: walks every cell the
// segment passes through (not samples along it); through a cell corner it touches all four cells
// there. PlanPath and GridDistance check every segment with this, so no sampling step can let a
// path clip an obstacle.
bool SegmentIsFree(const perception::OccupancyGrid& grid, const Eigen::Vector2d& a,
                   const Eigen::Vector2d& b);

// Polyline length (m).
double PathLength(const std::vector<Eigen::Vector2d>& points);

}  // namespace horti::control
