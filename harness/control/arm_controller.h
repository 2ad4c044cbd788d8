#pragma once

#include <memory>
#include <optional>
#include <string>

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
  bool ok() const { return status == Status::kOk; }
};

// Moves the arm kinematically with damped-least-squares inverse kinematics on MuJoCo's Jacobians,
// within joint limits, checking every intermediate pose (about every centimetre of tip motion) for
// collisions with FCL: the arm's links against the scene's rigid parts (main stems, fruit, walls,
// tables; leaves and thin stems are treated as soft and may be brushed) and against the robot's own
// base. Not thread-safe; one per World.
class ArmController {
 public:
  explicit ArmController(sim::World& world);
  ~ArmController();
  ArmController(const ArmController&) = delete;
  ArmController& operator=(const ArmController&) = delete;

  // Moves the tip camera `step_m` along `direction` keeping its orientation.
  ArmResult MoveTip(TipDirection direction, double step_m = 0.05);
  // Moves the tip camera so that the point seen at pixel (u, v) of `tip` (a tip-camera frame with
  // depth, taken at the current arm pose) comes to the image centre at the same distance.
  ArmResult CenterOn(const sim::Frame& tip, double u, double v);
  // Moves to a named configuration ("home", "scanning") along a straight line in joint space.
  ArmResult GoToConfiguration(const std::string& name);

  // Why the current pose collides ("" when it does not).
  std::string CollisionAtCurrentPose() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horti::control
