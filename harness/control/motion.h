#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "harness/control/navigation.h"
#include "harness/perception/occupancy_grid.h"
#include "harness/sim/world.h"

namespace horti::control {

// How the base moves. The robot moves kinematically in small steps; every intermediate pose is
// checked against the true scene with scenes::PoseConflict (the chassis rectangle against walls,
// tables and plant stem zones).
struct ExecutionOptions {
  double step_m = 0.03;      // translation step (m)
  double turn_step_deg = 3;  // rotation step (degrees)
  // Heading to turn to at the end of FollowPath (degrees, counter-clockwise from +x); when unset
  // the robot ends facing along the last segment.
  std::optional<double> final_yaw_deg;

  // Throws InputError naming the first bad field and its value.
  void Validate() const;
};

enum class MotionStatus {
  kOk,           // the motion completed
  kGoalSnapped,  // Navigate only: completed, to the nearest reachable free point of the goal
  kBlocked,      // stopped at the last conflict-free pose before a collision
  kRefused,      // not started: the arm is not in the "home" configuration
  kUnreachable,  // Navigate only: no path (see PlanStatus); the robot did not move
};

// "ok", "goal_snapped", "blocked", "refused", "unreachable".
const char* MotionStatusName(MotionStatus status);

struct MotionResult {
  MotionStatus status = MotionStatus::kOk;
  std::string message;       // plain English with the numbers, for an agent to read
  sim::BasePose final_pose;  // where the robot is now
  double traveled_m = 0;   // translation driven (turning in place adds nothing): SPL's path length
  double rotated_deg = 0;  // total absolute rotation

  bool ok() const { return status == MotionStatus::kOk || status == MotionStatus::kGoalSnapped; }
};

// Whether the arm is in the "home" configuration (every joint within 1e-6 rad), which every base
// motion requires.
bool ArmIsHome(const sim::World& world);

// Drives the base through `path` (world x-y points, m): for each point in turn it rotates in place
// to face it, then drives straight to it. Points closer than 1 mm to the robot are skipped, so the
// path may start at the robot's position. Ends facing the last segment, or options.final_yaw_deg.
// Turns go the shorter way unless that way collides and the other does not.
MotionResult FollowPath(sim::World& world, const std::vector<Eigen::Vector2d>& path,
                        const ExecutionOptions& options = {});

// Rotates in place by `angle_deg` (positive = counter-clockwise/left), collision-checked at every
// step.
MotionResult RotateInPlace(sim::World& world, double angle_deg,
                           const ExecutionOptions& options = {});

// Drives straight along the current heading by `distance_m` (negative = backwards),
// collision-checked at every step.
MotionResult DriveForward(sim::World& world, double distance_m,
                          const ExecutionOptions& options = {});

// Plans from the robot's position to `goal` on `inflated` (see PlanPath) and follows the path.
// kUnreachable (the robot does not move) when there is no plan; kGoalSnapped when it drove to a
// snapped goal; the message says both what was planned and what was driven.
MotionResult Navigate(sim::World& world, const perception::OccupancyGrid& inflated,
                      const Eigen::Vector2d& goal, const PlannerOptions& planner = {},
                      const ExecutionOptions& execution = {});

}  // namespace horti::control
