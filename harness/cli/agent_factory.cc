#include "harness/cli/agent_factory.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "agent/random_agent.h"
#include "harness/episode/expert_factory.h"
#include "harness/episode/model_call_store.h"

namespace horti::cli {

std::string VlmConfigJson(const agent::vlm::VlmAgentOptions& o, const std::string& endpoint,
                          const std::string& extra_json) {
  nlohmann::ordered_json j;
  j["base_url"] = endpoint;
  j["model"] = o.model;
  j["prompt"] = o.prompt;
  j["image_detail"] = o.image_detail;
  j["image_format"] = ToString(o.image_format);
  if (o.sampling.temperature) j["temperature"] = *o.sampling.temperature;
  if (o.sampling.top_p) j["top_p"] = *o.sampling.top_p;
  if (o.sampling.seed) j["seed"] = *o.sampling.seed;
  if (o.sampling.max_tokens) j["max_tokens"] = *o.sampling.max_tokens;
  j["episode_token_budget"] = o.episode_token_budget;
  // A replay is a run of its own (its episodes are compared with the recording's).
  j["llm_mode"] = agent::vlm::LlmModeName(o.llm_mode);
  const nlohmann::ordered_json extra = nlohmann::ordered_json::parse(extra_json);
  for (const auto& [key, value] : extra.items()) j[key] = value;
  return j.dump();
}

episode::AgentFactoryMaker MakeBaselineFactoryMaker(AgentKind agent) {
  if (agent == AgentKind::kExpert) {
    return [](int64_t) { return episode::MakeExpertFactory(); };
  }
  HORTI_CHECK(agent == AgentKind::kRandom, "no baseline agent ", ToString(agent));
  return [](int64_t) {
    return episode::AgentFactory([](const episode::EpisodeView&) {
      return std::unique_ptr<agent::Agent>(new agent::RandomAgent());
    });
  };
}

episode::AgentFactoryMaker MakeVlmFactoryMaker(const agent::vlm::VlmAgentOptions& vlm,
                                               const std::string& db, SpendingCap cap) {
  return [vlm, db, cap](int64_t run_id) {
    auto store = std::make_shared<store::Store>(store::Store::Open(db));
    auto cache = std::make_shared<episode::StoreModelCallCache>(*store);
    return episode::AgentFactory([=](const episode::EpisodeView& view) {
      agent::vlm::VlmAgentOptions o = vlm;
      o.repeat_index = view.repeat;
      agent::vlm::VlmAgentHooks hooks;
      hooks.cache = cache.get();
      // Record and replay modes keep their exchanges through the cache; a live run logs every
      // call too, so that any run's requests and responses can be looked at afterwards.
      if (o.llm_mode == agent::vlm::LlmMode::kLive) {
        hooks.on_model_call = [=](const agent::vlm::ModelCallRecord& call) {
          store::ModelCallRecord r;
          r.request_hash = call.response.key;
          r.model = o.model;
          r.request_json = call.canonical_request_json;
          r.response_json = call.response.raw_json;
          r.http_status = call.response.http_status;
          r.latency_ms = call.response.latency_s * 1000.0;
          r.prompt_tokens = call.response.prompt_tokens;
          r.completion_tokens = call.response.completion_tokens;
          if (!r.request_hash.empty()) store->PutModelCall(r);
        };
      }
      if (cap.max_usd > 0) {
        // The spend so far: stored episodes and retried attempts. Episodes in flight, this one and
        // other workers', count with the steps they have stored: every model call so far is in
        // one (the step it answered is committed before the next call is asked).
        hooks.budget_check = [=](const agent::Usage&) -> std::optional<std::string> {
          const double spent = cap.spent(*store, run_id);
          if (spent < cap.max_usd) return std::nullopt;
          char text[256];
          std::snprintf(text, sizeof(text), "%s reached $%.4f (%s %g)", cap.what.c_str(), spent,
                        cap.flag.c_str(), cap.max_usd);
          return std::string(text);
        };
      }
      return std::unique_ptr<agent::Agent>(agent::vlm::MakeVlmAgent(o, hooks).release());
    });
  };
}

}  // namespace horti::cli
