#include "agent/vlm/model_client.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "agent/vlm/mock_server.h"

namespace horti::agent::vlm {
namespace {

using nlohmann::json;

// A client against `server` whose sleeps are recorded instead of slept.
struct FakeSleepClient {
  std::vector<double> delays;
  std::unique_ptr<ModelClient> client;
  FakeSleepClient(const std::string& base_url, RetryPolicy retry = {}, double timeout_s = 10,
                  double now_unix_s = 0) {
    HttpClientOptions o;
    o.base_url = base_url;
    o.retry = retry;
    o.timeout_s = timeout_s;
    o.max_concurrency = 0;
    client = MakeHttpModelClient(
        o, {[this](double s) { delays.push_back(s); }, [now_unix_s] { return now_unix_s; }});
  }
};

ChatRequest SimpleRequest() {
  ChatRequest r;
  r.model = "mock-vlm";
  ChatMessage user;
  user.content = "hello";
  r.messages.push_back(user);
  return r;
}

std::vector<MockReply> Script(const std::string& yaml) { return ParseMockScript(yaml, "test"); }

TEST(RequestBody, SendsToolsSamplingAndImagesWithStableKeys) {
  ChatRequest r = SimpleRequest();
  r.tools = {*tools::FindToolSchema("rotate_robot")};
  r.sampling.temperature = 0;
  r.sampling.seed = 7;
  ChatMessage image;
  image.content = "look";
  image.image = MessageImage{"image/jpeg", {0xff, 0xd8, 0xff}};
  r.messages.push_back(image);
  r.image_detail = "low";
  const json body = json::parse(RequestBodyJson(r));
  EXPECT_EQ(body["tool_choice"], "auto");
  EXPECT_EQ(body["parallel_tool_calls"], false);
  EXPECT_EQ(body["temperature"], 0);
  EXPECT_EQ(body["seed"], 7);
  EXPECT_FALSE(body.contains("top_p"));
  EXPECT_FALSE(body.contains("max_tokens"));
  EXPECT_FALSE(body.contains("repeat_index"));
  EXPECT_EQ(body["tools"][0]["function"]["name"], "rotate_robot");
  const json& part = body["messages"][1]["content"][1];
  EXPECT_EQ(part["image_url"]["url"], "data:image/jpeg;base64,/9j/");
  EXPECT_EQ(part["image_url"]["detail"], "low");
  // Key order is part of the bytes: model first, sampling last.
  const std::string text = RequestBodyJson(r);
  EXPECT_LT(text.find("\"model\""), text.find("\"messages\""));
  EXPECT_LT(text.find("\"messages\""), text.find("\"tools\""));
  EXPECT_EQ(text, RequestBodyJson(r));
}

TEST(RequestBody, CanonicalFormHashesImagesAndKeysOnRepeatIndex) {
  ChatRequest r = SimpleRequest();
  ChatMessage image;
  image.image = MessageImage{"image/png", {1, 2, 3}};
  r.messages.push_back(image);
  const std::string canonical = CanonicalRequestJson(r);
  EXPECT_EQ(canonical.find("base64"), std::string::npos);
  EXPECT_NE(
      canonical.find("sha256:039058c6f2c0cb492c533b0a4d14ef77cc0f78abccced5287d84a1a2011cfb81"),
      std::string::npos);
  const std::string key = RequestKey(r);
  EXPECT_EQ(key.size(), 64u);
  EXPECT_EQ(key, RequestKey(r));
  ChatRequest repeat = r;
  repeat.repeat_index = 1;
  EXPECT_NE(key, RequestKey(repeat));
  ChatRequest other_image = r;
  other_image.messages[1].image->bytes = {1, 2, 4};
  EXPECT_NE(key, RequestKey(other_image));
}

TEST(ParseChatCompletion, ToleratesProviderQuirks) {
  ChatResponse r;
  // Arguments as an object, no id, no usage, text and a tool call in one message.
  EXPECT_EQ(ParseChatCompletion(
                R"({"choices":[{"message":{"content":"thinking","tool_calls":[{"function":
                {"name":"rotate_robot","arguments":{"angle":30}}}]},"finish_reason":"eos"}]})",
                r),
            "");
  EXPECT_EQ(r.text, "thinking");
  ASSERT_EQ(r.tool_calls.size(), 1u);
  EXPECT_EQ(r.tool_calls[0].arguments_json, R"({"angle":30})");
  EXPECT_TRUE(r.tool_calls[0].id_synthesised);
  EXPECT_EQ(r.tool_calls[0].id, "call_0");
  EXPECT_FALSE(r.usage_reported);
  EXPECT_EQ(r.finish_reason, "eos");

  // Content as parts, null arguments, legacy function_call, input/output token names.
  EXPECT_EQ(ParseChatCompletion(
                R"({"choices":[{"message":{"content":[{"type":"text","text":"a"},{"type":"text",
                "text":"b"}],"function_call":{"name":"capture_tip_camera_image","arguments":null}},
                "finish_reason":null}],"usage":{"input_tokens":5,"output_tokens":2}})",
                r),
            "");
  EXPECT_EQ(r.text, "ab");
  ASSERT_EQ(r.tool_calls.size(), 1u);
  EXPECT_EQ(r.tool_calls[0].arguments_json, "{}");
  EXPECT_EQ(r.prompt_tokens, 5);
  EXPECT_EQ(r.completion_tokens, 2);
  EXPECT_TRUE(r.usage_reported);

  EXPECT_EQ(ParseChatCompletion("{nope", r), "not JSON");
  EXPECT_EQ(ParseChatCompletion(R"({"choices":[]})", r), "no choices");
  EXPECT_NE(ParseChatCompletion(R"({"error":{"message":"busy"}})", r).find("busy"),
            std::string::npos);
}

TEST(RetryAfter, ReadsMillisecondsSecondsAndDates) {
  EXPECT_DOUBLE_EQ(*RetryAfterSeconds("1500", "9", 0), 1.5);
  EXPECT_DOUBLE_EQ(*RetryAfterSeconds("", "3", 0), 3.0);
  // Wed, 21 Oct 2015 07:28:00 GMT = 1445412480.
  EXPECT_DOUBLE_EQ(*RetryAfterSeconds("", "Wed, 21 Oct 2015 07:28:00 GMT", 1445412475.0), 5.0);
  EXPECT_DOUBLE_EQ(*RetryAfterSeconds("", "Wed, 21 Oct 2015 07:28:00 GMT", 1445412490.0), 0.0);
  EXPECT_FALSE(RetryAfterSeconds("", "", 0).has_value());
  EXPECT_FALSE(RetryAfterSeconds("soon", "never", 0).has_value());
}

TEST(HttpClient, RetriesRateLimitsAndServerErrorsHonouringRetryAfter) {
  MockServer server(Script(R"(
- {fault: rate_limit, retry_after: "2"}
- {fault: rate_limit, retry_after_ms: "1500", retry_after: "9"}
- {fault: server_error}
- {fault: overloaded}
- reply: {text: "hi", usage: {prompt_tokens: 11, completion_tokens: 3}}
)"));
  RetryPolicy retry;
  retry.base_delay_s = 0.5;
  retry.jitter = 0.25;
  FakeSleepClient c(server.base_url(), retry);
  const ChatResponse r = c.client->Complete(SimpleRequest());
  ASSERT_EQ(r.status, ChatResponse::Status::kOk) << r.error;
  EXPECT_EQ(r.attempts, 5);
  EXPECT_EQ(r.text, "hi");
  EXPECT_EQ(r.prompt_tokens, 11);
  ASSERT_EQ(c.delays.size(), 4u);
  EXPECT_DOUBLE_EQ(c.delays[0], 2.0);
  EXPECT_DOUBLE_EQ(c.delays[1], 1.5);
  // Exponential with jitter: failure 3 waits 0.5 * 4 * (1 - 0.25 u), failure 4 0.5 * 8 * (...).
  EXPECT_GT(c.delays[2], 1.5 - 1e-9);
  EXPECT_LE(c.delays[2], 2.0);
  EXPECT_GT(c.delays[3], 3.0 - 1e-9);
  EXPECT_LE(c.delays[3], 4.0);
  EXPECT_EQ(server.requests().size(), 5u);
  // The same seed gives the same jitter.
  MockServer again(Script(R"(
- {fault: rate_limit, retry_after: "2"}
- {fault: rate_limit, retry_after_ms: "1500"}
- {fault: server_error}
- {fault: overloaded}
- reply: {text: "hi"}
)"));
  FakeSleepClient c2(again.base_url(), retry);
  c2.client->Complete(SimpleRequest());
  EXPECT_EQ(c.delays, c2.delays);
}

TEST(HttpClient, HonoursRetryAfterAsHttpDate) {
  MockServer server(Script(R"(
- {raw: {status: 429, headers: {Retry-After: "Wed, 21 Oct 2015 07:28:00 GMT"}, body: "{}"}}
- reply: {text: "ok"}
)"));
  FakeSleepClient c(server.base_url(), {}, 10, 1445412473.0);
  const ChatResponse r = c.client->Complete(SimpleRequest());
  ASSERT_EQ(r.status, ChatResponse::Status::kOk) << r.error;
  ASSERT_EQ(c.delays.size(), 1u);
  EXPECT_DOUBLE_EQ(c.delays[0], 7.0);
}

TEST(HttpClient, GivesUpAfterMaxAttempts) {
  MockServer server(Script(R"(
- {fault: server_error}
- {fault: server_error}
- {fault: server_error}
- reply: {text: "too late"}
)"));
  RetryPolicy retry;
  retry.max_attempts = 3;
  FakeSleepClient c(server.base_url(), retry);
  const ChatResponse r = c.client->Complete(SimpleRequest());
  EXPECT_EQ(r.status, ChatResponse::Status::kRetriesExhausted);
  EXPECT_EQ(r.attempts, 3);
  EXPECT_EQ(r.http_status, 500);
  EXPECT_NE(r.error.find("HTTP 500"), std::string::npos) << r.error;
  EXPECT_EQ(server.requests().size(), 3u);
}

struct FatalCase {
  const char* fault;
  int status;
  const char* says;
};

TEST(HttpClient, StopsAtOnceOnAuthorisationQuotaAndMissingModel) {
  for (const FatalCase& f :
       {FatalCase{"unauthorized", 401, "invalid_api_key"}, FatalCase{"forbidden", 403, "HTTP 403"},
        FatalCase{"not_found", 404, "model_not_found"},
        FatalCase{"insufficient_quota", 429, "insufficient_quota"}}) {
    MockServer server(Script(std::string("- {fault: ") + f.fault + "}\n- reply: {text: x}\n"));
    FakeSleepClient c(server.base_url());
    const ChatResponse r = c.client->Complete(SimpleRequest());
    EXPECT_EQ(r.status, ChatResponse::Status::kFatal) << f.fault;
    EXPECT_EQ(r.attempts, 1) << f.fault;
    EXPECT_EQ(r.http_status, f.status) << f.fault;
    EXPECT_NE(r.error.find(f.says), std::string::npos) << r.error;
    EXPECT_TRUE(c.delays.empty()) << f.fault;
  }
}

TEST(HttpClient, RetriesMalformedBodiesAndTimeouts) {
  MockServer server(Script(R"(
- {fault: malformed}
- {fault: timeout, delay_s: 5}
- reply: {text: "fine"}
)"));
  FakeSleepClient c(server.base_url(), {}, /*timeout_s=*/1.0);
  const auto start = std::chrono::steady_clock::now();
  const ChatResponse r = c.client->Complete(SimpleRequest());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(4));
  ASSERT_EQ(r.status, ChatResponse::Status::kOk) << r.error;
  EXPECT_EQ(r.attempts, 3);
  EXPECT_EQ(c.delays.size(), 2u);
}

TEST(HttpClient, ConnectionErrorsAreRetriedThenReported) {
  int port = 0;
  {
    MockServer server(std::vector<MockReply>{});
    port = server.port();
  }
  RetryPolicy retry;
  retry.max_attempts = 2;
  FakeSleepClient c("http://127.0.0.1:" + std::to_string(port) + "/v1", retry);
  const ChatResponse r = c.client->Complete(SimpleRequest());
  EXPECT_EQ(r.status, ChatResponse::Status::kRetriesExhausted);
  EXPECT_EQ(r.http_status, 0);
  EXPECT_NE(r.error.find("connection"), std::string::npos) << r.error;
  EXPECT_EQ(c.delays.size(), 1u);
}

TEST(HttpClient, SendsTheApiKeyAndPostsToChatCompletions) {
  std::string seen_body;
  MockServer server([&seen_body](const std::string& body) {
    seen_body = body;
    return MakeChatReply("m", "ok", {}, "", true, 1, 1);
  });
  HttpClientOptions o;
  o.base_url = server.base_url() + "/";  // a trailing slash is tolerated
  o.api_key = "sk-test";
  o.max_concurrency = 0;
  auto client = MakeHttpModelClient(o);
  const ChatResponse r = client->Complete(SimpleRequest());
  ASSERT_EQ(r.status, ChatResponse::Status::kOk) << r.error;
  EXPECT_EQ(seen_body, RequestBodyJson(SimpleRequest()));
}

TEST(HttpClient, ConcurrencyLimitHoldsAcrossClients) {
  std::atomic<int> in_flight{0}, most{0};
  MockServer server([&](const std::string&) {
    const int now = ++in_flight;
    int seen = most.load();
    while (now > seen && !most.compare_exchange_weak(seen, now)) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
    --in_flight;
    return MakeChatReply("m", "ok", {}, "", true, 1, 1);
  });
  const std::string root =
      (std::filesystem::temp_directory_path() / ("horti_limit_" + std::to_string(getpid())))
          .string();
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t) {
    threads.emplace_back([&] {
      HttpClientOptions o;
      o.base_url = server.base_url();
      o.max_concurrency = 2;
      o.lock_root = root;
      auto client = MakeHttpModelClient(o);
      for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(client->Complete(SimpleRequest()).status, ChatResponse::Status::kOk);
      }
    });
  }
  for (auto& t : threads) t.join();
  std::filesystem::remove_all(root);
  EXPECT_EQ(most.load(), 2);
}

}  // namespace
}  // namespace horti::agent::vlm
