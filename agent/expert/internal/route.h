#pragma once

#include <Eigen/Core>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "agent/expert/expert_agent.h"
#include "agent/expert/internal/site.h"

// The order of the expert's stops: which plant serves which navigation subgoal, from which pose,
// in which order, by the judge's own binding rule.
namespace horti::expert::internal {

// The judge's bindings as the route search moves them forward.
struct BindingState {
  std::vector<int> nav_plant;  // per navigation subgoal: bound plant, -1 none
  std::vector<char> pending;   // per navigation subgoal: still pending in the judge
  std::vector<char> to_serve;  // per navigation subgoal: a stop must still serve it
};

// The judge's bindings now. A skipped navigation subgoal still needs a stop while inspections of
// it are pending on no bound plant.
BindingState CurrentBindings(const ExpertView& view);

// Whether navigation subgoal `nav` may progress, as the route moves forward: always in an
// unordered task; in an ordered one while no navigation subgoal before it still needs a stop (the
// stop that serves a subgoal also takes its photos).
bool OpenInOrder(const Site& site, const BindingState& s, int nav);

// The judge's binding rule at a base pose, among the subgoals open in order (OpenInOrder):
// (navigation subgoal, plant) or (-1, -1).
std::pair<int, int> SimulateBinding(const Site& site, const BindingState& s, double x, double y,
                                    double yaw_deg, const tasks::JudgeOptions& judge);

// Which subgoal a stop at `a` serves, given the bindings so far: the subgoal the judge binds there
// (which must bind a's own plant), else a skipped subgoal that accepts the plant; -1 when the stop
// would serve none, or would bind a plant that lacks the subgoal's targets.
int ServedAt(const Site& site, const BindingState& s, const ShotPose& a,
             const tasks::JudgeOptions& judge);

// The shortest route (grid distances) that serves the most subgoals: a depth-first search over
// the plants' stops (Site::StopsOf) in every order, pruned by the best complete route's length
// unless `exhaustive`.
class RouteSearch {
 public:
  RouteSearch(Site& site, const tasks::JudgeOptions& judge, const std::set<int>& banned_cells,
              bool exhaustive);

  ExpertRoute Run(const Eigen::Vector2d& start);

  // The first stop of the last Run's route, or nullptr.
  const ShotPose* first_stop() const {
    return best_seq_.empty() ? nullptr : &nodes_[best_seq_.front().first];
  }

 private:
  const std::vector<float>& FieldOf(int node, float bound);
  bool Better(int served, double cost) const;
  void Search(BindingState& s, int last, double cost, std::vector<std::pair<int, int>>& seq,
              std::vector<double>& legs);

  Site& site_;
  const tasks::JudgeOptions& judge_;
  bool exhaustive_;
  std::vector<ShotPose> nodes_;
  std::vector<std::vector<float>> fields_;
  std::vector<float> bounds_;
  std::vector<float> start_field_;
  int total_ = 0;
  int best_served_ = -1;
  double best_cost_ = std::numeric_limits<double>::infinity();
  std::vector<std::pair<int, int>> best_seq_;
  std::vector<double> best_legs_;
};

}  // namespace horti::expert::internal
