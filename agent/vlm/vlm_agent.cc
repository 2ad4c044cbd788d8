#include "agent/vlm/vlm_agent.h"

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "agent/vlm/internal/trim.h"
#include "core/error.h"
#include "core/text_format.h"

namespace horti::agent::vlm {
namespace {

constexpr char kNotifyTool[] = "ask_or_notify_human";

ChatMessage UserMessage(std::string text) {
  ChatMessage m;
  m.role = ChatMessage::Role::kUser;
  m.content = std::move(text);
  return m;
}

ChatMessage ToolMessage(const std::string& id, std::string text) {
  ChatMessage m;
  m.role = ChatMessage::Role::kTool;
  m.tool_call_id = id;
  m.content = std::move(text);
  return m;
}

using internal::TrimEnd;

// The message argument of an ask_or_notify_human call when it starts with `marker`.
std::optional<std::string> CompletionMessage(const ToolCall& call, const std::string& marker) {
  if (call.name != kNotifyTool) return std::nullopt;
  const auto args = nlohmann::json::parse(call.arguments_json, nullptr, false);
  if (!args.is_object() || !args.contains("message") || !args["message"].is_string()) {
    return std::nullopt;
  }
  const std::string message = args["message"].get<std::string>();
  const size_t start = message.find_first_not_of(" \t\r\n");
  if (start == std::string::npos || message.compare(start, marker.size(), marker) != 0) {
    return std::nullopt;
  }
  return message.substr(start);
}

void CheckPositive(double value, const char* flag) {
  if (!(value > 0) || !std::isfinite(value)) {
    throw InputError(flag, "", "must be > 0, got " + FormatNumber(value));
  }
}

}  // namespace

void VlmAgentOptions::Validate() const {
  if (model.empty()) throw InputError("--model", "", "must not be empty");
  if (api_key_env.empty()) throw InputError("--api-key-env", "", "must name a variable");
  CheckPositive(connect_timeout_s, "--connect-timeout-s");
  CheckPositive(timeout_s, "--timeout-s");
  if (retry.max_attempts < 1) {
    throw InputError("--max-attempts", "",
                     "must be >= 1, got " + std::to_string(retry.max_attempts));
  }
  if (max_concurrency < 0) {
    throw InputError("--max-concurrency", "",
                     "must be >= 0 (0 = unlimited), got " + std::to_string(max_concurrency));
  }
  if (sampling.temperature && (*sampling.temperature < 0 || *sampling.temperature > 2)) {
    throw InputError("--temperature", "",
                     "must be in [0, 2], got " + FormatNumber(*sampling.temperature));
  }
  if (sampling.top_p && (*sampling.top_p <= 0 || *sampling.top_p > 1)) {
    throw InputError("--top-p", "", "must be in (0, 1], got " + FormatNumber(*sampling.top_p));
  }
  if (sampling.max_tokens && *sampling.max_tokens < 1) {
    throw InputError("--max-tokens", "",
                     "must be >= 1, got " + std::to_string(*sampling.max_tokens));
  }
  if (image_detail != "auto" && image_detail != "low" && image_detail != "high") {
    throw InputError("--image-detail", "", "must be auto, low or high, got '" + image_detail + "'");
  }
  if (repeat_index < 0) {
    throw InputError("--repeat", "", "must be >= 0, got " + std::to_string(repeat_index));
  }
  if (episode_token_budget < 0) {
    throw InputError("--episode-token-budget", "",
                     "must be >= 0 (0 = none), got " + std::to_string(episode_token_budget));
  }
  if (!base_url.empty() && base_url.rfind("http://", 0) != 0 &&
      base_url.rfind("https://", 0) != 0) {
    throw InputError("--base-url", "",
                     "must start with http:// or https://, got '" + base_url + "'");
  }
}

ResolvedEndpoint ResolveEndpoint(const VlmAgentOptions& options,
                                 const std::function<const char*(const char*)>& getenv) {
  ResolvedEndpoint e;
  e.base_url = options.base_url;
  if (e.base_url.empty()) {
    const char* env = getenv("OPENAI_BASE_URL");
    e.base_url = env && *env ? env : "https://api.openai.com/v1";
    if (e.base_url.rfind("http://", 0) != 0 && e.base_url.rfind("https://", 0) != 0) {
      throw InputError("OPENAI_BASE_URL", "",
                       "must start with http:// or https://, got '" + e.base_url + "'");
    }
  }
  const char* key = getenv(options.api_key_env.c_str());
  e.api_key = key ? key : "";
  const bool openai = e.base_url.find("://api.openai.com") != std::string::npos;
  if (openai && e.api_key.empty() && options.llm_mode != LlmMode::kReplay) {
    throw InputError(options.api_key_env, "",
                     "not set: the OpenAI endpoint needs an API key (name another variable with "
                     "--api-key-env, or point --base-url at another server)");
  }
  return e;
}

VlmAgent::VlmAgent(VlmAgentOptions options, PromptPack pack, std::unique_ptr<ModelClient> client,
                   VlmAgentHooks hooks)
    : options_(std::move(options)),
      pack_(std::move(pack)),
      client_(std::move(client)),
      hooks_(std::move(hooks)) {
  HORTI_CHECK(client_ != nullptr, "VlmAgent needs a model client");
}

void VlmAgent::Begin(const EpisodeStart& start) {
  const std::string mode = ToString(start.mode);
  if (!pack_.modes.count(mode)) {
    throw InputError("--mode", "",
                     "prompt pack '" + pack_.name + "' has no text for mode '" + mode + "'");
  }
  tools_ = start.tools;
  messages_.clear();
  ChatMessage system;
  system.role = ChatMessage::Role::kSystem;
  system.content = pack_.SystemMessage(mode, ToString(start.map));
  messages_.push_back(std::move(system));
  messages_.push_back(UserMessage(pack_.TaskMessage(start.task_prompt)));
  pending_.reset();
  queued_notes_.clear();
  nudge_next_ = false;
  done_.reset();
  infra_error_.reset();
  image_message_.reset();
  image_step_ = 0;
  steps_ = 0;
  requests_ = 0;
  usage_ = {};
}

Turn VlmAgent::Next() {
  Turn turn;
  if (infra_error_) {
    turn.kind = Turn::Kind::kInfraError;
    turn.message = *infra_error_;
    return turn;
  }
  if (pending_) {
    Answer("not executed: the episode runner interrupted this call");
  }
  if (done_) {
    turn.kind = Turn::Kind::kDone;
    turn.message = *done_;
    return turn;
  }
  if (options_.episode_token_budget > 0 &&
      usage_.prompt_tokens + usage_.completion_tokens >= options_.episode_token_budget) {
    turn.kind = Turn::Kind::kBudgetExhausted;
    turn.message = "episode token budget of " + std::to_string(options_.episode_token_budget) +
                   " tokens spent (" +
                   std::to_string(usage_.prompt_tokens + usage_.completion_tokens) + " used)";
    return turn;
  }
  if (hooks_.budget_check) {
    if (std::optional<std::string> stop = hooks_.budget_check(usage_)) {
      turn.kind = Turn::Kind::kRunBudgetReached;
      turn.message = *stop;
      return turn;
    }
  }
  if (nudge_next_) {
    messages_.push_back(UserMessage(TrimEnd(pack_.nudge_message)));
    nudge_next_ = false;
  }

  ChatRequest request;
  request.model = options_.model;
  request.messages = messages_;
  request.tools = tools_;
  request.sampling = options_.sampling;
  request.image_detail = options_.image_detail;
  request.repeat_index = options_.repeat_index;
  const int request_index = requests_++;
  ChatResponse response = client_->Complete(request);
  if (hooks_.on_model_call) {
    hooks_.on_model_call({request_index, CanonicalRequestJson(request), response});
  }
  if (response.status != ChatResponse::Status::kOk) {
    infra_error_ =
        std::string("model call failed (") + StatusName(response.status) + "): " + response.error;
    turn.kind = Turn::Kind::kInfraError;
    turn.message = *infra_error_;
    return turn;
  }
  turn.usage = {response.prompt_tokens, response.completion_tokens, 1};
  usage_.prompt_tokens += response.prompt_tokens;
  usage_.completion_tokens += response.completion_tokens;
  usage_.model_calls += 1;

  ChatMessage assistant;
  assistant.role = ChatMessage::Role::kAssistant;
  assistant.content = response.text;
  for (size_t i = 0; i < response.tool_calls.size(); ++i) {
    const ResponseToolCall& r = response.tool_calls[i];
    ToolCall call;
    // Ids the server left out are made unique within the episode, so tool messages pair up.
    call.id =
        r.id_synthesised ? "call_" + std::to_string(request_index) + "_" + std::to_string(i) : r.id;
    call.name = r.name;
    call.arguments_json = r.arguments_json;
    call.reasoning = ReasoningOf(r.arguments_json);
    assistant.tool_calls.push_back(std::move(call));
  }
  messages_.push_back(assistant);
  if (assistant.tool_calls.empty()) {
    nudge_next_ = true;
    turn.kind = Turn::Kind::kNoToolCall;
    turn.message = response.text;
    return turn;
  }
  Pending pending{assistant.tool_calls.front(),
                  {assistant.tool_calls.begin() + 1, assistant.tool_calls.end()}};
  turn.kind = Turn::Kind::kToolCall;
  turn.call = pending.call;
  pending_ = std::move(pending);
  return turn;
}

void VlmAgent::Answer(const std::string& first_result) {
  HORTI_CHECK(pending_.has_value(), "no tool call to answer");
  messages_.push_back(ToolMessage(pending_->call.id, first_result));
  for (const ToolCall& extra : pending_->unexecuted) {
    messages_.push_back(ToolMessage(extra.id, "not executed: one tool call per step; only " +
                                                  pending_->call.name + " was run"));
  }
  pending_.reset();
  for (const std::string& note : queued_notes_) messages_.push_back(UserMessage(note));
  queued_notes_.clear();
}

void VlmAgent::AddImage(const std::string& tool_name, const Image& image) {
  if (image_message_) {
    ChatMessage& old = messages_[*image_message_];
    old.image.reset();
    old.content = "[image from step " + std::to_string(image_step_) + " omitted]";
  }
  ChatMessage m =
      UserMessage("Image returned by " + tool_name + " (step " + std::to_string(steps_) + ").");
  m.image = MessageImage{image.mime, image.bytes};
  image_message_ = messages_.size();
  image_step_ = steps_;
  messages_.push_back(std::move(m));
}

void VlmAgent::Observe(const ToolCall& call, const Observation& observation) {
  HORTI_CHECK(pending_.has_value(), "Observe without a pending tool call");
  HORTI_CHECK(call.id == pending_->call.id,
              "Observe for call '" + call.id + "', pending '" + pending_->call.id + "'");
  ++steps_;
  const ToolCall executed = pending_->call;
  // The image message must follow every tool message of the assistant turn, and queued notes
  // follow the image, so answer without the notes first.
  std::vector<std::string> notes = std::move(queued_notes_);
  queued_notes_.clear();
  Answer(std::string("status: ") + ToString(observation.status) + "\n" + observation.text);
  if (observation.image) AddImage(executed.name, *observation.image);
  for (const std::string& note : notes) messages_.push_back(UserMessage(note));
  if (observation.status == StepStatus::kOk) {
    if (std::optional<std::string> message = CompletionMessage(executed, pack_.completion_marker)) {
      done_ = *message;
    }
  }
}

void VlmAgent::Notify(const std::string& message) {
  std::string text = TrimEnd(pack_.skip_message);
  if (!message.empty()) text += (text.empty() ? "" : "\n") + message;
  if (pending_) {
    queued_notes_.push_back(std::move(text));
  } else {
    messages_.push_back(UserMessage(std::move(text)));
  }
}

std::unique_ptr<VlmAgent> MakeVlmAgent(const VlmAgentOptions& options, VlmAgentHooks hooks) {
  options.Validate();
  PromptPack pack = LoadPromptPack(options.prompt);
  if (options.llm_mode != LlmMode::kLive && hooks.cache == nullptr) {
    throw InputError("--llm-mode", "",
                     std::string(LlmModeName(options.llm_mode)) +
                         " needs a record of model calls (a results database)");
  }
  std::unique_ptr<ModelClient> live;
  if (options.llm_mode != LlmMode::kReplay) {
    const auto getenv = hooks.getenv ? hooks.getenv
                                     : std::function<const char*(const char*)>(
                                           [](const char* name) { return std::getenv(name); });
    const ResolvedEndpoint endpoint = ResolveEndpoint(options, getenv);
    HttpClientOptions http;
    http.base_url = endpoint.base_url;
    http.api_key = endpoint.api_key;
    http.connect_timeout_s = options.connect_timeout_s;
    http.timeout_s = options.timeout_s;
    http.retry = options.retry;
    http.max_concurrency = options.max_concurrency;
    live = MakeHttpModelClient(http, hooks.environment);
  }
  std::unique_ptr<ModelClient> client =
      MakeRecordReplayClient(options.llm_mode, hooks.cache, std::move(live));
  return std::make_unique<VlmAgent>(options, std::move(pack), std::move(client), std::move(hooks));
}

std::string ReasoningOf(const std::string& arguments_json) {
  const auto args = nlohmann::json::parse(arguments_json, nullptr, false);
  if (!args.is_object() || !args.contains("reasoning") || !args["reasoning"].is_string()) {
    return "";
  }
  return args["reasoning"].get<std::string>();
}

}  // namespace horti::agent::vlm
