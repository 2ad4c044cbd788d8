#include "agent/vlm/model_client.h"

#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "agent/vlm/concurrency_limiter.h"
#include "agent/vlm/internal/base64.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/sha256.h"

namespace horti::agent::vlm {
namespace {

using nlohmann::ordered_json;

const char* RoleName(ChatMessage::Role role) {
  switch (role) {
    case ChatMessage::Role::kSystem:
      return "system";
    case ChatMessage::Role::kUser:
      return "user";
    case ChatMessage::Role::kAssistant:
      return "assistant";
    case ChatMessage::Role::kTool:
      return "tool";
  }
  HORTI_UNREACHABLE("bad role");
}

// `canonical`: images by hash instead of data, for the record/replay key.
ordered_json MessageJson(const ChatMessage& m, const std::string& detail, bool canonical) {
  ordered_json j;
  j["role"] = RoleName(m.role);
  if (m.role == ChatMessage::Role::kTool) j["tool_call_id"] = m.tool_call_id;
  if (m.image) {
    const std::string url =
        canonical
            ? "sha256:" +
                  Sha256Hex(std::string_view(reinterpret_cast<const char*>(m.image->bytes.data()),
                                             m.image->bytes.size()))
            : "data:" + m.image->mime + ";base64," + internal::Base64Encode(m.image->bytes);
    ordered_json parts = ordered_json::array();
    if (!m.content.empty()) parts.push_back({{"type", "text"}, {"text", m.content}});
    parts.push_back({{"type", "image_url"}, {"image_url", {{"url", url}, {"detail", detail}}}});
    j["content"] = parts;
  } else if (m.role == ChatMessage::Role::kAssistant && m.content.empty() &&
             !m.tool_calls.empty()) {
    j["content"] = nullptr;
  } else {
    j["content"] = m.content;
  }
  if (!m.tool_calls.empty()) {
    ordered_json calls = ordered_json::array();
    for (const ToolCall& c : m.tool_calls) {
      calls.push_back({{"id", c.id},
                       {"type", "function"},
                       {"function", {{"name", c.name}, {"arguments", c.arguments_json}}}});
    }
    j["tool_calls"] = calls;
  }
  return j;
}

ordered_json RequestJson(const ChatRequest& r, bool canonical) {
  ordered_json j;
  j["model"] = r.model;
  ordered_json messages = ordered_json::array();
  for (const ChatMessage& m : r.messages)
    messages.push_back(MessageJson(m, r.image_detail, canonical));
  j["messages"] = messages;
  if (!r.tools.empty()) {
    ordered_json tools = ordered_json::array();
    for (const tools::ToolSchema& s : r.tools) {
      tools.push_back(ordered_json::parse(tools::ToOpenAiToolJson(s)));
    }
    j["tools"] = tools;
    j["tool_choice"] = "auto";
    j["parallel_tool_calls"] = false;
  }
  if (r.sampling.temperature) j["temperature"] = *r.sampling.temperature;
  if (r.sampling.top_p) j["top_p"] = *r.sampling.top_p;
  if (r.sampling.seed) j["seed"] = *r.sampling.seed;
  if (r.sampling.max_tokens) j["max_tokens"] = *r.sampling.max_tokens;
  if (canonical) j["repeat_index"] = r.repeat_index;
  return j;
}

std::string ContentText(const ordered_json& content) {
  if (content.is_string()) return content.get<std::string>();
  std::string text;
  if (content.is_array()) {
    for (const auto& part : content) {
      if (part.is_object() && part.value("type", "") == "text" && part.contains("text") &&
          part["text"].is_string()) {
        text += part["text"].get<std::string>();
      }
    }
  }
  return text;
}

std::string ArgumentsText(const ordered_json& fn) {
  if (!fn.contains("arguments") || fn["arguments"].is_null()) return "{}";
  const ordered_json& a = fn["arguments"];
  if (a.is_string()) return a.get<std::string>();
  return a.dump();
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// The error code of an OpenAI-style error body ({"error": {"code": ..., "type": ...}}), "" if none.
std::string ErrorCode(const std::string& body) {
  const ordered_json j = ordered_json::parse(body, nullptr, false);
  if (!j.is_object() || !j.contains("error") || !j["error"].is_object()) return "";
  const ordered_json& e = j["error"];
  for (const char* field : {"code", "type"}) {
    if (e.contains(field) && e[field].is_string()) {
      const std::string v = e[field].get<std::string>();
      if (v == "insufficient_quota") return v;
    }
  }
  if (e.contains("code") && e["code"].is_string()) return e["code"].get<std::string>();
  return "";
}

std::string ErrorMessage(const std::string& body) {
  const ordered_json j = ordered_json::parse(body, nullptr, false);
  if (j.is_object() && j.contains("error")) {
    const ordered_json& e = j["error"];
    if (e.is_object() && e.contains("message") && e["message"].is_string()) {
      return e["message"].get<std::string>();
    }
    if (e.is_string()) return e.get<std::string>();
  }
  return body.substr(0, 200);
}

std::once_flag curl_init_once;

struct CurlDeleter {
  void operator()(CURL* c) const { curl_easy_cleanup(c); }
};
struct SlistDeleter {
  void operator()(curl_slist* l) const { curl_slist_free_all(l); }
};

struct HttpResult {
  CURLcode code = CURLE_OK;
  std::string curl_error;
  long status = 0;
  std::string body;
  std::string retry_after, retry_after_ms;  // header values, "" when absent
};

size_t WriteBody(char* data, size_t size, size_t count, void* user) {
  static_cast<HttpResult*>(user)->body.append(data, size * count);
  return size * count;
}

size_t ReadHeader(char* data, size_t size, size_t count, void* user) {
  auto* r = static_cast<HttpResult*>(user);
  const std::string line(data, size * count);
  if (line.rfind("HTTP/", 0) == 0) {
    // A new response (after a 100 Continue or a redirect): forget the previous one's headers.
    r->retry_after.clear();
    r->retry_after_ms.clear();
    return size * count;
  }
  const size_t colon = line.find(':');
  if (colon == std::string::npos) return size * count;
  const std::string name = Lower(Trim(line.substr(0, colon)));
  const std::string value = Trim(line.substr(colon + 1));
  if (name == "retry-after") r->retry_after = value;
  if (name == "retry-after-ms") r->retry_after_ms = value;
  return size * count;
}

bool Retryable(long status) {
  return status == 408 || status == 409 || status == 429 || status >= 500;
}

class HttpModelClient final : public ModelClient {
 public:
  HttpModelClient(const HttpClientOptions& options, ClientEnvironment environment)
      : options_(options), env_(std::move(environment)), rng_(options.retry.jitter_seed) {
    HORTI_CHECK(options_.retry.max_attempts >= 1, "retry.max_attempts must be >= 1");
    if (!env_.sleep) {
      env_.sleep = [](double s) {
        std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, s)));
      };
    }
    if (!env_.now_unix_s) {
      env_.now_unix_s = [] {
        return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
            .count();
      };
    }
    std::call_once(curl_init_once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
    curl_.reset(curl_easy_init());
    HORTI_CHECK(curl_ != nullptr, "curl_easy_init failed");
    std::string base = options_.base_url;
    while (!base.empty() && base.back() == '/') base.pop_back();
    url_ = base + "/chat/completions";
    if (options_.max_concurrency > 0) {
      limiter_.emplace(ConcurrencyLimiter::EndpointDirectory(base, options_.lock_root),
                       options_.max_concurrency);
    }
  }

  ChatResponse Complete(const ChatRequest& request) override {
    const std::string body = RequestBodyJson(request);
    const auto start = std::chrono::steady_clock::now();
    ChatResponse response;
    for (int attempt = 1;; ++attempt) {
      response = ChatResponse{};
      response.attempts = attempt;
      const HttpResult http = Post(body);
      response.http_status = static_cast<int>(http.status);
      response.raw_json = http.body;
      std::string problem;
      bool retry = false;
      if (http.code != CURLE_OK) {
        problem = std::string("connection to ") + url_ + " failed: " + http.curl_error;
        retry = true;
      } else if (http.status == 200) {
        problem = ParseChatCompletion(http.body, response);
        if (problem.empty()) break;
        if (ErrorCode(http.body) == "insufficient_quota") {
          response.status = ChatResponse::Status::kFatal;
          response.error = "insufficient_quota: " + ErrorMessage(http.body);
          break;
        }
        problem = "malformed response body: " + problem;
        retry = true;
      } else {
        const std::string code = ErrorCode(http.body);
        problem = "HTTP " + std::to_string(http.status) + (code.empty() ? "" : " " + code) + ": " +
                  ErrorMessage(http.body);
        retry = Retryable(http.status) && code != "insufficient_quota";
      }
      if (!retry) {
        response.status = ChatResponse::Status::kFatal;
        response.error = problem;
        break;
      }
      if (attempt >= options_.retry.max_attempts) {
        response.status = ChatResponse::Status::kRetriesExhausted;
        response.error = "gave up after " + std::to_string(attempt) + " attempts; last: " + problem;
        break;
      }
      env_.sleep(Delay(attempt, http));
    }
    response.latency_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return response;
  }

 private:
  double Delay(int failures, const HttpResult& http) {
    const RetryPolicy& p = options_.retry;
    // Drawn on every retry, used or not, so the jitter sequence does not depend on which
    // responses carried a Retry-After.
    const double u = rng_.Uniform();
    if (std::optional<double> server =
            RetryAfterSeconds(http.retry_after_ms, http.retry_after, env_.now_unix_s())) {
      return std::min(*server, p.max_retry_after_s);
    }
    const double exponential = p.base_delay_s * std::pow(2.0, failures - 1);
    return std::min(p.max_delay_s, exponential) * (1.0 - p.jitter * u);
  }

  HttpResult Post(const std::string& body) {
    std::optional<ConcurrencyLimiter::Slot> slot;
    if (limiter_) slot.emplace(limiter_->Acquire());
    HttpResult r;
    CURL* c = curl_.get();
    curl_easy_reset(c);
    std::unique_ptr<curl_slist, SlistDeleter> headers;
    auto add_header = [&headers](const std::string& h) {
      curl_slist* next = curl_slist_append(headers.get(), h.c_str());
      HORTI_CHECK(next != nullptr, "curl_slist_append failed");
      headers.release();
      headers.reset(next);
    };
    add_header("Content-Type: application/json");
    add_header("Accept: application/json");
    add_header("Expect:");  // no 100-continue round trip for large image bodies
    if (!options_.api_key.empty()) add_header("Authorization: Bearer " + options_.api_key);
    char error[CURL_ERROR_SIZE] = {0};
    curl_easy_setopt(c, CURLOPT_URL, url_.c_str());
    curl_easy_setopt(c, CURLOPT_POST, 1L);
    curl_easy_setopt(c, CURLOPT_POSTFIELDS, body.data());
    curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, headers.get());
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, WriteBody);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &r);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, ReadHeader);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, &r);
    curl_easy_setopt(c, CURLOPT_ERRORBUFFER, error);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT_MS,
                     static_cast<long>(options_.connect_timeout_s * 1000));
    curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, static_cast<long>(options_.timeout_s * 1000));
    curl_easy_setopt(c, CURLOPT_ACCEPT_ENCODING, "");
    curl_easy_setopt(c, CURLOPT_USERAGENT, "horti-bench");
    r.code = curl_easy_perform(c);
    if (r.code != CURLE_OK) {
      r.curl_error = error[0] ? error : curl_easy_strerror(r.code);
      return r;
    }
    curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r.status);
    return r;
  }

  HttpClientOptions options_;
  ClientEnvironment env_;
  Rng rng_;
  std::unique_ptr<CURL, CurlDeleter> curl_;
  std::string url_;
  std::optional<ConcurrencyLimiter> limiter_;
};

}  // namespace

std::string RequestBodyJson(const ChatRequest& request) {
  return RequestJson(request, false).dump();
}

std::string CanonicalRequestJson(const ChatRequest& request) {
  return RequestJson(request, true).dump();
}

std::string RequestKey(const ChatRequest& request) {
  return Sha256Hex(CanonicalRequestJson(request));
}

const char* StatusName(ChatResponse::Status status) {
  switch (status) {
    case ChatResponse::Status::kOk:
      return "ok";
    case ChatResponse::Status::kFatal:
      return "fatal";
    case ChatResponse::Status::kRetriesExhausted:
      return "retries_exhausted";
    case ChatResponse::Status::kReplayMiss:
      return "replay_miss";
  }
  HORTI_UNREACHABLE("bad status");
}

std::string ParseChatCompletion(const std::string& body, ChatResponse& response) {
  const ordered_json j = ordered_json::parse(body, nullptr, false);
  if (j.is_discarded()) return "not JSON";
  if (!j.is_object()) return "not a JSON object";
  if (j.contains("error") && !j["error"].is_null()) return "error object: " + ErrorMessage(body);
  if (!j.contains("choices") || !j["choices"].is_array() || j["choices"].empty()) {
    return "no choices";
  }
  const ordered_json& choice = j["choices"][0];
  if (!choice.is_object() || !choice.contains("message") || !choice["message"].is_object()) {
    return "choices[0] has no message";
  }
  const ordered_json& message = choice["message"];
  response.text = message.contains("content") ? ContentText(message["content"]) : "";
  response.finish_reason = choice.contains("finish_reason") && choice["finish_reason"].is_string()
                               ? choice["finish_reason"].get<std::string>()
                               : "";
  response.tool_calls.clear();
  auto add_call = [&response](const ordered_json& fn, const ordered_json* id) {
    ResponseToolCall call;
    call.name = fn.contains("name") && fn["name"].is_string() ? fn["name"].get<std::string>() : "";
    call.arguments_json = ArgumentsText(fn);
    if (id && id->is_string() && !id->get<std::string>().empty()) {
      call.id = id->get<std::string>();
    } else {
      call.id = "call_" + std::to_string(response.tool_calls.size());
      call.id_synthesised = true;
    }
    response.tool_calls.push_back(std::move(call));
  };
  if (message.contains("tool_calls") && message["tool_calls"].is_array()) {
    for (const ordered_json& tc : message["tool_calls"]) {
      if (!tc.is_object()) return "tool_calls holds a non-object";
      const ordered_json* id = tc.contains("id") ? &tc["id"] : nullptr;
      // Some servers put name and arguments at the top level of the call.
      const ordered_json& fn =
          tc.contains("function") && tc["function"].is_object() ? tc["function"] : tc;
      add_call(fn, id);
    }
  } else if (message.contains("function_call") && message["function_call"].is_object()) {
    add_call(message["function_call"], nullptr);
  }
  response.usage_reported = false;
  response.prompt_tokens = response.completion_tokens = 0;
  if (j.contains("usage") && j["usage"].is_object()) {
    const ordered_json& u = j["usage"];
    auto get = [&u](const char* a, const char* b) -> std::optional<int64_t> {
      for (const char* k : {a, b}) {
        if (u.contains(k) && u[k].is_number()) return u[k].get<int64_t>();
      }
      return std::nullopt;
    };
    const auto prompt = get("prompt_tokens", "input_tokens");
    const auto completion = get("completion_tokens", "output_tokens");
    response.prompt_tokens = prompt.value_or(0);
    response.completion_tokens = completion.value_or(0);
    response.usage_reported = prompt.has_value() || completion.has_value();
  }
  return "";
}

std::unique_ptr<ModelClient> MakeHttpModelClient(const HttpClientOptions& options,
                                                 ClientEnvironment environment) {
  return std::make_unique<HttpModelClient>(options, std::move(environment));
}

std::optional<double> RetryAfterSeconds(const std::string& retry_after_ms,
                                        const std::string& retry_after, double now_unix_s) {
  auto number = [](const std::string& s) -> std::optional<double> {
    if (s.empty()) return std::nullopt;
    size_t used = 0;
    try {
      const double v = std::stod(s, &used);
      if (used != s.size() || !std::isfinite(v) || v < 0) return std::nullopt;
      return v;
    } catch (const std::exception&) {
      return std::nullopt;
    }
  };
  if (std::optional<double> ms = number(retry_after_ms)) return *ms / 1000.0;
  if (std::optional<double> s = number(retry_after)) return *s;
  if (retry_after.empty()) return std::nullopt;
  const time_t when = curl_getdate(retry_after.c_str(), nullptr);
  if (when < 0) return std::nullopt;
  return std::max(0.0, static_cast<double>(when) - now_unix_s);
}

}  // namespace horti::agent::vlm
