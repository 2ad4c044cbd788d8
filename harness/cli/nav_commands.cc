#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "core/text_format.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/control/motion.h"
#include "harness/control/navigation.h"
#include "harness/control/planning_grid.h"
#include "harness/perception/map_builder.h"
#include "harness/sim/world.h"

namespace horti::cli {
namespace {

struct NavPlanArgs {
  SceneSource source;
  std::string from;
  std::string to;
  uint64_t seed = 1;
};

struct NavBenchArgs {
  SceneSource source;
  int trials = 50;
  uint64_t seed = 1;
};

void NavPlan(const NavPlanArgs& a) {
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source));
  sim::BasePose start{scene.spec.robot_start.x_m, scene.spec.robot_start.y_m,
                      scene.spec.robot_start.yaw_deg};
  if (!a.from.empty()) {
    const std::vector<double> v = ParseNumbers("--from", a.from, 3, "x,y,yaw_deg");
    start = {v[0], v[1], v[2]};
    if (auto conflict = scenes::PoseConflict(scene, start.x_m, start.y_m, start.yaw_deg)) {
      throw InputError("--from", "", a.from + " is " + *conflict);
    }
  }
  const std::vector<double> to = ParseNumbers("--to", a.to, 2, "x,y");
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  const perception::OccupancyGrid grid = control::PlanningGrid(map.inflated, scene);
  control::PlannerOptions options;
  options.seed = a.seed;
  const control::PlanResult plan =
      control::PlanPath(grid, {start.x_m, start.y_m}, {to[0], to[1]}, options);
  std::printf("plan     %s: %s\n", control::PlanStatusName(plan.status), plan.message.c_str());
  for (size_t i = 0; i < plan.waypoints.size(); ++i) {
    std::printf("  waypoint %zu: (%s, %s)\n", i, FormatNumber(plan.waypoints[i].x(), 3).c_str(),
                FormatNumber(plan.waypoints[i].y(), 3).c_str());
  }
  if (!plan.ok()) return;
  sim::World world(scene);
  world.SetBasePose(start);
  const control::MotionResult motion = control::FollowPath(world, plan.waypoints);
  std::printf("motion   %s: %s\n", control::MotionStatusName(motion.status),
              motion.message.c_str());
  std::printf("traveled %s m\n", FormatNumber(motion.traveled_m, 3).c_str());
}

// A uniformly drawn free cell of `grid` (rejection sampling; the grid has free cells).
Eigen::Vector2d RandomFreePoint(const perception::OccupancyGrid& grid, Rng& rng) {
  for (;;) {
    const int ix = rng.UniformInt(0, grid.width - 1), iy = rng.UniformInt(0, grid.height - 1);
    if (grid.At(ix, iy) == perception::Cell::kFree) return grid.CenterOf(ix, iy);
  }
}

void NavBench(const NavBenchArgs& a) {
  if (a.trials < 1)
    throw InputError("--trials", "", "must be >= 1, got " + std::to_string(a.trials));
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source));
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  const perception::OccupancyGrid grid = control::PlanningGrid(map.inflated, scene);
  if (grid.Count(perception::Cell::kFree) == 0) {
    throw InputError("--env", "", "the map of " + scene.spec.name + " has no free cell");
  }
  sim::World world(scene);
  Rng rng = Rng::Derive(a.seed, "nav bench");
  std::vector<double> ms;
  int reached = 0, snapped = 0, unreachable = 0, blocked = 0;
  double traveled_m = 0;
  for (int t = 0; t < a.trials; ++t) {
    const Eigen::Vector2d from = RandomFreePoint(grid, rng);
    const Eigen::Vector2d to = RandomFreePoint(grid, rng);
    world.SetBasePose({from.x(), from.y(), 0});
    const auto t0 = std::chrono::steady_clock::now();
    const control::MotionResult r = control::Navigate(world, grid, to);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    traveled_m += r.traveled_m;
    switch (r.status) {
      case control::MotionStatus::kOk:
        ++reached;
        break;
      case control::MotionStatus::kGoalSnapped:
        ++snapped;
        break;
      case control::MotionStatus::kUnreachable:
        ++unreachable;
        break;
      default:
        ++blocked;
        break;
    }
  }
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted.size() % 2 == 1
                            ? sorted[sorted.size() / 2]
                            : (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]) / 2;
  std::printf("nav bench %s: %d trials (plan + execute, random free start and goal, seed %llu)\n",
              scene.spec.name.c_str(), a.trials, static_cast<unsigned long long>(a.seed));
  std::printf("  reached %d, snapped %d, unreachable %d, blocked %d; driven %s m in all\n", reached,
              snapped, unreachable, blocked, FormatNumber(traveled_m, 1).c_str());
  std::printf("  median %.2f ms, min %.2f ms, max %.2f ms (goal: median <= 50 ms)\n", median,
              sorted.front(), sorted.back());
}

}  // namespace

void RegisterNavCommands(CLI::App& app) {
  CLI::App* nav = app.add_subcommand(
      "nav", "plan and drive the robot base on the ground-truth map (OMPL + kinematic motion)");
  nav->require_subcommand(1);

  auto p = std::make_shared<NavPlanArgs>();
  CLI::App* plan = nav->add_subcommand(
      "plan", "plan a path on the ground-truth map, drive it, print the waypoints and distance");
  AddSceneSourceOptions(*plan, p->source, "");
  plan->add_option("--from", p->from, "start pose x,y,yaw_deg (default: the scene's robot start)");
  plan->add_option("--to", p->to, "goal x,y (metres)")->required();
  plan->add_option("--seed", p->seed, "planner seed")->capture_default_str();
  plan->final_callback([p] { NavPlan(*p); });

  auto b = std::make_shared<NavBenchArgs>();
  CLI::App* bench = nav->add_subcommand(
      "bench", "median time of planning + execution between random free start and goal cells");
  AddSceneSourceOptions(*bench, b->source, "complex_poly");
  bench->add_option("--trials", b->trials, "start/goal pairs")->capture_default_str();
  bench->add_option("--seed", b->seed, "seed of the start/goal pairs")->capture_default_str();
  bench->final_callback([b] { NavBench(*b); });
}

}  // namespace horti::cli
