#include "agent/expert/expert_agent.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <type_traits>

#include "agent/expert/internal/arm_planner.h"
#include "agent/expert/internal/geometry.h"
#include "agent/expert/internal/grid_distance.h"
#include "agent/expert/internal/route.h"
#include "agent/expert/internal/site.h"
#include "agent/expert/internal/targets.h"
#include "core/error.h"
#include "core/vocabulary.h"
#include "harness/control/arm_controller.h"
#include "harness/control/motion.h"
#include "harness/control/planning_grid.h"
#include "harness/perception/camera_geometry.h"
#include "harness/sim/world.h"
#include "scenes/robot_model.h"
#include "tasks/judge_rules.h"
#include "tasks/plant_selection.h"

namespace horti::expert {

using namespace internal;  // NOLINT(google-build-using-namespace): the expert's own parts

namespace {

using perception::OccupancyGrid;
using Status = tasks::SubgoalState::Status;

// Route stops dry-run before the expert drives to the first one.
constexpr int kStopVerifications = 12;
// Failed stops of one plant after which the expert rules the plant out for the subgoal.
constexpr int kStopsPerPlant = 3;

class ExpertAgent : public agent::Agent {
 public:
  ExpertAgent(const ExpertView& view, ExpertOptions options,
              std::shared_ptr<ExpertWorkspace> workspace)
      : view_(view),
        options_((options.Validate(), options)),
        workspace_(workspace ? std::move(workspace) : std::make_shared<ExpertWorkspace>()),
        world_(workspace_->SyncedWorld(view)),
        grid_(control::PlanningGrid(view.tools.map.inflated, view.tools.world.scene())),
        site_(view_, world_, grid_, options_),
        planner_(view_, world_, workspace_->Arm(), site_, options_) {}

  void Begin(const agent::EpisodeStart& start) override {
    for (const auto& t : start.tools) {
      if (t.name == "rotate_robot") rotate_tool_ = t.name;
      if (t.name == "rotate_robot_and_move_forward" && rotate_tool_.empty()) rotate_tool_ = t.name;
    }
  }

  agent::Turn Next() override {
    const agent::Turn turn = Decide();
    proposed_.reset();
    if (turn.kind == agent::Turn::Kind::kToolCall) proposed_ = turn.call;
    return turn;
  }

  void Observe(const agent::ToolCall& call, const agent::Observation& observation) override {
    workspace_->Resync();
    const bool ok = observation.status == StepStatus::kOk;
    frame_fresh_ = TipFrameFresh();
    const bool own = proposed_ && proposed_->name == call.name &&
                     proposed_->arguments_json == call.arguments_json;
    proposed_.reset();
    if (!own) {
      // A call it did not propose (a client that overrides it, as the flawed mock models do): the
      // bookkeeping of its plans describes a call that never ran, so it plans again from the
      // world and the judge's state as they are now.
      shot_.reset();
      plan_.reset();
      drive_.reset();
      return;
    }
    if (drive_ && call.name == "navigate_to_map_point") {
      ++drive_->nav_calls;
      // A drive that could not even start (blocked turning in place) would fail the same way
      // again: give up on the stop.
      if (!ok && (BaseXY() - drive_->from).norm() < 0.01) drive_->failed = true;
    }
    if (drive_ && call.name == rotate_tool_) ++drive_->turns;
    if (plan_ && plan_->sent) AfterPlannedAction(call);
    if (!shot_) return;
    if (call.name == "move_tip_camera") {
      ++shot_->depth_moves;
      if (!ok) shot_->depth_blocked = true;
    }
    if (call.name == "center_tip_camera_on_target_point") {
      ++shot_->centers;
      // An unpredicted centring the arm refused: this target is out of its reach from here.
      if (!ok) {
        banned_targets_.insert(shot_->pose.target.key);
        shot_.reset();
        return;
      }
    }
    if (call.name == "capture_tip_camera_image" && shot_->final_capture) {
      shot_->final_capture = false;
      ++shot_->captures;
      AfterCapture();
    }
  }

  void Notify(const std::string&) override {
    // The judge's state already says what was skipped; the next turn moves on from it.
    shot_.reset();
    plan_.reset();
  }

 private:
  struct Visit {
    int nav = -1;
    int plant_id = -1;
    std::optional<ShotPose> first;  // where to bind the plant, while the subgoal is pending
  };
  struct Drive {
    ShotPose goal;
    bool planned = false;
    std::optional<Eigen::Vector2d> pre;  // a point behind the goal, to arrive facing the target
    bool pre_done = false;
    int nav_calls = 0, turns = 0;
    bool failed = false;
    Eigen::Vector2d from = Eigen::Vector2d::Zero();  // where the last navigate call started
  };
  struct Shot {
    int order_index = -1;  // the inspection, as an index into the judge's order
    ShotPose pose;
    bool needs_base = false;  // the base must first drive to pose.p_W
    bool arm_ready = false;
    int centers = 0, depth_moves = 0, captures = 0;
    bool depth_blocked = false, final_capture = false, retry = false;
  };

  agent::Turn Decide() {
    // Every decision starts from the episode's world as it is; trials move only the scratch copy.
    workspace_->Resync();
    if (view_.judge.AllAchieved()) return Done("every subgoal is achieved");
    if (view_.judge.AllResolved()) return Done("nothing is left to do");
    for (int guard = 0; guard < 12; ++guard) {
      if (auto turn = Step()) return *turn;
    }
    return Done("no plan reaches the remaining subgoals");
  }

  static agent::Turn Done(const std::string& message) {
    agent::Turn t;
    t.kind = agent::Turn::Kind::kDone;
    t.message = message;
    return t;
  }

  static agent::Turn Call(const std::string& name, nlohmann::json args,
                          const std::string& reasoning) {
    args["reasoning"] = reasoning;
    agent::Turn t;
    t.kind = agent::Turn::Kind::kToolCall;
    t.call.name = name;
    t.call.arguments_json = args.dump();
    t.call.reasoning = reasoning;
    return t;
  }

  const scenes::PlantInfo& PlantOf(int id) const {
    return *tasks::FindPlant(world_.scene().metadata, id);
  }

  std::string PlantName(int id) const {
    return perception::LabelOfCrop(PlantOf(id).crop) + " " + std::to_string(id);
  }

  // Whether the tip frame the tools hold (a capture's, or the view a tip move or centring returned)
  // was taken at the tip camera's current pose, so that its pixels can be pointed at.
  bool TipFrameFresh() const {
    const auto& frame = view_.tools.last_tip_frame;
    if (!frame) return false;
    const Eigen::Isometry3d X_WC = planner_.Camera();
    return (frame->X_WC.translation() - X_WC.translation()).norm() < 1e-6 &&
           (frame->X_WC.linear() - X_WC.linear()).norm() < 1e-6;
  }

  Eigen::Vector2d BaseXY() const {
    const sim::BasePose b = world_.base_pose();
    return {b.x_m, b.y_m};
  }

  Status NavStatus(int nav) const {
    const auto& order = view_.judge.order();
    for (size_t i = 0; i < order.size(); ++i) {
      if (order[i].kind == tasks::SubgoalRef::Kind::kNavigation && order[i].index == nav) {
        return view_.judge.states()[i].status;
      }
    }
    HORTI_UNREACHABLE("navigation subgoal not in the judge's order");
  }

  // Pending inspections of a navigation subgoal that the expert has not given up on.
  std::vector<int> OpenInspections(int nav) const {
    std::vector<int> out;
    for (int i : site_.PendingInspections(nav)) {
      if (!given_up_.count(i)) out.push_back(i);
    }
    return out;
  }

  std::set<std::string> ExcludedTargets() const {
    std::set<std::string> out = banned_targets_;
    out.insert(dry_excluded_.begin(), dry_excluded_.end());
    for (const auto& s : view_.judge.states()) {
      if (!s.target.empty()) out.insert(s.target);
    }
    return out;
  }

  // Chooses what to do next: a bound plant with photos left, else the next stop of the route.
  bool ChooseVisit() {
    const BindingState s = CurrentBindings(view_);
    for (size_t n = 0; n < s.nav_plant.size(); ++n) {
      if (s.nav_plant[n] >= 0 && !OpenInspections(static_cast<int>(n)).empty()) {
        visit_ = Visit{static_cast<int>(n), s.nav_plant[n], std::nullopt};
        return true;
      }
    }
    // The route's first stop must be one from which a dry run photographs its plant's first
    // pending inspection: a stop that fails is rejected and the route searched again, with the
    // next best pose on that side of the plant in its place.
    std::optional<Visit> unverified;
    for (int attempt = 0; attempt < kStopVerifications; ++attempt) {
      RouteSearch search(site_, options_.judge, banned_cells_, false);
      const ExpertRoute route = search.Run(BaseXY());
      if (route.stops.empty() || search.first_stop() == nullptr) break;
      const Visit visit{route.stops.front().navigation, route.stops.front().plant_id,
                        *search.first_stop()};
      if (!unverified) unverified = visit;
      if (StopWorks(visit)) {
        visit_ = visit;
        return true;
      }
      site_.Reject(*visit.first);
      // A plant whose best poses on several sides all fail is one whose targets the arm cannot
      // reach: another plant is a better bet than its remaining poses.
      if (++failed_stops_[{visit.plant_id, visit.nav}] >= kStopsPerPlant) {
        site_.RejectPlant(visit.plant_id, visit.nav);
      }
    }
    // No stop verified: the first route's stop is still the best guess.
    visit_ = unverified;
    return visit_.has_value();
  }

  // Whether a dry run at the visit's stop (the base there, the arm from home) finds a photo for
  // the first open inspection of its navigation subgoal.
  bool StopWorks(const Visit& visit) {
    const std::vector<int> open = OpenInspections(visit.nav);
    if (open.empty()) return true;
    const bool fresh = frame_fresh_;
    frame_fresh_ = false;  // no tip frame exists at the stop yet
    const bool works = AtPose(*visit.first, [&] {
      const std::optional<ArmPlan> plan = planner_.PlanArm(
          visit.plant_id, {open.front()}, ExcludedTargets(), failed_captures_, frame_fresh_);
      if (!plan) return false;
      if (open.size() > 1 && !RestFeasible(visit, open, plan->target.key)) {
        site_.RejectPlant(visit.plant_id, visit.nav);
        return false;
      }
      return true;
    });
    frame_fresh_ = fresh;
    return works;
  }

  // Runs `dry_run` with the scratch world's base at `pose` and its arm home, then puts the
  // scratch robot back exactly as it was (dry runs nest).
  template <class DryRun>
  std::invoke_result_t<DryRun&> AtPose(const ShotPose& pose, DryRun&& dry_run) {
    const sim::RobotState saved = world_.robot_state();
    world_.SetBasePose({pose.p_W.x(), pose.p_W.y(), pose.yaw_deg});
    world_.SetArmJoints(scenes::FindArmConfiguration("home", "expert").joints);
    if (options_.on_trial) options_.on_trial();
    auto result = dry_run();
    world_.SetRobotState(saved);
    return result;
  }

  // With the base at the visit's stop: whether every open inspection after the first has a
  // target of its own (other than `first_key`) with a predicted photo, from this stop (the arm
  // from scanning) or from another shot pose around the plant.
  bool RestFeasible(const Visit& visit, const std::vector<int>& open,
                    const std::string& first_key) {
    dry_excluded_ = {first_key};
    bool feasible = true;
    for (size_t i = 1; i < open.size() && feasible; ++i) {
      if (const std::optional<ArmPlan> plan = planner_.PlanArm(
              visit.plant_id, {open[i]}, ExcludedTargets(), failed_captures_, frame_fresh_)) {
        dry_excluded_.insert(plan->target.key);
      } else if (const std::optional<Shot> shot = VerifiedDrive(visit.plant_id, {open[i]})) {
        dry_excluded_.insert(shot->pose.target.key);
      } else {
        feasible = false;
      }
    }
    dry_excluded_.clear();
    return feasible;
  }

  bool VisitDone() const {
    if (!visit_) return true;
    if (NavStatus(visit_->nav) == Status::kPending) return false;
    return OpenInspections(visit_->nav).empty();
  }

  // Sends the arm home, or first where a dry run shows the way home is open from (FoldingMove);
  // home when nothing does.
  agent::Turn ArmHome(const std::string& why) {
    const Fold fold = planner_.FoldingMove().value_or(Fold::kHome);
    switch (fold) {
      case Fold::kHome:
        return Call("set_joint_configuration", {{"configuration_mode", "home_position"}}, why);
      case Fold::kScanning:
        return Call("set_joint_configuration", {{"configuration_mode", "scanning_position"}},
                    "The arm cannot fold straight from here; going back to scanning first, from "
                    "where it can.");
      case Fold::kBackward:
      case Fold::kUp: {
        const std::string name = fold == Fold::kUp ? "up" : "backward";
        return Call("move_tip_camera", {{"direction", name}},
                    "The arm cannot fold from here; moving the tip camera " + name +
                        " first, from where it can.");
      }
    }
    return Call("set_joint_configuration", {{"configuration_mode", "home_position"}}, why);
  }

  // One decision; nullopt when the state changed and the decision is to be made again.
  std::optional<agent::Turn> Step() {
    if (visit_ && VisitDone()) {
      visit_.reset();
      shot_.reset();
      drive_.reset();
    }
    if (!visit_ && !ChooseVisit()) return Done("no reachable plant serves the remaining subgoals");
    if (NavStatus(visit_->nav) == Status::kPending) {
      if (!visit_->first) {
        visit_.reset();
        return std::nullopt;
      }
      if (auto turn = DriveTo(*visit_->first)) return turn;
      // Arrived (or gave up) without binding the plant: the plan was wrong here; try another.
      banned_cells_.insert(visit_->first->cell);
      visit_.reset();
      drive_.reset();
      return std::nullopt;
    }
    // The judge may bind the plant on arrival, before the turn to the heading the stop's photo
    // was verified from: finish that turn first (one call, where a photo planned from the
    // arrival heading often fails and costs more).
    if (visit_->first && drive_ && !drive_->failed && drive_->goal.cell == visit_->first->cell &&
        drive_->goal.yaw_deg == visit_->first->yaw_deg) {
      if (auto turn = DriveTo(*visit_->first)) return turn;
      drive_.reset();
    }
    const int bound = CurrentBindings(view_).nav_plant[visit_->nav];
    return Photograph(bound >= 0 ? bound : visit_->plant_id);
  }

  double PathHeading(const std::vector<Eigen::Vector2d>& waypoints) const {
    for (size_t i = waypoints.size(); i >= 2; --i) {
      const Eigen::Vector2d d = waypoints[i - 1] - waypoints[i - 2];
      if (d.norm() > 1e-3) return std::atan2(d.y(), d.x()) / kDeg;
    }
    return world_.base_pose().yaw_deg;
  }

  // Whether arriving at (p, yaw) would let the judge bind anything but `plant_id`.
  bool BindsWrongPlant(const Eigen::Vector2d& p, double yaw_deg, int plant_id) const {
    const auto [nav, plant] =
        SimulateBinding(site_, CurrentBindings(view_), p.x(), p.y(), yaw_deg, options_.judge);
    return nav >= 0 && plant != plant_id;
  }

  // Decides whether to come in through a point behind the goal, so that the last leg is straight
  // along the goal's heading: when the planned path would end facing elsewhere by less than the
  // smallest turn the tools allow, or would end in a pose that binds the wrong plant.
  std::optional<Eigen::Vector2d> PrePoint(const ShotPose& goal) const {
    const control::PlanResult plan = control::PlanPath(grid_, BaseXY(), goal.p_W);
    if (!plan.ok() || plan.status == control::PlanStatus::kGoalSnapped) return std::nullopt;
    const double arrive = PathHeading(plan.waypoints);
    const double delta = std::abs(tasks::WrapDeg(goal.yaw_deg - arrive));
    const bool polar = rotate_tool_ == "rotate_robot";
    const bool wrong = BindsWrongPlant(goal.p_W, arrive, goal.plant_id);
    if (!wrong && (delta <= 3 || !polar || delta >= 20)) return std::nullopt;
    const Eigen::Vector2d v(std::cos(goal.yaw_deg * kDeg), std::sin(goal.yaw_deg * kDeg));
    for (double back : {0.35, 0.5, 0.25, 0.7}) {
      const Eigen::Vector2d pre = RoundMm(goal.p_W - back * v);
      const auto [ix, iy] = grid_.CellOf(pre.x(), pre.y());
      if (!IsFree(grid_, ix, iy) || !control::SegmentIsFree(grid_, pre, goal.p_W) ||
          !site_.TurnFree(pre)) {
        continue;
      }
      const control::PlanResult to_pre = control::PlanPath(grid_, BaseXY(), pre);
      if (!to_pre.ok() || to_pre.status == control::PlanStatus::kGoalSnapped) continue;
      if (BindsWrongPlant(pre, PathHeading(to_pre.waypoints), goal.plant_id)) continue;
      return pre;
    }
    return std::nullopt;
  }

  agent::Turn Navigate(const Eigen::Vector2d& p, int plant_id, const std::string& why) {
    if (drive_) drive_->from = BaseXY();
    return Call(
        "navigate_to_map_point",
        {{"x", RoundMm(p).x()}, {"y", RoundMm(p).y()}, {"object_name", PlantName(plant_id)}}, why);
  }

  // Drives to a shot pose; nullopt once there (or when it cannot get there: drive_->failed).
  std::optional<agent::Turn> DriveTo(const ShotPose& goal) {
    if (!drive_ || drive_->goal.cell != goal.cell || drive_->goal.yaw_deg != goal.yaw_deg) {
      drive_ = Drive{goal};
    }
    Drive& d = *drive_;
    if (d.failed) return std::nullopt;
    const std::string plant = PlantName(goal.plant_id);
    if ((BaseXY() - goal.p_W).norm() > 0.05) {
      if (d.nav_calls >= 4) {
        d.failed = true;
        return std::nullopt;
      }
      if (!control::ArmIsHome(world_)) {
        return ArmHome("The base only drives with the arm folded; folding it before driving.");
      }
      if (!d.planned) {
        d.pre = PrePoint(goal);
        d.planned = true;
      }
      if (d.pre && !d.pre_done) {
        if ((BaseXY() - *d.pre).norm() > 0.05) {
          return Navigate(*d.pre, goal.plant_id,
                          "Driving to the aisle point " + Num((goal.p_W - *d.pre).norm()) +
                              " m short of my stop at " + plant + ", to come in facing it.");
        }
        d.pre_done = true;
      }
      return Navigate(goal.p_W, goal.plant_id,
                      "Driving to the free floor " +
                          Num((PlantOf(goal.plant_id).position_W.head<2>() - goal.p_W).norm()) +
                          " m from " + plant + ", where the tip camera reaches its " +
                          goal.target.key + ".");
    }
    const double delta = tasks::WrapDeg(goal.yaw_deg - world_.base_pose().yaw_deg);
    const bool polar = rotate_tool_ == "rotate_robot";
    if (std::abs(delta) > 3 && !rotate_tool_.empty() && (!polar || std::abs(delta) >= 20) &&
        d.turns < 2) {
      if (!control::ArmIsHome(world_)) {
        return ArmHome("The base only turns with the arm folded; folding it first.");
      }
      // To a thousandth of a degree: the dry runs at the stop assumed its exact heading.
      const double angle = std::min(180.0, std::round(std::abs(delta) * 1000) / 1000);
      const std::string why = "Turning " + Num(angle, 1) + " degrees to face " + plant + ".";
      if (polar) {
        return Call("rotate_robot", {{"angle", angle}, {"direction", delta > 0 ? "left" : "right"}},
                    why);
      }
      return Call("rotate_robot_and_move_forward",
                  {{"angle", angle},
                   {"direction", delta > 0 ? "counterclockwise" : "clockwise"},
                   {"distance", 0}},
                  why);
    }
    return std::nullopt;
  }

  // The next target of an inspection and where to photograph it from: from where the base stands
  // when one centring move reaches it, else from the best shot pose, whichever needs fewer calls.
  std::optional<Shot> PlanShot(int order_index, int plant_id) {
    const auto& insp = site_.InspectionAt(order_index);
    const std::set<std::string> excluded = ExcludedTargets();
    const sim::BasePose b = world_.base_pose();
    const Eigen::Vector2d v(std::cos(b.yaw_deg * kDeg), std::sin(b.yaw_deg * kDeg));
    const Eigen::Vector2d n(-v.y(), v.x());
    const Eigen::Matrix3d R = HorizontalCamera(b.yaw_deg);
    const double arm_calls = planner_.ArmAtScanning() ? 0 : 1;
    std::optional<Shot> best;
    double best_cost = 1e9;
    for (const Target& t : TargetsOf(world_, plant_id, insp.part, insp.attribute)) {
      if (excluded.count(t.key)) continue;
      const Eigen::Vector2d rel = t.p_W.head<2>() - BaseXY();
      const double fwd = rel.dot(v), lateral = rel.dot(n), h = t.p_W.z();
      if (h < kMinCameraHeightM || h > kMaxCameraHeightM) continue;
      if (std::abs(lateral) < MinLateral(h) - 0.02 || std::abs(lateral) > kMaxLateralM) continue;
      const double s = site_.StandoffFor(t);
      const double steps = std::round((fwd - kScanningForwardM - s) / kTipStepM);
      if (steps < -2 || steps > 4) continue;
      const double vis = site_.Visibility(t, t.p_W - s * R.col(2), R);
      if (vis < 0.6) continue;
      const double cost = arm_calls + 3 + std::abs(steps) + 10 * (1 - vis);
      if (cost < best_cost - 1e-9) {
        best_cost = cost;
        Shot shot;
        shot.order_index = order_index;
        shot.pose = {plant_id, t, s, BaseXY(), b.yaw_deg, lateral, -1, 0, 0};
        best = shot;
      }
    }
    const double drive_calls = (control::ArmIsHome(world_) ? 0 : 1) + 2 + 1 + 3;
    if (best_cost > drive_calls) {
      std::vector<ShotPose> poses =
          site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, true);
      // When no view is clear, the least occluded one is still worth a photo.
      if (poses.empty()) {
        poses = site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, false);
      }
      for (const ShotPose& p : poses) {
        if (banned_cells_.count(p.cell) || BindsWrongPlant(p.p_W, p.yaw_deg, plant_id)) continue;
        if (drive_calls + 0.5 * p.score < best_cost - 1e-9) {
          Shot shot;
          shot.order_index = order_index;
          shot.pose = p;
          shot.needs_base = true;
          best = shot;
        }
        break;
      }
    }
    return best;
  }

  // The pixel of the last tip frame to centre on so that p_W comes to the image centre: the one
  // whose depth point lies nearest to the optical axis through p_W, or on a retry the target's
  // visible pixel nearest to its mask centroid (the judge scores the visible part).
  std::optional<std::pair<int, int>> CentringPixel(const Shot& s) const {
    const auto& frame = view_.tools.last_tip_frame;
    if (!frame || frame->depth_m.empty()) return std::nullopt;
    const auto& k = frame->intrinsics;
    if (s.retry && !frame->geom_ids.empty()) {
      const auto& geoms = s.pose.target.geoms;
      double su = 0, sv = 0;
      int count = 0;
      for (int v = 0; v < k.height; ++v) {
        for (int u = 0; u < k.width; ++u) {
          const int g = frame->geom_ids[static_cast<size_t>(v) * k.width + u];
          if (g >= 0 && std::find(geoms.begin(), geoms.end(), g) != geoms.end()) {
            su += u;
            sv += v;
            ++count;
          }
        }
      }
      if (count > 0) {
        const double cu = su / count, cv = sv / count;
        double best = 1e18;
        std::optional<std::pair<int, int>> out;
        for (int v = 0; v < k.height; ++v) {
          for (int u = 0; u < k.width; ++u) {
            const size_t i = static_cast<size_t>(v) * k.width + u;
            const int g = frame->geom_ids[i];
            if (g < 0 || frame->depth_m[i] <= 0 ||
                std::find(geoms.begin(), geoms.end(), g) == geoms.end()) {
              continue;
            }
            const double e = (u - cu) * (u - cu) + (v - cv) * (v - cv);
            if (e < best) {
              best = e;
              out = {{u, v}};
            }
          }
        }
        if (out) return out;
      }
    }
    return planner_.PixelFor(s.pose.target.p_W);
  }

  // After a close-up the judge rejected: come closer when the target was small and centre on what
  // is visible of it, or give up on it after captures_per_target photos.
  void AfterCapture() {
    if (!shot_) return;
    if (view_.judge.states()[shot_->order_index].status != Status::kPending) {
      shot_.reset();
      return;
    }
    NoteRefusedCapture();
    const auto& capture = view_.tools.captures.back();
    int pixels = 0;
    const bool cluster = shot_->pose.target.key.rfind("cluster", 0) == 0;
    sim::Silhouette alone;
    for (const auto& o : capture.objects) {
      const std::string key =
          cluster ? tasks::ClusterTargetKey(o.cluster_id) : tasks::ObjectTargetKey(o.object_id);
      if (key != shot_->pose.target.key) continue;
      pixels += o.pixels;
      if (!cluster) alone = o.silhouette;
    }
    for (const auto& c : capture.clusters) {
      if (cluster && tasks::ClusterTargetKey(c.cluster_id) == shot_->pose.target.key) {
        alone = c.silhouette;
      }
    }
    if (shot_->captures >= options_.captures_per_target || pixels == 0) {
      banned_targets_.insert(shot_->pose.target.key);
      shot_.reset();
      return;
    }
    // Back off when the frame cut it off or it filled the frame, come closer when it was small.
    const tasks::FramingRule& rule = options_.judge.FramingFor(shot_->pose.target.part);
    const double image_px = static_cast<double>(capture.width) * capture.height;
    const double span = alone.empty() ? 0
                                      : std::max((alone.x1 - alone.x0) / capture.width,
                                                 (alone.y1 - alone.y0) / capture.height);
    if (!alone.empty() && ((rule.min_in_frame > 0 && alone.in_frame_px < 0.95 * alone.full_px) ||
                           alone.full_px > rule.max_area * image_px)) {
      shot_->pose.standoff_m =
          std::min(options_.max_standoff_m, shot_->pose.standoff_m + kTipStepM);
    } else if (span < 1.3 * rule.min_extent || pixels < 1.3 * rule.min_visible * image_px) {
      shot_->pose.standoff_m =
          std::max(options_.min_standoff_m, shot_->pose.standoff_m - kTipStepM);
    }
    shot_->retry = true;
    shot_->centers = 0;
  }

  std::optional<agent::Turn> Photograph(int plant) {
    const std::vector<int> open = OpenInspections(visit_->nav);
    if (open.empty()) {
      visit_.reset();
      return std::nullopt;
    }
    if (shot_ && std::find(open.begin(), open.end(), shot_->order_index) == open.end()) {
      shot_.reset();
    }
    if (PlanHolds() && planner_.PlanStillWorks(*plan_, failed_captures_)) return RunPlan();
    plan_.reset();
    if (!shot_) {
      plan_ = planner_.PlanArm(plant, open, ExcludedTargets(), failed_captures_, frame_fresh_);
      if (plan_) return RunPlan();
      shot_ = VerifiedDrive(plant, open);
      // Before an unpredicted attempt, a wider search: a photo missed here is a skipped subgoal.
      if (!shot_) shot_ = VerifiedDrive(plant, open, 48, 8);
      if (!shot_) shot_ = PlanShot(open.front(), plant);
      if (!shot_) {
        given_up_.insert(open.front());
        return std::nullopt;
      }
    }
    Shot& s = *shot_;
    const std::string what = s.pose.target.key + " of " + PlantName(plant);
    if (s.needs_base) {
      if (auto turn = DriveTo(s.pose)) return turn;
      if (drive_ && drive_->failed) {
        banned_cells_.insert(s.pose.cell);
        shot_.reset();
        drive_.reset();
        return std::nullopt;
      }
      s.needs_base = false;
      drive_.reset();
      // The target the dry run verified from this pose first, then any other.
      plan_ = planner_.PlanTarget(s.order_index, s.pose.target, !planner_.ArmAtScanning(),
                                  frame_fresh_);
      if (!plan_)
        plan_ = planner_.PlanArm(plant, open, ExcludedTargets(), failed_captures_, frame_fresh_);
      if (plan_) {
        shot_.reset();
        return RunPlan();
      }
    }
    if (!s.arm_ready) {
      if (!planner_.ArmAtScanning()) {
        return Call("set_joint_configuration", {{"configuration_mode", "scanning_position"}},
                    "Raising the tip camera to look for " + what + ".");
      }
      s.arm_ready = true;
    }
    const Eigen::Isometry3d X_WC = planner_.Camera();
    const Eigen::Vector3d rel = s.pose.target.p_W - X_WC.translation();
    const double x = rel.dot(X_WC.linear().col(0)), y = rel.dot(X_WC.linear().col(1));
    const double z = rel.dot(X_WC.linear().col(2));
    const bool off_axis = s.retry || std::hypot(x, y) > 0.02;
    if (off_axis && s.centers < (s.retry ? 1 : 2)) {
      if (!frame_fresh_) {
        return Call("capture_tip_camera_image", nlohmann::json::object(),
                    "Looking with the tip camera before moving it to " + what + ".");
      }
      if (auto px = CentringPixel(s)) {
        return Call("center_tip_camera_on_target_point", {{"x", px->first}, {"y", px->second}},
                    "Centring the tip camera on " + what + ", seen at pixel (" +
                        std::to_string(px->first) + ", " + std::to_string(px->second) + ").");
      }
    }
    const int steps = static_cast<int>(std::lround((z - s.pose.standoff_m) / kTipStepM));
    if (steps != 0 && !s.depth_blocked && s.depth_moves < 6) {
      return Call("move_tip_camera", {{"direction", steps > 0 ? "forward" : "backward"}},
                  "Bringing the tip camera to " + Num(s.pose.standoff_m) + " m from " + what + ".");
    }
    s.final_capture = true;
    return Call("capture_tip_camera_image", nlohmann::json::object(),
                "Taking the close-up photo of " + what + ".");
  }

  // The best shot pose (by ShotPoses' score, among the first few of each open inspection) from
  // which a predicted plan photographs its target: the base and arm are put there for the dry run
  // (arm from home to scanning) and put back.
  std::optional<Shot> VerifiedDrive(int plant_id, const std::vector<int>& open, int max_tries = 16,
                                    int tries_per_target = 3) {
    const std::set<std::string> excluded = ExcludedTargets();
    const sim::BasePose b0 = world_.base_pose();
    std::optional<Shot> best;
    double best_cost = 1e9;
    for (int order_index : open) {
      const auto& insp = site_.InspectionAt(order_index);
      std::vector<ShotPose> poses =
          site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, true);
      if (poses.empty()) {
        poses = site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, false);
      }
      int tried = 0;
      std::map<std::string, int> targets_tried;
      for (const ShotPose& p : poses) {
        if (tried >= max_tries) break;
        if (banned_cells_.count(p.cell) || BindsWrongPlant(p.p_W, p.yaw_deg, plant_id)) continue;
        if ((p.p_W - BaseXY()).norm() < 0.05 &&
            std::abs(tasks::WrapDeg(p.yaw_deg - b0.yaw_deg)) < 3) {
          continue;  // planned from here already
        }
        // A few poses per target: another target is likelier to work than yet another pose.
        if (targets_tried[p.target.key]++ >= tries_per_target) continue;
        ++tried;
        const std::optional<ArmPlan> plan =
            AtPose(p, [&] { return planner_.PlanTarget(order_index, p.target, true, false); });
        if (!plan) continue;
        const double cost = plan->actions.size() + 0.5 * p.score;
        if (cost < best_cost) {
          best_cost = cost;
          Shot shot;
          shot.order_index = order_index;
          shot.pose = p;
          shot.needs_base = true;
          best = shot;
        }
        break;
      }
    }
    return best;
  }

  // Sends the next action of plan_.
  agent::Turn RunPlan() {
    ArmPlan& p = *plan_;
    const std::string what = p.target.key + " of " + PlantName(PlantOfPlan());
    p.sent = true;
    switch (p.actions.front()) {
      case ArmAction::kScanning:
        return Call("set_joint_configuration", {{"configuration_mode", "scanning_position"}},
                    "Raising the tip camera to photograph " + what + ".");
      case ArmAction::kLook:
        return Call("capture_tip_camera_image", nlohmann::json::object(),
                    "Looking with the tip camera before moving it to " + what + ".");
      case ArmAction::kCenter: {
        const auto px = planner_.PixelFor(p.aim_W);
        HORTI_CHECK(px.has_value(), "centring without a tip frame");
        return Call("center_tip_camera_on_target_point", {{"x", px->first}, {"y", px->second}},
                    "Centring the tip camera on " + what + ", seen at pixel (" +
                        std::to_string(px->first) + ", " + std::to_string(px->second) + ").");
      }
      case ArmAction::kForward:
      case ArmAction::kBackward:
        return Call(
            "move_tip_camera",
            {{"direction", p.actions.front() == ArmAction::kForward ? "forward" : "backward"}},
            "Stepping the tip camera " +
                std::string(p.actions.front() == ArmAction::kForward ? "closer to "
                                                                     : "back from ") +
                what + " so that it fills the photo.");
      case ArmAction::kCapture:
        return Call("capture_tip_camera_image", nlohmann::json::object(),
                    "Taking the close-up photo of " + what + ".");
    }
    HORTI_UNREACHABLE("unknown arm action");
  }

  // The last capture achieved nothing: the planner never takes the same photo again.
  void NoteRefusedCapture() {
    if (view_.tools.captures.empty()) return;
    const tools::TipCapture& c = view_.tools.captures.back();
    planner_.NoteRefusedCapture(
        {{c.base.x_m, c.base.y_m, c.base.yaw_deg}, {c.arm_joints.begin(), c.arm_joints.end()}});
  }

  int PlantOfPlan() const {
    return view_.judge.states()[plan_->order_index].status == Status::kAchieved
               ? view_.judge.states()[plan_->order_index].plant_id
               : (visit_ ? visit_->plant_id : -1);
  }

  void AfterPlannedAction(const agent::ToolCall& call) {
    ArmPlan& p = *plan_;
    p.sent = false;
    const ArmAction a = p.actions.front();
    p.actions.erase(p.actions.begin());
    p.p_WC.erase(p.p_WC.begin());
    if (view_.judge.states()[p.order_index].status != Status::kPending) {
      plan_.reset();
      return;
    }
    if (a == ArmAction::kCapture && call.name == "capture_tip_camera_image") {
      NoteRefusedCapture();
      if (++failed_captures_[p.target.key] >= options_.captures_per_target) {
        banned_targets_.insert(p.target.key);
      }
      plan_.reset();
    }
  }

  // Whether plan_ still holds: the camera is where the plan expected it before its next action.
  bool PlanHolds() const {
    if (!plan_ || plan_->actions.empty()) return false;
    const std::vector<int> open = OpenInspections(visit_->nav);
    if (std::find(open.begin(), open.end(), plan_->order_index) == open.end()) return false;
    if ((planner_.Camera().translation() - plan_->p_WC.front()).norm() > 0.015) return false;
    if (plan_->actions.front() == ArmAction::kCenter && !frame_fresh_) return false;
    return true;
  }

  ExpertView view_;
  ExpertOptions options_;
  std::shared_ptr<ExpertWorkspace> workspace_;
  sim::World& world_;  // the workspace's scratch world: every plan and trial move runs on it
  OccupancyGrid grid_;
  Site site_;
  ArmPlanner planner_;
  std::string rotate_tool_;
  std::optional<Visit> visit_;
  std::optional<Drive> drive_;
  std::optional<Shot> shot_;
  std::optional<ArmPlan> plan_;
  std::map<std::string, int> failed_captures_;  // per target key: planned photos the judge refused
  std::set<int> banned_cells_;
  std::set<std::string> banned_targets_;
  std::map<std::pair<int, int>, int> failed_stops_;  // (plant, navigation subgoal) -> stops
  std::set<std::string> dry_excluded_;  // targets a feasibility dry run has already assigned
  std::set<int> given_up_;
  bool frame_fresh_ = false;
  std::optional<agent::ToolCall> proposed_;  // the call of the last turn, until observed
};

}  // namespace

void ExpertOptions::Validate() const {
  auto check = [](bool ok, const char* field, double value, const char* range) {
    if (!ok) {
      throw InputError("expert", field, std::string("must be ") + range + ", got " + Num(value, 3));
    }
  };
  check(min_stem_distance_m > 0 && min_stem_distance_m <= max_stem_distance_m,
        "min_stem_distance_m", min_stem_distance_m, "in (0, max_stem_distance_m]");
  check(max_stem_distance_m < 1.0, "max_stem_distance_m", max_stem_distance_m,
        "below the judge's default reach of 1 m");
  check(preferred_stem_distance_m >= min_stem_distance_m &&
            preferred_stem_distance_m <= max_stem_distance_m,
        "preferred_stem_distance_m", preferred_stem_distance_m, "between the limits");
  check(standoff_margin >= 1, "standoff_margin", standoff_margin, ">= 1");
  check(closeup_share >= 0 && closeup_share < 1, "closeup_share", closeup_share, "in [0, 1)");
  check(min_standoff_m > 0 && min_standoff_m <= max_standoff_m, "min_standoff_m", min_standoff_m,
        "in (0, max_standoff_m]");
  check(captures_per_target >= 1, "captures_per_target", captures_per_target, ">= 1");
}

struct ExpertWorkspace::Impl {
  const sim::World* source = nullptr;
  const perception::OccupancyOctree* octree = nullptr;
  std::string scene;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<control::ArmController> arm;
};

ExpertWorkspace::ExpertWorkspace() : impl_(std::make_unique<Impl>()) {}
ExpertWorkspace::~ExpertWorkspace() = default;

sim::World& ExpertWorkspace::SyncedWorld(const ExpertView& view) {
  Impl& w = *impl_;
  const sim::World& source = view.tools.world;
  if (w.source != &source || w.octree != &view.tools.map.octree ||
      w.scene != source.scene().metadata.scene) {
    w.arm.reset();
    w.world = std::make_unique<sim::World>(source.MakeScratch());
    // The tools' own controller settings, so that a move tried here is the move the tool makes.
    w.arm = std::make_unique<control::ArmController>(
        *w.world, control::ArmObstacles::Octree(view.tools.map.octree));
    w.source = &source;
    w.octree = &view.tools.map.octree;
    w.scene = source.scene().metadata.scene;
  }
  Resync();
  return *w.world;
}

control::ArmController& ExpertWorkspace::Arm() {
  HORTI_CHECK(impl_->arm != nullptr, "ExpertWorkspace::Arm before SyncedWorld");
  return *impl_->arm;
}

void ExpertWorkspace::Resync() {
  HORTI_CHECK(impl_->world != nullptr, "ExpertWorkspace::Resync before SyncedWorld");
  impl_->world->CopyStateFrom(*impl_->source);
}

ExpertRoute PlanExpertRoute(const ExpertView& view, const OccupancyGrid& planning_grid,
                            const ExpertOptions& options, bool exhaustive) {
  options.Validate();
  Site site(view, view.tools.world, planning_grid, options);
  RouteSearch search(site, options.judge, {}, exhaustive);
  const sim::BasePose b = view.tools.world.base_pose();
  return search.Run({b.x_m, b.y_m});
}

std::unique_ptr<agent::Agent> MakeExpertAgent(const ExpertView& view, ExpertOptions options,
                                              std::shared_ptr<ExpertWorkspace> workspace) {
  return std::make_unique<ExpertAgent>(view, options, std::move(workspace));
}

}  // namespace horti::expert
