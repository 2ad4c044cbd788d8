#pragma once

// A sweep's experiment matrix (`horti-bench sweep MATRIX.yaml`): models x prompt packs x modes x
// maps x envs, plus baseline agents x modes x maps x envs, over one task selection per env, each
// combination a run (a cell) labelled "<name>/<model>/<prompt>/<mode>/<map>" or
// "<name>/<agent>/<mode>/<map>". The format is in docs/sweeps.md.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agent/vlm/vlm_agent.h"
#include "core/vocabulary.h"

namespace horti::episode {

// A mock model the sweep serves itself on the loopback interface (`mock-vlm --policy expert`).
struct SweepMock {
  std::string policy = "expert";
  std::string flaws;  // `mock-vlm --flaw` text (canonical, see SweepChecks), "" for none
  uint64_t seed = 1;  // of the flaws' draws
};

// One entry of `models:`.
struct SweepModel {
  std::string label;
  std::optional<SweepMock> mock;
  // The agent's options: model, base_url ("" for a mock: the sweep sets its server's), api key
  // variable, concurrency, sampling, token budget. The prompt pack is the cell's.
  agent::vlm::VlmAgentOptions vlm;
  int line = 0;  // of the entry in its source
};

// A prompt pack of `prompts:`.
struct SweepPrompt {
  std::string load;  // what LoadPromptPack takes: a built-in name or a file path
  std::string name;  // the pack's name (cell labels use it)
  std::string hash;
  bool few_shot = false;
  std::string completion_marker;
};

// A map of `maps:`.
struct SweepMap {
  std::string spec;   // RunSpec::map: "gt", "noisy" or a file path
  std::string label;  // "gt", "noisy" or the file's name without extension
  MapKind kind = MapKind::kGroundTruth;
};

// One cross product of the matrix (the whole matrix, or one of its `studies:`).
struct SweepStudy {
  std::string name;  // "" when the matrix has no studies
  std::vector<std::string> envs;
  std::map<std::string, std::string> suites;  // env -> suite file; absent: the default suite
  std::vector<int> categories;                // empty: all
  int episodes = 0;                           // the first N selected tasks per env; 0: all
  int episodes_per_category = 0;              // the first N of each selected category; 0: off
  int repeats = 1;
  std::vector<SweepMap> maps;
  std::vector<Mode> modes;
  std::vector<SweepPrompt> prompts;
  std::vector<AgentKind> baselines;
};

struct SweepMatrix {
  std::string source;  // the file
  std::string name;
  std::vector<SweepModel> models;
  std::vector<SweepStudy> studies;  // one, named "", when the file has no `studies:`
  uint64_t seed = 1;
  SupervisorKind supervisor = SupervisorKind::kJudge;
  int early_stop = 9;
  double max_cost_usd = 0;  // over the whole sweep; 0: no cap
  int jobs = 1;
  // What a dry run reports instead of refusing (a missing API key).
  std::vector<std::string> warnings;
};

// What parsing checks against the outside world.
struct SweepChecks {
  // Whether the price table prices `model`: asked, under a cost cap, for every model that is not
  // a mock (a mock costs 0 unless priced). Unset: every model is priced.
  std::function<bool(const std::string& model)> priced;
  // The canonical text of a mock's `flaws` (what FlawsText(ParseFlaws(text, seed)) gives: kinds
  // in a fixed order, none at 0), so that the same flaws written two ways are the same runs;
  // throws InputError for text a mock cannot play. Unset: the text as written.
  std::function<std::string(const std::string& flaws, uint64_t seed)> canonical_flaws;
  std::function<const char*(const char*)> getenv;  // unset: std::getenv
  // A missing API key variable is an error; false (a dry run): a warning in `warnings`.
  bool require_api_keys = true;
};

// Parses a matrix; `source` names it in every error, and relative paths in it (prompt pack,
// suite and map files) are relative to its directory. `models_override`, when given, is YAML
// text of a `models:` list that replaces the file's (`sweep --models`; source "--models", paths
// relative to the working directory). Throws InputError "<source>: <field>: <problem> (line N)"
// for an unknown key, env, mode, prompt pack, map or agent, a missing or empty list, a duplicate
// label, prompt name or study name, a model without a price under a cost cap, an unset API key
// variable, a task selection that selects nothing, or a cell that two studies both define.
SweepMatrix ParseSweepMatrix(const std::string& yaml_text, const std::string& source,
                             const SweepChecks& checks,
                             const std::optional<std::string>& models_override = std::nullopt);
SweepMatrix LoadSweepMatrix(const std::string& path, const SweepChecks& checks,
                            const std::optional<std::string>& models_override = std::nullopt);

// One cell: one run of the sweep.
struct SweepCell {
  std::string label;  // "<name>/<model>/<prompt>/<mode>/<map>" or "<name>/<agent>/<mode>/<map>"
  std::string study;
  std::string env;
  std::string suite_file;  // "" for the env's default suite
  AgentKind agent = AgentKind::kVlm;
  int model = -1;      // index into SweepMatrix::models for a VLM cell
  SweepPrompt prompt;  // a VLM cell's
  Mode mode = Mode::kRobotCentric;
  SweepMap map;
  // The tasks, in suite order: the same for every cell of the study on this env.
  std::vector<std::string> task_ids;
  int repeats = 1;
  int episodes() const { return static_cast<int>(task_ids.size()) * repeats; }
};

// The matrix's cells, in order: per study, model cells (model, prompt, mode, map, env), then
// baseline cells (agent, mode, map, env). Loads the suites to select the tasks.
std::vector<SweepCell> ExpandSweep(const SweepMatrix& matrix);

// The matrix as canonical JSON: everything that defines its cells and their runs, with prompt
// packs, suites and map files by content hash; not `jobs`, `max_cost_usd`, API key variables or
// concurrency limits, which may change between invocations without changing a result.
std::string CanonicalSweepJson(const SweepMatrix& matrix);

// What differs between two canonical JSON texts, in words, e.g. "models 'gpt-4.1': temperature
// changed; studies 'noisy': envs changed"; "" when nothing does.
std::string DescribeSweepChange(const std::string& old_json, const std::string& new_json);

}  // namespace horti::episode
