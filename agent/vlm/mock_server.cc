#include "agent/vlm/mock_server.h"

#include <httplib.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <condition_variable>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "core/error.h"
#include "core/file_io.h"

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
ordered_json YamlToJson(const YAML::Node& node) {
  if (node.IsMap()) {
    ordered_json j = ordered_json::object();
    for (const auto& kv : node) j[kv.first.as<std::string>()] = YamlToJson(kv.second);
    return j;
  }
  if (node.IsSequence()) {
    ordered_json j = ordered_json::array();
    for (const auto& item : node) j.push_back(YamlToJson(item));
    return j;
  }
  if (node.IsNull()) return nullptr;
  const std::string text = node.as<std::string>();
  if (node.Tag() != "!") {
    const ordered_json parsed = ordered_json::parse(text, nullptr, false);
    if (!parsed.is_discarded() && (parsed.is_number() || parsed.is_boolean() || parsed.is_null())) {
      return parsed;
    }
  }
  return text;
}

class EntryReader {
 public:
  EntryReader(const YAML::Node& node, std::string source, std::string field)
      : node_(node), source_(std::move(source)), field_(std::move(field)) {}

  void Only(const std::set<std::string>& known) const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (known.count(key)) continue;
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(source_, field_ + "." + key, "unknown key (known: " + list + ")");
    }
  }
  bool Has(const char* key) const { return static_cast<bool>(node_[key]); }
  std::string String(const char* key, const std::string& fallback = "") const {
    if (!node_[key]) return fallback;
    if (!node_[key].IsScalar()) throw InputError(source_, field_ + "." + key, "must be a string");
    return node_[key].as<std::string>();
  }
  double Number(const char* key, double fallback) const {
    if (!node_[key]) return fallback;
    try {
      return node_[key].as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(source_, field_ + "." + key,
                       "must be a number, got '" + node_[key].as<std::string>("?") + "'");
    }
  }
  bool Bool(const char* key, bool fallback) const {
    if (!node_[key]) return fallback;
    try {
      return node_[key].as<bool>();
    } catch (const YAML::Exception&) {
      throw InputError(source_, field_ + "." + key, "must be true or false");
    }
  }
  const YAML::Node& node() const { return node_; }
  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }

 private:
  YAML::Node node_;
  std::string source_;
  std::string field_;
};

MockReply ParseReply(const EntryReader& r, size_t entry, const std::string& model) {
  if (!r.node().IsMap()) throw InputError(r.source(), r.field(), "must be a mapping");
  r.Only({"text", "tool_calls", "finish_reason", "usage"});
  std::vector<MockToolCall> calls;
  if (r.Has("tool_calls")) {
    const YAML::Node list = r.node()["tool_calls"];
    if (!list.IsSequence())
      throw InputError(r.source(), r.field() + ".tool_calls", "must be a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const EntryReader c(list[i], r.source(),
                          r.field() + ".tool_calls[" + std::to_string(i) + "]");
      if (!list[i].IsMap()) throw InputError(c.source(), c.field(), "must be a mapping");
      c.Only({"id", "name", "arguments", "arguments_as_object"});
      if (!c.Has("name")) throw InputError(c.source(), c.field() + ".name", "missing");
      MockToolCall call;
      call.name = c.String("name");
      call.id = c.String("id", "call_" + std::to_string(entry) + "_" + std::to_string(i));
      call.arguments_as_object = c.Bool("arguments_as_object", false);
      const YAML::Node args = list[i]["arguments"];
      if (!args) {
        call.arguments = "{}";
      } else if (args.IsMap()) {
        call.arguments = YamlToJson(args).dump();
      } else if (args.IsScalar()) {
        call.arguments = args.as<std::string>();  // verbatim, possibly broken on purpose
      } else {
        throw InputError(c.source(), c.field() + ".arguments", "must be a mapping or a string");
      }
      if (call.arguments_as_object &&
          !ordered_json::parse(call.arguments, nullptr, false).is_object()) {
        throw InputError(c.source(), c.field() + ".arguments",
                         "must be a JSON object when arguments_as_object is true");
      }
      calls.push_back(std::move(call));
    }
  }
  bool with_usage = true;
  int prompt = 100, completion = 20;
  if (r.Has("usage")) {
    const YAML::Node u = r.node()["usage"];
    if (u.IsScalar() && u.as<std::string>() == "none") {
      with_usage = false;
    } else if (u.IsMap()) {
      const EntryReader ur(u, r.source(), r.field() + ".usage");
      ur.Only({"prompt_tokens", "completion_tokens"});
      prompt = static_cast<int>(ur.Number("prompt_tokens", prompt));
      completion = static_cast<int>(ur.Number("completion_tokens", completion));
    } else {
      throw InputError(r.source(), r.field() + ".usage",
                       "must be none or {prompt_tokens, completion_tokens}");
    }
  }
  return MakeChatReply(model, r.String("text"), calls, r.String("finish_reason"), with_usage,
                       prompt, completion);
}

MockReply ParseFault(const EntryReader& r) {
  const std::string kind = r.String("fault");
  MockReply reply;
  if (kind == "rate_limit") {
    reply = ErrorReply(429, "requests", "rate_limit_exceeded", "Rate limit reached (mock).");
    if (r.Has("retry_after")) reply.headers.push_back({"Retry-After", r.String("retry_after")});
    if (r.Has("retry_after_ms")) {
      reply.headers.push_back({"retry-after-ms", r.String("retry_after_ms")});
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
    throw InputError(r.source(), r.field() + ".fault",
                     "unknown fault '" + kind +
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
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "", std::string("invalid YAML/JSON: ") + e.what());
  }
  if (!root.IsSequence()) throw InputError(source, "", "a mock script must be a list of entries");
  std::vector<MockReply> script;
  for (size_t i = 0; i < root.size(); ++i) {
    const EntryReader r(root[i], source, "[" + std::to_string(i) + "]");
    if (!root[i].IsMap()) throw InputError(source, r.field(), "must be a mapping");
    r.Only({"reply", "fault", "raw", "delay_s", "retry_after", "retry_after_ms"});
    const int kinds = r.Has("reply") + r.Has("fault") + r.Has("raw");
    if (kinds != 1) {
      throw InputError(source, r.field(), "needs exactly one of reply, fault, raw");
    }
    MockReply reply;
    if (r.Has("reply")) {
      reply =
          ParseReply(EntryReader(root[i]["reply"], source, r.field() + ".reply"), i, "mock-vlm");
    } else if (r.Has("fault")) {
      reply = ParseFault(r);
    } else {
      const EntryReader raw(root[i]["raw"], source, r.field() + ".raw");
      if (!root[i]["raw"].IsMap()) throw InputError(source, raw.field(), "must be a mapping");
      raw.Only({"status", "headers", "body"});
      reply.status = static_cast<int>(raw.Number("status", 200));
      reply.body = raw.String("body");
      if (raw.Has("headers")) {
        const YAML::Node h = root[i]["raw"]["headers"];
        if (!h.IsMap()) throw InputError(source, raw.field() + ".headers", "must be a mapping");
        for (const auto& kv : h) {
          reply.headers.push_back({kv.first.as<std::string>(), kv.second.as<std::string>()});
        }
      }
    }
    if (!r.Has("fault") && (r.Has("retry_after") || r.Has("retry_after_ms"))) {
      throw InputError(source, r.field(), "retry_after and retry_after_ms go with a fault");
    }
    reply.delay_s = r.Number("delay_s", reply.delay_s);
    if (reply.delay_s < 0) {
      throw InputError(source, r.field() + ".delay_s", "must be >= 0");
    }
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
