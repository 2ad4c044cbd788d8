#include "harness/control/arm_controller.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/ellipsoid.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/perception/camera_geometry.h"
#include "scenes/robot_model.h"

namespace horti::control {
namespace {

using Joints = std::array<double, 6>;

std::shared_ptr<fcl::CollisionGeometryd> ShapeOf(const mjModel* m, int g) {
  const double* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      return std::make_shared<fcl::Sphered>(s[0]);
    case mjGEOM_CAPSULE:
      return std::make_shared<fcl::Capsuled>(s[0], 2 * s[1]);
    case mjGEOM_CYLINDER:
      return std::make_shared<fcl::Cylinderd>(s[0], 2 * s[1]);
    case mjGEOM_BOX:
      return std::make_shared<fcl::Boxd>(2 * s[0], 2 * s[1], 2 * s[2]);
    case mjGEOM_ELLIPSOID:
      return std::make_shared<fcl::Ellipsoidd>(s[0], s[1], s[2]);
    default:
      return nullptr;
  }
}

fcl::Transform3d PoseOf(const mjData* d, int g) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = d->geom_xmat[9 * g + 3 * i + j];
  tf.linear() = r;
  tf.translation() =
      Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  return tf;
}

struct CollisionQuery {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  int hit = -1;  // geom id of the obstacle hit
};

bool OnCollision(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* q = static_cast<CollisionQuery*>(data);
  q->result.clear();
  fcl::collide(a, b, q->request, q->result);
  if (!q->result.isCollision()) return false;
  const void* user = a->getUserData() ? a->getUserData() : b->getUserData();
  q->hit = static_cast<int>(reinterpret_cast<intptr_t>(user)) - 1;
  return true;  // stop at the first contact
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
  const mjModel* m;
  mjData* d;
  int site = -1;
  int tip_camera = -1;
  std::array<int, 6> dof{}, qpos{}, joint{};
  // Scene obstacles (static, world frame) in a broadphase tree; user data = geom id + 1.
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;
  fcl::DynamicAABBTreeCollisionManagerd manager;
  // The arm's links and the base parts they may hit; body depth along the chain for adjacency.
  struct Link {
    int geom;
    int chain;  // 0 = base (chassis, mast, camera), 1.. = arm bodies from the shoulder out
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  std::vector<Link> links;

  explicit Impl(sim::World& w) : world(w), m(w.model()), d(w.data()) {
    site = mj_name2id(m, mjOBJ_SITE, "tip_camera");
    tip_camera = world.CameraId("tip");
    HORTI_CHECK(site >= 0 && tip_camera >= 0, "robot model without tip camera");
    for (int i = 0; i < 6; ++i) {
      joint[i] = mj_name2id(m, mjOBJ_JOINT, scenes::kArmJointNames[i]);
      dof[i] = m->jnt_dofadr[joint[i]];
      qpos[i] = m->jnt_qposadr[joint[i]];
    }
    std::map<int, int> chain_of_body;
    const char* arm_bodies[] = {"arm_base",   "arm_upper",  "arm_fore",
                                "arm_wrist1", "arm_wrist2", "arm_tip"};
    for (int i = 0; i < 6; ++i) chain_of_body[mj_name2id(m, mjOBJ_BODY, arm_bodies[i])] = i + 1;
    const int robot_body = mj_name2id(m, mjOBJ_BODY, "robot");
    for (int g = 0; g < m->ngeom; ++g) {
      const scenes::GeomInfo& info = world.GeomSemantics(g);
      if (info.part == scenes::Part::kRobot) {
        const int body = m->geom_bodyid[g];
        const int chain = body == robot_body          ? 0
                          : chain_of_body.count(body) ? chain_of_body[body]
                                                      : -1;
        auto shape = ShapeOf(m, g);
        if (chain < 0 || !shape) continue;
        links.push_back({g, chain, std::make_unique<fcl::CollisionObjectd>(shape)});
        continue;
      }
      // Rigid scene parts only: leaves, flowers and thin (mesh) stems give way to the arm.
      const bool rigid = info.part == scenes::Part::kFruit || info.part == scenes::Part::kWall ||
                         info.part == scenes::Part::kTable ||
                         (info.part == scenes::Part::kStem && m->geom_type[g] == mjGEOM_CAPSULE);
      auto shape = rigid ? ShapeOf(m, g) : nullptr;
      if (!shape) continue;
      auto object = std::make_unique<fcl::CollisionObjectd>(shape, PoseOf(d, g));
      object->setUserData(reinterpret_cast<void*>(static_cast<intptr_t>(g + 1)));
      object->computeAABB();
      obstacles.push_back(std::move(object));
    }
    for (auto& o : obstacles) manager.registerObject(o.get());
    manager.setup();
  }

  Joints Current() const { return world.arm_joints(); }

  // Describes the first collision of the arm at its current pose, or "".
  std::string Collision() {
    CollisionQuery q;
    for (Link& l : links) {
      l.object->setTransform(PoseOf(d, l.geom));
      l.object->computeAABB();
    }
    for (Link& l : links) {
      if (l.chain == 0) continue;
      q.hit = -1;
      manager.collide(l.object.get(), &q, OnCollision);
      if (q.hit >= 0) {
        return std::string(mj_id2name(m, mjOBJ_GEOM, l.geom)) + " would hit " +
               world.GeomSemantics(q.hit).name;
      }
      // Self-collision with links two or more steps away along the chain (the base counts as 0).
      for (Link& other : links) {
        if (other.chain >= l.chain - 1 || &other == &l) continue;
        if (l.chain <= 2 && other.chain == 0)
          continue;  // the shoulder and upper arm sit on the mast
        fcl::CollisionResultd r;
        fcl::collide(l.object.get(), other.object.get(), q.request, r);
        if (r.isCollision()) {
          return std::string(mj_id2name(m, mjOBJ_GEOM, l.geom)) + " would hit the robot's own " +
                 mj_id2name(m, mjOBJ_GEOM, other.geom);
        }
      }
    }
    return "";
  }

  Eigen::Vector3d SitePos() const {
    return {d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]};
  }
  Eigen::Matrix3d SiteRot() const {
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = d->site_xmat[9 * site + 3 * i + j];
    return r;
  }

  // Damped least squares towards (p_target, R_target) from the current joints. On success the world
  // is left at the solution; returns false (world restored) when it does not converge.
  bool SolveIk(const Eigen::Vector3d& p_target, const Eigen::Matrix3d& R_target, Joints& out) {
    const Joints start = Current();
    Joints q = start;
    std::vector<double> jacp(3 * m->nv), jacr(3 * m->nv);
    for (int iter = 0; iter < 200; ++iter) {
      const Eigen::Vector3d e_p = p_target - SitePos();
      const Eigen::Matrix3d R = SiteRot();
      Eigen::Vector3d e_r = Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) e_r += 0.5 * R.col(c).cross(R_target.col(c));
      if (e_p.norm() < 5e-4 && e_r.norm() < 2e-3) {
        out = q;
        return true;
      }
      mj_jacSite(m, d, jacp.data(), jacr.data(), site);
      Eigen::Matrix<double, 6, 6> J;
      for (int i = 0; i < 6; ++i) {
        for (int r = 0; r < 3; ++r) {
          J(r, i) = jacp[r * m->nv + dof[i]];
          J(3 + r, i) = jacr[r * m->nv + dof[i]];
        }
      }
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
                   const std::string& what) {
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
    double fraction = 0;
    const std::string hit = Sweep(goal, fraction);
    if (!hit.empty()) reason = "stopped before a collision: " + hit;
    ArmResult r;
    r.moved_m = (SitePos() - p0).norm();
    if (reason.empty()) {
      r.status = ArmResult::Status::kOk;
      r.message =
          what + ": done, the tip camera moved " + FormatNumber(r.moved_m * 100, 1) + " cm.";
    } else {
      r.status = r.moved_m > 1e-3 ? ArmResult::Status::kPartial : ArmResult::Status::kFailed;
      r.message = what + ": false, " + reason + "; the tip camera moved " +
                  FormatNumber(r.moved_m * 100, 1) + " cm and is as close as it can get.";
    }
    return r;
  }
};

ArmController::ArmController(sim::World& world) : impl_(std::make_unique<Impl>(world)) {}
ArmController::~ArmController() = default;

std::string ArmController::CollisionAtCurrentPose() const { return impl_->Collision(); }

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
  return s.MoveTo(s.SitePos() + step_m * dir, s.SiteRot(), "move_tip_camera");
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
  ArmResult r = s.MoveTo(s.SitePos() + shift, s.SiteRot(), "center_tip_camera_on_target_point");
  const auto px =
      perception::WorldToPixel(tip.intrinsics, s.world.CameraPose(s.tip_camera), target);
  r.remaining_error_px =
      px ? std::hypot(px->x() - tip.intrinsics.cx, px->y() - tip.intrinsics.cy) : 1e9;
  r.message +=
      " The target is now " + FormatNumber(r.remaining_error_px, 0) + " px from the image centre.";
  return r;
}

ArmResult ArmController::GoToConfiguration(const std::string& name) {
  Impl& s = *impl_;
  const scenes::ArmConfiguration target = scenes::FindArmConfiguration(name, "configuration_mode");
  const Eigen::Vector3d p0 = s.SitePos();
  double fraction = 0;
  const std::string hit = s.Sweep(target.joints, fraction);
  ArmResult r;
  r.moved_m = (s.SitePos() - p0).norm();
  if (hit.empty()) {
    r.message = "The arm is in " + name + " position.";
    return r;
  }
  r.status = ArmResult::Status::kFailed;
  r.message = "The arm stopped on its way to " + name + " position: " + hit + ".";
  return r;
}

}  // namespace horti::control
