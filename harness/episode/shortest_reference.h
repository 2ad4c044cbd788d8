#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "harness/control/grid_distance.h"
#include "scenes/scene.h"
#include "tasks/judge_rules.h"
#include "tasks/task.h"

namespace horti::episode {

// The judge's navigation state when the robot starts: per navigation subgoal the plant bound to it
// (-1: none) and whether it is still pending (Judge::bound_plants and the subgoals' states after
// the start pose was judged), and the plants each subgoal accepts (Judge::AcceptedPlants).
struct NavigationState {
  std::vector<std::vector<int>> accepted;
  std::vector<int> bound;
  std::vector<char> pending;
};

// The shortest way to achieve every pending navigation subgoal: the length (m), and the bindings
// in the order they are made.
struct ShortestNavigation {
  double length_m = 0;
  std::vector<tasks::Binding> bindings;
};

// The exact length of the shortest path from `start` that achieves every pending navigation
// subgoal of `task` under the judge's binding rule (tasks::BindingAt), over every visiting order
// (only the listed one for an ordered task, Task::ordered) and every choice of plants, on
// `distance`'s lattice (the planning grid's free space; see control::GridDistance for how close
// that is to the continuum).
//
// The robot binds at the stops it makes: at a stop, the judge binds (subgoal, plant) when
// BindingAt says so for the state so far and some heading there (turning in place adds no
// length; the headings tried are every one at which a plant enters or leaves the front cone,
// nudged to either side, and the one facing the plant, so no configuration of the cone is missed).
// The search is best-first over sequences of bindings: a sequence's value is the length of the
// shortest path making its stops in order, from a Dijkstra seeded with the previous sequence's
// distances on the region where its last binding happens (exact, so values only grow along a
// sequence and the first complete sequence taken from the queue is the shortest). Distances are
// computed up to a limit that doubles until the answer lies within it.
//
// nullopt when the pending subgoals cannot all be achieved (no reachable stop binds one). A start
// that is not free space joins the free nodes within `start_escape_m` by straight lines, as the
// planner's escape does. Deterministic.
std::optional<ShortestNavigation> ShortestNavigationPath(
    const control::GridDistance& distance, const tasks::Task& task,
    const scenes::SceneMetadata& scene, const NavigationState& state, const Eigen::Vector2d& start,
    const tasks::JudgeOptions& options, double start_escape_m = 0.3);

}  // namespace horti::episode
