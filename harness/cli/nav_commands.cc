#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "core/text_format.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/control/grid_distance.h"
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
  const control::PlanResult plan = control::PlanPath(grid, {start.x_m, start.y_m}, {to[0], to[1]});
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

// Where a navigation to a plant ends: the first free point of `grid` 0.75 m north, south, east or
// west of each plant's stem (plants with none are left out).
std::vector<Eigen::Vector2d> PlantStops(const scenes::Scene& scene,
                                        const perception::OccupancyGrid& grid) {
  std::vector<Eigen::Vector2d> stops;
  for (const scenes::PlantInfo& plant : scene.metadata.plants) {
    for (const Eigen::Vector2d& d : {Eigen::Vector2d(0, 0.75), Eigen::Vector2d(0, -0.75),
                                     Eigen::Vector2d(0.75, 0), Eigen::Vector2d(-0.75, 0)}) {
      const Eigen::Vector2d p = plant.position_W.head<2>() + d;
      if (grid.AtWorld(p.x(), p.y()) == perception::Cell::kFree) {
        stops.push_back(p);
        break;
      }
    }
  }
  return stops;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 == 1 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

double Max(const std::vector<double>& v) {
  return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}

double MillisecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct QuerySetStats {
  int trials = 0;
  int reached = 0, snapped = 0, unreachable = 0, blocked = 0;
  int missed = 0;              // the reference found a path the planner did not
  std::vector<double> ratios;  // planned length / reference length, for references > 1 cm
  std::vector<double> plan_ms, navigate_ms;
  double traveled_m = 0;
};

// Plans, measures against the reference and drives each query.
QuerySetStats RunQueries(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& queries,
                         const perception::OccupancyGrid& grid,
                         const control::GridDistance& reference, sim::World& world) {
  QuerySetStats s;
  for (const auto& [from, to] : queries) {
    ++s.trials;
    auto t0 = std::chrono::steady_clock::now();
    const control::PlanResult plan = control::PlanPath(grid, from, to);
    s.plan_ms.push_back(MillisecondsSince(t0));
    const double best = reference.Between(from, plan.ok() ? plan.goal_used : to);
    if (plan.ok() && best > 0.01) s.ratios.push_back(plan.length_m / best);
    if (!plan.ok() && std::isfinite(best)) ++s.missed;

    world.SetBasePose({from.x(), from.y(), 0});
    t0 = std::chrono::steady_clock::now();
    const control::MotionResult r = control::Navigate(world, grid, to);
    s.navigate_ms.push_back(MillisecondsSince(t0));
    s.traveled_m += r.traveled_m;
    switch (r.status) {
      case control::MotionStatus::kOk:
        ++s.reached;
        break;
      case control::MotionStatus::kGoalSnapped:
        ++s.snapped;
        break;
      case control::MotionStatus::kUnreachable:
        ++s.unreachable;
        break;
      default:
        ++s.blocked;
        break;
    }
  }
  return s;
}

void PrintQuerySet(const char* name, const QuerySetStats& s) {
  std::printf("%-7s %6d %5d %7d %11d %7d %6d %13s %12s %10s %8s %16s\n", name, s.trials, s.reached,
              s.snapped, s.unreachable, s.blocked, s.missed,
              FormatNumber(Median(s.ratios), 3).c_str(), FormatNumber(Max(s.ratios), 3).c_str(),
              FormatNumber(Median(s.plan_ms), 2).c_str(), FormatNumber(Max(s.plan_ms), 2).c_str(),
              FormatNumber(Median(s.navigate_ms), 2).c_str());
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
  const control::GridDistance reference(grid, 2);
  sim::World world(scene);

  Rng rng = Rng::Derive(a.seed, "nav bench");
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> random, plants;
  for (int t = 0; t < a.trials; ++t) {
    const Eigen::Vector2d from = RandomFreePoint(grid, rng);
    random.emplace_back(from, RandomFreePoint(grid, rng));
  }
  const std::vector<Eigen::Vector2d> stops = PlantStops(scene, grid);
  Rng plant_rng = Rng::Derive(a.seed, "nav bench plants");
  for (int t = 0; t < a.trials && stops.size() >= 2; ++t) {
    const int i = plant_rng.UniformInt(0, static_cast<int>(stops.size()) - 1);
    int j = plant_rng.UniformInt(0, static_cast<int>(stops.size()) - 2);
    if (j >= i) ++j;
    plants.emplace_back(stops[static_cast<size_t>(i)], stops[static_cast<size_t>(j)]);
  }

  std::printf(
      "nav bench %s: %d queries per set (seed %llu); ratio = planned length / shortest length "
      "(Dijkstra on a 2x finer 32-connected lattice)\n",
      scene.spec.name.c_str(), a.trials, static_cast<unsigned long long>(a.seed));
  std::printf("%-7s %6s %5s %7s %11s %7s %6s %13s %12s %10s %8s %16s\n", "queries", "trials", "ok",
              "snapped", "unreachable", "blocked", "missed", "ratio median", "ratio worst",
              "plan ms", "plan max", "plan+drive ms");
  QuerySetStats all;
  for (const auto& [name, queries] :
       {std::make_pair("random", &random), std::make_pair("plants", &plants)}) {
    if (queries->empty()) continue;
    const QuerySetStats s = RunQueries(*queries, grid, reference, world);
    PrintQuerySet(name, s);
    all.traveled_m += s.traveled_m;
    all.navigate_ms.insert(all.navigate_ms.end(), s.navigate_ms.begin(), s.navigate_ms.end());
  }
  std::printf("driven %s m in all; plan+drive median %s ms (goal: median <= 50 ms)\n",
              FormatNumber(all.traveled_m, 1).c_str(),
              FormatNumber(Median(all.navigate_ms), 2).c_str());
}

}  // namespace

void RegisterNavCommands(CLI::App& app) {
  CLI::App* nav = app.add_subcommand(
      "nav", "plan and drive the robot base on the ground-truth map (grid A* + kinematic motion)");
  nav->require_subcommand(1);

  auto p = std::make_shared<NavPlanArgs>();
  CLI::App* plan = nav->add_subcommand(
      "plan", "plan a path on the ground-truth map, drive it, print the waypoints and distance");
  AddSceneSourceOptions(*plan, p->source, "");
  plan->add_option("--from", p->from, "start pose x,y,yaw_deg (default: the scene's robot start)");
  plan->add_option("--to", p->to, "goal x,y (metres)")->required();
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
