#pragma once

// The benchmark's closed sets of names: agent modes, map kinds, agent kinds, supervisors, how an
// episode ends, a step's status, a subgoal's status and image formats. Each has one enum and one
// print/parse pair. The printed names are the ones the results database stores, the command line
// takes and every report prints; they never change.
//
// Every Parse* throws InputError "<source>: <field>: unknown <what> '<text>' (known: a, b, ...)"
// for a name outside the set (field omitted when empty), e.g.
//   --mode: unknown mode 'v3' (known: polar, robot_centric)

#include <string_view>

namespace horti {

// The tool set an agent is served (the authors' agent modes).
enum class Mode {
  kPolar,         // "polar": the authors' v2, front camera with polar actions
  kRobotCentric,  // "robot_centric": the authors' v3, robot-centric map and rotate-and-move
};
const char* ToString(Mode mode);
Mode ParseMode(std::string_view text, std::string_view source, std::string_view field = "");

// Which semantic map an episode runs on.
enum class MapKind {
  kGroundTruth,  // "gt": built from the scene
  kNoisy,        // "noisy": a detector's map (the env's shipped one, or a map file)
};
const char* ToString(MapKind kind);
MapKind ParseMapKind(std::string_view text, std::string_view source, std::string_view field = "");

// Who picks the tool calls.
enum class AgentKind {
  kExpert,  // "expert": the scripted expert
  kRandom,  // "random": a seeded random policy
  kVlm,     // "vlm": a vision-language model
  kHuman,   // "human": a person at a terminal
};
const char* ToString(AgentKind kind);
AgentKind ParseAgentKind(std::string_view text, std::string_view source,
                         std::string_view field = "");

// Who answers the agent's ask_or_notify_human calls.
enum class SupervisorKind {
  kJudge,        // "judge": answers from the judge's state, as the paper's human supervisors did
  kAcknowledge,  // "acknowledge": acknowledges every message and says to go on
};
const char* ToString(SupervisorKind kind);
SupervisorKind ParseSupervisorKind(std::string_view text, std::string_view source,
                                   std::string_view field = "");

// How an episode ended. kInfraError and kSimError are failures of the harness rather than of
// the agent, and kCostCap is the user's spending cap: metrics exclude those three from the scored
// trials and count them separately, and `run --resume` runs them again.
enum class Termination {
  kSuccess,            // "success": every subgoal achieved
  kAgentDeclaredDone,  // "agent_declared_done": the agent said it was done with subgoals left
  kStepCap,            // "step_cap": the step limit was reached
  kAllSkipped,         // "all_skipped": every remaining subgoal was skipped (nine-call rule)
  kBudgetExhausted,    // "budget_exhausted": a token or cost budget ran out
  kOperatorStopped,    // "operator_stopped": a person (supervisor or operator) ended it early
  kInfraError,         // "infra_error": the model server or another service failed
  kSimError,           // "sim_error": the simulator failed
  kCostCap,            // "cost_cap": the run's spending cap (--max-cost-usd) was reached
};
const char* ToString(Termination termination);
Termination ParseTermination(std::string_view text, std::string_view source,
                             std::string_view field = "");
// False for kInfraError, kSimError and kCostCap: the outcomes that are not the agent's.
bool IsScored(Termination termination);

// The status of one step: a tool call's result, or a reply without a tool call.
enum class StepStatus {
  kOk,                // "ok": the tool did what was asked
  kFailed,            // "failed": it ran but could not (a blocked move): the text says why
  kInvalidArguments,  // "invalid_arguments": the call did not match the schema
  kUnknownTool,       // "unknown_tool": no tool of that name is served
  kInternalError,     // "internal_error": a fault of the harness, never the agent's
  kNoToolCall,        // "no_tool_call": the agent replied without a tool call (never a tool's)
};
const char* ToString(StepStatus status);
StepStatus ParseStepStatus(std::string_view text, std::string_view source,
                           std::string_view field = "");

// Where the judge has a subgoal.
enum class SubgoalStatus {
  kPending,   // "pending"
  kAchieved,  // "achieved"
  kSkipped,   // "skipped": the early stop gave it up
};
const char* ToString(SubgoalStatus status);
SubgoalStatus ParseSubgoalStatus(std::string_view text, std::string_view source,
                                 std::string_view field = "");

// How an image is encoded.
enum class ImageFormat {
  kJpeg,  // "jpeg"
  kPng,   // "png"
};
const char* ToString(ImageFormat format);
ImageFormat ParseImageFormat(std::string_view text, std::string_view source,
                             std::string_view field = "");
// "image/jpeg" or "image/png".
const char* MimeType(ImageFormat format);

}  // namespace horti
