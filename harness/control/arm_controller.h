#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "harness/perception/occupancy_octree.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

namespace horti::control {

// Directions of move_tip_camera, in the tip camera's own frame (image up/down/left/right, forward =
// along the optical axis).
enum class TipDirection { kUp, kDown, kLeft, kRight, kForward, kBackward };
std::optional<TipDirection> ParseTipDirection(const std::string& name);

// The outcome of an arm motion. kPartial: the full motion was impossible (reach, joint limits,
// collision) and the arm moved as far as it safely could in that direction; the message says why.
struct ArmResult {
  enum class Status { kOk, kPartial, kFailed };
  Status status = Status::kOk;
  std::string message;
  double moved_m = 0;             // how far the tip camera moved
  double remaining_error_px = 0;  // CenterOn: distance of the target from the image centre after
  bool planned = false;  // the motion followed a joint-space path planned around an obstacle
  // Every arm configuration the motion passed through, checked and collision-free, in order
  // (start excluded): the executed joint trajectory.
  std::vector<std::array<double, 6>> trajectory;
  bool ok() const { return status == Status::kOk; }
};

// What the arm's links are checked against.
struct ArmObstacles {
  enum class Kind {
    // The map's octree: what the robot perceived (every occupied voxel is an obstacle). What the
    // tools use.
    kOctree,
    // The scene's true rigid parts (main stems, fruit, walls, tables; leaves and thin stems give
    // way): for tests and benchmarks that leave perception out.
    kTrueScene,
  };
  Kind kind = Kind::kOctree;
  const perception::OccupancyOctree* octree = nullptr;  // kOctree: outlives the controller

  static ArmObstacles Octree(const perception::OccupancyOctree& octree) {
    return {Kind::kOctree, &octree};
  }
  static ArmObstacles TrueScene() { return {Kind::kTrueScene, nullptr}; }
};

struct ArmOptions {
  // Poses along a motion are checked at most this far apart (tip travel, joint angle).
  double check_step_m = 0.01;
  double check_step_rad = 0.02;
  // Joint-space planning (OMPL RRT-Connect over the six joints within their limits) when the
  // straight joint-space line to a collision-free goal collides. Bounded by planner iterations,
  // not time, so that the same inputs give the same path.
  bool plan_around_obstacles = true;
  int planner_iterations = 1000;
  int shortcut_attempts = 50;
  uint32_t planner_seed = 1;
  // Throws InputError naming the field and value.
  void Validate() const;
};

// Moves the arm kinematically with damped-least-squares inverse kinematics on MuJoCo's Jacobians,
// within joint limits, checking every intermediate pose (about every centimetre of tip motion) for
// collisions with FCL: the arm's links against the obstacles (see ArmObstacles) and against the
// robot's own base. Octree checks ignore voxels inside the space the robot's body takes with the
// arm at home (the robot stands there, so they are mapping errors) and keep the floor. Not
// thread-safe; one per World. Planning reseeds OMPL's process-wide seed generator.
class ArmController {
 public:
  ArmController(sim::World& world, const ArmObstacles& obstacles, const ArmOptions& options = {});
  ~ArmController();
  ArmController(const ArmController&) = delete;
  ArmController& operator=(const ArmController&) = delete;

  // Moves the tip camera `step_m` along `direction` keeping its orientation (move_tip_camera's step
  // is tools::kTipStepM).
  ArmResult MoveTip(TipDirection direction, double step_m);
  // Moves the tip camera so that the point seen at pixel (u, v) of `tip` (a tip-camera frame with
  // depth, taken at the current arm pose) comes to the image centre at the same distance. When
  // the straight joint-space motion to the solution collides, plans around the obstacle.
  ArmResult CenterOn(const sim::Frame& tip, double u, double v);
  // Moves to a named configuration ("home", "scanning"): a straight line in joint space, or a
  // planned path when that collides.
  ArmResult GoToConfiguration(const std::string& name);
  // Moves to `goal` (clamped to the joint limits) as GoToConfiguration does; `what` names the
  // motion in the message.
  ArmResult GoToJoints(const std::array<double, 6>& goal, const std::string& what);

  // Why the current pose collides ("" when it does not).
  std::string CollisionAtCurrentPose() const;

  // Planned paths (and failed searches) are remembered by base pose, start and goal, and a repeat
  // gets the same answer without searching. This drops them, for benchmarks that time the search.
  void ForgetPlans();
  // How many planned paths and failed searches are remembered.
  size_t remembered_plans() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horti::control
