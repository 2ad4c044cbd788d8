// expert_run: runs the scripted expert on a task suite and prints one line per episode (and, with
// --steps, every tool call). A development and benchmark tool; the acceptance figures live in
// test/expert_agent_test.cc.
//
//   expert_run SUITE.json [--task ID] [--steps] [--full] [--mode polar|robot_centric]

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "core/error.h"
#include "harness/episode/expert_factory.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"
#include "tasks/suite.h"

namespace {

using namespace horti;

class StepPrinter : public episode::EpisodeSink {
 public:
  explicit StepPrinter(bool full) : width_(full ? std::string::npos : 90) {}
  void OnStep(const episode::StepRecord& s) override {
    std::string achieved;
    for (int a : s.achieved) achieved += " +" + std::to_string(a);
    if (s.skipped) achieved += " skip" + std::to_string(*s.skipped);
    std::printf("  %2d %-34s %-6s (%.2f, %.2f, %.0f)%s  agent %.1f ms  %s\n", s.index,
                s.call.name.c_str(), ToString(s.status), s.pose.x_m, s.pose.y_m, s.pose.yaw_deg,
                achieved.c_str(), s.agent_ms, s.call.arguments_json.substr(0, width_).c_str());
    if (!s.ok) {
      std::printf("       %s\n", s.result_text.substr(0, width_ == 90 ? 200 : width_).c_str());
    }
  }
  void OnFinish(const episode::EpisodeOutcome&) override {}

 private:
  std::size_t width_;
};

int Run(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: expert_run SUITE.json [--task ID] [--steps] [--full] [--mode MODE]\n");
    return 2;
  }
  std::string task_id, mode = "robot_centric";
  bool steps = false, full = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--task" && i + 1 < argc) {
      task_id = argv[++i];
    } else if (a == "--steps") {
      steps = true;
    } else if (a == "--full") {
      steps = full = true;
    } else if (a == "--mode" && i + 1 < argc) {
      mode = argv[++i];
    } else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  const tasks::Suite suite = tasks::LoadSuite(argv[1]);
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(suite.env));
  sim::World world(scene);
  sim::Renderer renderer(world);
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  episode::Workbench bench{world, renderer, map};
  episode::RunnerOptions options;
  options.mode = ParseMode(mode, "--mode");
  int runs = 0, successes = 0;
  double calls = 0, path = 0, agent_ms = 0, max_agent_ms = 0;
  int agent_turns = 0;
  const episode::AgentFactory expert = episode::MakeExpertFactory();
  for (const tasks::Task& task : suite.tasks) {
    if (!task_id.empty() && task.id != task_id) continue;
    StepPrinter printer(full);
    struct Timing : episode::EpisodeSink {
      episode::EpisodeSink* inner = nullptr;
      double sum = 0, max = 0;
      int n = 0;
      void OnStep(const episode::StepRecord& s) override {
        sum += s.agent_ms;
        max = std::max(max, s.agent_ms);
        ++n;
        if (inner) inner->OnStep(s);
      }
      void OnFinish(const episode::EpisodeOutcome&) override {}
    } timing;
    if (steps) timing.inner = &printer;
    const auto out = episode::RunEpisode(task, bench, expert, options, &timing);
    ++runs;
    successes += out.success;
    calls += out.tool_calls;
    path += out.traveled_m;
    agent_ms += timing.sum;
    agent_turns += timing.n;
    max_agent_ms = std::max(max_agent_ms, timing.max);
    std::string detail;
    for (size_t i = 0; i < out.subgoals.size(); ++i) {
      detail += " " + std::string(ToString(out.subgoals[i].status)).substr(0, 3);
    }
    std::printf("%-22s cat %d %-8s calls %2d path %5.2f m agent %6.1f s %s%s%s\n", task.id.c_str(),
                static_cast<int>(task.category), out.success ? "ok" : "FAIL", out.tool_calls,
                out.traveled_m, timing.sum / 1000, detail.c_str(), out.message.empty() ? "" : "  ",
                out.message.c_str());
  }
  if (runs > 0) {
    std::printf(
        "%s: SR %.1f%% (%d/%d), mean calls %.1f, mean path %.2f m, agent %.2f ms/call "
        "(max %.1f)\n",
        suite.env.c_str(), 100.0 * successes / runs, successes, runs, calls / runs, path / runs,
        agent_turns ? agent_ms / agent_turns : 0.0, max_agent_ms);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // one line per episode as it finishes
  try {
    return Run(argc, argv);
  } catch (const horti::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
}
