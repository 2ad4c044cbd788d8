#include "harness/control/motion.h"

#include <cmath>

#include "core/error.h"
#include "core/text_format.h"
#include "scenes/robot_model.h"
#include "scenes/scene.h"

namespace horti::control {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Degrees in (-180, 180].
double WrapDeg(double a) {
  a = std::fmod(a, 360.0);
  if (a <= -180) a += 360;
  if (a > 180) a -= 360;
  return a;
}

std::string PoseText(const sim::BasePose& p) {
  return "(" + FormatNumber(p.x_m, 2) + ", " + FormatNumber(p.y_m, 2) + "), heading " +
         FormatNumber(p.yaw_deg, 1) + " deg";
}

// The moving state of one motion command: the pose reached so far and what it cost.
struct Progress {
  sim::BasePose pose;
  double traveled_m = 0;
  double rotated_deg = 0;
  std::optional<std::string> conflict;  // why the last attempted step was refused
};

// Rotates by `angle_deg` in steps; on a conflict stops at the last free heading.
void Rotate(const scenes::Scene& scene, double angle_deg, double step_deg, Progress& p) {
  const int n = static_cast<int>(std::ceil(std::abs(angle_deg) / step_deg - 1e-9));
  const double start = p.pose.yaw_deg;
  for (int i = 1; i <= n; ++i) {
    const double yaw = WrapDeg(start + angle_deg * i / n);
    if (auto c = scenes::PoseConflict(scene, p.pose.x_m, p.pose.y_m, yaw)) {
      p.conflict = "turning further would put the robot " + *c;
      return;
    }
    p.pose.yaw_deg = yaw;
    p.rotated_deg += std::abs(angle_deg) / n;
  }
}

// Whether a rotation by `angle_deg` from `p` is conflict-free all the way.
bool CanRotate(const scenes::Scene& scene, double angle_deg, double step_deg, const Progress& p) {
  Progress trial = p;
  Rotate(scene, angle_deg, step_deg, trial);
  return !trial.conflict;
}

// Drives `distance_m` along the current heading in steps; on a conflict stops at the last free
// position.
void Drive(const scenes::Scene& scene, double distance_m, double step_m, Progress& p) {
  const int n = static_cast<int>(std::ceil(std::abs(distance_m) / step_m - 1e-9));
  const double yaw = p.pose.yaw_deg * kPi / 180;
  const double x0 = p.pose.x_m, y0 = p.pose.y_m;
  for (int i = 1; i <= n; ++i) {
    const double d = distance_m * i / n;
    const double x = x0 + d * std::cos(yaw), y = y0 + d * std::sin(yaw);
    if (auto c = scenes::PoseConflict(scene, x, y, p.pose.yaw_deg)) {
      p.conflict = "driving further would put the robot " + *c;
      return;
    }
    p.pose.x_m = x;
    p.pose.y_m = y;
    p.traveled_m += std::abs(distance_m) / n;
  }
}

// Turns to `yaw_deg` the shorter way, or the longer way when only that one is free.
void TurnTo(const scenes::Scene& scene, double yaw_deg, double step_deg, Progress& p) {
  const double shorter = WrapDeg(yaw_deg - p.pose.yaw_deg);
  if (std::abs(shorter) < 1e-9) return;
  const double longer = shorter > 0 ? shorter - 360 : shorter + 360;
  if (!CanRotate(scene, shorter, step_deg, p) && CanRotate(scene, longer, step_deg, p)) {
    Rotate(scene, longer, step_deg, p);
  } else {
    Rotate(scene, shorter, step_deg, p);
  }
  // Land exactly on the requested heading, not on the sum of the steps.
  if (!p.conflict) p.pose.yaw_deg = WrapDeg(yaw_deg);
}

std::optional<MotionResult> RefuseUnlessHome(const sim::World& world) {
  if (ArmIsHome(world)) return std::nullopt;
  MotionResult r;
  r.status = MotionStatus::kRefused;
  r.final_pose = world.base_pose();
  r.message =
      "the base did not move: the arm is not in its home configuration; call "
      "set_joint_configuration with home_position first";
  return r;
}

MotionResult Finish(sim::World& world, const Progress& p, const std::string& done) {
  world.SetBasePose(p.pose);
  MotionResult r;
  r.final_pose = p.pose;
  r.traveled_m = p.traveled_m;
  r.rotated_deg = p.rotated_deg;
  if (p.conflict) {
    r.status = MotionStatus::kBlocked;
    r.message = "blocked after driving " + FormatNumber(p.traveled_m, 2) + " m and turning " +
                FormatNumber(p.rotated_deg, 1) + " deg: " + *p.conflict + "; stopped at " +
                PoseText(p.pose);
  } else {
    r.status = MotionStatus::kOk;
    r.message = done + "; now at " + PoseText(p.pose);
  }
  return r;
}

}  // namespace

const char* MotionStatusName(MotionStatus status) {
  switch (status) {
    case MotionStatus::kOk:
      return "ok";
    case MotionStatus::kGoalSnapped:
      return "goal_snapped";
    case MotionStatus::kBlocked:
      return "blocked";
    case MotionStatus::kRefused:
      return "refused";
    case MotionStatus::kUnreachable:
      return "unreachable";
  }
  return "?";
}

void ExecutionOptions::Validate() const {
  if (!(step_m > 0 && step_m <= 0.5))
    throw InputError("execution", "step_m", "must be in (0, 0.5], got " + FormatNumber(step_m));
  if (!(turn_step_deg > 0 && turn_step_deg <= 45))
    throw InputError("execution", "turn_step_deg",
                     "must be in (0, 45], got " + FormatNumber(turn_step_deg));
  if (final_yaw_deg && !std::isfinite(*final_yaw_deg))
    throw InputError("execution", "final_yaw_deg", "must be finite");
}

bool ArmIsHome(const sim::World& world) {
  const std::array<double, 6> q = world.arm_joints();
  for (const scenes::ArmConfiguration& c : scenes::NamedArmConfigurations()) {
    if (c.name != "home") continue;
    for (int i = 0; i < 6; ++i) {
      if (std::abs(q[i] - c.joints[i]) > 1e-6) return false;
    }
    return true;
  }
  HORTI_UNREACHABLE("no \"home\" arm configuration");
}

MotionResult FollowPath(sim::World& world, const std::vector<Eigen::Vector2d>& path,
                        const ExecutionOptions& options) {
  options.Validate();
  if (auto refused = RefuseUnlessHome(world)) return *refused;
  const scenes::Scene& scene = world.scene();
  Progress p{world.base_pose()};
  int reached = 0;
  for (const Eigen::Vector2d& target : path) {
    const Eigen::Vector2d d = target - Eigen::Vector2d(p.pose.x_m, p.pose.y_m);
    const double distance = d.norm();
    if (distance >= 1e-3) {
      TurnTo(scene, std::atan2(d.y(), d.x()) * 180 / kPi, options.turn_step_deg, p);
      if (p.conflict) break;
      Drive(scene, distance, options.step_m, p);
      if (p.conflict) break;
      // Land exactly on the waypoint so that rounding does not accumulate along the path.
      p.pose.x_m = target.x();
      p.pose.y_m = target.y();
    }
    ++reached;
  }
  if (!p.conflict && options.final_yaw_deg) {
    TurnTo(scene, *options.final_yaw_deg, options.turn_step_deg, p);
  }
  MotionResult r = Finish(world, p,
                          "followed the path of " + std::to_string(path.size()) +
                              " waypoints, driving " + FormatNumber(p.traveled_m, 2) + " m");
  if (r.status == MotionStatus::kBlocked) {
    r.message += " (reached " + std::to_string(reached) + " of " + std::to_string(path.size()) +
                 " waypoints)";
  }
  return r;
}

MotionResult RotateInPlace(sim::World& world, double angle_deg, const ExecutionOptions& options) {
  options.Validate();
  if (auto refused = RefuseUnlessHome(world)) return *refused;
  Progress p{world.base_pose()};
  const double target = WrapDeg(p.pose.yaw_deg + angle_deg);
  Rotate(world.scene(), angle_deg, options.turn_step_deg, p);
  if (!p.conflict) p.pose.yaw_deg = target;
  return Finish(world, p,
                "turned " + FormatNumber(std::abs(angle_deg), 1) + " deg " +
                    (angle_deg >= 0 ? "left" : "right"));
}

MotionResult DriveForward(sim::World& world, double distance_m, const ExecutionOptions& options) {
  options.Validate();
  if (auto refused = RefuseUnlessHome(world)) return *refused;
  Progress p{world.base_pose()};
  Drive(world.scene(), distance_m, options.step_m, p);
  return Finish(world, p,
                std::string("drove ") + FormatNumber(std::abs(distance_m), 2) + " m " +
                    (distance_m >= 0 ? "forward" : "backward"));
}

MotionResult Navigate(sim::World& world, const perception::OccupancyGrid& inflated,
                      const Eigen::Vector2d& goal, const PlannerOptions& planner,
                      const ExecutionOptions& execution) {
  execution.Validate();
  if (auto refused = RefuseUnlessHome(world)) return *refused;
  const sim::BasePose start = world.base_pose();
  const PlanResult plan = PlanPath(inflated, {start.x_m, start.y_m}, goal, planner);
  if (!plan.ok()) {
    MotionResult r;
    r.status = MotionStatus::kUnreachable;
    r.final_pose = start;
    r.message = "the base did not move: " + plan.message;
    return r;
  }
  MotionResult r = FollowPath(world, plan.waypoints, execution);
  r.message = "planned a " + plan.message + "; " + r.message;
  if (r.status == MotionStatus::kOk && plan.status == PlanStatus::kGoalSnapped) {
    r.status = MotionStatus::kGoalSnapped;
  }
  return r;
}

}  // namespace horti::control
