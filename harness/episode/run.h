#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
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
  size_t run = 0;           // which of ExecuteRuns' parts (0 for ExecuteRun)
  int done = 0, total = 0;  // episodes of this invocation, all its runs together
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

// One of several runs that ExecuteRuns runs together (a sweep's cell).
struct RunPart {
  RunSpec spec;  // every part's `db` must be the same; ExecuteRuns' `jobs` replaces spec.jobs
  // The tasks to run, by id and in this order, each spec.repeats times; empty: the spec's own
  // selection (category, episodes).
  std::vector<std::string> task_ids;
  AgentFactoryMaker make_factory;
};

struct RunsSummary {
  std::vector<RunSummary> runs;  // by part; their wall_s, peak_rss_mib and failed_workers are
                                 // the invocation's
  int failed_workers = 0;
  double wall_s = 0;
  double peak_rss_mib = 0;
};

// The order ExecuteRuns runs the episodes of several runs in. `positions[r]` holds, ascending,
// the positions in run r's selection of the episodes it still has to run; the result lists them
// as (r, index into positions[r]), ordered by position and then by run: the episode at position k
// of every run comes before the one at position k + 1 of any, so that an invocation stopped at
// any point (a spending cap, a kill) leaves every run with the same positions done, give or take
// the episodes that were in flight.
std::vector<std::pair<size_t, size_t>> InterleavedOrder(
    const std::vector<std::vector<int>>& positions);

// ExecuteRun for several runs at once, into one database: validates every part, then plans each
// as ExecuteRun does (finds or creates its run; skips its finished episodes; with spec.resume runs
// again those without a scored outcome and those a killed process left unfinished; without it,
// a part whose every selected episode is finished is an InputError), then runs all the remaining
// episodes from one list in InterleavedOrder: in this process when `jobs` is 1, else in `jobs`
// worker processes that claim them one at a time. A worker builds a world and renderer per env,
// a map (and arm controller) per env and map, and an agent factory per part (make_factory with
// the part's run id) once, when its first episode needs them; it dies with the calling process.
// An episode that ends as cost_cap stops every part: no worker begins another. Progress reports
// count over all parts. Workers are forks: a process that has run episodes itself (jobs 1) holds
// renderer threads its forks lack, so run with workers before that, or from another process. Throws
// InputError for `jobs` outside 1..64 or parts with different databases.
RunsSummary ExecuteRuns(const std::vector<RunPart>& parts, int jobs, const ProgressFn& progress);

}  // namespace horti::episode
