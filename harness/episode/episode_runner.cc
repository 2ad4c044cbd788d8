#include "harness/episode/episode_runner.h"

#include <algorithm>
#include <chrono>
#include <exception>

#include "core/error.h"
#include "harness/control/arm_controller.h"
#include "harness/tools/tool_schema.h"

namespace horti::episode {
namespace {

using Clock = std::chrono::steady_clock;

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

std::string SkipMessage(const std::string& subgoal_description) {
  return "Nine tool calls have passed without completing the current subgoal (" +
         subgoal_description +
         "). Skip it and continue with the next part of the task; do not come back to it.";
}

tasks::CaptureTruth ToCaptureTruth(const tools::TipCapture& capture) {
  tasks::CaptureTruth truth;
  truth.width = capture.width;
  truth.height = capture.height;
  for (const auto& o : capture.objects) {
    truth.objects.push_back({o.object_id, o.plant_id, o.part, o.color, o.ripeness, o.cluster_id,
                             o.pixels, o.centroid_dx_px, o.centroid_dy_px});
  }
  return truth;
}

EpisodeOutcome RunEpisode(const tasks::Task& task, Workbench& bench, const AgentFactory& make_agent,
                          const RunnerOptions& options, EpisodeSink* sink, uint64_t seed,
                          int repeat) {
  const auto t_episode = Clock::now();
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
  tools::ScriptedSupervisor supervisor;
  tools::ToolContext context{world, bench.renderer, bench.map, supervisor, options.tools};
  context.arm = bench.arm.get();
  const tools::ToolRegistry registry = MakeRegistry();
  const std::vector<std::string> served = ServedTools(options);
  tasks::Judge judge(task, world.scene().metadata, options.judge);

  EpisodeOutcome out;
  const int subgoal_count = static_cast<int>(judge.order().size());
  const int step_cap = options.step_cap_per_subgoal * subgoal_count + options.step_cap_extra;
  auto finish = [&](Termination t, const std::string& message) {
    out.termination = t;
    out.success = judge.AllAchieved();
    if (out.success && t != Termination::kInfraError && t != Termination::kSimError) {
      out.termination = Termination::kSuccess;
    }
    out.completion = judge.Completion();
    out.traveled_m = context.traveled_m;
    out.message = message;
    out.subgoals = judge.states();
    out.wall_s = MsSince(t_episode) / 1000.0;
    if (sink) sink->OnFinish(out);
    return out;
  };

  std::unique_ptr<agent::Agent> agent;
  try {
    agent = make_agent(EpisodeView{task, repeat, context, judge});
    agent::EpisodeStart start;
    start.task_id = task.id;
    start.env = task.env;
    start.task_prompt = task.prompt;
    start.mode = options.mode;
    for (const auto& name : served) start.tools.push_back(*tools::FindToolSchema(name));
    start.seed = seed;
    agent->Begin(start);
  } catch (const std::exception& e) {
    return finish(Termination::kInfraError, std::string("the agent failed to start: ") + e.what());
  }
  // Judge the start pose too: an agent that starts beside its plant has reached it.
  judge.Observe(0, {task.start.x_m, task.start.y_m, task.start.yaw_deg}, nullptr);
  std::vector<int> start_achieved;
  for (int i = 0; i < subgoal_count; ++i) {
    if (judge.states()[i].status == tasks::SubgoalState::Status::kAchieved)
      start_achieved.push_back(i);
  }
  int calls_since_progress = 0;
  while (true) {
    if (judge.AllAchieved()) return finish(Termination::kSuccess, "");
    if (judge.AllResolved()) return finish(Termination::kAllSkipped, "");
    if (out.steps >= step_cap) {
      return finish(Termination::kStepCap, "step cap of " + std::to_string(step_cap) + " reached");
    }
    const auto t_agent = Clock::now();
    agent::Turn turn;
    try {
      turn = agent->Next();
    } catch (const std::exception& e) {
      return finish(Termination::kInfraError, std::string("the agent failed: ") + e.what());
    }
    const double agent_ms = MsSince(t_agent);
    out.usage.prompt_tokens += turn.usage.prompt_tokens;
    out.usage.completion_tokens += turn.usage.completion_tokens;
    out.usage.model_calls += turn.usage.model_calls;
    if (turn.kind == agent::Turn::Kind::kInfraError) {
      return finish(Termination::kInfraError, turn.message);
    }
    if (turn.kind == agent::Turn::Kind::kBudgetExhausted) {
      return finish(Termination::kBudgetExhausted, turn.message);
    }
    if (turn.kind == agent::Turn::Kind::kRunBudgetReached) {
      return finish(Termination::kCostCap, turn.message);
    }
    if (turn.kind == agent::Turn::Kind::kDone) {
      return finish(Termination::kAgentDeclaredDone, turn.message);
    }
    StepRecord step;
    step.index = ++out.steps;
    step.agent_ms = agent_ms;
    step.usage = turn.usage;
    const auto t_tool = Clock::now();
    if (turn.kind == agent::Turn::Kind::kNoToolCall) {
      step.kind = StepRecord::Kind::kNoToolCall;
      step.status = StepStatus::kNoToolCall;
      step.result_text = turn.message;
    } else {
      ++out.tool_calls;
      step.call = turn.call;
      const size_t captures_before = context.captures.size();
      tools::ToolResult result;
      if (std::find(served.begin(), served.end(), turn.call.name) == served.end()) {
        std::string list;
        for (const auto& n : served) list += (list.empty() ? "" : ", ") + n;
        result = {
            tools::ToolResult::Status::kUnknownTool,
            "false: there is no tool named '" + turn.call.name + "'. The tools are: " + list + ".",
            "",
            {}};
      } else {
        result = registry.Execute(context, turn.call.name, turn.call.arguments_json);
      }
      if (result.status == tools::ToolResult::Status::kInternalError) {
        step.status = result.status;
        step.result_text = result.text;
        step.pose = world.base_pose();
        step.traveled_m = context.traveled_m;
        step.tool_ms = MsSince(t_tool);
        if (sink) sink->OnStep(step);
        return finish(Termination::kSimError, result.text);
      }
      step.status = result.status;
      step.result_text = result.text;
      step.ok = result.ok();
      std::optional<tasks::CaptureTruth> truth;
      if (context.captures.size() > captures_before) {
        step.capture = context.captures.back();
        truth = ToCaptureTruth(context.captures.back());
      }
      const sim::BasePose pose = world.base_pose();
      const tasks::StepVerdict verdict =
          judge.Observe(step.index, {pose.x_m, pose.y_m, pose.yaw_deg}, truth ? &*truth : nullptr);
      step.achieved = verdict.achieved;
      if (step.index == 1) {
        step.achieved.insert(step.achieved.begin(), start_achieved.begin(), start_achieved.end());
      }
      agent::Observation observation;
      observation.status = step.status;
      observation.text = result.text;
      // Tip photographs are always encoded: the store keeps them with their ground truth.
      if (result.image && (options.encode_images || step.capture)) {
        const bool png = options.encode_images && options.image_format == ImageFormat::kPng;
        agent::Image image;
        image.mime = png ? "image/png" : "image/jpeg";
        image.width = result.image->width;
        image.height = result.image->height;
        image.bytes = perception::EncodeView(
            *result.image, png ? perception::ImageFormat::kPng : perception::ImageFormat::kJpeg,
            options.jpeg_quality);
        if (options.encode_images) observation.image = image;
        step.image = std::move(image);
      }
      try {
        agent->Observe(turn.call, observation);
      } catch (const std::exception& e) {
        step.pose = pose;
        step.traveled_m = context.traveled_m;
        step.tool_ms = MsSince(t_tool);
        if (sink) sink->OnStep(step);
        return finish(Termination::kInfraError, std::string("the agent failed: ") + e.what());
      }
      calls_since_progress = verdict.achieved.empty() ? calls_since_progress + 1 : 0;
    }
    step.pose = world.base_pose();
    step.traveled_m = context.traveled_m;
    // The early stop: too many calls without progress skip the current subgoal.
    if (options.early_stop_calls > 0 && calls_since_progress >= options.early_stop_calls) {
      if (auto current = judge.Current()) {
        judge.Skip(*current, step.index);
        step.skipped = *current;
        calls_since_progress = 0;
        if (!judge.AllResolved()) {
          try {
            agent->Notify(SkipMessage(tasks::Describe(task, judge.order()[*current])));
          } catch (const std::exception& e) {
            step.tool_ms = MsSince(t_tool);
            if (sink) sink->OnStep(step);
            return finish(Termination::kInfraError, std::string("the agent failed: ") + e.what());
          }
        }
      }
    }
    step.tool_ms = MsSince(t_tool);
    if (sink) sink->OnStep(step);
  }
}

}  // namespace horti::episode
