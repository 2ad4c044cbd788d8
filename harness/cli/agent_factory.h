#pragma once

// The agents `run` and `sweep` hand the runner: one factory maker per run (called once per worker
// with the run's id, after the fork).

#include <cstdint>
#include <functional>
#include <string>

#include "agent/vlm/vlm_agent.h"
#include "core/vocabulary.h"
#include "harness/episode/run.h"
#include "harness/store/store.h"

namespace horti::cli {

// The VLM options that change results, as a run's agent configuration (part of the run's key):
// `endpoint` is the server as recorded ("https://api.openai.com/v1"; a sweep's mock model records
// "mock" rather than its port, which changes every time). `extra` keys are appended (a JSON object
// text, "{}" for none).
std::string VlmConfigJson(const agent::vlm::VlmAgentOptions& options, const std::string& endpoint,
                          const std::string& extra_json = "{}");

// A cap on model spending: an episode that would make a model call once `spent` (US dollars, of
// the run `run_id` and whatever else the cap covers) has reached `max_usd` ends as cost_cap.
struct SpendingCap {
  double max_usd = 0;  // 0: no cap
  std::function<double(const store::Store& db, int64_t run_id)> spent;
  std::string what;  // "the run's spend on gpt-4.1", for the message
  std::string flag;  // "--max-cost-usd"
};

// The expert's or the random agent's maker.
episode::AgentFactoryMaker MakeBaselineFactoryMaker(AgentKind agent);

// The VLM agent's maker: one database connection per worker holds its record/replay cache, logs
// every live call and reads the spend for `cap`.
episode::AgentFactoryMaker MakeVlmFactoryMaker(const agent::vlm::VlmAgentOptions& vlm,
                                               const std::string& db, SpendingCap cap);

}  // namespace horti::cli
