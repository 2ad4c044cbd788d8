#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "agent/vlm/model_call_cache.h"
#include "agent/vlm/model_client.h"
#include "agent/vlm/prompt_pack.h"

namespace horti::agent::vlm {

// Everything `horti-bench run --agent vlm` configures, as plain data with the flag each field
// comes from. Validate() throws InputError naming the flag and value.
struct VlmAgentOptions {
  // --base-url; "" = $OPENAI_BASE_URL, else https://api.openai.com/v1 (as the OpenAI SDK does).
  std::string base_url;
  std::string model = "gpt-4.1";               // --model
  std::string api_key_env = "OPENAI_API_KEY";  // --api-key-env: the variable holding the key
  double connect_timeout_s = 10;               // --connect-timeout-s
  double timeout_s = 180;                      // --timeout-s (per attempt)
  RetryPolicy retry;                           // --max-attempts sets retry.max_attempts
  int max_concurrency = 4;                     // --max-concurrency (per endpoint, all processes)
  SamplingParams sampling;                     // --temperature --top-p --seed --max-tokens
  std::string prompt = "zero_shot";            // --prompt zero_shot|few_shot|PATH
  std::string image_detail = "auto";           // --image-detail auto|low|high
  // --image-format jpeg|png: how the runner should encode observation images; the agent sends
  // each image with the MIME type it arrives in.
  ImageFormat image_format = ImageFormat::kJpeg;
  LlmMode llm_mode = LlmMode::kLive;  // --llm-mode
  int repeat_index = 0;               // which repetition of an episode (part of the record key)
  int64_t episode_token_budget = 0;   // --episode-token-budget (prompt + completion); 0 = none

  void Validate() const;
};

// The endpoint an options struct resolves to, given the environment (`getenv` is injectable for
// tests). Throws InputError naming the variable when the OpenAI endpoint is used without a key
// (other endpoints may need none; replay needs none).
struct ResolvedEndpoint {
  std::string base_url;
  std::string api_key;
};
ResolvedEndpoint ResolveEndpoint(const VlmAgentOptions& options,
                                 const std::function<const char*(const char*)>& getenv);

// One model call, as reported to VlmAgentHooks::on_model_call (to log it in the results
// database whatever the record/replay mode).
struct ModelCallRecord {
  int request_index = 0;  // 0-based within the episode
  std::string canonical_request_json;
  ChatResponse response;  // response.key is the record key
};

// What the caller plugs in besides the options.
struct VlmAgentHooks {
  // The record of earlier exchanges; required unless llm_mode is live. Must outlive the agent.
  ModelCallCache* cache = nullptr;
  // Asked before every model call with the episode's usage so far; a returned message stops the
  // episode with Turn::kRunBudgetReached (the run's --max-cost-usd lives here).
  std::function<std::optional<std::string>(const Usage& episode_usage)> budget_check;
  std::function<void(const ModelCallRecord&)> on_model_call;
  ClientEnvironment environment;  // sleep and clock of the HTTP client (fakes in tests)
  std::function<const char*(const char*)> getenv;  // default: std::getenv
};

// The paper's planner. Per episode the context is: the system message (the pack's context, the
// additions of the episode's map kind and mode, and their demonstrations), the mode's tools, then
// the task as the first user message. Each Next() makes one model call and returns its first tool
// call; Observe() answers it with a tool message ("status: <status>\n<text>") and, for a tool that
// returned an image, a user message holding the image. Only the most recent image is kept:
// earlier image messages become "[image from step N omitted]". Extra tool calls in one reply are
// answered with a synthetic "not executed" result, and a call still unanswered when Next() is
// called (the runner cut in) with an "interrupted" one, so every call id has its answer.
//
// Completion: the model finishes by calling ask_or_notify_human with a message that starts with
// the pack's completion_marker ("TASK COMPLETE"); that call is a normal tool call (executed and
// counted), and when its result is ok the next Next() returns kDone with that message.
// A reply without a tool call returns kNoToolCall (a step) and the pack's nudge_message is sent as
// a user message before the next request. Notify(m) adds a user message: the pack's skip_message,
// then m. A model call that fails (fatal status, retries exhausted, replay miss) returns
// kInfraError, and so does every later Next(). A spent token budget returns kBudgetExhausted and
// a budget_check message kRunBudgetReached, both without calling the model.
class VlmAgent final : public Agent {
 public:
  VlmAgent(VlmAgentOptions options, PromptPack pack, std::unique_ptr<ModelClient> client,
           VlmAgentHooks hooks);

  void Begin(const EpisodeStart& start) override;
  Turn Next() override;
  void Observe(const ToolCall& call, const Observation& observation) override;
  void Notify(const std::string& message) override;

  const PromptPack& prompt_pack() const { return pack_; }
  // The conversation so far (what the next request sends).
  const std::vector<ChatMessage>& messages() const { return messages_; }
  // The episode's usage so far.
  const Usage& episode_usage() const { return usage_; }

 private:
  struct Pending {
    ToolCall call;
    std::vector<ToolCall> unexecuted;
  };
  void Answer(const std::string& first_result);
  void AddImage(const std::string& tool_name, const Image& image);

  VlmAgentOptions options_;
  PromptPack pack_;
  std::unique_ptr<ModelClient> client_;
  VlmAgentHooks hooks_;

  std::vector<tools::ToolSchema> tools_;
  std::vector<ChatMessage> messages_;
  std::optional<Pending> pending_;
  std::vector<std::string> queued_notes_;  // Notify() while a call is unanswered
  bool nudge_next_ = false;
  std::optional<std::string> done_;
  std::optional<std::string> infra_error_;
  std::optional<size_t> image_message_;  // index into messages_ of the kept image
  int image_step_ = 0;
  int steps_ = 0;  // tool calls answered
  int requests_ = 0;
  Usage usage_;
};

// Builds the agent `options` describe: resolves the endpoint, loads the prompt pack, creates the
// HTTP client (not in replay mode, which never touches the network) wrapped in record/replay.
// Throws InputError for bad options, a bad pack or a missing key.
std::unique_ptr<VlmAgent> MakeVlmAgent(const VlmAgentOptions& options, VlmAgentHooks hooks);

// The `reasoning` argument of a tool call's arguments text ("" when absent or not JSON).
std::string ReasoningOf(const std::string& arguments_json);

}  // namespace horti::agent::vlm
