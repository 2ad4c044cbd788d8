#pragma once

#include <optional>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "core/rng.h"

namespace horti::agent {

struct RandomAgentOptions {
  // Declares the task done (Turn::kDone) after this many tool calls; 0 = never (the runner's
  // step limit ends the episode).
  int max_calls = 0;
};

// A baseline that picks a tool uniformly from the episode's tools and fills every parameter with a
// uniformly random valid value: an enum value, a number within the schema's minimum/maximum (a
// whole number where the parameter is integral or an integer), a short text for free strings.
// Numbers without a maximum are drawn from [minimum, minimum + 640] (pixel coordinates), without a
// minimum from [maximum - 20, maximum], and without either from [-10, 10] (map metres). Seeded from
// EpisodeStart::seed, so an episode replays exactly. Every call passes tools::ValidateArguments.
class RandomAgent final : public Agent {
 public:
  explicit RandomAgent(RandomAgentOptions options = {}) : options_(options) {}

  void Begin(const EpisodeStart& start) override;
  Turn Next() override;
  void Observe(const ToolCall& call, const Observation& observation) override;
  void Notify(const std::string& message) override;

 private:
  RandomAgentOptions options_;
  std::vector<tools::ToolSchema> tools_;
  Rng rng_{0};
  int calls_ = 0;
};

}  // namespace horti::agent
