#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/cli/commands.h"
#include "harness/control/arm_controller.h"
#include "harness/perception/map_builder.h"
#include "harness/perception/map_stats.h"
#include "harness/perception/semantic_map.h"
#include "harness/perception/views.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"
#include "harness/tools/tool_schema.h"
#include "scenes/builtin_scenes.h"

namespace horti::cli {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Median wall time of `fn` over `frames` runs, after two warm-up runs.
double TimeMedianMs(int frames, const std::function<void()>& fn) {
  fn();
  fn();
  std::vector<double> samples;
  samples.reserve(frames);
  for (int i = 0; i < frames; ++i) {
    const auto t0 = Clock::now();
    fn();
    samples.push_back(Ms(Clock::now() - t0));
  }
  return Median(samples);
}

struct BenchArgs {
  std::vector<std::string> envs;
  int frames = 30;
  int width = 640;
  int height = 480;
  std::string profile = "fast";
};

void BenchRender(const BenchArgs& a) {
  if (a.frames < 1)
    throw InputError("--frames", "", "must be >= 1, got " + std::to_string(a.frames));
  std::vector<std::string> envs = a.envs.empty() ? scenes::BuiltinSceneNames() : a.envs;
  const bool fast = a.profile == "fast";
  const char* threads = std::getenv("LP_NUM_THREADS");
  std::printf(
      "render benchmark: %dx%d, %d frames per figure (median), visual profile %s, "
      "LP_NUM_THREADS=%s\n",
      a.width, a.height, a.frames, a.profile.c_str(), threads ? threads : "(llvmpipe default)");
  std::printf("%-12s %6s %8s %6s %-6s %8s %12s %6s %8s %11s %6s\n", "env", "geoms", "build_ms",
              "gl_ms", "camera", "rgbd_ms", "raw_rgbd_ms", "ratio", "seg_ms", "raw_seg_ms",
              "ratio");
  for (const std::string& env : envs) {
    const auto t0 = Clock::now();
    scenes::BuildOptions options;
    options.visual = fast ? scenes::VisualProfile::kFast : scenes::VisualProfile::kMujocoDefault;
    auto world =
        std::make_unique<sim::World>(scenes::BuildScene(scenes::LoadBuiltinScene(env), options));
    const double build_ms = Ms(Clock::now() - t0);
    const auto& start = world->scene().spec.robot_start;
    world->SetBasePose({start.x_m, start.y_m, start.yaw_deg});
    world->SetArmConfiguration("scanning");
    sim::RenderSettings settings;
    settings.shadows = settings.reflections = !fast;
    const auto t1 = Clock::now();
    sim::Renderer renderer(*world, settings);
    const double gl_ms = Ms(Clock::now() - t1);
    for (const char* camera : {"front", "tip"}) {
      sim::RenderRequest rgbd{camera, a.width, a.height, true, true, false};
      sim::RenderRequest seg{camera, a.width, a.height, false, false, true};
      const double ours = TimeMedianMs(a.frames, [&] { renderer.Render(*world, rgbd); });
      const double raw =
          TimeMedianMs(a.frames, [&] { renderer.RenderRawForBenchmark(*world, rgbd); });
      const double ours_seg = TimeMedianMs(a.frames, [&] { renderer.Render(*world, seg); });
      const double raw_seg =
          TimeMedianMs(a.frames, [&] { renderer.RenderRawSegmentationForBenchmark(*world, seg); });
      std::printf("%-12s %6d %8.1f %6.1f %-6s %8.2f %12.2f %6.2f %8.2f %11.2f %6.2f\n", env.c_str(),
                  world->geom_count(), build_ms, gl_ms, camera, ours, raw, ours / raw, ours_seg,
                  raw_seg, ours_seg / raw_seg);
    }
    std::fflush(stdout);
  }
  std::printf(
      "build_ms: YAML parse + plant generation + MJCF compile; gl_ms: GL context + model upload.\n"
      "rgbd: RGB + metric depth; seg: one segmentation\n"
      "pass decoded to geom ids. raw: MuJoCo's mjv_updateScene + mjr_render + mjr_readPixels "
      "alone, same settings.\n"
      "Goals (fast profile, per robot camera at 640x480 on 2 cores): rgbd <= 30 ms, seg <= 30 ms, "
      "ratio <= 1.3,\n"
      "build <= 1000 ms.\n");
}

void BenchViews(const BenchArgs& a) {
  if (a.frames < 1)
    throw InputError("--frames", "", "must be >= 1, got " + std::to_string(a.frames));
  std::vector<std::string> envs = a.envs.empty() ? scenes::BuiltinSceneNames() : a.envs;
  std::printf(
      "views benchmark: median ms over %d runs to compose each view (camera frames %dx%d "
      "rendered once, not timed), default view options\n",
      a.frames, a.width, a.height);
  std::printf("%-12s %7s %8s %8s %10s %8s %8s %6s %10s\n", "env", "objects", "map_ms", "robot_ms",
              "actions_ms", "polar_ms", "tip_ms", "moves", "png_map_ms");
  for (const std::string& env : envs) {
    const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(env));
    const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
    const auto& start = scene.spec.robot_start;
    const sim::BasePose pose{start.x_m, start.y_m, start.yaw_deg};
    sim::World world(scene);
    world.SetBasePose(pose);
    world.SetArmConfiguration("scanning");
    sim::Renderer renderer(world);
    const sim::Frame front =
        renderer.Render(world, {"front", a.width, a.height, true, true, false});
    const sim::Frame tip = renderer.Render(world, {"tip", a.width, a.height, true, false, false});
    const std::vector<perception::PolarAction> actions =
        perception::CandidatePolarActions(map, pose);
    const perception::ViewImage global = perception::RenderGlobalMap(map, pose);

    const double map_ms = TimeMedianMs(a.frames, [&] { perception::RenderGlobalMap(map, pose); });
    const double robot_ms =
        TimeMedianMs(a.frames, [&] { perception::RenderRobotCentricMap(map, pose); });
    const double actions_ms =
        TimeMedianMs(a.frames, [&] { perception::CandidatePolarActions(map, pose); });
    const double polar_ms = TimeMedianMs(a.frames, [&] {
      perception::RenderPolarActions(front, perception::CandidatePolarActions(map, pose));
    });
    const double tip_ms = TimeMedianMs(a.frames, [&] { perception::RenderTipGrid(tip); });
    const double png_ms = TimeMedianMs(
        a.frames, [&] { perception::EncodeView(global, perception::ImageFormat::kPng); });
    std::printf("%-12s %7zu %8.2f %8.2f %10.2f %8.2f %8.2f %6zu %10.2f\n", env.c_str(),
                map.objects.size(), map_ms, robot_ms, actions_ms, polar_ms, tip_ms, actions.size(),
                png_ms);
    std::fflush(stdout);
  }
  std::printf(
      "map: RenderGlobalMap; robot: RenderRobotCentricMap; actions: CandidatePolarActions alone;\n"
      "polar: CandidatePolarActions + RenderPolarActions; tip: RenderTipGrid; moves: candidate\n"
      "moves kept at the scene's robot_start; png_map: EncodeView of the global map (PNG), for\n"
      "comparison. Ground-truth map, robot at robot_start. Goal: composing each view <= 15 ms\n"
      "on 2 cores.\n");
}

}  // namespace

void BenchMaps(const std::vector<std::string>& env_list, uint64_t seed) {
  const std::vector<std::string> envs = env_list.empty() ? scenes::BuiltinSceneNames() : env_list;
  std::printf(
      "map benchmark: ground-truth and noisy (OctoMap + detector + tracks) builds, seed %llu\n",
      static_cast<unsigned long long>(seed));
  std::printf("%-12s %7s %7s %7s %8s %7s %6s %6s %6s %5s %8s\n", "env", "gt_s", "frames", "noisy_s",
              "ms/frame", "objects", "prec", "recall", "labels", "fp", "rmse_m");
  for (const std::string& env : envs) {
    const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(env));
    const auto t0 = Clock::now();
    perception::BuildGroundTruthMap(scene);
    const double gt_s = Ms(Clock::now() - t0) / 1000;
    const int frames = static_cast<int>(perception::MappingRoute(scene).size());
    const auto t1 = Clock::now();
    const perception::SemanticMap map =
        perception::BuildNoisyMap(scene, seed, perception::DetectorConfig::Defaults());
    const double noisy_s = Ms(Clock::now() - t1) / 1000;
    const perception::MapStats st = perception::ComputeMapStats(map, scene);
    std::printf("%-12s %7.2f %7d %7.1f %8.1f %7d %6.2f %6.2f %6.2f %5d %8.3f\n", env.c_str(), gt_s,
                frames, noisy_s, 1000 * noisy_s / frames, st.objects, st.precision, st.recall,
                st.label_accuracy, st.false_positives, st.position_rmse_m);
    std::fflush(stdout);
  }
  std::printf("Goal: noisy map build <= 60 s per env on 2 cores.\n");
}

void BenchArm(int trials, const std::string& map_file) {
  if (trials < 1) throw InputError("--trials", "", "must be >= 1, got " + std::to_string(trials));
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"));
  const auto t_map = Clock::now();
  const perception::SemanticMap map = map_file.empty()
                                          ? perception::BuildGroundTruthMap(scene)
                                          : perception::LoadSemanticMap(map_file, scene);
  const double map_ms = Ms(Clock::now() - t_map);
  sim::World world(scene);
  world.SetBasePose({-2.0, -1.73, -90});  // facing a tomato plant
  world.SetArmConfiguration("scanning");
  const auto start = world.arm_joints();
  sim::Renderer renderer(world);
  const sim::Frame tip = renderer.Render(world, {"tip", 640, 480, false, true, false});
  std::printf(
      "arm benchmark (complex_poly, facing a tomato plant, %d trials, median ms); octree: %s "
      "(%zu bytes, %zu occupied voxels, %s %.0f ms)\n",
      trials, map_file.empty() ? "ground-truth map" : map_file.c_str(), map.octree.binary().size(),
      map.octree.OccupiedVoxelCount(), map_file.empty() ? "built in" : "loaded in", map_ms);
  std::printf("%-10s %8s %8s %8s %8s %10s\n", "obstacles", "setup", "move", "center", "config",
              "remembered");
  for (const bool octree : {true, false}) {
    world.SetArmJoints(start);
    const auto t0 = Clock::now();
    control::ArmController arm(world, octree ? control::ArmObstacles::Octree(map.octree)
                                             : control::ArmObstacles::TrueScene());
    const double setup_ms = Ms(Clock::now() - t0);
    const double move_ms =
        TimeMedianMs(trials,
                     [&] {
                       arm.MoveTip(control::TipDirection::kUp, tools::kTipStepM);
                       arm.MoveTip(control::TipDirection::kDown, tools::kTipStepM);
                     }) /
        2;
    control::ArmResult centred;
    // Each trial searches afresh; a repeated plan would be remembered (timed separately below).
    const double center_ms = TimeMedianMs(trials, [&] {
      world.SetArmJoints(start);
      arm.ForgetPlans();
      centred = arm.CenterOn(tip, 420, 180);
    });
    const double remembered_ms = TimeMedianMs(trials, [&] {
      world.SetArmJoints(start);
      arm.CenterOn(tip, 420, 180);
    });
    world.SetArmJoints(start);
    const double config_ms = TimeMedianMs(trials,
                                          [&] {
                                            arm.GoToConfiguration("home");
                                            arm.GoToConfiguration("scanning");
                                          }) /
                             2;
    std::printf("%-10s %8.2f %8.2f %8.2f %8.2f %10.2f   centring: %s\n",
                octree ? "octree" : "true scene", setup_ms, move_ms, center_ms, config_ms,
                remembered_ms, centred.message.c_str());
  }
  // Joint-space planning on a synthetic octree in the central aisle: a block of voxels halfway
  // along a 1.4 rad shoulder pan from scanning, which the straight motion would hit and a path
  // over or under avoids.
  world.SetBasePose({0, 0, 90});
  auto panned = [](double pan) {
    auto q = scenes::FindArmConfiguration("scanning", "bench").joints;
    q[0] += pan;
    return q;
  };
  world.SetArmJoints(panned(0.7));
  const Eigen::Vector3d mid = world.CameraPose(world.CameraId("tip")).translation();
  std::vector<Eigen::Vector3d> block;
  for (double x = -0.05; x <= 0.05 + 1e-9; x += 0.025)
    for (double y = -0.05; y <= 0.05 + 1e-9; y += 0.025)
      for (double z = -0.1; z <= 0.1 + 1e-9; z += 0.025)
        block.push_back(mid + Eigen::Vector3d(x, y, z));
  const auto tree = perception::OccupancyOctree::FromOccupiedPoints(block, 0.05);
  world.SetArmConfiguration("scanning");
  control::ArmController planner_arm(world, control::ArmObstacles::Octree(tree));
  control::ArmResult planned;
  const double plan_ms = TimeMedianMs(trials, [&] {
    world.SetArmConfiguration("scanning");
    planner_arm.ForgetPlans();
    planned = planner_arm.GoToJoints(panned(1.4), "the panned pose");
  });
  std::printf("set_joint_configuration around a block (planned: %s, %zu poses)  %8.2f ms\n",
              planned.planned ? "yes" : "no", planned.trajectory.size(), plan_ms);
  std::printf(
      "setup: ArmController construction (octree parse); move: move_tip_camera, %s cm (IK + "
      "collision sweep);\ncenter: center_tip_camera_on_target_point (a fresh search each trial); "
      "config: set_joint_configuration home <-> scanning;\nremembered: the same centring again, "
      "its plan remembered. Goals: move <= 10 ms, center <= 20 ms.\n",
      FormatNumber(tools::kTipStepM * 100).c_str());
}

void RegisterBenchCommands(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "benchmarks (figures printed, not asserted)");
  bench->require_subcommand(1);
  auto a = std::make_shared<BenchArgs>();
  CLI::App* render = bench->add_subcommand(
      "render", "scene build time and per-frame render cost, ours vs MuJoCo's raw cost");
  render->add_option("--env", a->envs, "environments (default: all built-in)");
  render->add_option("--frames", a->frames, "timed frames per figure")->capture_default_str();
  render->add_option("--width", a->width, "image width")->capture_default_str();
  render->add_option("--height", a->height, "image height")->capture_default_str();
  render->add_option("--profile", a->profile, "visual profile: fast | mujoco-default")
      ->check(CLI::IsMember({"fast", "mujoco-default"}))
      ->capture_default_str();
  render->final_callback([a] { BenchRender(*a); });

  auto v = std::make_shared<BenchArgs>();
  v->frames = 50;
  CLI::App* views = bench->add_subcommand(
      "views", "time to compose each agent view (map, robot map, polar actions, tip grid)");
  views->add_option("--env", v->envs, "environments (default: all built-in)");
  views->add_option("--frames", v->frames, "timed runs per figure")->capture_default_str();
  views->add_option("--width", v->width, "camera image width")->capture_default_str();
  views->add_option("--height", v->height, "camera image height")->capture_default_str();
  views->final_callback([v] { BenchViews(*v); });

  auto m_envs = std::make_shared<std::vector<std::string>>();
  auto m_seed = std::make_shared<uint64_t>(1);
  CLI::App* maps = bench->add_subcommand(
      "maps", "ground-truth and noisy map build time per env, with map quality");
  maps->add_option("--env", *m_envs, "environments (default: all built-in)");
  maps->add_option("--seed", *m_seed, "detector seed")->capture_default_str();
  maps->final_callback([m_envs, m_seed] { BenchMaps(*m_envs, *m_seed); });

  auto arm_trials = std::make_shared<int>(50);
  auto arm_map = std::make_shared<std::string>();
  CLI::App* arm = bench->add_subcommand(
      "arm", "time of the arm tools (IK and collision checks, rendering excluded)");
  arm->add_option("--trials", *arm_trials, "timed runs per figure")->capture_default_str();
  arm->add_option("--map", *arm_map,
                  "complex_poly map file whose octree the arm checks against (default: the "
                  "ground-truth map)");
  arm->final_callback([arm_trials, arm_map] { BenchArm(*arm_trials, *arm_map); });

  auto c_episodes = std::make_shared<int>(10000);
  auto c_resamples = std::make_shared<int>(10000);
  CLI::App* compare = bench->add_subcommand(
      "compare", "time of `compare` over a synthetic results database of N episodes");
  compare->add_option("--episodes", *c_episodes, "episodes in the database (two variants)")
      ->capture_default_str();
  compare->add_option("--resamples", *c_resamples, "bootstrap resamples")->capture_default_str();
  compare->final_callback([c_episodes, c_resamples] { BenchCompare(*c_episodes, *c_resamples); });
}

}  // namespace horti::cli
