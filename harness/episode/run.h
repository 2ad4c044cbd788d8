#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "harness/episode/episode_runner.h"
#include "tasks/suite.h"

namespace horti::episode {

// Everything that defines a benchmark run (what `horti-bench run` takes).
struct RunSpec {
  std::string env = "complex_poly";
  std::string suite_file;  // empty: the env's default suite (tasks/suites/<env>.json)
  AgentKind agent = AgentKind::kExpert;
  std::string model;        // VLM model name (empty for other agents)
  std::string prompt_pack;  // VLM prompt pack name and hash
  std::string prompt_pack_hash;
  bool few_shot = false;
  std::string agent_config_json = "{}";  // agent options that change results (sampling, ...)
  // The user's name for this variant (`run --label`): free text, part of the run's identity.
  std::string label;
  // ToString(MapKind::kGroundTruth), ToString(MapKind::kNoisy) (the env's shipped map) or a map
  // file (a noisy map), as for `run --map`.
  std::string map = "gt";
  std::optional<int> category;  // only this category
  int episodes = 0;             // the first N episodes of the selection; 0: all
  int repeats = 1;
  int jobs = 1;
  uint64_t seed = 1;
  std::string db = "results.sqlite";
  bool resume = false;
  RunnerOptions runner;
  // Throws InputError naming the flag for a bad value.
  void Validate() const;
};

// Throws InputError naming `where` unless `label` is a usable run label: at most 120 characters,
// no control characters, no leading or trailing space, not a plain number (compare takes numbers
// for run ids). "" (no label) is fine.
void ValidateRunLabel(const std::string& label, const std::string& where);

// The run's configuration in one line, as `run` prints it: "agent expert, mode robot_centric,
// map gt, supervisor judge, early stop after 9 calls".
std::string RunConfigLine(const RunSpec& spec);

// The directory holding tasks/suites and maps (the source tree by default; HORTI_DATA_DIR
// overrides it).
std::string DataDir();
// The suite a run uses: `spec.suite_file`, or the env's default suite.
tasks::Suite LoadRunSuite(const RunSpec& spec);

// Progress of a run, for the caller to display.
struct RunProgress {
  int done = 0, total = 0;  // episodes of this invocation
  std::string task_id;
  int repeat = 0;
  std::string termination;
  int tool_calls = 0;
  double elapsed_s = 0;
};
using ProgressFn = std::function<void(const RunProgress&)>;

struct RunSummary {
  int64_t run_id = 0;
  int selected = 0;      // episodes the spec selects
  int already_done = 0;  // finished before (resume)
  int ran = 0;           // finished by this invocation
  int retried = 0;       // of those planned now, how many had ended in a fault (resume)
  int unfinished = 0;    // begun but not finished (a worker died)
  int cost_capped = 0;   // ended as cost_cap: the run's spending cap was reached
  int not_begun = 0;     // never begun, because the spending cap was reached
  int failed_workers = 0;
  double wall_s = 0;
  double peak_rss_mib = 0;  // the largest resident set of a worker (of this process for --jobs 1)
};

// Creates an agent factory for one worker of run `run_id` (called once per worker process, after
// the fork).
using AgentFactoryMaker = std::function<AgentFactory(int64_t run_id)>;

// Runs the selected episodes of the spec into the results database: finds or creates the run
// (same spec but for the selection of episodes, same run: another selection extends it with the
// episodes it has not finished, and --resume also runs again those that ended without a scored
// outcome; without --resume, a selection whose every episode the run has finished is an
// InputError), then runs the remaining episodes in order, or in `jobs` worker processes that
// each build their own world, renderer and map and claim episodes one at a time. Every step is
// committed as it happens; on resume, an episode a killed process left unfinished restarts from
// scratch, and so does one without a scored outcome (infra_error, sim_error, cost_cap; the
// attempt is kept in retried_attempts). An episode that ends as cost_cap (the run's spending cap)
// stops the run: no worker begins another. Episode i of a task has seed Derive(spec.seed,
// task_id/repeat), whatever the number of workers.
RunSummary ExecuteRun(const RunSpec& spec, const AgentFactoryMaker& make_factory,
                      const ProgressFn& progress);

}  // namespace horti::episode
