#include "harness/control/arm_controller.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/control/internal/arm_collision.h"
#include "harness/control/internal/joint_planner.h"
#include "harness/perception/camera_geometry.h"
#include "scenes/robot_model.h"

namespace horti::control {
namespace {

using Joints = std::array<double, 6>;

// Says that a motion went around an obstacle, for the result text.
std::string PlannedNote(const ArmResult& r) {
  return r.planned ? " (the straight joint motion would collide, so it followed a planned path "
                     "around the obstacle)"
                   : "";
}

}  // namespace

std::optional<TipDirection> ParseTipDirection(const std::string& name) {
  if (name == "up") return TipDirection::kUp;
  if (name == "down") return TipDirection::kDown;
  if (name == "left") return TipDirection::kLeft;
  if (name == "right") return TipDirection::kRight;
  if (name == "forward") return TipDirection::kForward;
  if (name == "backward") return TipDirection::kBackward;
  return std::nullopt;
}

struct ArmController::Impl {
  sim::World& world;
  ArmOptions options;
  int site = -1;
  int tip_camera = -1;
  Joints lower{}, upper{};
  internal::ArmCollisionChecker checker;

  Impl(sim::World& w, const ArmObstacles& obstacles, const ArmOptions& o)
      : world(w), options(o), checker(w, obstacles) {
    site = world.SiteId("tip_camera");
    tip_camera = world.CameraId("tip");
    HORTI_CHECK(site >= 0 && tip_camera >= 0, "robot model without tip camera");
    const sim::ArmJointLimits limits = world.arm_joint_limits();
    lower = limits.lower;
    upper = limits.upper;
  }

  Joints Current() const { return world.arm_joints(); }

  // Describes the first collision of the arm at its current pose, or "".
  std::string Collision() { return checker.Check(); }

  // Checks the poses of the joint-space line from a to b that a motion along it visits (at most
  // check_step_m of tip travel and check_step_rad of any joint apart, b included, a not), in
  // order, until one collides. Appends the free ones to `free_poses` (when given) and returns the
  // first collision's reason ("collides" unless `describe`), "" when there is none. Leaves the
  // world at the last pose checked.
  std::string CheckLine(const Joints& a, const Joints& b, std::vector<Joints>* free_poses,
                        bool describe = true) {
    world.SetArmJoints(a);
    const Eigen::Vector3d p0 = SitePos();
    world.SetArmJoints(b);
    const double tip_travel = (SitePos() - p0).norm();
    double max_joint = 0;
    for (int i = 0; i < 6; ++i) max_joint = std::max(max_joint, std::abs(b[i] - a[i]));
    const int steps = std::max({2, static_cast<int>(std::ceil(tip_travel / options.check_step_m)),
                                static_cast<int>(std::ceil(max_joint / options.check_step_rad))});
    for (int k = 1; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      Joints q;
      for (int i = 0; i < 6; ++i) q[i] = a[i] + t * (b[i] - a[i]);
      world.SetArmJoints(q);
      if (checker.Collides()) return describe ? Collision() : "collides";
      if (free_poses) free_poses->push_back(q);
    }
    return "";
  }

  // Moves along the joint-space line from the current joints to `goal`, stopping before the first
  // colliding pose; the poses passed are appended to `trajectory`. Returns the collision's
  // reason, "" when the goal was reached.
  std::string Sweep(const Joints& goal, std::vector<Joints>& trajectory) {
    const Joints start = Current();
    const size_t before = trajectory.size();
    const std::string hit = CheckLine(start, goal, &trajectory);
    world.SetArmJoints(trajectory.size() > before ? trajectory.back() : start);
    return hit;
  }

  // Moves to `goal`: along the straight joint-space line when it is free; otherwise, when the goal
  // pose is itself free, along a path planned around the obstacle; otherwise (or when no path is
  // found) along the line until just before the collision. Returns the reason the goal was not
  // reached ("" when it was).
  std::string MoveJoints(const Joints& goal, bool may_plan, ArmResult& result) {
    const Joints start = Current();
    std::vector<Joints> line;
    const std::string hit = CheckLine(start, goal, &line);
    world.SetArmJoints(start);
    if (hit.empty()) {
      world.SetArmJoints(goal);
      result.trajectory.insert(result.trajectory.end(), line.begin(), line.end());
      return "";
    }
    if (may_plan && options.plan_around_obstacles) {
      const std::optional<std::vector<Joints>> path = Plan(start, goal);
      if (path) {
        for (size_t i = 1; i < path->size(); ++i) {
          const std::string blocked = Sweep((*path)[i], result.trajectory);
          HORTI_CHECK(blocked.empty(), "a planned arm path collides on execution: " + blocked);
        }
        result.planned = true;
        return "";
      }
    }
    world.SetArmJoints(start);
    Sweep(goal, result.trajectory);
    return hit;
  }

  // Plan()'s answers by base pose, start and goal (bit patterns): the planner is deterministic
  // (its seed is fixed) and the obstacles never change, so a repeated question, common when an
  // agent dry-runs the same folds from several decisions, gets the same answer without the
  // search. Failed searches, the costliest (they run to the iteration limit), are kept too.
  using PlanKey = std::array<uint64_t, 15>;
  std::map<PlanKey, std::optional<std::vector<Joints>>> plan_cache;
  static constexpr size_t kPlanCacheSize = 4096;

  // A collision-free joint path from `start` to `goal`, or nullopt. When the search from `start`
  // fails, the search from `goal` to `start` is tried and its path reversed: the two searches
  // differ (the planner's random samples are drawn in another order), and an arm that came in by a
  // planned path finds the way back this way, since that path is remembered. Leaves the world at
  // `start`.
  std::optional<std::vector<Joints>> Plan(const Joints& start, const Joints& goal) {
    std::optional<std::vector<Joints>> path = PlanOneWay(start, goal);
    if (!path) {
      path = PlanOneWay(goal, start);
      if (path) std::reverse(path->begin(), path->end());
      world.SetArmJoints(start);
    }
    return path;
  }

  std::optional<std::vector<Joints>> PlanOneWay(const Joints& start, const Joints& goal) {
    const sim::BasePose base = world.base_pose();
    PlanKey key;
    const double base_values[3] = {base.x_m, base.y_m, base.yaw_deg};
    for (int i = 0; i < 3; ++i) key[i] = std::bit_cast<uint64_t>(base_values[i]);
    for (int i = 0; i < 6; ++i) {
      key[3 + i] = std::bit_cast<uint64_t>(start[i]);
      key[9 + i] = std::bit_cast<uint64_t>(goal[i]);
    }
    if (auto it = plan_cache.find(key); it != plan_cache.end()) {
      world.SetArmJoints(start);
      return it->second;
    }
    std::optional<std::vector<Joints>> path = PlanUncached(start, goal);
    if (plan_cache.size() >= kPlanCacheSize) plan_cache.clear();
    plan_cache.emplace(key, path);
    return path;
  }

  // A collision-free joint path from `start` to `goal`, or nullopt (also when either end collides).
  // Leaves the world at `start`.
  std::optional<std::vector<Joints>> PlanUncached(const Joints& start, const Joints& goal) {
    internal::JointPlanRequest r;
    r.start = start;
    r.goal = goal;
    r.lower = lower;
    r.upper = upper;
    r.iterations = options.planner_iterations;
    r.shortcut_attempts = options.shortcut_attempts;
    r.seed = options.planner_seed;
    r.state_valid = [this](const Joints& q) {
      world.SetArmJoints(q);
      return !checker.Collides();
    };
    r.motion_valid = [this](const Joints& a, const Joints& b) {
      return CheckLine(a, b, nullptr, /*describe=*/false).empty();
    };
    std::optional<std::vector<Joints>> path;
    if (r.state_valid(start) && r.state_valid(goal)) path = internal::PlanJointPath(r);
    // RRT-Connect checks the goal tree's edges from their far end; execution checks every edge
    // from its near end, so check the path that way too (the poses differ by rounding only).
    if (path) {
      for (size_t i = 1; i < path->size(); ++i) {
        if (!r.motion_valid((*path)[i - 1], (*path)[i])) {
          path.reset();
          break;
        }
      }
    }
    world.SetArmJoints(start);
    return path;
  }

  Eigen::Vector3d SitePos() const { return world.SitePosition(site); }
  Eigen::Matrix3d SiteRot() const { return world.SiteRotation(site); }

  // Damped least squares towards (p_target, R_target) from the current joints. On success the world
  // is left at the solution; returns false (world restored) when it does not converge.
  bool SolveIk(const Eigen::Vector3d& p_target, const Eigen::Matrix3d& R_target, Joints& out) {
    const Joints start = Current();
    Joints q = start;
    for (int iter = 0; iter < 200; ++iter) {
      const Eigen::Vector3d e_p = p_target - SitePos();
      const Eigen::Matrix3d R = SiteRot();
      Eigen::Vector3d e_r = Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) e_r += 0.5 * R.col(c).cross(R_target.col(c));
      if (e_p.norm() < 5e-4 && e_r.norm() < 2e-3) {
        out = q;
        return true;
      }
      const Eigen::Matrix<double, 6, 6> J = world.ArmSiteJacobian(site);
      Eigen::Matrix<double, 6, 1> e;
      e << e_p, e_r;
      const double lambda = 0.03;
      const Eigen::Matrix<double, 6, 6> A =
          J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
      Eigen::Matrix<double, 6, 1> dq = J.transpose() * A.ldlt().solve(e);
      const double max_step = 0.2;
      if (dq.cwiseAbs().maxCoeff() > max_step) dq *= max_step / dq.cwiseAbs().maxCoeff();
      for (int i = 0; i < 6; ++i) q[i] += dq[i];
      world.SetArmJoints(q);  // clamps to the limits
      q = Current();
    }
    world.SetArmJoints(start);
    return false;
  }

  // Moves along the joint-space line from the current joints to `goal`, checking collisions at
  // steps of at most ~1 cm of tip motion. Stops before the first colliding pose; returns its
  // reason.
  std::string Sweep(const Joints& goal, double& fraction_done) {
    const Joints start = Current();
    const Eigen::Vector3d p0 = SitePos();
    world.SetArmJoints(goal);
    const double tip_travel = (SitePos() - p0).norm();
    double max_joint = 0;
    for (int i = 0; i < 6; ++i) max_joint = std::max(max_joint, std::abs(goal[i] - start[i]));
    const int steps = std::max({2, static_cast<int>(std::ceil(tip_travel / 0.01)),
                                static_cast<int>(std::ceil(max_joint / 0.02))});
    Joints last_safe = start;
    fraction_done = 0;
    for (int k = 1; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      Joints q;
      for (int i = 0; i < 6; ++i) q[i] = start[i] + t * (goal[i] - start[i]);
      world.SetArmJoints(q);
      const std::string hit = Collision();
      if (!hit.empty()) {
        world.SetArmJoints(last_safe);
        return hit;
      }
      last_safe = q;
      fraction_done = t;
    }
    return "";
  }

  ArmResult MoveTo(const Eigen::Vector3d& p_target, const Eigen::Matrix3d& R_target,
                   const std::string& what, bool may_plan) {
    const Eigen::Vector3d p0 = SitePos();
    const Joints start = Current();
    Joints goal;
    std::string reason;
    if (!SolveIk(p_target, R_target, goal)) {
      // Out of reach (or joint limits): go as far as possible along the way, by bisection.
      double lo = 0, hi = 1;
      Joints best = start;
      for (int i = 0; i < 8; ++i) {
        const double mid = 0.5 * (lo + hi);
        world.SetArmJoints(start);
        Joints q;
        if (SolveIk(p0 + mid * (p_target - p0), R_target, q)) {
          lo = mid;
          best = q;
        } else {
          hi = mid;
        }
      }
      world.SetArmJoints(start);
      goal = best;
      reason = "the arm cannot reach further (reach or joint limits)";
    }
    world.SetArmJoints(start);
    ArmResult r;
    const std::string hit = MoveJoints(goal, may_plan, r);
    if (!hit.empty()) reason = "stopped before a collision: " + hit;
    r.moved_m = (SitePos() - p0).norm();
    if (reason.empty()) {
      r.status = ArmResult::Status::kOk;
      r.message = what + ": done" + PlannedNote(r) + ", the tip camera moved " +
                  FormatNumber(r.moved_m * 100, 1) + " cm.";
    } else {
      r.status = r.moved_m > 1e-3 ? ArmResult::Status::kPartial : ArmResult::Status::kFailed;
      r.message = what + ": false, " + reason + "; the tip camera moved " +
                  FormatNumber(r.moved_m * 100, 1) + " cm and is as close as it can get.";
    }
    return r;
  }
};

void ArmOptions::Validate() const {
  auto fail = [](const char* field, const std::string& problem) {
    throw InputError("arm options", field, problem);
  };
  if (!(check_step_m > 0)) fail("check_step_m", "must be > 0, got " + FormatNumber(check_step_m));
  if (!(check_step_rad > 0))
    fail("check_step_rad", "must be > 0, got " + FormatNumber(check_step_rad));
  if (planner_iterations < 1)
    fail("planner_iterations", "must be >= 1, got " + std::to_string(planner_iterations));
  if (shortcut_attempts < 0)
    fail("shortcut_attempts", "must be >= 0, got " + std::to_string(shortcut_attempts));
}

ArmController::ArmController(sim::World& world, const ArmObstacles& obstacles,
                             const ArmOptions& options) {
  options.Validate();
  impl_ = std::make_unique<Impl>(world, obstacles, options);
}
ArmController::~ArmController() = default;

std::string ArmController::CollisionAtCurrentPose() const { return impl_->Collision(); }

void ArmController::ForgetPlans() { impl_->plan_cache.clear(); }

size_t ArmController::remembered_plans() const { return impl_->plan_cache.size(); }

ArmResult ArmController::MoveTip(TipDirection direction, double step_m) {
  Impl& s = *impl_;
  const Eigen::Isometry3d X_WC = s.world.CameraPose(s.tip_camera);
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  switch (direction) {
    case TipDirection::kUp:
      dir = -X_WC.linear().col(1);
      break;
    case TipDirection::kDown:
      dir = X_WC.linear().col(1);
      break;
    case TipDirection::kLeft:
      dir = -X_WC.linear().col(0);
      break;
    case TipDirection::kRight:
      dir = X_WC.linear().col(0);
      break;
    case TipDirection::kForward:
      dir = X_WC.linear().col(2);
      break;
    case TipDirection::kBackward:
      dir = -X_WC.linear().col(2);
      break;
  }
  // A step stays a straight step: blocked, it stops as close as it can instead of detouring.
  return s.MoveTo(s.SitePos() + step_m * dir, s.SiteRot(), "move_tip_camera", /*may_plan=*/false);
}

ArmResult ArmController::CenterOn(const sim::Frame& tip, double u, double v) {
  Impl& s = *impl_;
  const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
  const Eigen::Vector3d target =
      perception::FramePixelToWorld(tip, iu, iv);  // InputError if unusable
  const Eigen::Vector3d c = tip.X_WC.translation();
  const Eigen::Vector3d f = tip.X_WC.linear().col(2);
  const Eigen::Vector3d rel = target - c;
  // Shift the camera in its image plane so that the target is on the optical axis.
  const Eigen::Vector3d shift = rel - rel.dot(f) * f;
  ArmResult r = s.MoveTo(s.SitePos() + shift, s.SiteRot(), "center_tip_camera_on_target_point",
                         /*may_plan=*/true);
  const auto px =
      perception::WorldToPixel(tip.intrinsics, s.world.CameraPose(s.tip_camera), target);
  r.remaining_error_px =
      px ? std::hypot(px->x() - tip.intrinsics.cx, px->y() - tip.intrinsics.cy) : 1e9;
  r.message +=
      " The target is now " + FormatNumber(r.remaining_error_px, 0) + " px from the image centre.";
  return r;
}

ArmResult ArmController::GoToConfiguration(const std::string& name) {
  const scenes::ArmConfiguration target = scenes::FindArmConfiguration(name, "configuration_mode");
  return GoToJoints(target.joints, name + " position");
}

ArmResult ArmController::GoToJoints(const std::array<double, 6>& goal, const std::string& what) {
  Impl& s = *impl_;
  Joints clamped = goal;
  for (int i = 0; i < 6; ++i) clamped[i] = std::clamp(goal[i], s.lower[i], s.upper[i]);
  const Eigen::Vector3d p0 = s.SitePos();
  ArmResult r;
  const std::string hit = s.MoveJoints(clamped, /*may_plan=*/true, r);
  r.moved_m = (s.SitePos() - p0).norm();
  if (hit.empty()) {
    r.message = "The arm is in " + what + PlannedNote(r) + ".";
    return r;
  }
  r.status = ArmResult::Status::kFailed;
  r.message = "The arm stopped on its way to " + what + ": " + hit + ".";
  return r;
}

}  // namespace horti::control
