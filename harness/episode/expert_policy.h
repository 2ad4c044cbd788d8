#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "agent/vlm/mock_server.h"
#include "harness/episode/expert_flaws.h"
#include "tasks/suite.h"

namespace horti::episode {

// Plays the expert behind an OpenAI-compatible endpoint, so that the whole VLM path (client,
// agent, HTTP, record/replay) can be run and tested offline: `horti-bench mock-vlm --policy
// expert`. For each chat-completions request it finds the task (the suite task whose prompt the
// first user message contains) and the conversation's executed tool calls, runs them in its own
// world through the same episode runner (so the judge and the early stop match the client's), and
// answers with the expert's next tool call; when the expert is done it answers with
// ask_or_notify_human carrying `completion_marker`. Conversations stay live between requests (up
// to four, each in its own world), so a request that continues one costs only its new calls; any
// other request (a different history, a restarted client) starts a fresh replay. Requests are
// served one at a time.
//
// With `flaws` it is a model of known skill: at each decision (each request; the decision's index
// is the number of tool calls the conversation executed) each flaw is drawn with its probability
// (FlawRng: a function of the seed, the task, the decision index and the kind only) and, when it
// can apply, its call replaces the expert's (FlawPlayer; docs/vlm.md). The expert sees the calls
// the client executed, flawed or not, and plans on from where they left the robot. The reply's
// message text (never the tool call) starts with "[flaw KIND] " when a flaw played. The same
// conversation gets the same answer, byte for byte, whatever the order of requests.
class ExpertPolicy {
 public:
  // `map` is "gt", "noisy" or a map file, as for `run --map`. Throws InputError for invalid
  // `flaws` (FlawOptions::Validate).
  ExpertPolicy(tasks::Suite suite, std::string map, std::string completion_marker,
               std::string model, FlawOptions flaws = {});
  ~ExpertPolicy();
  agent::vlm::MockReply Respond(const std::string& request_body);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::mutex mutex_;
};

}  // namespace horti::episode
