#pragma once

#include <Eigen/Geometry>
#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "agent/expert/expert_agent.h"
#include "agent/expert/internal/site.h"
#include "agent/expert/internal/targets.h"
#include "harness/control/arm_controller.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

// Predicted arm plans: sequences of arm tool calls tried on the expert's scratch world and arm
// controller before any is sent, with the tip camera's view ray-cast instead of rendered.
namespace horti::expert::internal {

// A sequence of arm tool calls for one inspection whose outcome was predicted on the scratch
// world's arm controller: the last call is the capture the judge should accept.
enum class ArmAction { kScanning, kLook, kCenter, kForward, kBackward, kCapture };
struct ArmPlan {
  int order_index = -1;  // the inspection, as an index into the judge's order
  Target target;
  Eigen::Vector3d aim_W = Eigen::Vector3d::Zero();  // the point to centre on
  std::vector<ArmAction> actions;                   // still to send, first first
  std::vector<Eigen::Vector3d> p_WC;                // predicted camera position before each action
  double share = 0;        // predicted share of the image the target covers
  bool sent = false;       // actions.front() was sent and awaits its observation
  bool validated = false;  // PlanStillWorks checked the centring on the real frame
};

// The move_tip_camera direction of a depth step.
control::TipDirection TipDirectionOf(ArmAction a);

// Moves that fold the arm (see ArmPlanner::FoldingMove).
enum class Fold { kHome, kScanning, kBackward, kUp };

// The target's share of a low-resolution tip image at the arm's current pose, and whether the
// judge (with margins for the lower resolution) would accept it there.
struct Prediction {
  double share = 0;
  bool passes = false;
};

// Plans on `world` (the expert's scratch world) with `arm` (its controller). Every method leaves
// the scratch arm where it found it. Frames come from the episode's tool context (the last tip
// frame the agent saw).
class ArmPlanner {
 public:
  ArmPlanner(const ExpertView& view, sim::World& world, control::ArmController& arm,
             const Site& site, const ExpertOptions& options);

  // The tip camera's pose (OpenCV optical frame) on the scratch world.
  Eigen::Isometry3d Camera() const;
  bool ArmAtScanning() const;
  // Whether the tip camera looks horizontally along the base's heading, as from scanning: the
  // orientation every move_tip_camera and centring keeps.
  bool CameraHorizontal() const;

  // The pixel of the last tip frame whose depth point lies nearest to the optical axis through
  // `aim_W` once the camera is centred on it (same offset from the axis).
  std::optional<std::pair<int, int>> PixelFor(const Eigen::Vector3d& aim_W) const;

  // The first move that folds the arm from where it is, dry-run: straight home, back to scanning
  // (from where home works), or a tip step backward or up (from where home works). nullopt when
  // none works.
  std::optional<Fold> FoldingMove();

  // A ray-cast prediction of the photo of `t` at the arm's current pose; it never passes where
  // the photo would repeat one that counted (tasks::Judge::RepeatsCountedCapture) or one the judge
  // refused (NoteRefusedCapture).
  Prediction Predict(const Target& t);

  // The cheapest predicted plan for target `t` of inspection `order_index` starting with the arm
  // where it is (`reset` false; the camera must look as from scanning) or from scanning; `fresh`:
  // the last tip frame was taken at the current pose. nullopt when no centring and at most five
  // depth steps give a photo the judge accepts.
  std::optional<ArmPlan> PlanTarget(int order_index, const Target& t, bool reset, bool fresh);

  // The cheapest predicted plan over the open inspections of `plant_id` and their targets not in
  // `excluded`, from the arm's current pose and from scanning; targets with a refused photo in
  // `failed_captures` come last among equals.
  std::optional<ArmPlan> PlanArm(int plant_id, const std::vector<int>& open,
                                 const std::set<std::string>& excluded,
                                 const std::map<std::string, int>& failed_captures, bool fresh);

  // Before the centring of `p`, which was predicted on a synthetic frame: whether the rest of the
  // plan still gives an accepted photo when centred on the pixel of the real frame it will send
  // (depth points and pixel rounding differ a little, and near an obstacle that matters). A plan
  // that fails counts as a refused photo of its target in `failed_captures`.
  bool PlanStillWorks(ArmPlan& p, std::map<std::string, int>& failed_captures);

  // Records a photo the judge refused: no plan photographs from that pose again.
  void NoteRefusedCapture(const tasks::CapturePose& pose);

 private:
  const sim::CameraIntrinsics& TipIntrinsics();
  // Whether a capture with the scratch robot where it stands would repeat one that counted.
  bool RepeatsCountedCapture() const;
  // Whether the camera stands where a photo the judge refused was taken (the same image again).
  bool RepeatsRefusedCapture() const;
  // A tip frame at the current (simulated) camera pose in which one pixel sees `aim_W`, for a dry
  // run of center_tip_camera_on_target_point; the pixel is returned in `u`, `v`.
  sim::Frame SyntheticFrame(const Eigen::Vector3d& aim_W, int& u, int& v);
  std::optional<ArmPlan> PlanTargetUncached(int order_index, const Target& t, bool reset,
                                            bool fresh);
  // From the centred pose, the fewest forward or backward steps (at most five towards the
  // standoff, two the other way) after which `t` passes; appends them and the capture to `plan`.
  bool StepsToPass(ArmPlan& plan, const Target& t);

  ExpertView view_;
  sim::World& world_;
  control::ArmController& arm_;
  const Site& site_;
  ExpertOptions options_;
  int tip_camera_ = -1;
  std::array<double, 6> scanning_{};
  std::map<std::string, std::optional<ArmPlan>> plan_cache_;  // PlanTarget from scanning
  // The judge's options made stricter for Predict's coarse rays (made on first use).
  const tasks::JudgeOptions& MarginedJudge();
  std::optional<tasks::JudgeOptions> margined_judge_;
  std::vector<tasks::CapturePose> refused_;  // poses of photos the judge refused
  std::vector<char> target_mask_;            // scratch of Predict, per geom
  std::vector<int> near_geoms_;              // scratch of Predict
  std::optional<sim::CameraIntrinsics> tip_intrinsics_;
};

}  // namespace horti::expert::internal
