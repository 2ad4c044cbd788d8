#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "harness/tools/tool_schema.h"

namespace horti::agent::vlm {

// An image attached to a user message, sent as a `data:` URL.
struct MessageImage {
  std::string mime;  // "image/jpeg" or "image/png"
  std::vector<uint8_t> bytes;
};

// One chat message in OpenAI's chat-completions shape.
struct ChatMessage {
  enum class Role { kSystem, kUser, kAssistant, kTool };
  Role role = Role::kUser;
  std::string content;                // text; for an assistant with tool calls it may be empty
  std::optional<MessageImage> image;  // user messages only: sent after the text part
  std::vector<ToolCall> tool_calls;   // assistant messages only (id, name, arguments_json)
  std::string tool_call_id;           // tool messages only
};

// Sampling parameters; an unset one is left out of the request (the server's default applies).
struct SamplingParams {
  std::optional<double> temperature;
  std::optional<double> top_p;
  std::optional<int64_t> seed;
  std::optional<int64_t> max_tokens;
};

// One chat-completions request. Tools are sent in function format with `tool_choice: "auto"` and
// `parallel_tool_calls: false`. `repeat_index` is not sent: it distinguishes repeated runs of the
// same episode in the record/replay key.
struct ChatRequest {
  std::string model;
  std::vector<ChatMessage> messages;
  std::vector<tools::ToolSchema> tools;
  SamplingParams sampling;
  std::string image_detail = "auto";  // "auto" | "low" | "high"
  int repeat_index = 0;
};

// The request body sent to the server (compact JSON, stable key order, images as data URLs).
std::string RequestBodyJson(const ChatRequest& request);
// The canonical form of a request for record/replay: the body with every image's data URL replaced
// by "sha256:<hex of the image bytes>", plus "repeat_index". Stable bytes for equal requests.
std::string CanonicalRequestJson(const ChatRequest& request);
// SHA-256 (hex) of CanonicalRequestJson: the record/replay key.
std::string RequestKey(const ChatRequest& request);

// A tool call as the model returned it, after tolerating provider quirks: `arguments_json` is the
// arguments text (an object sent instead of a string is serialised; missing arguments become "{}");
// a missing id is synthesised as "call_<index>" by the parser and replaced by the agent with a
// per-episode id.
struct ResponseToolCall {
  std::string id;
  std::string name;
  std::string arguments_json;
  bool id_synthesised = false;
};

// The outcome of one model call.
struct ChatResponse {
  enum class Status {
    kOk,
    kFatal,             // 400/401/403/404/insufficient_quota...: retrying cannot help
    kRetriesExhausted,  // transient failures (connection, timeout, 408/409/429/5xx, malformed
                        // body) on every attempt
    kReplayMiss,        // replay mode found no recorded response for the request's key
  };
  Status status = Status::kOk;
  std::string error;  // why, when status != kOk (names the HTTP status, error code or key)

  std::string text;  // the message text ("" when none)
  std::vector<ResponseToolCall> tool_calls;
  std::string finish_reason;  // as sent ("stop", "tool_calls", "length", ...; "" when missing)
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
  bool usage_reported = false;

  std::string raw_json;  // the response body of the last attempt
  int http_status = 0;   // of the last attempt; 0 when no HTTP response arrived
  double latency_s = 0;  // wall time of all attempts and waits together
  int attempts = 0;      // HTTP attempts made (0 when answered from the record)
  bool from_record = false;
  std::string key;  // RequestKey of the request (set by the caching client)
};

const char* StatusName(ChatResponse::Status status);

// Parses a 200 response body into `response` (text, tool calls, finish reason, usage). Returns ""
// on success or what is wrong with the body (not JSON, no choices, an error object). Tolerates:
// arguments as an object, null or missing arguments, missing usage or ids, content as an array of
// parts, text and tool calls in one message, the legacy `function_call` field.
std::string ParseChatCompletion(const std::string& body, ChatResponse& response);

// The seam between the VLM agent and whoever answers chat-completions requests (the HTTP client,
// the record/replay layer, a fake in tests).
class ModelClient {
 public:
  virtual ~ModelClient() = default;
  // Never throws for outside failures: they come back as a status.
  virtual ChatResponse Complete(const ChatRequest& request) = 0;
};

// Retry schedule. The delay before retry n (n = 1, 2, ...) is the server's Retry-After /
// retry-after-ms when given (capped at max_retry_after_s), otherwise
// min(max_delay_s, base_delay_s * 2^(n-1)) * (1 - jitter * u) with u uniform in [0, 1) drawn from
// an Rng seeded with `jitter_seed`.
struct RetryPolicy {
  int max_attempts = 6;
  double base_delay_s = 1.0;
  double max_delay_s = 30.0;
  double jitter = 0.25;
  double max_retry_after_s = 120.0;
  uint64_t jitter_seed = 0;
};

// How the HTTP client waits and tells the time; replaced by fakes in tests.
struct ClientEnvironment {
  std::function<void(double seconds)> sleep;  // default: std::this_thread::sleep_for
  std::function<double()> now_unix_s;         // default: the system clock (for Retry-After dates)
};

struct HttpClientOptions {
  std::string base_url = "https://api.openai.com/v1";  // POST {base_url}/chat/completions
  std::string api_key;  // sent as "Authorization: Bearer ..." when not empty
  double connect_timeout_s = 10;
  double timeout_s = 180;  // per attempt, whole request
  RetryPolicy retry;
  // In-flight requests allowed to this base URL across all processes of this user; 0 = unlimited.
  int max_concurrency = 4;
  std::string lock_root;  // where the concurrency lock files live; "" = default (see
                          // concurrency_limiter.h)
};

// The libcurl implementation. Connection errors, timeouts, 408, 409, 429 (except
// insufficient_quota), 5xx and malformed 200 bodies are retried per `retry`; any other status is
// fatal at once. Not thread-safe (one per agent).
std::unique_ptr<ModelClient> MakeHttpModelClient(const HttpClientOptions& options,
                                                 ClientEnvironment environment = {});

// The delay (seconds) a retry-after-ms or Retry-After header value asks for, given the current
// time; nullopt when absent or unparseable. Exposed for tests.
std::optional<double> RetryAfterSeconds(const std::string& retry_after_ms,
                                        const std::string& retry_after, double now_unix_s);

}  // namespace horti::agent::vlm
