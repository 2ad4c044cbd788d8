#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "agent/expert/expert_agent.h"
#include "agent/expert/internal/targets.h"
#include "harness/perception/occupancy_grid.h"
#include "harness/sim/world.h"
#include "tasks/judge_rules.h"

namespace horti::expert::internal {

// A base pose from which one target can be photographed with one centring move: the tip camera,
// taken from the scanning pose sideways by `lateral_m` and down or up to the target, lands
// `standoff_m` in front of it.
struct ShotPose {
  int plant_id = -1;
  Target target;
  double standoff_m = 0;
  Eigen::Vector2d p_W = Eigen::Vector2d::Zero();  // base position
  double yaw_deg = 0;
  double lateral_m = 0;  // positive: the camera to the left of the base's axis
  int cell = -1;
  int side = 0;  // 0..3: viewed towards the east, north, west or south
  double score = 0;
};

// The margins a binding stop keeps inside the judge's reach and front cone, and by which its plant
// must be nearer than any other plant in front (the judge binds the nearest: FacedPlant; the base
// stops within millimetres of a goal, so two plants' distances change by far less).
constexpr double kBindingMarginM = 0.05;
constexpr double kBindingMarginDeg = 5;
constexpr double kNearerMarginM = 0.02;

// What the route search and the agent share: the scene's plants, their shot poses and inventory.
// Ray tests and target poses read `world` (the expert's scratch world while an episode runs: its
// robot stands where the plan being tried puts it).
class Site {
 public:
  Site(const ExpertView& view, const sim::World& world, const perception::OccupancyGrid& grid,
       const ExpertOptions& options);

  const ExpertView& view() const { return view_; }
  const sim::World& world() const { return world_; }
  const perception::OccupancyGrid& grid() const { return grid_; }
  const ExpertOptions& options() const { return options_; }
  const std::vector<int>& accepted(int nav) const { return accepted_[nav]; }
  const std::vector<std::vector<int>>& accepted() const { return accepted_; }

  const tasks::PlantTargets* InventoryOf(int plant_id) const;
  // Pending inspections of navigation subgoal `nav`, as indices into the judge's order.
  std::vector<int> PendingInspections(int nav) const;
  const tasks::InspectionSubgoal& InspectionAt(int order_index) const;
  // What the pending inspections of navigation subgoal `nav` ask of its plant.
  tasks::TargetDemand PendingDemands(int nav) const;

  // The farthest close-up distance (in whole centimetres) at which the target should make a
  // close-up (ExpertOptions::standoff_margin, closeup_share).
  double StandoffFor(const Target& t) const;
  // Fraction of rays from `from` to points spread over the target that reach one of its geoms
  // first (the robot's own geoms are not in the way: the arm will have moved).
  double Visibility(const Target& t, const Eigen::Vector3d& from, const Eigen::Matrix3d& R) const;

  // Whether the judge would bind `plant` at (p, yaw) with margins: it is the plant faced there
  // (tasks::FacedPlant) even with the reach and cone widened by the margins, and every other
  // plant in front is farther by kNearerMarginM.
  bool FacesWithMargin(const scenes::PlantInfo& plant, const Eigen::Vector2d& p,
                       double yaw_deg) const;

  // Every shot pose for the plant's targets of (part, attribute), best first. `bind`: the pose
  // must also put the stem within the judge's reach and front cone (with 5 cm and 5 degrees of
  // margin) and make it the plant faced there (FacesWithMargin).
  // `visibility`: score (and require) an unoccluded view, which costs ray tests.
  std::vector<ShotPose> ShotPoses(int plant_id, const std::string& part,
                                  const std::string& attribute,
                                  const std::set<std::string>& exclude, bool bind,
                                  bool visibility) const;

  // Whether the base can turn a full circle at p without touching a wall, a table or a stem
  // zone (every whole degree; the rotate tool checks every 3 degrees from wherever it starts): a
  // stop where it can is one it can also leave whatever its heading on arrival.
  bool TurnFree(const Eigen::Vector2d& p) const;

  // The route's stops at a plant for a navigation subgoal: on each side (at most four), the best
  // shot pose of its first pending inspection that has not been rejected, cached per plant and
  // demand.
  std::vector<ShotPose> StopsOf(int plant_id, int nav);

  // Takes a stop out of StopsOf (a dry run found no photo from it); the side's next best pose
  // takes its place.
  void Reject(const ShotPose& p) { rejected_.insert(StopKey(p)); }
  // Takes every stop of a plant for a navigation subgoal out (its inspections cannot all be
  // photographed).
  void RejectPlant(int plant_id, int nav) { rejected_plants_.insert({plant_id, nav}); }

 private:
  static std::string StopKey(const ShotPose& p);

  ExpertView view_;
  const sim::World& world_;
  const perception::OccupancyGrid& grid_;
  ExpertOptions options_;
  std::vector<tasks::PlantTargets> inventory_;
  std::vector<std::vector<int>> accepted_;
  std::map<std::string, std::vector<ShotPose>> stops_;  // every binding shot pose, best first
  std::set<std::string> rejected_;
  std::set<std::pair<int, int>> rejected_plants_;  // (plant, navigation subgoal)
  mutable std::map<std::pair<long, long>, bool> turn_free_;
};

}  // namespace horti::expert::internal
