#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "core/vocabulary.h"
#include "harness/control/grid_distance.h"
#include "harness/perception/semantic_map.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"
#include "harness/tools/tool_registry.h"
#include "tasks/judge.h"
#include "tasks/task.h"

namespace horti::episode {

// How an episode ends is a Termination (core/vocabulary.h): the ones !IsScored (the agent's model
// server failed, the harness itself failed, the spending cap) are never scored as the agent's
// failure: metrics exclude them and count them separately.

struct RunnerOptions {
  // The tool set served. The paper's main setting (noiseless, zero-shot, ground-truth map) uses
  // the robot-centric map for local navigation; polar actions appear only in its noisy-map study.
  Mode mode = Mode::kRobotCentric;
  // Who answers ask_or_notify_human (harness/episode/supervisor.h). kJudge is the closest to the
  // paper's human supervisors; kAcknowledge says "Message received. Continue..." to everything.
  SupervisorKind supervisor = SupervisorKind::kJudge;
  bool enable_navigate_to_image_point = false;
  // The paper's early stop: after this many tool calls without a completed subgoal the agent is
  // told to skip the current one. 0 disables it.
  int early_stop_calls = 9;
  // Step cap: per_subgoal x subgoals + extra (tool calls and replies without one).
  int step_cap_per_subgoal = 9;
  int step_cap_extra = 9;
  tasks::JudgeOptions judge;
  tools::ToolOptions tools;
  // Encode every returned image (JPEG) into the observation, for agents that look at images. Tip
  // photographs are encoded in any case, for the results store.
  bool encode_images = false;
  ImageFormat image_format = ImageFormat::kJpeg;  // of the observation images
  int jpeg_quality = 90;
  // Throws InputError naming the field for a bad value.
  void Validate() const;
};

// One step of an episode, as it happened (the store keeps it as a store::StepRow).
struct StepRecord {
  int index = 0;  // 1-based
  enum class Kind { kToolCall, kNoToolCall } kind = Kind::kToolCall;
  agent::ToolCall call;
  StepStatus status = StepStatus::kOk;  // the tool's result, or kNoToolCall
  std::string result_text;
  bool ok = false;
  double tool_ms = 0;   // harness time: the tool, the judge, the image encoding
  double agent_ms = 0;  // the agent's own time to answer
  sim::BasePose pose;   // after the step
  double traveled_m = 0;
  agent::Usage usage;
  std::vector<int> achieved;   // subgoals (indices into the judge's order) achieved here
  std::optional<int> skipped;  // a subgoal the early stop skipped after this step
  std::optional<tools::TipCapture> capture;  // the tip photograph this step took
  std::optional<agent::Image> image;         // the image returned, when encoded
};

// How an episode ended, as the runner returns it (the store keeps it as a store::OutcomeRecord).
struct EpisodeOutcome {
  Termination termination = Termination::kSuccess;
  bool success = false;
  double completion = 0;  // fraction of subgoals achieved (TCR)
  int tool_calls = 0;
  int steps = 0;
  double traveled_m = 0;
  // The shortest path (m) from the start that achieves every navigation subgoal the start pose
  // left pending, over the best order and choice of plants, on the planning grid of the episode's
  // map (ShortestNavigationPath): SPL's `--spl-reference shortest`. nullopt when no path does.
  std::optional<double> shortest_m;
  agent::Usage usage;
  double wall_s = 0;
  std::string message;  // the agent's completion message, or the fault
  std::vector<tasks::SubgoalState> subgoals;
};

// Receives an episode as it runs (the results store; a progress printer). Each call happens after
// the step it reports, so a sink that commits per call loses at most the step in flight.
class EpisodeSink {
 public:
  virtual ~EpisodeSink() = default;
  virtual void OnStep(const StepRecord& step) = 0;
  virtual void OnFinish(const EpisodeOutcome& outcome) = 0;
};

// What a privileged agent (the expert) may read during an episode.
struct EpisodeView {
  const tasks::Task& task;
  int repeat;  // 0-based repetition of the task within its run
  const tools::ToolContext& tools;
  const tasks::Judge& judge;
};
using AgentFactory = std::function<std::unique_ptr<agent::Agent>(const EpisodeView& view)>;

// The scene, world, renderer and map of one worker; reused across episodes (the runner resets the
// robot). Owned by the caller.
struct Workbench {
  Workbench(sim::World& w, sim::Renderer& r, const perception::SemanticMap& m)
      : world(w), renderer(r), map(m) {}
  sim::World& world;
  sim::Renderer& renderer;
  const perception::SemanticMap& map;
  // The arm controller over the map's octree, built by the first episode and kept for the next:
  // parsing the octree is the costliest part of an episode's setup, and the plans it remembers
  // are the ones a new controller would make.
  std::shared_ptr<control::ArmController> arm;
  // The shortest-path lattice over the map's planning grid, built by the first episode and kept
  // for the next (the same map gives the same lattice); shared like `arm`, so that a Workbench
  // stays copyable.
  std::shared_ptr<const control::GridDistance> distance;
};

// Runs one episode: places the robot at the task's start with the arm home, gives the agent the
// prompt and the mode's tools, then loops agent -> tool -> judge -> sink until a termination
// rule fires. Deterministic for deterministic agents. Never throws for agent or tool faults
// (they become outcomes); throws InputError for a start pose the robot cannot take.
EpisodeOutcome RunEpisode(const tasks::Task& task, Workbench& bench, const AgentFactory& make_agent,
                          const RunnerOptions& options, EpisodeSink* sink, uint64_t seed = 0,
                          int repeat = 0);

// The judge's view of a tip capture.
tasks::CaptureTruth ToCaptureTruth(const tools::TipCapture& capture);

}  // namespace horti::episode
