#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace horti::agent::vlm {

// One HTTP answer of the mock server.
struct MockReply {
  int status = 200;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
  double delay_s = 0;  // waits this long before answering (a timeout when longer than the client's)
};

// Decides the answer to a chat-completions request body (the integrator's expert policy, say).
// Called on the server's threads, possibly for several requests at once.
using MockPolicy = std::function<MockReply(const std::string& request_body)>;

// A tool call for MakeChatReply. `arguments` is sent verbatim as the arguments string (it may be
// invalid JSON on purpose), or as a JSON object when `arguments_as_object` (a provider quirk).
// An empty `id` leaves the id out (another quirk).
struct MockToolCall {
  std::string id;
  std::string name;
  std::string arguments = "{}";
  bool arguments_as_object = false;
};

// A 200 chat.completion body with one choice. `finish_reason` "" = "tool_calls" when there are
// calls, else "stop". Usage is left out when `with_usage` is false.
MockReply MakeChatReply(const std::string& model, const std::string& text,
                        const std::vector<MockToolCall>& calls, const std::string& finish_reason,
                        bool with_usage, int prompt_tokens, int completion_tokens);

// Parses a mock script (YAML, or JSON, which is YAML too): a list of entries answered in order,
// one per chat-completions request; see agent/vlm/README.md for the format. Throws InputError
// naming `source`, the entry and the field.
std::vector<MockReply> ParseMockScript(const std::string& text, const std::string& source);
std::vector<MockReply> LoadMockScript(const std::string& path);

struct MockServerOptions {
  std::string host = "127.0.0.1";
  int port = 0;                    // 0 = any free port
  std::string model = "mock-vlm";  // listed by GET /v1/models
};

// An OpenAI-compatible server on the loopback interface, for tests and offline demonstrations:
// POST /v1/chat/completions (also /chat/completions) and GET /v1/models. It serves on a background
// thread from construction until Stop() or destruction; a request waiting out a delay is answered
// 503 at once when the server stops. Thread-safe.
class MockServer {
 public:
  // Answers with the script's entries in order; after the last one, 500 "mock script exhausted".
  explicit MockServer(std::vector<MockReply> script, MockServerOptions options = {});
  explicit MockServer(MockPolicy policy, MockServerOptions options = {});
  ~MockServer();
  MockServer(const MockServer&) = delete;
  MockServer& operator=(const MockServer&) = delete;

  int port() const { return port_; }
  // "http://127.0.0.1:<port>/v1"
  std::string base_url() const;
  void Stop();

  // The chat-completions request bodies received so far, in arrival order.
  std::vector<std::string> requests() const;

 private:
  struct Impl;
  MockReply Answer(const std::string& body);
  std::unique_ptr<Impl> impl_;
  MockServerOptions options_;
  MockPolicy policy_;
  std::vector<MockReply> script_;
  size_t next_ = 0;
  int port_ = 0;
  mutable std::mutex mutex_;
  std::vector<std::string> requests_;
};

}  // namespace horti::agent::vlm
