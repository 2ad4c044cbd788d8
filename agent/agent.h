#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/vocabulary.h"
#include "harness/tools/tool_schema.h"

namespace horti::agent {

// One tool call an agent makes. `arguments_json` is the arguments object as text, exactly as the
// agent produced it (it may be invalid: the registry answers that with an error result).
// `reasoning` is the call's reasoning argument when present. `id` is the call's id in the agent's
// own protocol (OpenAI's tool_call_id), empty for agents without one.
struct ToolCall {
  std::string id;
  std::string name;
  std::string arguments_json;
  std::string reasoning;
};

// An encoded image returned by a tool (PNG or JPEG bytes).
struct Image {
  std::string mime;  // "image/png" or "image/jpeg"
  int width = 0, height = 0;
  std::vector<uint8_t> bytes;
};

// What the agent learns after a call: the result status, the text for the tool message, and the
// image if the tool returned one.
struct Observation {
  StepStatus status = StepStatus::kOk;
  std::string text;
  std::optional<Image> image;
};

// Token usage of the model calls behind one turn (zero for agents without a model).
struct Usage {
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
  int64_t model_calls = 0;
};

// An agent's answer to "what next?".
struct Turn {
  enum class Kind {
    kToolCall,    // `call` is the next tool call
    kNoToolCall,  // the agent replied without a tool call (a VLM's text-only reply): counts as a
                  // step
    kDone,        // the agent declares the task finished; `message` says why
    kInfraError,  // the agent could not answer for reasons outside it (model server down, quota):
                  // the episode ends as infra_error and is never scored as the agent's failure
    kBudgetExhausted,   // the agent stopped cleanly because its episode's token budget is spent
                        // (`message` names the budget): the episode ends, as a budget stop
    kRunBudgetReached,  // the run's spending cap is reached (`message` says how): the episode
                        // ends as cost_cap, is not scored, and the run begins no other episode
  };
  Kind kind = Kind::kToolCall;
  ToolCall call;
  std::string message;  // kNoToolCall: the reply text; kDone: the completion message; kInfraError,
                        // kBudgetExhausted and kRunBudgetReached: why
  Usage usage;
};

// What an agent is told when an episode starts.
struct EpisodeStart {
  std::string task_id;
  std::string env;
  std::string task_prompt;
  Mode mode = Mode::kRobotCentric;
  MapKind map = MapKind::kGroundTruth;   // the semantic map the tools draw on
  std::vector<tools::ToolSchema> tools;  // the mode's tools, in the order served
  uint64_t seed = 0;                     // for agents with their own randomness
};

// The seam between the episode runner and whoever picks the tool calls (a VLM, the scripted
// expert, a person at a terminal, a random policy). The runner calls Begin once per episode, then
// alternates Next and Observe (Observe answers every kToolCall turn), and may call Notify between
// turns with a message from the supervisor (the nine-call skip notice). Agents are not
// thread-safe; the runner gives each episode its own agent.
class Agent {
 public:
  virtual ~Agent() = default;
  virtual void Begin(const EpisodeStart& start) = 0;
  virtual Turn Next() = 0;
  virtual void Observe(const ToolCall& call, const Observation& observation) = 0;
  virtual void Notify(const std::string& message) = 0;
};

}  // namespace horti::agent
