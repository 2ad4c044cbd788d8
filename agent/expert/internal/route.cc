#include "agent/expert/internal/route.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "agent/expert/internal/geometry.h"
#include "agent/expert/internal/grid_distance.h"
#include "tasks/judge_rules.h"

namespace horti::expert::internal {

using Status = tasks::SubgoalState::Status;

BindingState CurrentBindings(const ExpertView& view) {
  const size_t n = view.task.navigation.size();
  BindingState s{view.judge.bound_plants(), std::vector<char>(n, 0), std::vector<char>(n, 0)};
  const auto& order = view.judge.order();
  const auto& states = view.judge.states();
  for (size_t i = 0; i < order.size(); ++i) {
    if (order[i].kind != tasks::SubgoalRef::Kind::kNavigation) continue;
    s.pending[order[i].index] = states[i].status == Status::kPending;
    s.to_serve[order[i].index] = states[i].status == Status::kPending;
  }
  // A skipped navigation subgoal still needs a stop while inspections of it are pending on no
  // bound plant.
  for (size_t i = 0; i < order.size(); ++i) {
    if (order[i].kind != tasks::SubgoalRef::Kind::kInspection) continue;
    const int nav = view.task.inspection[order[i].index].navigation;
    if (states[i].status == Status::kPending && !s.pending[nav] && s.nav_plant[nav] < 0) {
      s.to_serve[nav] = 1;
    }
  }
  return s;
}

bool OpenInOrder(const Site& site, const BindingState& s, int nav) {
  if (!site.view().task.ordered) return true;
  for (int m = 0; m < nav; ++m) {
    if (s.to_serve[m]) return false;
  }
  return true;
}

std::pair<int, int> SimulateBinding(const Site& site, const BindingState& s, double x, double y,
                                    double yaw_deg, const tasks::JudgeOptions& judge) {
  std::vector<char> pending = s.pending;
  for (size_t n = 0; n < pending.size(); ++n) {
    pending[n] = pending[n] && OpenInOrder(site, s, static_cast<int>(n));
  }
  const std::optional<tasks::Binding> b =
      tasks::BindingAt(site.view().task, site.world().scene().metadata, site.accepted(),
                       s.nav_plant, pending, {x, y, yaw_deg}, judge);
  return b ? std::pair{b->navigation, b->plant_id} : std::pair{-1, -1};
}

int ServedAt(const Site& site, const BindingState& s, const ShotPose& a,
             const tasks::JudgeOptions& judge) {
  const auto [nav, plant] = SimulateBinding(site, s, a.p_W.x(), a.p_W.y(), a.yaw_deg, judge);
  if (nav >= 0) {
    if (plant != a.plant_id) return -1;
    return tasks::Offers(site.InventoryOf(plant), site.PendingDemands(nav)) ? nav : -1;
  }
  for (size_t n = 0; n < s.to_serve.size(); ++n) {
    if (!s.to_serve[n] || s.pending[n] || !OpenInOrder(site, s, static_cast<int>(n))) continue;
    const auto& acc = site.accepted(static_cast<int>(n));
    if (std::find(acc.begin(), acc.end(), a.plant_id) == acc.end()) continue;
    if (!tasks::PlantFree(s.nav_plant, a.plant_id, static_cast<int>(n)) ||
        !tasks::RowFree(site.view().task, site.world().scene().metadata, s.nav_plant, a.plant_id,
                        static_cast<int>(n))) {
      continue;
    }
    if (tasks::Offers(site.InventoryOf(a.plant_id), site.PendingDemands(static_cast<int>(n)))) {
      return static_cast<int>(n);
    }
  }
  return -1;
}

RouteSearch::RouteSearch(Site& site, const tasks::JudgeOptions& judge,
                         const std::set<int>& banned_cells, bool exhaustive)
    : site_(site), judge_(judge), exhaustive_(exhaustive) {
  const BindingState s = CurrentBindings(site.view());
  std::set<int> plants;
  for (size_t n = 0; n < s.to_serve.size(); ++n) {
    if (!s.to_serve[n]) continue;
    const tasks::TargetDemand d = site.PendingDemands(static_cast<int>(n));
    for (int p : site.accepted(static_cast<int>(n))) {
      if (tasks::Offers(site.InventoryOf(p), d)) plants.insert(p);
    }
  }
  for (int p : plants) {
    for (size_t n = 0; n < s.to_serve.size(); ++n) {
      const auto& acc = site.accepted(static_cast<int>(n));
      if (!s.to_serve[n] || std::find(acc.begin(), acc.end(), p) == acc.end()) continue;
      for (const ShotPose& a : site.StopsOf(p, static_cast<int>(n))) {
        if (banned_cells.count(a.cell)) continue;
        const bool dup = std::any_of(nodes_.begin(), nodes_.end(), [&](const ShotPose& b) {
          return b.plant_id == a.plant_id && b.cell == a.cell && b.yaw_deg == a.yaw_deg;
        });
        if (!dup) nodes_.push_back(a);
      }
    }
  }
  fields_.resize(nodes_.size());
  bounds_.assign(nodes_.size(), -1);
}

ExpertRoute RouteSearch::Run(const Eigen::Vector2d& start) {
  BindingState s = CurrentBindings(site_.view());
  total_ = static_cast<int>(std::count(s.to_serve.begin(), s.to_serve.end(), 1));
  start_field_ = DistanceField(site_.grid(), SeedsAt(site_.grid(), start), kInf);
  std::vector<std::pair<int, int>> seq;  // (node, nav)
  std::vector<double> legs;
  Search(s, -1, 0.0, seq, legs);
  ExpertRoute route;
  route.unserved = total_ - static_cast<int>(best_seq_.size());
  for (size_t i = 0; i < best_seq_.size(); ++i) {
    const ShotPose& a = nodes_[best_seq_[i].first];
    route.stops.push_back(
        {best_seq_[i].second, a.plant_id, a.p_W.x(), a.p_W.y(), a.yaw_deg, best_legs_[i]});
    route.grid_path_m += best_legs_[i];
  }
  return route;
}

const std::vector<float>& RouteSearch::FieldOf(int node, float bound) {
  if (bounds_[node] < bound) {
    fields_[node] = DistanceField(site_.grid(), {{nodes_[node].cell, 0.0f}}, bound);
    bounds_[node] = bound;
  }
  return fields_[node];
}

bool RouteSearch::Better(int served, double cost) const {
  return served > best_served_ || (served == best_served_ && cost < best_cost_ - 1e-9);
}

void RouteSearch::Search(BindingState& s, int last, double cost,
                         std::vector<std::pair<int, int>>& seq, std::vector<double>& legs) {
  const int served = static_cast<int>(seq.size());
  if (Better(served, cost)) {
    best_served_ = served;
    best_cost_ = cost;
    best_seq_ = seq;
    best_legs_ = legs;
  }
  if (served == total_) return;
  const bool complete = best_served_ == total_;
  const float bound =
      exhaustive_ || !complete ? kInf : static_cast<float>(best_cost_ - cost + 1e-6);
  const std::vector<float>& field = last < 0 ? start_field_ : FieldOf(last, bound);
  std::vector<std::pair<float, int>> next;
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const float d = field[nodes_[i].cell];
    if (!std::isfinite(d)) continue;
    bool used = false;
    for (const auto& [node, nav] : seq) used = used || nodes_[node].plant_id == nodes_[i].plant_id;
    if (!used) next.push_back({d, static_cast<int>(i)});
  }
  std::sort(next.begin(), next.end());
  for (const auto& [d, i] : next) {
    if (!exhaustive_ && best_served_ == total_ && cost + d >= best_cost_ - 1e-9) break;
    const int nav = ServedAt(site_, s, nodes_[i], judge_);
    if (nav < 0) continue;
    const BindingState saved = s;
    s.nav_plant[nav] = nodes_[i].plant_id;
    s.pending[nav] = 0;
    s.to_serve[nav] = 0;
    seq.push_back({i, nav});
    legs.push_back(d);
    Search(s, i, cost + d, seq, legs);
    seq.pop_back();
    legs.pop_back();
    s = saved;
  }
}

}  // namespace horti::expert::internal
