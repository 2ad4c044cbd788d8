#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "agent/agent.h"

namespace horti::agent {

struct HumanAgentOptions {
  // Where tool images are written (created when missing), as step_<NNN>_<tool>.<png|jpg>.
  std::string image_dir = "human_images";
};

// A person drives the episode's tools from a terminal; `in` and `out` are the terminal (injected
// for tests). Begin prints the task and the tools; each Next() reads lines until one is a valid
// command:
//   help                          the tools and their arguments (help NAME: one tool)
//   NAME {json}                   a call with its arguments object, e.g. rotate_robot {"angle": 30,
//                                 "direction": "left", "reasoning": "..."}
//   NAME key=value ...            the same with typed values; quote values with spaces ("...");
//                                 a missing reasoning becomes "human operator"
//   done [message]                declares the task finished
// End of input also declares it finished. Unknown tools, malformed input and arguments that fail
// tools::ValidateArguments are explained and asked again, without counting as a call. After each
// call the result's status and text are printed, and the path of its image when it has one.
class HumanAgent final : public Agent {
 public:
  HumanAgent(std::istream& in, std::ostream& out, HumanAgentOptions options = {});

  void Begin(const EpisodeStart& start) override;
  Turn Next() override;
  void Observe(const ToolCall& call, const Observation& observation) override;
  void Notify(const std::string& message) override;

 private:
  void PrintHelp(const std::string& tool_name) const;

  std::istream& in_;
  std::ostream& out_;
  HumanAgentOptions options_;
  std::vector<tools::ToolSchema> tools_;
  int calls_ = 0;
};

}  // namespace horti::agent
