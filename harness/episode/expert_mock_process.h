#pragma once

#include <sys/types.h>

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "harness/episode/expert_flaws.h"
#include "tasks/suite.h"

namespace horti::episode {

// What an expert mock model plays (ExpertPolicy's arguments, `mock-vlm --policy expert --flaw`).
struct MockModelSpec {
  tasks::Suite suite;
  std::string map = "gt";  // "gt", "noisy" or a map file, as for `run --map`
  std::string completion_marker;
  std::string model = "mock-vlm";  // the model id it answers as
  FlawOptions flaws;               // none by default: the expert itself
};

// What a mock model served, as its process reports it when stopped.
struct MockModelStats {
  int64_t requests = 0;
  int max_in_flight = 0;  // the most chat-completions requests it was answering at once
};

// The expert behind an OpenAI-compatible endpoint (ExpertPolicy in a MockServer) on 127.0.0.1, in
// a child process of its own, as `mock-vlm --policy expert` serves it: the expert's planning uses
// process-wide state (OMPL's seed) and its own worlds, so it runs beside the episodes, not inside
// one of their processes. The child dies with this process. Not thread-safe.
class MockModelProcess {
 public:
  // Forks the server and waits until it listens. The child is a fork, not an exec: construct it
  // while this process runs no other thread. Throws InternalError when the server fails to start
  // (with its message).
  explicit MockModelProcess(const MockModelSpec& spec);
  ~MockModelProcess();
  MockModelProcess(const MockModelProcess&) = delete;
  MockModelProcess& operator=(const MockModelProcess&) = delete;

  // "http://127.0.0.1:<port>/v1"
  std::string base_url() const;
  // Stops the server and returns what it served (the same on a later call).
  MockModelStats Stop();

 private:
  pid_t pid_ = -1;
  FILE* from_child_ = nullptr;
  int port_ = 0;
  std::optional<MockModelStats> stats_;
};

}  // namespace horti::episode
