#include "agent/vlm/vlm_agent.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "agent/vlm/mock_server.h"
#include "core/error.h"
#include "harness/tools/tool_schema.h"

namespace horti::agent::vlm {
namespace {

using nlohmann::ordered_json;

EpisodeStart Start(const std::string& mode = "polar") {
  EpisodeStart s;
  s.task_id = "t1";
  s.env = "complex_poly";
  s.task_prompt = "Take a photo of a ripe tomato.";
  s.mode = ParseMode(mode, "test");
  for (const std::string& name : tools::ModeToolNames(s.mode)) {
    s.tools.push_back(*tools::FindToolSchema(name));
  }
  s.seed = 3;
  return s;
}

Image TinyImage(uint8_t marker) { return {"image/jpeg", 2, 1, {0xff, 0xd8, marker}}; }

VlmAgentOptions Options(const std::string& base_url) {
  VlmAgentOptions o;
  o.base_url = base_url;
  o.model = "mock-vlm";
  o.max_concurrency = 0;
  o.timeout_s = 5;
  o.sampling.temperature = 0;
  return o;
}

VlmAgentHooks Hooks(ModelCallCache* cache = nullptr) {
  VlmAgentHooks h;
  h.cache = cache;
  h.environment.sleep = [](double) {};
  h.getenv = [](const char*) -> const char* { return nullptr; };
  return h;
}

// A fixed observation for every tool: image tools return an image whose last byte counts calls.
Observation Result(const ToolCall& call, int step) {
  Observation o;
  o.status = StepStatus::kOk;
  o.text = call.name + " done (step " + std::to_string(step) + ")";
  if (call.name.rfind("capture", 0) == 0 || call.name.rfind("get_", 0) == 0) {
    o.image = TinyImage(static_cast<uint8_t>(step));
  }
  return o;
}

// Drives `agent` until it stops; Observes every call. Returns the turns.
std::vector<Turn> RunEpisode(Agent& agent, int max_turns = 20) {
  std::vector<Turn> turns;
  agent.Begin(Start());
  int steps = 0;
  for (int i = 0; i < max_turns; ++i) {
    Turn t = agent.Next();
    turns.push_back(t);
    if (t.kind == Turn::Kind::kToolCall) {
      agent.Observe(t.call, Result(t.call, ++steps));
    } else if (t.kind != Turn::Kind::kNoToolCall) {
      break;
    }
  }
  return turns;
}

const char* kScript = R"(
- reply:
    tool_calls:
      - {name: get_occupancy_map_with_objects, arguments: {reasoning: "find the tomatoes"}}
- reply: {text: "I will now drive to the tomato plant."}
- reply:
    text: "Two at once."
    tool_calls:
      - {id: "", name: capture_front_camera_with_potential_actions, arguments_as_object: true,
         arguments: {reasoning: "look ahead"}}
      - {name: rotate_robot, arguments: {angle: 30, direction: left, reasoning: "turn"}}
- reply:
    tool_calls:
      - {name: fly_to_the_moon, arguments: {reasoning: "why not"}}
- reply:
    tool_calls:
      - {name: execute_action_id, arguments: "{\"action_id\": 2, \"reasoning\": \"close"}
- reply:
    tool_calls:
      - name: ask_or_notify_human
        arguments: {reasoning: "all done", message: "TASK COMPLETE: photographed one ripe tomato"}
)";

std::string Pretty(const std::string& body) { return ordered_json::parse(body).dump(2) + "\n"; }

void ExpectMatchesGolden(const std::string& actual, const std::string& name) {
  const std::string path = std::string(HORTI_SOURCE_DIR) + "/agent/vlm/test/golden/" + name;
  const char* update = std::getenv("HORTI_UPDATE_GOLDENS");
  if (update && std::string(update) == "1") {
    std::ofstream(path, std::ios::binary) << actual;
    GTEST_SKIP() << "rewrote " << path;
  }
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path << " is missing; run with HORTI_UPDATE_GOLDENS=1 to write it";
  std::stringstream expected;
  expected << in.rdbuf();
  EXPECT_EQ(actual, expected.str())
      << "request body differs from " << path << " (HORTI_UPDATE_GOLDENS=1 regenerates it)";
}

TEST(VlmAgent, ScriptedExchange) {
  MockServer server(ParseMockScript(kScript, "script"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  const std::vector<Turn> turns = RunEpisode(*agent);
  ASSERT_EQ(turns.size(), 7u);
  EXPECT_EQ(turns[0].kind, Turn::Kind::kToolCall);
  EXPECT_EQ(turns[0].call.name, "get_occupancy_map_with_objects");
  EXPECT_EQ(turns[0].call.id, "call_0_0");  // the script's own id
  EXPECT_EQ(turns[0].call.reasoning, "find the tomatoes");
  EXPECT_EQ(turns[0].usage.prompt_tokens, 100);
  EXPECT_EQ(turns[0].usage.model_calls, 1);
  EXPECT_EQ(turns[1].kind, Turn::Kind::kNoToolCall);
  EXPECT_EQ(turns[1].message, "I will now drive to the tomato plant.");
  // Two calls in one reply: the first is run; its missing id is synthesised per episode.
  EXPECT_EQ(turns[2].kind, Turn::Kind::kToolCall);
  EXPECT_EQ(turns[2].call.name, "capture_front_camera_with_potential_actions");
  EXPECT_EQ(turns[2].call.id, "call_2_0");
  EXPECT_EQ(turns[2].call.arguments_json, R"({"reasoning":"look ahead"})");
  // An unknown tool and broken arguments go to the runner as calls.
  EXPECT_EQ(turns[3].kind, Turn::Kind::kToolCall);
  EXPECT_EQ(turns[3].call.name, "fly_to_the_moon");
  EXPECT_EQ(turns[4].kind, Turn::Kind::kToolCall);
  EXPECT_EQ(turns[4].call.arguments_json, R"({"action_id": 2, "reasoning": "close)");
  EXPECT_EQ(turns[4].call.reasoning, "");
  EXPECT_EQ(turns[5].call.name, "ask_or_notify_human");
  EXPECT_EQ(turns[6].kind, Turn::Kind::kDone);
  EXPECT_EQ(turns[6].message, "TASK COMPLETE: photographed one ripe tomato");
  EXPECT_EQ(agent->episode_usage().model_calls, 6);
  EXPECT_EQ(agent->episode_usage().prompt_tokens, 600);

  const std::vector<std::string> requests = server.requests();
  ASSERT_EQ(requests.size(), 6u);
  ExpectMatchesGolden(Pretty(requests.back()), "scripted_exchange_last_request.json");
}

// Every request holds at most one image, the latest; the older ones are stubs.
TEST(VlmAgent, KeepsOnlyTheLatestImage) {
  MockServer server(ParseMockScript(kScript, "script"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  RunEpisode(*agent);
  const std::vector<std::string> requests = server.requests();
  for (size_t i = 0; i < requests.size(); ++i) {
    const ordered_json body = ordered_json::parse(requests[i]);
    int images = 0;
    for (const auto& m : body["messages"]) {
      if (!m["content"].is_array()) continue;
      for (const auto& part : m["content"]) images += part["type"] == "image_url";
    }
    EXPECT_EQ(images, i == 0 ? 0 : 1) << "request " << i;
  }
  const ordered_json last = ordered_json::parse(requests.back());
  bool stub = false;
  for (const auto& m : last["messages"]) {
    stub |= m["content"].is_string() && m["content"] == "[image from step 1 omitted]";
  }
  EXPECT_TRUE(stub);
  // The kept image is step 2's (the second capture), and only its data is sent.
  EXPECT_NE(requests.back().find("data:image/jpeg;base64,/9gC"), std::string::npos);
}

// Every assistant tool call id is answered by a tool message before the next user or assistant
// message, in every request.
TEST(VlmAgent, AnswersEveryToolCall) {
  MockServer server(ParseMockScript(kScript, "script"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  RunEpisode(*agent);
  for (const std::string& request : server.requests()) {
    const ordered_json messages = ordered_json::parse(request)["messages"];
    for (size_t i = 0; i < messages.size(); ++i) {
      if (messages[i]["role"] != "assistant" || !messages[i].contains("tool_calls")) continue;
      size_t j = i + 1;
      for (const auto& call : messages[i]["tool_calls"]) {
        ASSERT_LT(j, messages.size());
        EXPECT_EQ(messages[j]["role"], "tool");
        EXPECT_EQ(messages[j]["tool_call_id"], call["id"]);
        ++j;
      }
    }
  }
  const ordered_json messages = ordered_json::parse(server.requests().back())["messages"];
  bool synthetic = false;
  for (const auto& m : messages) {
    synthetic |= m["role"] == "tool" && m["content"].get<std::string>().rfind(
                                            "not executed: one tool call per step", 0) == 0;
  }
  EXPECT_TRUE(synthetic);
}

TEST(VlmAgent, NudgesAfterAReplyWithoutToolCall) {
  MockServer server(ParseMockScript(kScript, "script"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  RunEpisode(*agent);
  const ordered_json messages = ordered_json::parse(server.requests()[2])["messages"];
  const auto& nudge = messages.back();
  EXPECT_EQ(nudge["role"], "user");
  EXPECT_NE(nudge["content"].get<std::string>().find("did not call a tool"), std::string::npos);
}

// The system message follows the episode's map: the detector's caveats only on a noisy map.
TEST(VlmAgent, SystemMessageFollowsTheMapKind) {
  for (const MapKind map : {MapKind::kGroundTruth, MapKind::kNoisy}) {
    MockServer server(ParseMockScript("- reply: {text: \"ok\"}\n", "script"));
    auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
    EpisodeStart start = Start("robot_centric");
    start.map = map;
    agent->Begin(start);
    agent->Next();
    const std::string system =
        ordered_json::parse(server.requests().at(0))["messages"][0]["content"].get<std::string>();
    EXPECT_EQ(system, LoadPromptPack("zero_shot").SystemMessage("robot_centric", ToString(map)));
    EXPECT_EQ(system.find("mislabelled") != std::string::npos, map == MapKind::kNoisy);
  }
}

TEST(VlmAgent, SkipNoticeAndInterruptedCalls) {
  MockServer server(ParseMockScript(R"(
- reply: {tool_calls: [{name: capture_front_camera_with_potential_actions, arguments: {reasoning: a}}]}
- reply: {tool_calls: [{name: rotate_robot, arguments: {angle: 30, direction: left, reasoning: b}}]}
- reply: {text: "ok"}
)",
                                    "script"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  agent->Begin(Start());
  Turn t = agent->Next();
  // A notice while a call is pending waits until the call is answered.
  agent->Notify("Skipped: photograph the eggplant.");
  agent->Observe(t.call, Result(t.call, 1));
  t = agent->Next();
  // The runner cuts in without answering: the next request still answers the call.
  agent->Next();
  const ordered_json second = ordered_json::parse(server.requests()[1])["messages"];
  EXPECT_EQ(second[second.size() - 1]["role"], "user");
  EXPECT_NE(second[second.size() - 1]["content"].get<std::string>().find(
                "Skipped: photograph the eggplant."),
            std::string::npos);
  EXPECT_EQ(second[second.size() - 2]["content"][1]["type"], "image_url");
  EXPECT_EQ(second[second.size() - 3]["role"], "tool");
  const ordered_json third = ordered_json::parse(server.requests()[2])["messages"];
  EXPECT_EQ(third.back()["role"], "tool");
  EXPECT_EQ(third.back()["tool_call_id"], t.call.id);
  EXPECT_EQ(third.back()["content"], "not executed: the episode runner interrupted this call");
}

TEST(VlmAgent, CompletionNeedsTheMarkerAndAnOkResult) {
  MockServer server(ParseMockScript(R"(
- reply: {tool_calls: [{name: ask_or_notify_human, arguments: {reasoning: a, message: "Is this the right plant?"}}]}
- reply: {tool_calls: [{name: ask_or_notify_human, arguments: {reasoning: b, message: "TASK COMPLETE"}}]}
- reply: {tool_calls: [{name: ask_or_notify_human, arguments: {reasoning: c, message: "  TASK COMPLETE now"}}]}
)",
                                    "script"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  agent->Begin(Start());
  Turn t = agent->Next();
  agent->Observe(t.call, {StepStatus::kOk, "The operator says: yes.", std::nullopt});
  t = agent->Next();
  EXPECT_EQ(t.kind, Turn::Kind::kToolCall);
  agent->Observe(t.call, {StepStatus::kInvalidArguments, "bad", std::nullopt});
  t = agent->Next();
  EXPECT_EQ(t.kind, Turn::Kind::kToolCall);
  agent->Observe(t.call, {StepStatus::kOk, "noted", std::nullopt});
  t = agent->Next();
  EXPECT_EQ(t.kind, Turn::Kind::kDone);
  EXPECT_EQ(t.message, "TASK COMPLETE now");
  EXPECT_EQ(server.requests().size(), 3u);
}

TEST(VlmAgent, StopsCleanlyOnTokenBudgetAndCostHook) {
  MockServer server(ParseMockScript(R"(
- reply: {tool_calls: [{name: capture_tip_camera_image, arguments: {reasoning: a}}]}
- reply: {tool_calls: [{name: capture_tip_camera_image, arguments: {reasoning: b}}]}
- reply: {tool_calls: [{name: capture_tip_camera_image, arguments: {reasoning: c}}]}
)",
                                    "script"));
  VlmAgentOptions o = Options(server.base_url());
  o.episode_token_budget = 150;  // each reply uses 100 + 20
  auto agent = MakeVlmAgent(o, Hooks());
  const std::vector<Turn> turns = RunEpisode(*agent);
  ASSERT_EQ(turns.size(), 3u);
  EXPECT_EQ(turns[2].kind, Turn::Kind::kBudgetExhausted);
  EXPECT_NE(turns[2].message.find("150"), std::string::npos) << turns[2].message;
  EXPECT_EQ(server.requests().size(), 2u);

  VlmAgentHooks hooks = Hooks();
  std::vector<int64_t> seen;
  hooks.budget_check = [&seen](const Usage& u) -> std::optional<std::string> {
    seen.push_back(u.prompt_tokens);
    if (u.model_calls >= 1) return "max cost of 0.01 USD reached";
    return std::nullopt;
  };
  auto capped = MakeVlmAgent(Options(server.base_url()), hooks);
  const std::vector<Turn> capped_turns = RunEpisode(*capped);
  ASSERT_EQ(capped_turns.size(), 2u);
  EXPECT_EQ(capped_turns[1].kind, Turn::Kind::kRunBudgetReached);
  EXPECT_EQ(capped_turns[1].message, "max cost of 0.01 USD reached");
  EXPECT_EQ(seen, (std::vector<int64_t>{0, 100}));
}

TEST(VlmAgent, FatalServerErrorsAreInfraErrors) {
  MockServer server(ParseMockScript("- {fault: insufficient_quota}\n- reply: {text: x}\n", "s"));
  auto agent = MakeVlmAgent(Options(server.base_url()), Hooks());
  agent->Begin(Start());
  const Turn t = agent->Next();
  EXPECT_EQ(t.kind, Turn::Kind::kInfraError);
  EXPECT_NE(t.message.find("insufficient_quota"), std::string::npos) << t.message;
  EXPECT_EQ(agent->Next().kind, Turn::Kind::kInfraError);
  EXPECT_EQ(server.requests().size(), 1u);
}

TEST(VlmAgent, RecordThenReplayGivesIdenticalTurnsOffline) {
  InMemoryModelCallCache cache;
  std::vector<Turn> recorded;
  std::string base_url;
  {
    MockServer server(ParseMockScript(kScript, "script"));
    base_url = server.base_url();
    VlmAgentOptions o = Options(base_url);
    o.llm_mode = LlmMode::kRecord;
    std::vector<ModelCallRecord> calls;
    VlmAgentHooks hooks = Hooks(&cache);
    hooks.on_model_call = [&calls](const ModelCallRecord& r) { calls.push_back(r); };
    auto agent = MakeVlmAgent(o, hooks);
    recorded = RunEpisode(*agent);
    EXPECT_EQ(cache.entries().size(), 6u);
    ASSERT_EQ(calls.size(), 6u);
    EXPECT_EQ(calls[0].response.key.size(), 64u);
    EXPECT_FALSE(calls[0].response.from_record);
  }  // the server is gone: replay must not need it
  VlmAgentOptions o = Options(base_url);
  o.llm_mode = LlmMode::kReplay;
  auto agent = MakeVlmAgent(o, Hooks(&cache));
  const std::vector<Turn> replayed = RunEpisode(*agent);
  ASSERT_EQ(replayed.size(), recorded.size());
  for (size_t i = 0; i < recorded.size(); ++i) {
    EXPECT_EQ(replayed[i].kind, recorded[i].kind) << i;
    EXPECT_EQ(replayed[i].message, recorded[i].message) << i;
    EXPECT_EQ(replayed[i].call.id, recorded[i].call.id) << i;
    EXPECT_EQ(replayed[i].call.name, recorded[i].call.name) << i;
    EXPECT_EQ(replayed[i].call.arguments_json, recorded[i].call.arguments_json) << i;
    EXPECT_EQ(replayed[i].call.reasoning, recorded[i].call.reasoning) << i;
    EXPECT_EQ(replayed[i].usage.prompt_tokens, recorded[i].usage.prompt_tokens) << i;
    EXPECT_EQ(replayed[i].usage.completion_tokens, recorded[i].usage.completion_tokens) << i;
  }

  // Another repetition of the episode is a different key: a miss, reported with the key.
  o.repeat_index = 1;
  auto other = MakeVlmAgent(o, Hooks(&cache));
  other->Begin(Start());
  const Turn miss = other->Next();
  EXPECT_EQ(miss.kind, Turn::Kind::kInfraError);
  EXPECT_NE(miss.message.find("replay: no recorded response for request key "), std::string::npos)
      << miss.message;
}

TEST(VlmAgent, RecordMissingAsksOnlyForWhatIsMissing) {
  InMemoryModelCallCache cache;
  MockServer server(ParseMockScript(kScript, "script"));
  VlmAgentOptions o = Options(server.base_url());
  o.llm_mode = LlmMode::kRecordMissing;
  auto first = MakeVlmAgent(o, Hooks(&cache));
  RunEpisode(*first);
  EXPECT_EQ(server.requests().size(), 6u);
  auto second = MakeVlmAgent(o, Hooks(&cache));
  RunEpisode(*second);
  EXPECT_EQ(server.requests().size(), 6u);
}

TEST(VlmAgentOptions, ValidateNamesTheFlag) {
  VlmAgentOptions o;
  o.sampling.temperature = 3;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--temperature"), std::string::npos) << e.what();
  }
  o = {};
  o.image_detail = "ultra";
  EXPECT_THROW(o.Validate(), InputError);
  o = {};
  o.base_url = "localhost:8000";
  EXPECT_THROW(o.Validate(), InputError);
  o = {};
  o.llm_mode = LlmMode::kReplay;
  EXPECT_THROW(MakeVlmAgent(o, Hooks()), InputError);  // replay without a record
}

TEST(ResolveEndpoint, FollowsTheOpenAiEnvironment) {
  VlmAgentOptions o;
  auto env = [](const char* name) -> const char* {
    if (std::string(name) == "OPENAI_BASE_URL") return "http://127.0.0.1:9/v1";
    if (std::string(name) == "MY_KEY") return "sk-mine";
    return nullptr;
  };
  ResolvedEndpoint e = ResolveEndpoint(o, env);
  EXPECT_EQ(e.base_url, "http://127.0.0.1:9/v1");
  EXPECT_EQ(e.api_key, "");
  o.api_key_env = "MY_KEY";
  EXPECT_EQ(ResolveEndpoint(o, env).api_key, "sk-mine");
  // The OpenAI endpoint without a key is an error naming the variable.
  VlmAgentOptions openai;
  try {
    ResolveEndpoint(openai, [](const char*) -> const char* { return nullptr; });
    FAIL() << "no error";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("OPENAI_API_KEY"), std::string::npos);
  }
}

}  // namespace
}  // namespace horti::agent::vlm
