#include "agent/expert/internal/arm_planner.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>

#include "agent/expert/internal/geometry.h"
#include "core/error.h"
#include "harness/control/motion.h"
#include "scenes/robot_model.h"

namespace horti::expert::internal {

ArmPlanner::ArmPlanner(const ExpertView& view, sim::World& world, control::ArmController& arm,
                       const Site& site, const ExpertOptions& options)
    : view_(view),
      world_(world),
      arm_(arm),
      site_(site),
      options_(options),
      tip_camera_(world.CameraId("tip")),
      scanning_(scenes::FindArmConfiguration("scanning", "expert").joints) {}

control::TipDirection TipDirectionOf(ArmAction a) {
  HORTI_CHECK(a == ArmAction::kForward || a == ArmAction::kBackward, "not a depth step");
  return a == ArmAction::kForward ? control::TipDirection::kForward
                                  : control::TipDirection::kBackward;
}

Eigen::Isometry3d ArmPlanner::Camera() const { return world_.CameraPose(tip_camera_); }

bool ArmPlanner::ArmAtScanning() const {
  const auto q = world_.arm_joints();
  for (int i = 0; i < 6; ++i) {
    if (std::abs(q[i] - scanning_[i]) > 1e-6) return false;
  }
  return true;
}

bool ArmPlanner::CameraHorizontal() const {
  const Eigen::Matrix3d R = Camera().linear();
  return (R.col(2) - HorizontalCamera(world_.base_pose().yaw_deg).col(2)).norm() < 0.02;
}

std::optional<std::pair<int, int>> ArmPlanner::PixelFor(const Eigen::Vector3d& aim_W) const {
  const auto& frame = view_.tools.last_tip_frame;
  if (!frame || frame->depth_m.empty()) return std::nullopt;
  const auto& k = frame->intrinsics;
  const Eigen::Matrix3d R = frame->X_WC.linear();
  const Eigen::Vector3d rel = aim_W - frame->X_WC.translation();
  const double want_x = rel.dot(R.col(0)), want_y = rel.dot(R.col(1));
  double best = 1e18;
  std::optional<std::pair<int, int>> out;
  for (int v = 0; v < k.height; v += 2) {
    for (int u = 0; u < k.width; u += 2) {
      const float z = frame->depth_m[static_cast<size_t>(v) * k.width + u];
      if (z <= 0) continue;
      const double x = (u - k.cx) / k.fx * z, y = (v - k.cy) / k.fy * z;
      const double e = (x - want_x) * (x - want_x) + (y - want_y) * (y - want_y);
      if (e < best) {
        best = e;
        out = {{u, v}};
      }
    }
  }
  return out;
}

std::optional<Fold> ArmPlanner::FoldingMove() {
  const std::array<double, 6> q0 = world_.arm_joints();
  auto works = [&](const std::function<bool()>& moves) {
    const bool ok = moves();
    world_.SetArmJoints(q0);
    return ok;
  };
  auto home = [&] { return arm_.GoToConfiguration("home").ok(); };
  if (works(home)) return Fold::kHome;
  if (!ArmAtScanning() &&
      works([&] { return arm_.GoToConfiguration("scanning").ok() && home(); })) {
    return Fold::kScanning;
  }
  for (const auto& [direction, fold] :
       {std::pair{control::TipDirection::kBackward, Fold::kBackward},
        std::pair{control::TipDirection::kUp, Fold::kUp}}) {
    if (works([&, direction = direction] {
          return arm_.MoveTip(direction, kTipStepM).status == control::ArmResult::Status::kOk &&
                 home();
        })) {
      return fold;
    }
  }
  return std::nullopt;
}

Prediction ArmPlanner::Predict(const Target& t) {
  // A coarse grid of rays over a canvas twice the tip camera's field each way: the segmentation
  // and the judge's drawing of the target alone (sim::Renderer::Silhouettes) without rendering
  // them (a software render costs ~50 ms). The judge's own rule then decides, with margins for
  // the lower resolution.
  constexpr int kW = 96, kH = 72;
  constexpr double kWiden = 2.0;
  const Eigen::Isometry3d X_WC = Camera();
  const Eigen::Matrix3d R = X_WC.linear();
  const Eigen::Vector3d c = X_WC.translation();
  const sim::CameraIntrinsics& k = TipIntrinsics();
  std::vector<char>& mask = target_mask_;
  mask.assign(world_.geom_count(), 0);
  double far = 0;
  for (int g : t.geoms) {
    mask[g] = 1;
    far = std::max(far, (world_.GeomPosition(g) - c).dot(R.col(2)) + world_.GeomBoundingRadius(g));
  }
  // Half-angles of the canvas, widened by each geom's bounding sphere below.
  const double tan_x = kWiden * (0.5 * k.width + 1) / k.fx;
  const double tan_y = kWiden * (0.5 * k.height + 1) / k.fy;
  std::vector<int>& near = near_geoms_;
  near.clear();
  for (int g = 0; g < world_.geom_count(); ++g) {
    if (world_.geom_shape(g) == sim::GeomShape::kPlane || world_.GeomGroup(g) > 2 ||
        world_.GeomAlpha(g) == 0) {
      continue;
    }
    const Eigen::Vector3d q = R.transpose() * (world_.GeomPosition(g) - c);
    const double r = world_.GeomBoundingRadius(g);
    if (q.z() + r <= 0 || q.z() - r > far) continue;
    const double zc = std::max(q.z(), 0.0);
    if (std::abs(q.x()) - r > tan_x * zc + r || std::abs(q.y()) - r > tan_y * zc + r) continue;
    near.push_back(g);
  }
  // Image pixels per ray, along each axis and in area.
  const double step_u = kWiden * k.width / kW, step_v = kWiden * k.height / kH;
  const double cell_px = step_u * step_v;
  double su = 0, sv = 0;
  int seen = 0, alone = 0, alone_in_frame = 0;
  // The photo's subject: what the image shows of every other object of the target's part.
  const bool rivals_matter = MarginedJudge().FramingFor(t.part).subject_ratio > 0;
  std::map<int, int> rival_rays;  // object id -> in-frame rays that first hit it
  tasks::Outline outline;
  outline.x0 = outline.y0 = 1e18;
  outline.x1 = outline.y1 = -1e18;
  for (int j = 0; j < kH; ++j) {
    for (int i = 0; i < kW; ++i) {
      const double u = k.cx + (i + 0.5 - 0.5 * kW) * step_u;
      const double v = k.cy + (j + 0.5 - 0.5 * kH) * step_v;
      const Eigen::Vector3d dir = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1);
      const double len2 = dir.squaredNorm();
      double best = 1e18;
      int hit = -1;
      bool hits_target = false;
      for (int g : near) {
        // Bounding-sphere test first: the ray's closest approach to the geom's centre.
        const Eigen::Vector3d w = world_.GeomPosition(g) - c;
        const double along = w.dot(dir) / len2;
        const double r = world_.GeomBoundingRadius(g);
        if ((w - along * dir).squaredNorm() > r * r) continue;
        // A target geom is tested even behind a nearer hit: the drawing alone counts it.
        if (!mask[g] && along - r / std::sqrt(len2) > best) continue;
        const std::optional<double> dist = world_.RayDistanceToGeom(g, c, dir);
        if (!dist) continue;
        if (mask[g]) hits_target = true;
        if (*dist < best) {
          best = *dist;
          hit = g;
        }
      }
      const bool in_frame = u >= -0.5 && u < k.width - 0.5 && v >= -0.5 && v < k.height - 0.5;
      if (rivals_matter && in_frame && hit >= 0 && !mask[hit]) {
        const scenes::GeomInfo& info = world_.GeomSemantics(hit);
        if (scenes::PartName(info.part) == t.part) ++rival_rays[info.object_id];
      }
      if (!hits_target) continue;
      ++alone;
      outline.x0 = std::min(outline.x0, u);
      outline.x1 = std::max(outline.x1, u);
      outline.y0 = std::min(outline.y0, v);
      outline.y1 = std::max(outline.y1, v);
      if (i == 0 || j == 0 || i == kW - 1 || j == kH - 1) outline.clipped = true;
      if (!in_frame) continue;
      ++alone_in_frame;
      if (hit >= 0 && mask[hit]) {
        su += u;
        sv += v;
        ++seen;
      }
    }
  }
  Prediction p;
  p.share = static_cast<double>(seen) * cell_px / (k.width * k.height);
  if (seen == 0) return p;
  outline.full_px = alone * cell_px;
  outline.in_frame_px = alone_in_frame * cell_px;
  tasks::CaptureTarget target;
  target.key = t.key;
  target.part = t.part;
  target.pixels = static_cast<int>(seen * cell_px);
  target.dx = su / seen - k.cx;
  target.dy = sv / seen - k.cy;
  target.outline = outline;
  for (const auto& [object, rays] : rival_rays) {
    target.rival_pixels = std::max(target.rival_pixels, static_cast<int>(rays * cell_px));
  }
  p.passes = tasks::AssessTarget(target, "", k.width, k.height, MarginedJudge()) ==
             tasks::TargetFault::kNone;
  // The judge counts an image once: a photo from where one already counted achieves nothing; and
  // the same image again is refused again.
  if (p.passes && (RepeatsCountedCapture() || RepeatsRefusedCapture())) p.passes = false;
  return p;
}

const tasks::JudgeOptions& ArmPlanner::MarginedJudge() {
  if (!margined_judge_) {
    // Stricter than the judge by about a ray's worth of error, so a predicted pass is a pass.
    tasks::JudgeOptions o = view_.judge.options();
    o.central_fraction *= 0.85;
    for (auto& [part, r] : o.framing) {
      if (r.min_in_frame > 0) r.min_in_frame = std::min(1.0, r.min_in_frame + 0.05);
      r.min_unoccluded = std::min(1.0, r.min_unoccluded + 0.08);
      r.min_extent *= 1.15;
      r.max_area *= 0.85;
      r.min_visible *= 1.15;
      r.subject_ratio *= 0.8;
    }
    margined_judge_ = o;
  }
  return *margined_judge_;
}

void ArmPlanner::NoteRefusedCapture(const tasks::CapturePose& pose) { refused_.push_back(pose); }

bool ArmPlanner::RepeatsRefusedCapture() const {
  const sim::BasePose b = world_.base_pose();
  const std::array<double, 6> q = world_.arm_joints();
  const tasks::CapturePose here{{b.x_m, b.y_m, b.yaw_deg}, {q.begin(), q.end()}};
  for (const tasks::CapturePose& r : refused_) {
    if (tasks::SameCapturePose(here, r, view_.judge.options())) return true;
  }
  return false;
}

bool ArmPlanner::RepeatsCountedCapture() const {
  const sim::BasePose b = world_.base_pose();
  const std::array<double, 6> q = world_.arm_joints();
  return view_.judge.RepeatsCountedCapture({{b.x_m, b.y_m, b.yaw_deg}, {q.begin(), q.end()}});
}

const sim::CameraIntrinsics& ArmPlanner::TipIntrinsics() {
  if (!tip_intrinsics_) {
    tip_intrinsics_ = view_.tools.renderer.Intrinsics(
        world_, "tip", view_.tools.options.camera_width, view_.tools.options.camera_height);
  }
  return *tip_intrinsics_;
}

sim::Frame ArmPlanner::SyntheticFrame(const Eigen::Vector3d& aim_W, int& u, int& v) {
  TipIntrinsics();
  sim::Frame f;
  f.camera = "tip";
  f.intrinsics = tip_intrinsics_.value();
  f.X_WC = Camera();
  const auto& k = f.intrinsics;
  const Eigen::Vector3d rel = f.X_WC.linear().transpose() * (aim_W - f.X_WC.translation());
  // Any depth works as long as the pixel stays in the image: CenterOn only uses the point's
  // offset from the optical axis.
  double z = std::max({rel.z(), 0.05, 1.05 * std::abs(rel.x()) * k.fx / (k.cx - 1),
                       1.05 * std::abs(rel.y()) * k.fy / (k.cy - 1)});
  u = static_cast<int>(std::lround(k.fx * rel.x() / z + k.cx));
  v = static_cast<int>(std::lround(k.fy * rel.y() / z + k.cy));
  f.depth_m.assign(static_cast<size_t>(k.width) * k.height, 0.0f);
  f.depth_m[static_cast<size_t>(v) * k.width + u] = static_cast<float>(z);
  return f;
}

std::optional<ArmPlan> ArmPlanner::PlanTarget(int order_index, const Target& t, bool reset,
                                              bool fresh) {
  // From scanning the plan depends only on where the base stands, where the arm starts and the
  // target (the scene is static): dry runs repeated from the same state are looked up.
  if (!reset) return PlanTargetUncached(order_index, t, reset, fresh);
  const sim::BasePose b = world_.base_pose();
  std::string key = t.key;
  for (double v : {b.x_m, b.y_m, b.yaw_deg})
    key += "|" + std::to_string(std::bit_cast<uint64_t>(v));
  for (double v : world_.arm_joints()) key += "|" + std::to_string(std::bit_cast<uint64_t>(v));
  // The photos that counted so far (a plan must not repeat one) change with every achievement.
  key += "|" + std::to_string(view_.judge.achieved_count());
  auto it = plan_cache_.find(key);
  if (it == plan_cache_.end()) {
    it = plan_cache_.emplace(key, PlanTargetUncached(order_index, t, reset, fresh)).first;
  }
  std::optional<ArmPlan> plan = it->second;
  if (plan) plan->order_index = order_index;
  return plan;
}

std::optional<ArmPlan> ArmPlanner::PlanTargetUncached(int order_index, const Target& t, bool reset,
                                                      bool fresh) {
  const std::array<double, 6> q0 = world_.arm_joints();
  ArmPlan plan;
  plan.order_index = order_index;
  plan.target = t;
  plan.aim_W = t.p_W;
  auto restore = [&] { world_.SetArmJoints(q0); };
  auto push = [&](ArmAction a) {
    plan.actions.push_back(a);
    plan.p_WC.push_back(Camera().translation());
  };
  if (reset) {
    push(ArmAction::kScanning);
    if (!arm_.GoToConfiguration("scanning").ok()) {
      restore();
      return std::nullopt;
    }
  }
  Prediction here = Predict(t);
  if (here.passes) {
    push(ArmAction::kCapture);
    plan.share = here.share;
    restore();
    return plan;
  }
  if (reset || !fresh) push(ArmAction::kLook);
  push(ArmAction::kCenter);
  const std::array<double, 6> q_start = world_.arm_joints();
  const std::vector<ArmAction> prefix = plan.actions;
  const std::vector<Eigen::Vector3d> prefix_p = plan.p_WC;
  // Off-centre aim points when the direct one cannot be reached: the judge only needs the
  // target's centroid in the middle of the image.
  const Eigen::Matrix3d R = Camera().linear();
  const double o = std::clamp(
      0.6 * site_.StandoffFor(t) * 0.2 * TipIntrinsics().width / TipIntrinsics().fx, 0.01, 0.05);
  const Eigen::Vector3d offsets[] = {Eigen::Vector3d::Zero(), -o * R.col(1), o * R.col(1),
                                     -o * R.col(0), o * R.col(0)};
  for (const Eigen::Vector3d& offset : offsets) {
    world_.SetArmJoints(q_start);
    plan.aim_W = t.p_W + offset;
    plan.actions = prefix;
    plan.p_WC = prefix_p;
    if (!reset && fresh) {
      const auto px = PixelFor(plan.aim_W);
      if (!px) continue;
      arm_.CenterOn(*view_.tools.last_tip_frame, px->first, px->second);
    } else {
      int u = 0, v = 0;
      const sim::Frame f = SyntheticFrame(plan.aim_W, u, v);
      arm_.CenterOn(f, u, v);
    }
    if (StepsToPass(plan, t)) {
      restore();
      return plan;
    }
  }
  restore();
  return std::nullopt;
}

bool ArmPlanner::StepsToPass(ArmPlan& plan, const Target& t) {
  auto push = [&](ArmAction a) {
    plan.actions.push_back(a);
    plan.p_WC.push_back(Camera().translation());
  };
  const std::array<double, 6> q_centred = world_.arm_joints();
  const std::vector<ArmAction> prefix = plan.actions;
  const std::vector<Eigen::Vector3d> prefix_p = plan.p_WC;
  const double z = (plan.aim_W - Camera().translation()).dot(Camera().linear().col(2));
  const ArmAction first = z > site_.StandoffFor(t) ? ArmAction::kForward : ArmAction::kBackward;
  const ArmAction second =
      first == ArmAction::kForward ? ArmAction::kBackward : ArmAction::kForward;
  for (const auto& [dir, max_steps] : {std::pair{first, 5}, std::pair{second, 2}}) {
    world_.SetArmJoints(q_centred);
    plan.actions = prefix;
    plan.p_WC = prefix_p;
    for (int k = 0; k <= max_steps; ++k) {
      if (k > 0) {
        push(dir);
        const control::ArmResult r = arm_.MoveTip(TipDirectionOf(dir), kTipStepM);
        if (r.status == control::ArmResult::Status::kFailed) break;
      }
      const Prediction p = Predict(t);
      // A photo pose the arm could not fold from would strand the robot there.
      if (p.passes && !FoldingMove()) break;
      if (p.passes) {
        push(ArmAction::kCapture);
        plan.share = p.share;
        return true;
      }
    }
  }
  return false;
}

std::optional<ArmPlan> ArmPlanner::PlanArm(int plant_id, const std::vector<int>& open,
                                           const std::set<std::string>& excluded,
                                           const std::map<std::string, int>& failed_captures,
                                           bool fresh) {
  const bool from_here = !control::ArmIsHome(world_) && !ArmAtScanning() && CameraHorizontal();
  const Eigen::Matrix3d R = HorizontalCamera(world_.base_pose().yaw_deg);
  const sim::BasePose b = world_.base_pose();
  const Eigen::Vector2d heading(std::cos(b.yaw_deg * kDeg), std::sin(b.yaw_deg * kDeg));
  std::optional<ArmPlan> best;
  for (int order_index : open) {
    const auto& insp = site_.InspectionAt(order_index);
    struct Candidate {
      double cost;
      Target t;
    };
    std::vector<Candidate> candidates;
    for (Target& t : TargetsOf(world_, plant_id, insp.part, insp.attribute)) {
      if (excluded.count(t.key)) continue;
      const double s = site_.StandoffFor(t);
      const Eigen::Vector2d rel = t.p_W.head<2>() - Eigen::Vector2d(b.x_m, b.y_m);
      const double ahead = rel.dot(heading);
      if (ahead < kScanningForwardM - 0.1) continue;  // behind the camera's reach
      const double vis = site_.Visibility(t, t.p_W - s * R.col(2), R);
      const double depth = ahead - kScanningForwardM;
      const double steps = std::abs(depth - s) / kTipStepM;
      const double offset =
          std::hypot(rel.dot(Eigen::Vector2d(-heading.y(), heading.x())), t.p_W.z() - 1.26);
      const double cost = steps + 2 * offset + 6 * (1 - vis);
      candidates.push_back({cost, std::move(t)});
    }
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const Candidate& a, const Candidate& b) { return a.cost < b.cost; });
    if (candidates.size() > 4) candidates.resize(4);
    for (const Candidate& c : candidates) {
      for (bool reset : {false, true}) {
        if (!reset && !from_here) continue;
        if (reset && ArmAtScanning() && from_here) continue;
        // From scanning itself, planning "from here" is the same as without a reset.
        const bool do_reset = reset && !ArmAtScanning();
        std::optional<ArmPlan> p = PlanTarget(order_index, c.t, do_reset, fresh);
        if (!p) continue;
        const int penalty = failed_captures.count(c.t.key) ? 3 : 0;
        p->share -= penalty;  // a target the judge refused once comes last among equals
        if (!best || p->actions.size() + penalty < best->actions.size() ||
            (p->actions.size() + penalty == best->actions.size() && p->share > best->share)) {
          best = std::move(p);
        }
        if (!do_reset) break;
      }
    }
  }
  return best;
}

bool ArmPlanner::PlanStillWorks(ArmPlan& p, std::map<std::string, int>& failed_captures) {
  if (p.validated || p.actions.front() != ArmAction::kCenter) return true;
  p.validated = true;
  const auto px = PixelFor(p.aim_W);
  if (!px) return false;
  const std::array<double, 6> q0 = world_.arm_joints();
  arm_.CenterOn(*view_.tools.last_tip_frame, px->first, px->second);
  // The plan holds only where the camera lands where the plan expects it.
  bool works = p.p_WC.size() < 2 || (Camera().translation() - p.p_WC[1]).norm() <= 0.015;
  for (size_t i = 1; works && i < p.actions.size(); ++i) {
    const ArmAction a = p.actions[i];
    if (a == ArmAction::kForward || a == ArmAction::kBackward) {
      works =
          arm_.MoveTip(TipDirectionOf(a), kTipStepM).status != control::ArmResult::Status::kFailed;
    } else if (a == ArmAction::kCapture) {
      works = Predict(p.target).passes;
    }
  }
  world_.SetArmJoints(q0);
  if (!works) ++failed_captures[p.target.key];  // it comes last among equals from now on
  return works;
}

}  // namespace horti::expert::internal
