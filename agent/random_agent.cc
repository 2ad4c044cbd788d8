#include "agent/random_agent.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace horti::agent {
namespace {

using tools::ParamSpec;

nlohmann::ordered_json RandomValue(const ParamSpec& p, Rng& rng) {
  if (!p.enum_values.empty()) {
    return p.enum_values[rng.UniformInt(0, static_cast<int>(p.enum_values.size()) - 1)];
  }
  if (p.type == ParamSpec::Type::kString) {
    if (p.name == "reasoning") return "random baseline: no reasoning";
    if (p.name == "object_name") return "";
    return "random message " + std::to_string(rng.UniformInt(0, 9999));
  }
  const double lo = p.minimum.value_or(p.maximum ? *p.maximum - 20 : -10);
  const double hi = p.maximum.value_or(p.minimum ? *p.minimum + 640 : 10);
  if (p.integral || p.type == ParamSpec::Type::kInteger) {
    const int ilo = static_cast<int>(std::ceil(lo));
    const int ihi = static_cast<int>(std::floor(hi));
    return rng.UniformInt(ilo, ihi);
  }
  // Two decimals keep the arguments readable; rounding stays inside [lo, hi].
  const double v = std::round(rng.Uniform(lo, hi) * 100) / 100;
  return std::clamp(v, lo, hi);
}

}  // namespace

void RandomAgent::Begin(const EpisodeStart& start) {
  HORTI_CHECK(!start.tools.empty(), "an episode needs tools");
  tools_ = start.tools;
  rng_ = Rng::Derive(start.seed, "random_agent");
  calls_ = 0;
}

Turn RandomAgent::Next() {
  Turn turn;
  if (options_.max_calls > 0 && calls_ >= options_.max_calls) {
    turn.kind = Turn::Kind::kDone;
    turn.message = "random agent: made its " + std::to_string(options_.max_calls) + " calls";
    return turn;
  }
  const tools::ToolSchema& tool = tools_[rng_.UniformInt(0, static_cast<int>(tools_.size()) - 1)];
  nlohmann::ordered_json args = nlohmann::ordered_json::object();
  for (const ParamSpec& p : tool.params) args[p.name] = RandomValue(p, rng_);
  ++calls_;
  turn.call.id = "random_" + std::to_string(calls_);
  turn.call.name = tool.name;
  turn.call.arguments_json = args.dump();
  if (args.contains("reasoning")) turn.call.reasoning = args["reasoning"].get<std::string>();
  return turn;
}

void RandomAgent::Observe(const ToolCall&, const Observation&) {}

void RandomAgent::Notify(const std::string&) {}

}  // namespace horti::agent
