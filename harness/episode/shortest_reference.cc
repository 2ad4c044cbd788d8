#include "harness/episode/shortest_reference.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <utility>

#include "core/error.h"

namespace horti::episode {
namespace {

using control::GridDistance;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Headings are tried this far (deg) to either side of the angles where a plant enters or leaves
// the front cone, so that each side of every such angle is represented.
constexpr double kNudgeDeg = 1e-4;
// The first limit (m) distances are computed to; it doubles while the answer lies beyond it.
constexpr double kFirstLimitM = 8;
constexpr double kLastLimitM = 1e4;

// A sequence of bindings, made in order at stops along one path.
struct Sequence {
  int parent = -1;
  tasks::Binding binding;  // the last one (none for the empty sequence)
  std::vector<int> bound;  // the judge's state after it
  std::vector<char> pending;
  bool evaluated = false;
  double value = 0;  // once evaluated: the shortest path making these stops
  // Once evaluated: the stops where the last binding can happen, at the distance of the shortest
  // path that makes the earlier ones and ends there.
  std::vector<GridDistance::Seed> region;
  // Once evaluated: the distance at which the last stop can be the start point itself (which is
  // no lattice node), +infinity when it cannot.
  double start_stop = kInf;
  std::vector<double> field;     // once expanded: the distance to every node after the last stop
  double start_distance = kInf;  // once expanded: the distance back to the start point
  int unevaluated_children = 0;
};

class Search {
 public:
  Search(const GridDistance& distance, const tasks::Task& task, const scenes::SceneMetadata& scene,
         const NavigationState& state, const tasks::JudgeOptions& options, double limit_m)
      : distance_(distance),
        task_(task),
        scene_(scene),
        state_(state),
        options_(options),
        limit_m_(limit_m) {}

  // The shortest complete sequence within the limit; `truncated` says whether any distance was
  // cut by it (so that a larger limit could still find one).
  std::optional<ShortestNavigation> Run(const Eigen::Vector2d& start,
                                        const std::vector<GridDistance::Seed>& start_seeds,
                                        bool& truncated) {
    start_ = start;
    start_seeds_ = start_seeds;
    Sequence root;
    root.bound = state_.bound;
    root.pending = state_.pending;
    root.evaluated = true;
    root.start_stop = 0;
    sequences_.push_back(std::move(root));
    open_.emplace(0.0, 0);
    while (!open_.empty()) {
      const int index = open_.top().second;
      open_.pop();
      Sequence& s = sequences_[static_cast<size_t>(index)];
      if (!s.evaluated) {
        Evaluate(index);
        if (s.value <= limit_m_) open_.emplace(s.value, index);
        continue;
      }
      if (std::none_of(s.pending.begin(), s.pending.end(), [](char p) { return p != 0; })) {
        return Result(index);
      }
      Expand(index);
    }
    truncated = truncated_;
    return std::nullopt;
  }

 private:
  const scenes::PlantInfo& Plant(int plant_id) const {
    for (const scenes::PlantInfo& p : scene_.plants) {
      if (p.id == plant_id) return p;
    }
    HORTI_UNREACHABLE("no plant with that id");
  }

  // The free nodes within reach of the plant, and the plants near enough to matter there (within
  // twice the reach), computed once per plant.
  struct PlantArea {
    std::vector<int> nodes;
    std::vector<const scenes::PlantInfo*> neighbours;
  };
  const PlantArea& Area(int plant_id) {
    auto it = areas_.find(plant_id);
    if (it != areas_.end()) return it->second;
    const Eigen::Vector2d c = Plant(plant_id).position_W.head<2>();
    PlantArea area;
    area.nodes = distance_.NodesWithin(c, options_.reach_radius_m);
    for (const scenes::PlantInfo& p : scene_.plants) {
      if ((p.position_W.head<2>() - c).norm() <= 2 * options_.reach_radius_m) {
        area.neighbours.push_back(&p);
      }
    }
    return areas_.emplace(plant_id, std::move(area)).first->second;
  }

  // Whether a stop at x (any heading) makes the judge bind `want` in the state (bound, pending).
  // Only plants within reach can bind (BindingDistance), so the accepted lists are cut to them.
  bool Binds(const Eigen::Vector2d& x, const PlantArea& area, const std::vector<int>& bound,
             const std::vector<char>& pending, const tasks::Binding& want) const {
    std::vector<std::vector<int>> accepted(state_.accepted.size());
    std::vector<double> headings;
    double want_bearing = 0;
    bool want_near = false;
    for (const scenes::PlantInfo* p : area.neighbours) {
      const Eigen::Vector2d d = p->position_W.head<2>() - x;
      if (d.norm() > options_.reach_radius_m) continue;
      const double bearing = std::atan2(d.y(), d.x()) * 180.0 / M_PI;
      if (p->id == want.plant_id) {
        want_bearing = bearing;
        want_near = true;
      }
      for (double side : {-1.0, 1.0}) {
        for (double nudge : {-kNudgeDeg, kNudgeDeg}) {
          headings.push_back(bearing + side * options_.front_half_angle_deg + nudge);
        }
      }
      for (size_t n = 0; n < accepted.size(); ++n) {
        const std::vector<int>& a = state_.accepted[n];
        if (std::find(a.begin(), a.end(), p->id) != a.end()) accepted[n].push_back(p->id);
      }
    }
    if (!want_near) return false;
    headings.push_back(want_bearing);
    for (double h : headings) {
      if (std::abs(tasks::WrapDeg(h - want_bearing)) > options_.front_half_angle_deg) continue;
      const std::optional<tasks::Binding> b = tasks::BindingAt(
          task_, scene_, accepted, bound, pending, {x.x(), x.y(), tasks::WrapDeg(h)}, options_);
      if (b && b->navigation == want.navigation && b->plant_id == want.plant_id) return true;
    }
    return false;
  }

  // The sequence's region and value, from its parent's field.
  void Evaluate(int index) {
    Sequence& s = sequences_[static_cast<size_t>(index)];
    Sequence& parent = sequences_[static_cast<size_t>(s.parent)];
    const PlantArea& area = Area(s.binding.plant_id);
    s.value = kInf;
    for (int node : area.nodes) {
      const double d = parent.field[static_cast<size_t>(node)];
      if (!std::isfinite(d)) continue;
      if (!Binds(distance_.NodePoint(node), area, parent.bound, parent.pending, s.binding))
        continue;
      s.region.push_back({node, d});
      s.value = std::min(s.value, d);
    }
    if (parent.start_distance <= limit_m_ &&
        Binds(start_, area, parent.bound, parent.pending, s.binding)) {
      s.start_stop = parent.start_distance;
      s.value = std::min(s.value, s.start_stop);
    }
    s.evaluated = true;
    // The parent's field is needed only until its last child is evaluated.
    if (--parent.unevaluated_children == 0) std::vector<double>().swap(parent.field);
  }

  // Computes the sequence's field and queues every binding that can follow, at a lower bound of
  // its value (the nearest node within reach of the plant).
  void Expand(int index) {
    bool cut = false;
    double start_distance = kInf;
    std::vector<double> field;
    {
      const Sequence& s = sequences_[static_cast<size_t>(index)];
      // A stop at the start point leaves from there: the start's own ways onto the lattice.
      std::vector<GridDistance::Seed> seeds = s.region;
      if (std::isfinite(s.start_stop)) {
        for (const GridDistance::Seed& j : start_seeds_) {
          seeds.push_back({j.node, s.start_stop + j.distance_m});
        }
      }
      field = distance_.FieldFrom(seeds, limit_m_, &cut);
      start_distance = std::min(s.start_stop, distance_.DistanceTo(field, start_));
    }
    truncated_ = truncated_ || cut;
    std::vector<std::pair<double, Sequence>> children;
    {
      const Sequence& s = sequences_[static_cast<size_t>(index)];
      // An ordered task serves its plants in the order listed: only the first pending one next.
      const size_t first_pending =
          static_cast<size_t>(std::find(s.pending.begin(), s.pending.end(), 1) - s.pending.begin());
      for (size_t n = 0; n < s.pending.size(); ++n) {
        if (!s.pending[n] || (task_.ordered && n != first_pending)) continue;
        for (int plant_id : state_.accepted[n]) {
          const int nav = static_cast<int>(n);
          if (!tasks::PlantFree(s.bound, plant_id, nav) ||
              !tasks::RowFree(task_, scene_, s.bound, plant_id, nav)) {
            continue;
          }
          const PlantArea& area = Area(plant_id);
          double bound = kInf;
          for (int node : area.nodes) bound = std::min(bound, field[static_cast<size_t>(node)]);
          if ((start_ - Plant(plant_id).position_W.head<2>()).norm() <= options_.reach_radius_m) {
            bound = std::min(bound, start_distance);
          }
          if (bound > limit_m_) continue;
          Sequence child;
          child.parent = index;
          child.binding = {nav, plant_id};
          child.bound = s.bound;
          child.bound[n] = plant_id;
          child.pending = s.pending;
          child.pending[n] = 0;
          children.emplace_back(bound, std::move(child));
        }
      }
    }
    Sequence& s = sequences_[static_cast<size_t>(index)];
    s.field = std::move(field);
    s.start_distance = start_distance;
    s.unevaluated_children = static_cast<int>(children.size());
    if (children.empty()) std::vector<double>().swap(s.field);
    for (auto& [bound, child] : children) {
      sequences_.push_back(std::move(child));
      open_.emplace(bound, static_cast<int>(sequences_.size()) - 1);
    }
  }

  ShortestNavigation Result(int index) const {
    ShortestNavigation r;
    r.length_m = sequences_[static_cast<size_t>(index)].value;
    for (int i = index; sequences_[static_cast<size_t>(i)].parent >= 0;
         i = sequences_[static_cast<size_t>(i)].parent) {
      r.bindings.push_back(sequences_[static_cast<size_t>(i)].binding);
    }
    std::reverse(r.bindings.begin(), r.bindings.end());
    return r;
  }

  const GridDistance& distance_;
  const tasks::Task& task_;
  const scenes::SceneMetadata& scene_;
  const NavigationState& state_;
  const tasks::JudgeOptions& options_;
  const double limit_m_;
  Eigen::Vector2d start_ = Eigen::Vector2d::Zero();
  std::vector<GridDistance::Seed> start_seeds_;
  std::vector<Sequence> sequences_;
  // (lower bound or value, sequence index): ties go to the sequence made first.
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open_;
  std::map<int, PlantArea> areas_;
  bool truncated_ = false;
};

}  // namespace

std::optional<ShortestNavigation> ShortestNavigationPath(
    const control::GridDistance& distance, const tasks::Task& task,
    const scenes::SceneMetadata& scene, const NavigationState& state, const Eigen::Vector2d& start,
    const tasks::JudgeOptions& options, double start_escape_m) {
  HORTI_CHECK(state.accepted.size() == task.navigation.size() &&
                  state.bound.size() == task.navigation.size() &&
                  state.pending.size() == task.navigation.size(),
              "ShortestNavigationPath: the state must have one entry per navigation subgoal");
  if (std::none_of(state.pending.begin(), state.pending.end(), [](char p) { return p != 0; })) {
    return ShortestNavigation{};
  }
  std::vector<GridDistance::Seed> seeds = distance.SeedsAt(start);
  if (seeds.empty()) {
    for (int node : distance.NodesWithin(start, start_escape_m)) {
      seeds.push_back({node, (distance.NodePoint(node) - start).norm()});
    }
  }
  if (seeds.empty()) return std::nullopt;
  for (double limit = kFirstLimitM; limit <= kLastLimitM; limit *= 2) {
    bool truncated = false;
    Search search(distance, task, scene, state, options, limit);
    std::optional<ShortestNavigation> found = search.Run(start, seeds, truncated);
    if (found || !truncated) return found;
  }
  return std::nullopt;
}

}  // namespace horti::episode
