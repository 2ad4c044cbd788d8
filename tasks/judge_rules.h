#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "scenes/scene.h"
#include "tasks/task.h"

// The judge's rules as pure functions: which plant a base pose binds to a navigation subgoal,
// which photograph targets a capture shows and whether one satisfies an inspection, and which
// targets a plant offers. The online judge (tasks/judge.h), the task generator and the scripted
// expert all call these, so that the rule each of them relies on is written once.
namespace horti::tasks {

// What a close-up of one kind of target must show, as a person judges a photo: the target is its
// subject, mostly visible, neither a speck nor so close that the frame cuts it off.
struct FramingRule {
  // Share of the target's silhouette (the target drawn alone from the same pose) inside the
  // image; 0 for a kind that runs on past any close-up (a stem).
  double min_in_frame = 0.85;
  // Share of its silhouette inside the image that is seen, not hidden behind something else.
  double min_unoccluded = 0.6;
  // The larger side of what the image holds of it (bounding box), as a share of the image's side.
  double min_extent = 0.12;
  // Its whole silhouette's area as a share of the image's (a close-up, not a wall of colour).
  double max_area = 0.45;
  // What the image shows of it (seen pixels) as a share of the image's: a thin stem or an
  // edge-on leaf can span the image and still be a sliver.
  double min_visible = 0;
  // The photo's subject: no other target of its kind in view (of any plant or attribute) shows
  // more than this many times its seen pixels. 0: not checked (a stem is photographed among
  // others).
  double subject_ratio = 0;
};

// Thresholds of the automatic judge. The framing rules per kind are calibrated against a
// labelled set of captures (tasks/calibration/, docs/tasks.md).
struct JudgeOptions {
  double reach_radius_m = 1.0;       // base centre to plant stem, in the floor plane
  double front_half_angle_deg = 45;  // the plant must lie within this angle of the heading
  double central_fraction = 0.5;     // the target's centroid must lie in the middle half (w and h)
  // By inspected part (fruit, fruit_cluster, leaf, stem, lettuce_head); DefaultFraming().
  std::map<std::string, FramingRule> framing;
  JudgeOptions();
  // The rule for `part` (the fruit's for a part without one of its own).
  const FramingRule& FramingFor(const std::string& part) const;
  // A capture repeats an earlier one (the same image again) when its base position, heading and
  // every arm joint are within these of that capture's.
  double repeat_position_m = 0.001;
  double repeat_yaw_deg = 0.1;
  double repeat_joint_rad = 0.001;
  // Throws InputError naming `source` and the field for a value out of range.
  void Validate(const std::string& source) const;
};
std::map<std::string, FramingRule> DefaultFraming();

struct BasePose {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

// A target drawn alone from a capture's pose (sim::Silhouette, in the judge's terms): areas in
// image pixels, a bounding box in image pixel coordinates (it may reach outside the image).
struct Outline {
  double full_px = 0;      // the whole silhouette
  double in_frame_px = 0;  // the part inside the image
  double x0 = 1, y0 = 1, x1 = 0, y1 = 0;
  bool clipped = false;  // larger than the measuring canvas: far more than the image holds
  bool known() const { return full_px > 0; }
};

// One object seen in a tip-camera capture, from the segmentation (ground truth).
struct CaptureObject {
  int object_id = -1;
  int plant_id = -1;
  std::string part;  // scenes::PartName
  std::string color, ripeness;
  int cluster_id = -1;
  int pixels = 0;
  double centroid_dx_px = 0, centroid_dy_px = 0;  // mask centroid minus image centre
  Outline outline;                                // unknown for specks and parts not inspected
};

// A fruit cluster or lettuce head in a capture, drawn alone (all geoms of its cluster id).
struct CaptureCluster {
  int cluster_id = -1;
  int plant_id = -1;
  Outline outline;
};

// Where a tip capture was taken from: the base pose and the arm's joints (rad, in the robot
// model's joint order).
struct CapturePose {
  BasePose base;
  std::vector<double> arm_joints_rad;
};

struct CaptureTruth {
  int width = 0, height = 0;
  std::vector<CaptureObject> objects;
  std::vector<CaptureCluster> clusters;
  std::optional<CapturePose> pose;  // nullopt: not known (such a capture is never a repeat)
};

// Whether two captures were taken from the same pose (and so show the same image of the static
// greenhouse): base position, heading and every arm joint within the options' repeat tolerances.
// Poses with different numbers of joints differ.
bool SameCapturePose(const CapturePose& a, const CapturePose& b, const JudgeOptions& options);

// An angle in degrees wrapped to [-180, 180).
double WrapDeg(double angle_deg);

// --- navigation: binding a plant ------------------------------------------------------------

// `bound[n]` is the plant bound to navigation subgoal n, -1 for none. A plant binds to at most
// one navigation subgoal.
bool PlantFree(const std::vector<int>& bound, int plant_id, int except_navigation);
// Whether binding `plant_id` to subgoal `navigation` keeps "in different rows" true: when that
// subgoal asks for a different row, no other subgoal asking the same may hold a plant of its row.
// `bound` may be shorter than the task's subgoals (the ones not listed hold nothing).
bool RowFree(const Task& task, const scenes::SceneMetadata& scene, const std::vector<int>& bound,
             int plant_id, int navigation);

// The distance (m, floor plane) from the base to the plant's stem when the stem is within the
// judge's reach and front cone, else nullopt.
std::optional<double> BindingDistance(const scenes::PlantInfo& plant, const BasePose& base,
                                      const JudgeOptions& options);

// The plant the robot stands in front of at `base`: the nearest plant, of any crop, whose stem is
// within reach and the front cone (BindingDistance); of two at the same distance the one listed
// first in the metadata. nullopt when no plant is in reach and in front.
std::optional<int> FacedPlant(const scenes::SceneMetadata& scene, const BasePose& base,
                              const JudgeOptions& options);

struct Binding {
  int navigation = -1;
  int plant_id = -1;
};
// The judge's binding rule at a base pose: a navigation subgoal is reached at one plant at a
// time, the faced plant (FacedPlant); no other plant can bind there. It binds to the first
// navigation subgoal in order with `pending[n]` set that accepts it (`accepted[n]`) and for which
// it is free by PlantFree and RowFree. nullopt when nothing binds, among others when the faced
// plant is already bound (a pose that bound its plant binds nothing else) or is of another crop.
std::optional<Binding> BindingAt(const Task& task, const scenes::SceneMetadata& scene,
                                 const std::vector<std::vector<int>>& accepted,
                                 const std::vector<int>& bound, const std::vector<char>& pending,
                                 const BasePose& base, const JudgeOptions& options);

// --- ordered tasks ------------------------------------------------------------------------------

// Whether the subgoals of navigation subgoal `navigation` (its own and its inspections') may be
// achieved now. Always for an unordered task; for an ordered one (Task::ordered) once every
// subgoal before that navigation subgoal in SubgoalOrder is resolved, `resolved[i]` saying so for
// SubgoalOrder(task)[i]: the plants are served in the order the prompt lists them, the
// inspections of one plant in any order.
bool GroupOpen(const Task& task, const std::vector<char>& resolved, int navigation);

// --- inspection: photograph targets -----------------------------------------------------------

// Whether an inspection of `part` photographs a union of objects (a fruit cluster: its fruits; a
// lettuce head: its core and leaves) rather than a single object.
bool IsUnionPart(const std::string& part);
// Whether an object of part `member_part` counts towards a union target of `part`.
bool IsUnionMember(const std::string& part, const std::string& member_part);
// Whether a union of `part` is a target only when its core is among its members (a lettuce head).
bool UnionNeedsCore(const std::string& part);
// The judge's names of targets: "object 412", "cluster 17".
std::string ObjectTargetKey(int object_id);
std::string ClusterTargetKey(int cluster_id);

// One photograph target of a capture: an object, or the union of a cluster's members.
struct CaptureTarget {
  std::string key;
  std::string part;             // the inspected part
  int pixels = 0;               // seen (in the image, not hidden)
  double dx = 0, dy = 0;        // centroid of what is seen minus image centre (px)
  std::string color, ripeness;  // a cluster's are those of its most visible fruit
  Outline outline;              // the target drawn alone
  // The most pixels seen of any other target of its part in the capture, of any plant (0: none,
  // or not known).
  int rival_pixels = 0;
};
// The targets of `part` on plant `plant_id` that `capture` shows, most pixels first (stable).
std::vector<CaptureTarget> CaptureTargets(const CaptureTruth& capture, const std::string& part,
                                          int plant_id);

enum class TargetFault {
  kNone,
  kAttribute,   // not the colour or ripeness asked for
  kCropped,     // the image border cuts off too much of it
  kHidden,      // too much of what the image holds of it is behind something else
  kTooSmall,    // a speck, not a close-up
  kTooClose,    // it fills the frame
  kOffCentre,   // its centroid is outside the middle of the image
  kNotSubject,  // another target of its kind in view is far more prominent
};
// A short phrase for a fault ("cut off by the image border").
const char* TargetFaultText(TargetFault fault);

// The measures the framing rule looks at, for a target of a `width` x `height` capture.
struct Framing {
  double in_frame = 0;    // share of the silhouette inside the image
  double unoccluded = 0;  // seen pixels / silhouette pixels inside the image
  double extent = 0;      // larger side of the in-image bounding box / the image's side
  double area = 0;        // whole silhouette / image area
  double visible = 0;     // seen pixels / image area
};
Framing FramingOf(const CaptureTarget& target, int width, int height);

// Whether a target of a `width` x `height` capture satisfies an inspection asking for
// `attribute` (ignoring whether it was used before): the attribute, then the framing rule of the
// target's part (cropping, occlusion, size), then the centroid's place, then whether it is the
// photo's subject.
TargetFault AssessTarget(const CaptureTarget& target, const std::string& attribute, int width,
                         int height, const JudgeOptions& options);
// Whether a centroid offset (px) passes the judge's centre rule.
bool CentralEnough(double dx_px, double dy_px, int width, int height, const JudgeOptions& options);

// --- what plants offer and inspections ask ----------------------------------------------------

// "part" or "part/attribute": how targets are counted per kind.
std::string TargetKindKey(const std::string& part, const std::string& attribute);

// What one plant offers the tasks: distinct targets per (part, attribute).
struct PlantTargets {
  int plant_id = -1;
  // key "part" or "part/attribute" -> number of distinct targets ("fruit/ripe" -> 4).
  std::vector<std::pair<std::string, int>> counts;
  int Count(const std::string& part, const std::string& attribute) const;
};
// Every plant's targets, by plant id. A fruit counts for each attribute it matches; a cluster
// counts for an attribute when one of its fruits has it.
std::vector<PlantTargets> TargetInventory(const scenes::SceneMetadata& scene);

// What a set of inspections asks of one plant: TargetKindKey -> number of distinct targets.
using TargetDemand = std::map<std::string, int>;
// What `inspections` ask, together.
TargetDemand DemandOf(const std::vector<const InspectionSubgoal*>& inspections);
// Whether a plant (nullptr: one without targets) offers enough distinct targets for `demand`.
bool Offers(const PlantTargets* plant, const TargetDemand& demand);

}  // namespace horti::tasks
