#include "agent/expert/expert_agent.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "harness/control/planning_grid.h"
#include "harness/episode/expert_factory.h"
#include "harness/episode/run.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"
#include "scenes/scene.h"
#include "tasks/spl_references.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

// One greenhouse with its renderer and ground-truth map, built once per env and reused.
struct Env {
  explicit Env(const std::string& name)
      : scene(scenes::BuildScene(scenes::LoadBuiltinScene(name))),
        world(scene),
        renderer(world),
        map(perception::BuildGroundTruthMap(scene)),
        suite(tasks::LoadSuite(std::string(HORTI_SOURCE_DIR) + "/tasks/suites/" + name + ".json")),
        bench{world, renderer, map} {}
  scenes::Scene scene;
  sim::World world;
  sim::Renderer renderer;
  perception::SemanticMap map;
  tasks::Suite suite;
  Workbench bench;
  // The suite's episodes share one expert workspace, as a run's worker does.
  AgentFactory expert = MakeExpertFactory();
};

Env& EnvNamed(const std::string& name) {
  // Never destroyed: a renderer torn down after Mesa's own exit handlers crashes the process.
  static auto* envs = new std::map<std::string, std::unique_ptr<Env>>();
  auto& e = (*envs)[name];
  if (!e) e = std::make_unique<Env>(name);
  return *e;
}

// Records every step, to compare runs.
class Recorder : public EpisodeSink {
 public:
  void OnStep(const StepRecord& s) override {
    steps.push_back(s.call.name + " " + s.call.arguments_json + " -> " + ToString(s.status));
    agent_ms.push_back(s.agent_ms);
  }
  void OnFinish(const EpisodeOutcome&) override {}
  std::vector<std::string> steps;
  std::vector<double> agent_ms;
};

TEST(ExpertAgentTest, SameTaskTwiceGivesTheSameSteps) {
  Env& env = EnvNamed("complex_poly");
  for (const int index : {0, 45}) {
    const tasks::Task& task = env.suite.tasks.at(index);
    Recorder a, b;
    const EpisodeOutcome first = RunEpisode(task, env.bench, env.expert, {}, &a);
    const EpisodeOutcome second = RunEpisode(task, env.bench, env.expert, {}, &b);
    EXPECT_EQ(a.steps, b.steps) << task.id;
    EXPECT_EQ(first.traveled_m, second.traveled_m) << task.id;
    EXPECT_EQ(first.success, second.success) << task.id;
    EXPECT_FALSE(a.steps.empty()) << task.id;
  }
}

// Wraps the expert and checks, around every decision (Next, whether it returns or throws), that
// the episode's robot and its arm controller's remembered plans are exactly as before: every
// trial runs on the expert's scratch world.
class Watched : public agent::Agent {
 public:
  Watched(const EpisodeView& view, std::unique_ptr<agent::Agent> inner,
          std::vector<std::string>* changes)
      : view_(view), inner_(std::move(inner)), changes_(changes) {}
  void Begin(const agent::EpisodeStart& start) override { inner_->Begin(start); }
  agent::Turn Next() override {
    const sim::RobotState before = view_.tools.world.robot_state();
    const size_t plans = view_.tools.arm->remembered_plans();
    struct Check {
      const Watched& w;
      const sim::RobotState& before;
      size_t plans;
      ~Check() {
        const sim::RobotState after = w.view_.tools.world.robot_state();
        if (after.base != before.base || after.arm != before.arm) {
          w.changes_->push_back("robot moved");
        }
        if (w.view_.tools.arm->remembered_plans() != plans) w.changes_->push_back("plan cache");
      }
    } check{*this, before, plans};
    ++decisions;
    return inner_->Next();
  }
  void Observe(const agent::ToolCall& c, const agent::Observation& o) override {
    inner_->Observe(c, o);
  }
  void Notify(const std::string& m) override { inner_->Notify(m); }
  int decisions = 0;

 private:
  EpisodeView view_;  // by value: the runner passes a temporary
  std::unique_ptr<agent::Agent> inner_;
  std::vector<std::string>* changes_;
};

TEST(ExpertAgentTest, DecisionsLeaveTheEpisodesWorldAndPlansAlone) {
  Env& env = EnvNamed("complex_poly");
  auto workspace = std::make_shared<expert::ExpertWorkspace>();
  std::vector<std::string> changes;
  int decisions = 0;
  AgentFactory watched = [&](const EpisodeView& view) {
    auto agent = std::make_unique<Watched>(
        view, expert::MakeExpertAgent(ExpertViewOf(view), {}, workspace), &changes);
    return std::unique_ptr<agent::Agent>(std::move(agent));
  };
  Recorder plain, checked;
  for (const int index : {3, 30, 50}) {
    const tasks::Task& task = env.suite.tasks.at(index);
    env.bench.arm->ForgetPlans();
    RunEpisode(task, env.bench, env.expert, {}, &plain);
    env.bench.arm->ForgetPlans();
    const EpisodeOutcome out = RunEpisode(task, env.bench, watched, {}, &checked);
    decisions += out.steps;
  }
  EXPECT_GT(decisions, 20);
  EXPECT_TRUE(changes.empty()) << changes.size()
                               << " decisions changed the episode, first: " << changes.front();
  EXPECT_EQ(plain.steps, checked.steps) << "the watched expert acts as the plain one";
  // The trials did plan on the scratch controller (so the cache check above could fail).
  EXPECT_GT(workspace->Arm().remembered_plans(), 0u);
}

// Plays the expert, but runs another call in place of its first call of each name in `replace`
// (a client that overrides it, as the flawed mock models do); the expert sees the call that ran.
class Overridden : public agent::Agent {
 public:
  Overridden(std::unique_ptr<agent::Agent> inner, std::map<std::string, agent::ToolCall> replace,
             int* overridden)
      : inner_(std::move(inner)), replace_(std::move(replace)), overridden_(overridden) {}
  void Begin(const agent::EpisodeStart& start) override { inner_->Begin(start); }
  agent::Turn Next() override {
    agent::Turn t = inner_->Next();
    if (t.kind != agent::Turn::Kind::kToolCall) return t;
    if (auto it = replace_.find(t.call.name); it != replace_.end()) {
      t.call = it->second;
      replace_.erase(it);
      ++*overridden_;
    }
    return t;
  }
  void Observe(const agent::ToolCall& c, const agent::Observation& o) override {
    inner_->Observe(c, o);
  }
  void Notify(const std::string& m) override { inner_->Notify(m); }

 private:
  std::unique_ptr<agent::Agent> inner_;
  std::map<std::string, agent::ToolCall> replace_;
  int* overridden_;
};

agent::ToolCall CallOf(const std::string& name, const std::string& arguments) {
  agent::ToolCall c;
  c.name = name;
  c.arguments_json = arguments;
  return c;
}

TEST(ExpertAgentTest, CallsItDidNotProposeArePlannedAround) {
  Env& env = EnvNamed("mono");
  // Its first drive goes to an aisle elsewhere, its first centring becomes a tip move, and its
  // first photo folds the arm: each leaves its plan in progress describing a call that never ran.
  const std::map<std::string, agent::ToolCall> replace = {
      {"navigate_to_map_point",
       CallOf("navigate_to_map_point",
              R"({"x": 0, "y": -1.25, "object_name": "", "reasoning": "elsewhere"})")},
      {"center_tip_camera_on_target_point",
       CallOf("move_tip_camera", R"({"direction": "up", "reasoning": "up"})")},
      {"capture_tip_camera_image",
       CallOf("set_joint_configuration",
              R"({"configuration_mode": "home_position", "reasoning": "fold"})")}};
  int overridden = 0;
  AgentFactory factory = [&](const EpisodeView& view) -> std::unique_ptr<agent::Agent> {
    return std::make_unique<Overridden>(env.expert(view), replace, &overridden);
  };
  for (const int index : {0, 21, 45}) {
    const tasks::Task& task = env.suite.tasks.at(index);
    overridden = 0;
    const EpisodeOutcome plain = RunEpisode(task, env.bench, env.expert, {}, nullptr);
    const EpisodeOutcome out = RunEpisode(task, env.bench, factory, {}, nullptr);
    ASSERT_TRUE(plain.success) << task.id;
    EXPECT_GE(overridden, 2) << task.id;
    EXPECT_TRUE(out.success) << task.id << ": " << ToString(out.termination) << ", " << out.message;
    EXPECT_GT(out.tool_calls, plain.tool_calls) << task.id;
  }
}

TEST(ExpertAgentTest, AFailedTrialLeavesTheEpisodesWorldAsItWas) {
  Env& env = EnvNamed("complex_poly");
  // A multi-plant task: its route has dry runs at several stops.
  const tasks::Task& task = env.suite.tasks.at(40);
  expert::ExpertOptions options;
  int trials = 0;
  options.on_trial = [&trials] {
    if (++trials == 3) throw std::runtime_error("trial failed");
  };
  std::vector<std::string> changes;
  AgentFactory failing = [&](const EpisodeView& view) {
    return std::unique_ptr<agent::Agent>(
        new Watched(view, expert::MakeExpertAgent(ExpertViewOf(view), options), &changes));
  };
  const EpisodeOutcome out = RunEpisode(task, env.bench, failing, {}, nullptr);
  ASSERT_EQ(trials, 3) << "the task's plan has fewer than three dry runs at another pose";
  EXPECT_EQ(out.termination, Termination::kInfraError);
  EXPECT_NE(out.message.find("trial failed"), std::string::npos) << out.message;
  EXPECT_TRUE(changes.empty()) << changes.front();
}

TEST(ExpertAgentTest, RouteSearchWithBoundsEqualsExhaustiveSearch) {
  Env& env = EnvNamed("mono");
  const perception::OccupancyGrid grid = control::PlanningGrid(env.map.inflated, env.scene);
  int multi = 0;
  for (const tasks::Task& task : env.suite.tasks) {
    if (task.navigation.size() < 2 || multi >= 4) continue;
    ++multi;
    env.world.SetBasePose({task.start.x_m, task.start.y_m, task.start.yaw_deg});
    tasks::Judge judge(task, env.scene.metadata);
    tools::ScriptedSupervisor supervisor;
    tools::ToolContext context{env.world, env.renderer, env.map, supervisor};
    const expert::ExpertView view{task, judge, context};
    const expert::ExpertRoute fast = expert::PlanExpertRoute(view, grid, {}, false);
    const expert::ExpertRoute full = expert::PlanExpertRoute(view, grid, {}, true);
    ASSERT_EQ(fast.unserved, 0) << task.id;
    ASSERT_EQ(fast.stops.size(), task.navigation.size()) << task.id;
    EXPECT_NEAR(fast.grid_path_m, full.grid_path_m, 1e-6) << task.id;
    std::vector<int> plants;
    for (const expert::ExpertStop& s : fast.stops) {
      const auto accepted = judge.AcceptedPlants(s.navigation);
      EXPECT_NE(std::find(accepted.begin(), accepted.end(), s.plant_id), accepted.end())
          << task.id << ": stop at plant " << s.plant_id;
      EXPECT_EQ(std::find(plants.begin(), plants.end(), s.plant_id), plants.end())
          << task.id << ": plant " << s.plant_id << " visited twice";
      plants.push_back(s.plant_id);
      // A stop is a pose the base can turn a full circle at: it can leave whatever its heading.
      for (int k = 0; k < 360; ++k) {
        const auto conflict = scenes::PoseConflict(env.scene, s.x_m, s.y_m, k);
        EXPECT_FALSE(conflict.has_value()) << task.id << ": stop (" << s.x_m << ", " << s.y_m
                                           << ") at heading " << k << ": " << conflict.value_or("");
      }
    }
  }
  EXPECT_EQ(multi, 4);
}

// The whole committed suite of an env on the ground-truth map. The expert is the reference
// operator: on every env it achieves at least 95% of the tasks (the goal), which this asserts.
// The expert is deterministic, so the rate is the same on every run of the same build.
class ExpertSuiteTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExpertSuiteTest, SucceedsOnTheCommittedSuite) {
  Env& env = EnvNamed(GetParam());
  int successes = 0;
  std::map<int, std::pair<int, double>> calls_by_category;  // category -> (tasks, calls)
  double path_m = 0, agent_ms = 0, max_agent_ms = 0;
  int turns = 0;
  std::string failures;
  std::map<std::string, double> completed;  // the shipped SPL references' distances
  for (const tasks::Task& task : env.suite.tasks) {
    Recorder rec;
    const EpisodeOutcome out = RunEpisode(task, env.bench, env.expert, {}, &rec);
    successes += out.success;
    if (out.success) completed[task.id] = out.traveled_m;
    auto& c = calls_by_category[static_cast<int>(task.category)];
    ++c.first;
    c.second += out.tool_calls;
    path_m += out.traveled_m;
    for (double ms : rec.agent_ms) {
      agent_ms += ms;
      max_agent_ms = std::max(max_agent_ms, ms);
      ++turns;
    }
    if (!out.success) {
      std::string states;
      for (const auto& s : out.subgoals) states += std::string(" ") + ToString(s.status);
      failures += "  " + task.id + ": " + ToString(out.termination) + ";" + states +
                  (out.message.empty() ? "" : "; " + out.message) + "\n";
    }
  }
  const int n = static_cast<int>(env.suite.tasks.size());
  const double sr = static_cast<double>(successes) / n;
  std::printf("%s: SR %.1f%% (%d/%d), mean path %.2f m, expert %.2f ms per call (max %.1f)\n",
              GetParam().c_str(), 100 * sr, successes, n, path_m / n,
              turns ? agent_ms / turns : 0.0, max_agent_ms);
  for (const auto& [category, c] : calls_by_category) {
    std::printf("  category %d: mean %.1f tool calls over %d tasks\n", category, c.second / c.first,
                c.first);
  }
  if (!failures.empty()) std::printf("failures:\n%s", failures.c_str());
  EXPECT_GE(100 * successes, 95 * n) << "failures:\n" << failures;  // SR >= 95%, exactly
  // The shipped SPL references are these episodes' distances, byte for byte.
  const std::string shipped_path = tasks::ShippedSplReferencesPath(DataDir(), GetParam()).string();
  const std::string regenerated =
      tasks::SplReferencesToJson(tasks::MakeSplReferences(env.suite, completed));
  EXPECT_EQ(regenerated, tasks::SplReferencesToJson(tasks::LoadSplReferences(shipped_path)))
      << shipped_path << " is stale: run `horti-bench tasks references --env " << GetParam()
      << "` and commit it";
  std::string shipped_bytes;
  {
    std::ifstream in(shipped_path, std::ios::binary);
    shipped_bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  EXPECT_EQ(regenerated, shipped_bytes) << shipped_path << ": not in the writer's format";
}

INSTANTIATE_TEST_SUITE_P(Envs, ExpertSuiteTest,
                         ::testing::Values("complex_poly", "mono", "simple_poly"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace horti::episode
