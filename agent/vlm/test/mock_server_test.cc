#include "agent/vlm/mock_server.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"

namespace horti::agent::vlm {
namespace {

using nlohmann::json;

std::string ErrorOf(const std::string& script) {
  try {
    ParseMockScript(script, "script.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MockScript, BuildsRepliesAndFaults) {
  const std::vector<MockReply> s = ParseMockScript(R"(
- reply:
    text: "hello"
    usage: none
- reply:
    tool_calls: [{name: rotate_robot, arguments: {angle: 30, direction: left, reasoning: "t"}}]
- {fault: rate_limit, retry_after: "3", retry_after_ms: "2500"}
- {fault: timeout, delay_s: 2}
- {raw: {status: 418, headers: {X-Mock: "1"}, body: "teapot"}}
)",
                                                   "s");
  ASSERT_EQ(s.size(), 5u);
  const json first = json::parse(s[0].body);
  EXPECT_EQ(first["choices"][0]["message"]["content"], "hello");
  EXPECT_EQ(first["choices"][0]["finish_reason"], "stop");
  EXPECT_FALSE(first.contains("usage"));
  const json second = json::parse(s[1].body);
  const json& call = second["choices"][0]["message"]["tool_calls"][0];
  EXPECT_EQ(call["id"], "call_1_0");
  EXPECT_EQ(call["function"]["arguments"], R"({"angle":30,"direction":"left","reasoning":"t"})");
  EXPECT_EQ(second["choices"][0]["finish_reason"], "tool_calls");
  EXPECT_EQ(second["usage"]["prompt_tokens"], 100);
  EXPECT_EQ(s[2].status, 429);
  EXPECT_EQ(s[2].headers, (std::vector<std::pair<std::string, std::string>>{
                              {"Retry-After", "3"}, {"retry-after-ms", "2500"}}));
  EXPECT_EQ(s[3].delay_s, 2);
  EXPECT_EQ(s[4].status, 418);
  EXPECT_EQ(s[4].body, "teapot");
}

TEST(MockScript, RejectsBadEntriesNamingThem) {
  EXPECT_EQ(ErrorOf("- {fault: meteor}").rfind("script.yaml: [0].fault: unknown fault 'meteor'", 0),
            0u)
      << ErrorOf("- {fault: meteor}");
  EXPECT_NE(ErrorOf("- {reply: {text: a}, fault: server_error}")
                .find("[0]: needs exactly one of reply, fault, raw"),
            std::string::npos);
  EXPECT_NE(ErrorOf("- {reply: {txt: a}}").find("[0].reply.txt: unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf("- reply: {tool_calls: [{arguments: {}}]}")
                .find("[0].reply.tool_calls[0].name: missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf("{a: 1}").find("must be a list"), std::string::npos);
}

TEST(MockServer, ServesTheScriptThenSaysItIsExhausted) {
  MockServer server(ParseMockScript("- reply: {text: one}\n", "s"));
  httplib::Client client("127.0.0.1", server.port());
  auto models = client.Get("/v1/models");
  ASSERT_TRUE(models);
  EXPECT_EQ(json::parse(models->body)["data"][0]["id"], "mock-vlm");
  auto first = client.Post("/v1/chat/completions", R"({"model":"m"})", "application/json");
  ASSERT_TRUE(first);
  EXPECT_EQ(first->status, 200);
  EXPECT_EQ(json::parse(first->body)["choices"][0]["message"]["content"], "one");
  auto second = client.Post("/v1/chat/completions", "{}", "application/json");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 500);
  EXPECT_NE(second->body.find("mock script exhausted"), std::string::npos);
  EXPECT_EQ(server.requests(), (std::vector<std::string>{R"({"model":"m"})", "{}"}));
  EXPECT_EQ(server.base_url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/v1");
}

TEST(MockServer, StopInterruptsADelayedReply) {
  auto server =
      std::make_unique<MockServer>(ParseMockScript("- {fault: timeout, delay_s: 60}\n", "s"));
  httplib::Client client("127.0.0.1", server->port());
  std::thread caller([&client] { client.Post("/v1/chat/completions", "{}", "application/json"); });
  while (server->requests().empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto start = std::chrono::steady_clock::now();
  server->Stop();
  caller.join();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(MockServer, PolicyAnswersEveryRequest) {
  MockServer server([](const std::string& body) {
    return MakeChatReply("m", "echo " + body, {}, "", false, 0, 0);
  });
  httplib::Client client("127.0.0.1", server.port());
  auto r = client.Post("/chat/completions", "x", "text/plain");
  ASSERT_TRUE(r);
  EXPECT_EQ(json::parse(r->body)["choices"][0]["message"]["content"], "echo x");
}

}  // namespace
}  // namespace horti::agent::vlm

namespace horti::agent::vlm {
namespace {

// The script example in agent/vlm/README.md parses: the documentation stays true.
TEST(MockScript, ReadmeExampleParses) {
  const std::string readme =
      ReadFileOrThrow(std::string(HORTI_SOURCE_DIR) + "/agent/vlm/README.md", "readme");
  const size_t start = readme.find("```yaml\n");
  ASSERT_NE(start, std::string::npos);
  const size_t end = readme.find("```", start + 8);
  const std::vector<MockReply> script =
      ParseMockScript(readme.substr(start + 8, end - start - 8), "agent/vlm/README.md");
  EXPECT_EQ(script.size(), 15u);
}

}  // namespace
}  // namespace horti::agent::vlm
