#include "agent/vlm/mock_server.h"

#include <httplib.h>

#include <chrono>
#include <condition_variable>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.h"
#include "core/file_io.h"
#include "core/yaml_reader.h"

namespace horti::agent::vlm {
namespace {

using nlohmann::ordered_json;

MockReply ErrorReply(int status, const std::string& type, const std::string& code,
                     const std::string& message) {
  MockReply r;
  r.status = status;
  ordered_json e = {{"message", message}, {"type", type}, {"param", nullptr}};
  e["code"] = code.empty() ? ordered_json(nullptr) : ordered_json(code);
  r.body = ordered_json{{"error", e}}.dump();
  return r;
}

// YAML to JSON: plain scalars that read as JSON numbers, booleans or null become those; quoted
// scalars stay strings.
ordered_json YamlToJson(const YamlNode& node) {
  if (node.IsMap()) {
    ordered_json j = ordered_json::object();
    for (const auto& [key, value] : node.Entries()) j[key] = YamlToJson(value);
    return j;
  }
  if (node.IsSequence()) {
    ordered_json j = ordered_json::array();
    for (const YamlNode& item : node.Items()) j.push_back(YamlToJson(item));
    return j;
  }
  if (node.IsNull()) return nullptr;
  const std::string text = node.As<std::string>();
  if (!node.IsQuoted()) {
    const ordered_json parsed = ordered_json::parse(text, nullptr, false);
    if (!parsed.is_discarded() && (parsed.is_number() || parsed.is_boolean() || parsed.is_null())) {
      return parsed;
    }
  }
  return text;
}

MockToolCall ParseToolCall(const YamlNode& node, size_t entry, size_t index) {
  node.ForbidUnknownKeys({"id", "name", "arguments", "arguments_as_object"});
  MockToolCall call;
  call.name = node.Get<std::string>("name");
  call.id =
      node.Get<std::string>("id", "call_" + std::to_string(entry) + "_" + std::to_string(index));
  call.arguments_as_object = node.Get<bool>("arguments_as_object", false);
  const std::optional<YamlNode> args = node.Find("arguments");
  if (!args) {
    call.arguments = "{}";
    return call;
  }
  if (args->IsMap()) {
    call.arguments = YamlToJson(*args).dump();
  } else if (args->IsScalar()) {
    call.arguments = args->As<std::string>();  // verbatim, possibly broken on purpose
  } else {
    args->Fail("must be a mapping or a string");
  }
  if (call.arguments_as_object &&
      !ordered_json::parse(call.arguments, nullptr, false).is_object()) {
    args->Fail("must be a JSON object when arguments_as_object is true");
  }
  return call;
}

MockReply ParseReply(const YamlNode& node, size_t entry, const std::string& model) {
  node.ForbidUnknownKeys({"text", "tool_calls", "finish_reason", "usage"});
  std::vector<MockToolCall> calls;
  if (const auto list = node.Find("tool_calls")) {
    const std::vector<YamlNode> items = list->Items();
    for (size_t i = 0; i < items.size(); ++i) calls.push_back(ParseToolCall(items[i], entry, i));
  }
  bool with_usage = true;
  int prompt = 100, completion = 20;
  if (const auto usage = node.Find("usage")) {
    if (usage->IsScalar() && usage->As<std::string>() == "none") {
      with_usage = false;
    } else if (usage->IsMap()) {
      usage->ForbidUnknownKeys({"prompt_tokens", "completion_tokens"});
      prompt = static_cast<int>(usage->Get<double>("prompt_tokens", prompt));
      completion = static_cast<int>(usage->Get<double>("completion_tokens", completion));
    } else {
      usage->Fail("must be none or {prompt_tokens, completion_tokens}");
    }
  }
  return MakeChatReply(model, node.Get<std::string>("text", ""), calls,
                       node.Get<std::string>("finish_reason", ""), with_usage, prompt, completion);
}

MockReply ParseFault(const YamlNode& entry) {
  const std::string kind = entry.Get<std::string>("fault");
  MockReply reply;
  if (kind == "rate_limit") {
    reply = ErrorReply(429, "requests", "rate_limit_exceeded", "Rate limit reached (mock).");
    if (const auto after = entry.Optional<std::string>("retry_after")) {
      reply.headers.push_back({"Retry-After", *after});
    }
    if (const auto after_ms = entry.Optional<std::string>("retry_after_ms")) {
      reply.headers.push_back({"retry-after-ms", *after_ms});
    }
  } else if (kind == "insufficient_quota") {
    reply = ErrorReply(429, "insufficient_quota", "insufficient_quota",
                       "You exceeded your current quota (mock).");
  } else if (kind == "server_error") {
    reply = ErrorReply(500, "server_error", "", "The server had an error (mock).");
  } else if (kind == "overloaded") {
    reply = ErrorReply(503, "server_error", "", "The engine is currently overloaded (mock).");
  } else if (kind == "unauthorized") {
    reply =
        ErrorReply(401, "invalid_request_error", "invalid_api_key", "Incorrect API key (mock).");
  } else if (kind == "forbidden") {
    reply = ErrorReply(403, "invalid_request_error", "unsupported_country_region_territory",
                       "Forbidden (mock).");
  } else if (kind == "not_found") {
    reply = ErrorReply(404, "invalid_request_error", "model_not_found",
                       "The model does not exist (mock).");
  } else if (kind == "malformed") {
    reply.body = "{\"id\": \"chatcmpl-mock\", \"choices\": [{\"message\": ";
  } else if (kind == "timeout") {
    // Answers eventually (so a client with a long timeout would see it), but late.
    reply = ErrorReply(504, "server_error", "", "Answered after the delay (mock).");
    reply.delay_s = 30;
  } else {
    entry.At("fault").Fail("unknown fault '" + kind +
                           "' (known: rate_limit, insufficient_quota, server_error, overloaded, "
                           "unauthorized, forbidden, not_found, malformed, timeout)");
  }
  return reply;
}

}  // namespace

MockReply MakeChatReply(const std::string& model, const std::string& text,
                        const std::vector<MockToolCall>& calls, const std::string& finish_reason,
                        bool with_usage, int prompt_tokens, int completion_tokens) {
  ordered_json message = {{"role", "assistant"}};
  message["content"] = text.empty() && !calls.empty() ? ordered_json(nullptr) : ordered_json(text);
  if (!calls.empty()) {
    ordered_json list = ordered_json::array();
    for (const MockToolCall& c : calls) {
      ordered_json call;
      if (!c.id.empty()) call["id"] = c.id;
      call["type"] = "function";
      call["function"]["name"] = c.name;
      if (c.arguments_as_object) {
        call["function"]["arguments"] = ordered_json::parse(c.arguments);
      } else {
        call["function"]["arguments"] = c.arguments;
      }
      list.push_back(call);
    }
    message["tool_calls"] = list;
  }
  ordered_json body = {
      {"id", "chatcmpl-mock"}, {"object", "chat.completion"}, {"created", 0}, {"model", model}};
  body["choices"] = ordered_json::array(
      {{{"index", 0},
        {"message", message},
        {"finish_reason",
         finish_reason.empty() ? (calls.empty() ? "stop" : "tool_calls") : finish_reason}}});
  if (with_usage) {
    body["usage"] = {{"prompt_tokens", prompt_tokens},
                     {"completion_tokens", completion_tokens},
                     {"total_tokens", prompt_tokens + completion_tokens}};
  }
  MockReply reply;
  reply.body = body.dump();
  return reply;
}

std::vector<MockReply> ParseMockScript(const std::string& text, const std::string& source) {
  const YamlNode root = ParseYaml(text, source);
  if (!root.IsSequence()) root.Fail("a mock script must be a list of entries");
  std::vector<MockReply> script;
  const std::vector<YamlNode> entries = root.Items();
  for (size_t i = 0; i < entries.size(); ++i) {
    const YamlNode& entry = entries[i];
    entry.ForbidUnknownKeys({"reply", "fault", "raw", "delay_s", "retry_after", "retry_after_ms"});
    const int kinds = entry.Has("reply") + entry.Has("fault") + entry.Has("raw");
    if (kinds != 1) entry.Fail("needs exactly one of reply, fault, raw");
    MockReply reply;
    if (const auto body = entry.Find("reply")) {
      reply = ParseReply(*body, i, "mock-vlm");
    } else if (entry.Has("fault")) {
      reply = ParseFault(entry);
    } else {
      const YamlNode raw = entry.At("raw");
      raw.ForbidUnknownKeys({"status", "headers", "body"});
      reply.status = static_cast<int>(raw.Get<double>("status", 200));
      reply.body = raw.Get<std::string>("body", "");
      if (const auto headers = raw.Find("headers")) {
        for (const auto& [name, value] : headers->Entries()) {
          reply.headers.push_back({name, value.As<std::string>()});
        }
      }
    }
    if (!entry.Has("fault") && (entry.Has("retry_after") || entry.Has("retry_after_ms"))) {
      entry.Fail("retry_after and retry_after_ms go with a fault");
    }
    if (const auto delay = entry.Find("delay_s")) reply.delay_s = delay->AtLeast(0.0);
    script.push_back(std::move(reply));
  }
  return script;
}

std::vector<MockReply> LoadMockScript(const std::string& path) {
  return ParseMockScript(ReadFileOrThrow(path, "mock script"), path);
}

struct MockServer::Impl {
  httplib::Server server;
  std::thread thread;
  std::mutex stop_mutex;
  std::condition_variable stop_cv;
  bool stopping = false;
};

MockServer::MockServer(std::vector<MockReply> script, MockServerOptions options)
    : MockServer(MockPolicy{}, std::move(options)) {
  script_ = std::move(script);
}

MockServer::MockServer(MockPolicy policy, MockServerOptions options)
    : impl_(std::make_unique<Impl>()), options_(std::move(options)), policy_(std::move(policy)) {
  Impl& impl = *impl_;
  auto chat = [this](const httplib::Request& req, httplib::Response& res) {
    const MockReply reply = Answer(req.body);
    if (reply.delay_s > 0) {
      std::unique_lock<std::mutex> lock(impl_->stop_mutex);
      if (impl_->stop_cv.wait_for(lock, std::chrono::duration<double>(reply.delay_s),
                                  [this] { return impl_->stopping; })) {
        res.status = 503;
        res.set_content("{\"error\": {\"message\": \"mock server stopping\"}}", "application/json");
        return;
      }
    }
    res.status = reply.status;
    for (const auto& [name, value] : reply.headers) res.set_header(name, value);
    res.set_content(reply.body, "application/json");
  };
  // A short keep-alive so that Stop() does not wait long for idle client connections.
  impl.server.set_keep_alive_timeout(1);
  impl.server.Post("/v1/chat/completions", chat);
  impl.server.Post("/chat/completions", chat);
  impl.server.Get("/v1/models", [this](const httplib::Request&, httplib::Response& res) {
    const ordered_json body = {{"object", "list"},
                               {"data", ordered_json::array({{{"id", options_.model},
                                                              {"object", "model"},
                                                              {"created", 0},
                                                              {"owned_by", "horti-bench"}}})}};
    res.set_content(body.dump(), "application/json");
  });
  if (options_.port == 0) {
    port_ = impl.server.bind_to_any_port(options_.host);
  } else {
    port_ = impl.server.bind_to_port(options_.host, options_.port) ? options_.port : -1;
  }
  if (port_ <= 0) {
    throw InputError("--port", "",
                     "cannot listen on " + options_.host + ":" + std::to_string(options_.port));
  }
  impl.thread = std::thread([&impl] { impl.server.listen_after_bind(); });
  // stop() is a no-op until the server runs, so wait for it: a server stopped at once must stop.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!impl.server.is_running()) {
    HORTI_CHECK(std::chrono::steady_clock::now() < deadline,
                "the mock server did not start on port " + std::to_string(port_));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

MockServer::~MockServer() { Stop(); }

std::string MockServer::base_url() const {
  return "http://" + options_.host + ":" + std::to_string(port_) + "/v1";
}

void MockServer::Stop() {
  {
    std::lock_guard<std::mutex> lock(impl_->stop_mutex);
    if (impl_->stopping && !impl_->thread.joinable()) return;
    impl_->stopping = true;
  }
  impl_->stop_cv.notify_all();
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::vector<std::string> MockServer::requests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return requests_;
}

MockReply MockServer::Answer(const std::string& body) {
  std::unique_lock<std::mutex> lock(mutex_);
  requests_.push_back(body);
  if (policy_) {
    lock.unlock();
    return policy_(body);
  }
  if (next_ < script_.size()) return script_[next_++];
  return ErrorReply(500, "server_error", "",
                    "mock script exhausted after " + std::to_string(script_.size()) + " entries");
}

}  // namespace horti::agent::vlm
