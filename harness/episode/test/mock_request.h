#pragma once

// Chat-completions requests as the VLM agent sends them, for the tests of the expert's mock
// endpoint (expert_policy_test, expert_flaws_test).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tasks/task.h"

namespace horti::episode::test {

// An executed tool call of the conversation.
struct Call {
  std::string name, arguments;
  bool operator==(const Call& o) const { return name == o.name && arguments == o.arguments; }
};

// The task in the first user message and the executed calls as assistant turns (each followed by
// its tool result).
inline std::string Request(const tasks::Task& task, const std::vector<Call>& history) {
  using nlohmann::json;
  json messages = json::array();
  messages.push_back({{"role", "system"}, {"content", "You drive a greenhouse robot."}});
  messages.push_back({{"role", "user"}, {"content", "Task: " + task.prompt}});
  for (size_t i = 0; i < history.size(); ++i) {
    const std::string id = "call_" + std::to_string(i + 1);
    messages.push_back(
        {{"role", "assistant"},
         {"tool_calls",
          json::array({{{"id", id},
                        {"type", "function"},
                        {"function",
                         {{"name", history[i].name}, {"arguments", history[i].arguments}}}}})}});
    messages.push_back({{"role", "tool"}, {"tool_call_id", id}, {"content", "done"}});
  }
  return json{{"model", "mock"}, {"messages", messages}}.dump();
}

}  // namespace horti::episode::test
