#include "harness/episode/episode_runner.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <optional>
#include <utility>

#include "core/error.h"
#include "harness/control/arm_controller.h"
#include "harness/control/planning_grid.h"
#include "harness/episode/shortest_reference.h"
#include "harness/episode/supervisor.h"
#include "harness/tools/tool_schema.h"

namespace horti::episode {
namespace {

using Clock = std::chrono::steady_clock;

// The shortest-path lattice's subdivision of the planning grid (see control::GridDistance): the
// same as `nav bench` measures planned paths against.
constexpr int kShortestSubdivision = 2;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

tools::ToolRegistry MakeRegistry() {
  tools::ToolRegistry registry;
  tools::RegisterObservationTools(registry);
  tools::RegisterBaseTools(registry);
  tools::RegisterArmTools(registry);
  return registry;
}

std::vector<std::string> ServedTools(const RunnerOptions& options) {
  std::vector<std::string> names = tools::ModeToolNames(options.mode);
  if (options.enable_navigate_to_image_point) names.push_back("navigate_to_image_point");
  return names;
}

// Places the robot at the task's start with the arm home, and builds the workbench's arm
// controller on first use. Throws InputError for a start pose the robot cannot take.
void PlaceRobot(const tasks::Task& task, Workbench& bench) {
  sim::World& world = bench.world;
  if (auto conflict =
          scenes::PoseConflict(world.scene(), task.start.x_m, task.start.y_m, task.start.yaw_deg)) {
    throw InputError(task.id, "start", "the robot cannot start there: " + *conflict);
  }
  world.SetBasePose({task.start.x_m, task.start.y_m, task.start.yaw_deg});
  world.SetArmConfiguration("home");
  if (!bench.arm) {
    bench.arm = std::make_shared<control::ArmController>(
        world, control::ArmObstacles::Octree(bench.map.octree));
  }
  if (!bench.distance) {
    bench.distance = std::make_shared<const control::GridDistance>(
        control::PlanningGrid(bench.map.inflated, world.scene()), kShortestSubdivision);
  }
}

// The termination a turn that is not a step ends the episode with; nullopt for a tool call or a
// reply without one.
std::optional<Termination> TerminationOfTurn(agent::Turn::Kind kind) {
  switch (kind) {
    case agent::Turn::Kind::kInfraError:
      return Termination::kInfraError;
    case agent::Turn::Kind::kBudgetExhausted:
      return Termination::kBudgetExhausted;
    case agent::Turn::Kind::kRunBudgetReached:
      return Termination::kCostCap;
    case agent::Turn::Kind::kDone:
      return Termination::kAgentDeclaredDone;
    case agent::Turn::Kind::kToolCall:
    case agent::Turn::Kind::kNoToolCall:
      return std::nullopt;
  }
  HORTI_UNREACHABLE("unknown Turn::Kind");
}

// The answer to a call of a tool the mode does not serve.
tools::ToolResult UnknownToolResult(const std::string& name,
                                    const std::vector<std::string>& served) {
  std::string list;
  for (const auto& n : served) list += (list.empty() ? "" : ", ") + n;
  return {tools::ToolResult::Status::kUnknownTool,
          "false: there is no tool named '" + name + "'. The tools are: " + list + ".",
          "",
          {}};
}

std::string AgentFailed(const std::exception& e) {
  return std::string("the agent failed: ") + e.what();
}

// One episode in progress, after the robot is placed: the tools' context, the judge, the agent
// and the outcome so far. Run() is the loop agent -> tool -> judge -> sink; every way out of it
// goes through Finish().
class EpisodeLoop {
 public:
  EpisodeLoop(const tasks::Task& task, Workbench& bench, const RunnerOptions& options,
              EpisodeSink* sink, Clock::time_point t_episode)
      : task_(task),
        options_(options),
        sink_(sink),
        t_episode_(t_episode),
        world_(bench.world),
        map_kind_(bench.map.mode == ToString(MapKind::kNoisy) ? MapKind::kNoisy
                                                              : MapKind::kGroundTruth),
        judge_(task, bench.world.scene().metadata, options.judge),
        answering_(judge_, MapPlantNames(bench.world.scene().metadata, bench.map)),
        context_{bench.world, bench.renderer, bench.map, ChosenSupervisor(), options.tools},
        registry_(MakeRegistry()),
        served_(ServedTools(options)),
        step_cap_(options.step_cap_per_subgoal * static_cast<int>(judge_.order().size()) +
                  options.step_cap_extra),
        distance_(bench.distance) {
    context_.arm = bench.arm.get();
  }

  EpisodeOutcome Run(const AgentFactory& make_agent, uint64_t seed, int repeat) {
    try {
      StartAgent(make_agent, seed, repeat);
    } catch (const std::exception& e) {
      return Finish(Termination::kInfraError,
                    std::string("the agent failed to start: ") + e.what());
    }
    JudgeStartPose();
    out_.shortest_m = ShortestReference();
    while (true) {
      if (judge_.AllAchieved()) return Finish(Termination::kSuccess, "");
      if (judge_.AllResolved()) return Finish(Termination::kAllSkipped, "");
      if (out_.steps >= step_cap_) {
        return Finish(Termination::kStepCap,
                      "step cap of " + std::to_string(step_cap_) + " reached");
      }
      if (std::optional<EpisodeOutcome> ended = PlayTurn()) return *ended;
    }
  }

 private:
  // The outcome, with `termination` unless every subgoal was achieved (then kSuccess, except for
  // a fault of the harness or the model server), reported to the sink.
  EpisodeOutcome Finish(Termination termination, const std::string& message) {
    out_.termination = termination;
    out_.success = judge_.AllAchieved();
    if (out_.success && termination != Termination::kInfraError &&
        termination != Termination::kSimError) {
      out_.termination = Termination::kSuccess;
    }
    out_.completion = judge_.Completion();
    out_.traveled_m = context_.traveled_m;
    out_.message = message;
    out_.subgoals = judge_.states();
    out_.wall_s = MsSince(t_episode_) / 1000.0;
    if (sink_) sink_->OnFinish(out_);
    return out_;
  }

  // Makes the agent and begins its episode with the prompt and the mode's tools. Throws what the
  // factory or the agent throws.
  void StartAgent(const AgentFactory& make_agent, uint64_t seed, int repeat) {
    agent_ = make_agent(EpisodeView{task_, repeat, context_, judge_});
    agent::EpisodeStart start;
    start.task_id = task_.id;
    start.env = task_.env;
    start.task_prompt = task_.prompt;
    start.mode = options_.mode;
    start.map = map_kind_;
    for (const auto& name : served_) start.tools.push_back(*tools::FindToolSchema(name));
    start.seed = seed;
    agent_->Begin(start);
  }

  // Judges the start pose too: an agent that starts beside its plant has reached it. The subgoals
  // achieved there are reported with the first step.
  void JudgeStartPose() {
    judge_.Observe(0, {task_.start.x_m, task_.start.y_m, task_.start.yaw_deg}, nullptr);
    for (int i = 0; i < static_cast<int>(judge_.order().size()); ++i) {
      if (judge_.states()[i].status == tasks::SubgoalState::Status::kAchieved) {
        start_achieved_.push_back(i);
      }
    }
  }

  // EpisodeOutcome::shortest_m, from the judge's state after the start pose.
  std::optional<double> ShortestReference() const {
    NavigationState state;
    state.bound = judge_.bound_plants();
    state.pending.assign(task_.navigation.size(), 0);
    for (size_t i = 0; i < judge_.order().size(); ++i) {
      const tasks::SubgoalRef& ref = judge_.order()[i];
      if (ref.kind != tasks::SubgoalRef::Kind::kNavigation) continue;
      state.pending[static_cast<size_t>(ref.index)] =
          judge_.states()[i].status == tasks::SubgoalState::Status::kPending;
    }
    for (int n = 0; n < static_cast<int>(task_.navigation.size()); ++n) {
      state.accepted.push_back(judge_.AcceptedPlants(n));
    }
    const std::optional<ShortestNavigation> path =
        ShortestNavigationPath(*distance_, task_, world_.scene().metadata, state,
                               {task_.start.x_m, task_.start.y_m}, options_.judge);
    if (!path) return std::nullopt;
    return path->length_m;
  }

  // Asks the agent for its next turn and plays it: a step (reported to the sink), or the end of
  // the episode. Returns the outcome when the episode ended.
  std::optional<EpisodeOutcome> PlayTurn() {
    const auto t_agent = Clock::now();
    agent::Turn turn;
    try {
      turn = agent_->Next();
    } catch (const std::exception& e) {
      return Finish(Termination::kInfraError, AgentFailed(e));
    }
    const double agent_ms = MsSince(t_agent);
    out_.usage.prompt_tokens += turn.usage.prompt_tokens;
    out_.usage.completion_tokens += turn.usage.completion_tokens;
    out_.usage.model_calls += turn.usage.model_calls;
    if (std::optional<Termination> ended = TerminationOfTurn(turn.kind)) {
      return Finish(*ended, turn.message);
    }
    StepRecord step;
    step.index = ++out_.steps;
    step.agent_ms = agent_ms;
    step.usage = turn.usage;
    const auto t_tool = Clock::now();
    if (turn.kind == agent::Turn::Kind::kNoToolCall) {
      step.kind = StepRecord::Kind::kNoToolCall;
      step.status = StepStatus::kNoToolCall;
      step.result_text = turn.message;
    } else if (std::optional<EpisodeOutcome> ended = PlayToolCall(turn.call, step, t_tool)) {
      return ended;
    }
    step.pose = world_.base_pose();
    step.traveled_m = context_.traveled_m;
    if (std::optional<EpisodeOutcome> ended = EarlyStop(step, t_tool)) return ended;
    Report(step, t_tool);
    return std::nullopt;
  }

  // Runs the agent's tool call, judges its result and shows it to the agent, filling `step`.
  // Returns the outcome when the episode ended there (a fault of the harness or of the agent).
  std::optional<EpisodeOutcome> PlayToolCall(const agent::ToolCall& call, StepRecord& step,
                                             Clock::time_point t_tool) {
    ++out_.tool_calls;
    step.call = call;
    const size_t captures_before = context_.captures.size();
    const tools::ToolResult result = Execute(call);
    step.status = result.status;
    step.result_text = result.text;
    if (result.status == tools::ToolResult::Status::kInternalError) {
      step.pose = world_.base_pose();
      step.traveled_m = context_.traveled_m;
      Report(step, t_tool);
      return Finish(Termination::kSimError, result.text);
    }
    step.ok = result.ok();
    std::optional<tasks::CaptureTruth> truth;
    if (context_.captures.size() > captures_before) {
      step.capture = context_.captures.back();
      truth = ToCaptureTruth(context_.captures.back());
    }
    const sim::BasePose pose = world_.base_pose();
    const tasks::StepVerdict verdict =
        judge_.Observe(step.index, {pose.x_m, pose.y_m, pose.yaw_deg}, truth ? &*truth : nullptr);
    step.achieved = verdict.achieved;
    if (truth) answering_.OnPhoto({*truth, PhotoAchieved(verdict.achieved)});
    if (step.index == 1) {
      step.achieved.insert(step.achieved.begin(), start_achieved_.begin(), start_achieved_.end());
    }
    agent::Observation observation;
    observation.status = step.status;
    observation.text = result.text;
    EncodeImage(result, step, observation);
    try {
      agent_->Observe(call, observation);
    } catch (const std::exception& e) {
      step.pose = pose;
      step.traveled_m = context_.traveled_m;
      Report(step, t_tool);
      return Finish(Termination::kInfraError, AgentFailed(e));
    }
    calls_since_progress_ = verdict.achieved.empty() ? calls_since_progress_ + 1 : 0;
    return std::nullopt;
  }

  // The result of `call`: the registry's for a served tool, an unknown-tool result otherwise.
  tools::ToolResult Execute(const agent::ToolCall& call) {
    if (std::find(served_.begin(), served_.end(), call.name) == served_.end()) {
      return UnknownToolResult(call.name, served_);
    }
    return registry_.Execute(context_, call.name, call.arguments_json);
  }

  // Encodes the image the tool returned into the observation (when images are encoded for the
  // agent) and the step. Tip photographs are always encoded: the store keeps them with their
  // ground truth.
  void EncodeImage(const tools::ToolResult& result, StepRecord& step,
                   agent::Observation& observation) const {
    if (!result.image || !(options_.encode_images || step.capture)) return;
    const ImageFormat format = options_.encode_images ? options_.image_format : ImageFormat::kJpeg;
    agent::Image image;
    image.mime = MimeType(format);
    image.width = result.image->width;
    image.height = result.image->height;
    image.bytes = perception::EncodeView(*result.image, format, options_.jpeg_quality);
    if (options_.encode_images) observation.image = image;
    step.image = std::move(image);
  }

  // The paper's early stop: too many calls without progress skip the current subgoal, and the
  // agent is told so. Returns the outcome when telling the agent failed.
  std::optional<EpisodeOutcome> EarlyStop(StepRecord& step, Clock::time_point t_tool) {
    if (options_.early_stop_calls <= 0 || calls_since_progress_ < options_.early_stop_calls) {
      return std::nullopt;
    }
    const std::optional<int> current = judge_.Current();
    if (!current) return std::nullopt;
    judge_.Skip(*current, step.index);
    step.skipped = *current;
    calls_since_progress_ = 0;
    if (judge_.AllResolved()) return std::nullopt;
    try {
      agent_->Notify(SkipMessage(options_.early_stop_calls, judge_, *current, answering_.names()));
    } catch (const std::exception& e) {
      Report(step, t_tool);
      return Finish(Termination::kInfraError, AgentFailed(e));
    }
    return std::nullopt;
  }

  // The supervisor the options ask for (the members it reads are constructed before it is used).
  tools::Supervisor& ChosenSupervisor() {
    if (options_.supervisor == SupervisorKind::kAcknowledge) return acknowledging_;
    return answering_;
  }

  // Of the subgoals a step achieved, the inspections (the ones a photo achieves).
  std::vector<int> PhotoAchieved(const std::vector<int>& achieved) const {
    std::vector<int> out;
    for (int i : achieved) {
      if (judge_.order()[i].kind == tasks::SubgoalRef::Kind::kInspection) out.push_back(i);
    }
    return out;
  }

  // Stamps the harness time of the step and hands it to the sink.
  void Report(StepRecord& step, Clock::time_point t_tool) {
    step.tool_ms = MsSince(t_tool);
    if (sink_) sink_->OnStep(step);
  }

  const tasks::Task& task_;
  const RunnerOptions& options_;
  EpisodeSink* sink_;
  const Clock::time_point t_episode_;
  sim::World& world_;
  const MapKind map_kind_;
  tasks::Judge judge_;
  tools::ScriptedSupervisor acknowledging_;  // --supervisor acknowledge
  JudgeSupervisor answering_;                // --supervisor judge; told of every photo either way
  tools::ToolContext context_;
  const tools::ToolRegistry registry_;
  const std::vector<std::string> served_;
  const int step_cap_;
  const std::shared_ptr<const control::GridDistance> distance_;
  std::unique_ptr<agent::Agent> agent_;
  std::vector<int> start_achieved_;  // subgoals achieved at the start pose
  int calls_since_progress_ = 0;
  EpisodeOutcome out_;
};

}  // namespace

void RunnerOptions::Validate() const {
  if (early_stop_calls < 0) {
    throw InputError("--early-stop", "", "must be >= 0, got " + std::to_string(early_stop_calls));
  }
  if (step_cap_per_subgoal < 1 || step_cap_extra < 0) {
    throw InputError("--step-cap", "", "needs a per-subgoal cap >= 1 and an extra >= 0");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw InputError("jpeg_quality", "", "must be 1..100, got " + std::to_string(jpeg_quality));
  }
  judge.Validate("judge");
}

namespace {

tasks::Outline ToOutline(const sim::Silhouette& s) {
  return {s.full_px, s.in_frame_px, s.x0, s.y0, s.x1, s.y1, s.clipped};
}

}  // namespace

tasks::CaptureTruth ToCaptureTruth(const tools::TipCapture& capture) {
  tasks::CaptureTruth truth;
  truth.width = capture.width;
  truth.height = capture.height;
  for (const auto& o : capture.objects) {
    truth.objects.push_back({o.object_id, o.plant_id, o.part, o.color, o.ripeness, o.cluster_id,
                             o.pixels, o.centroid_dx_px, o.centroid_dy_px,
                             ToOutline(o.silhouette)});
  }
  for (const auto& c : capture.clusters) {
    truth.clusters.push_back({c.cluster_id, c.plant_id, ToOutline(c.silhouette)});
  }
  truth.pose = tasks::CapturePose{{capture.base.x_m, capture.base.y_m, capture.base.yaw_deg},
                                  {capture.arm_joints.begin(), capture.arm_joints.end()}};
  return truth;
}

EpisodeOutcome RunEpisode(const tasks::Task& task, Workbench& bench, const AgentFactory& make_agent,
                          const RunnerOptions& options, EpisodeSink* sink, uint64_t seed,
                          int repeat) {
  const auto t_episode = Clock::now();
  PlaceRobot(task, bench);
  EpisodeLoop loop(task, bench, options, sink, t_episode);
  return loop.Run(make_agent, seed, repeat);
}

}  // namespace horti::episode
