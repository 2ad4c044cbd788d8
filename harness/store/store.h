#pragma once

// The results database: one SQLite file (WAL journal) holding runs, episodes, subgoals, steps,
// captures, blobs and recorded model calls. The episode runner writes it as an episode happens;
// metrics and reports read only it. The schema, every table and column, is in
// harness/store/SCHEMA.md.
//
// Durability: every write method commits its own transaction before returning, so a process that
// is killed (even with SIGKILL) loses at most the call in flight; the file stays consistent.
// Concurrency: several processes (`--jobs N`) may open the same file and write at once; writers
// queue on SQLite's lock (busy timeout 60 s). A Store object is not thread-safe: use one per
// thread or process.
// Errors: a file that is not a SQLite database, is corrupt, or holds another schema throws
// InputError naming the file, and nothing in it is changed. Misuse by the caller (an unknown
// episode id, finishing an episode twice) throws InternalError.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/vocabulary.h"

namespace horti::store {

// The schema version this build writes (PRAGMA user_version and meta.schema_version).
inline constexpr int kSchemaVersion = 5;

// What defines a run, plus its provenance. Episodes of the same run share all of it.
struct RunRecord {
  std::string source = "horti-bench";  // who produced the episodes ("authors-release" on import)
  std::string agent;                   // ToString(AgentKind)
  std::string model;                   // the VLM's model name; empty for agents without one
  std::string prompt_pack;             // prompt pack name; empty when none
  std::string prompt_pack_hash;        // SHA-256 hex of the pack's files
  // The stored names: ToString(Mode) (imports may hold "v1", a mode horti-bench does not serve)
  // and ToString(MapKind).
  std::string mode;
  std::string map;
  bool few_shot = false;           // the prompt includes demonstrations
  std::vector<std::string> envs;   // env names in the run, e.g. {"complex_poly", "mono"}
  std::string suite_hash;          // SHA-256 hex of the task suite
  uint64_t seed = 0;               // the run's base seed
  std::string config_json = "{}";  // the complete run configuration, canonical JSON
  // The user's name for the variant (`run --label`), free text; part of the run's key, so the
  // same configuration under two labels is two runs (an A/A comparison, say).
  std::string label;
  // Provenance, recorded when the run is created and not part of its key.
  std::string git_commit;
  std::string mujoco_version;
};

// A deterministic key of everything in `record` that defines the run (all fields except
// git_commit and mujoco_version): SHA-256 hex of a canonical JSON text.
std::string RunKey(const RunRecord& record);

struct RunRow {
  int64_t id = 0;
  std::string run_key;
  RunRecord record;
  std::string created_at;  // UTC, ISO 8601 ("2025-10-02T13:54:26Z"); never used by metrics
};

// FindOrCreateRun's answer: the stored run, and whether this call created it. On resume the
// stored record's git_commit may differ from the caller's: comparing them is the caller's choice.
struct RunHandle {
  RunRow run;
  bool created = false;
};

// An episode as it starts. Key: (run_id, task_id, repeat).
struct EpisodeRecord {
  int64_t run_id = 0;
  std::string task_id;
  std::string env;
  int category = 0;  // 0..3: single plant-single target, single-multiple, multiple-single,
                     // multiple-multiple
  int repeat = 0;    // 0-based repetition of the task within the run
  uint64_t seed = 0;
  std::string prompt;
  std::string subgoals_json = "[]";  // the task's subgoals as the suite defines them
  std::string suite_hash;
  std::string operator_name;      // the person who drove (human agent) or supervised the episode
  std::string extra_json = "{}";  // source-specific fields (an import keeps the original record)
};

// How an episode ended, written once by FinishEpisode (stored in the episode's row).
struct OutcomeRecord {
  Termination termination = Termination::kSuccess;
  bool success = false;
  double completion = 0;  // fraction of subgoals achieved, 0..1
  int tool_calls = 0;
  double traveled_m = 0;  // distance the base drove (turns in place add nothing)
  // The shortest path that achieves the episode's navigation subgoals (SPL's shortest
  // reference); nullopt when none was computed or none exists.
  std::optional<double> shortest_m;
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
  // Total tokens; 0 means prompt_tokens + completion_tokens. Larger when only the total is known
  // (the authors' release records only totals).
  int64_t total_tokens = 0;
  double wall_s = 0;
  std::string error;  // what went wrong for infra/sim errors; empty otherwise
};

// An episode's attempt that was begun again: it ended without a scored outcome (infra_error,
// sim_error, cost_cap) or never ended (its process was killed: termination nullopt, stored as
// "unfinished", with the tool calls and tokens of its stored steps).
struct RetriedAttempt {
  std::string task_id;
  int repeat = 0;
  std::optional<Termination> termination;
  std::string error;
  int tool_calls = 0;
  int64_t prompt_tokens = 0, completion_tokens = 0;  // what the attempt spent
  std::string started_at, finished_at, retried_at;   // UTC
};

struct EpisodeKey {
  std::string task_id;
  int repeat = 0;
  bool operator<(const EpisodeKey& other) const {
    return task_id != other.task_id ? task_id < other.task_id : repeat < other.repeat;
  }
  bool operator==(const EpisodeKey& other) const = default;
};

struct SubgoalRecord {
  int index = 0;     // 0-based, in the task's order
  std::string kind;  // e.g. "navigation", "active_vision"
  std::string description;
};

// One step as stored: a tool call (or a reply without one) and its result.
struct StepRow {
  int64_t episode_id = 0;
  int index = 0;  // 0-based step number within the episode
  std::string tool;
  std::string arguments_json;
  std::string reasoning;
  StepStatus status = StepStatus::kOk;
  std::string result_text;
  bool ok = false;
  double latency_ms = 0;                             // wall time of the tool call
  double x_m = 0, y_m = 0, yaw_deg = 0;              // base pose in the world frame after the call
  double traveled_m = 0;                             // cumulative distance driven after the call
  int64_t prompt_tokens = 0, completion_tokens = 0;  // of the model call(s) behind this step
};

struct SubgoalRow {
  SubgoalRecord subgoal;
  SubgoalStatus state = SubgoalStatus::kPending;
  std::optional<int> step;  // the step that achieved or skipped it
};

struct CaptureRow {
  int step = 0;
  std::string blob_sha256;
  std::string ground_truth_json;
};

struct Blob {
  std::string sha256;
  std::string mime;
  std::string bytes;
};

// A recorded VLM request and its response, for record/replay. Key: (request_hash, repeat):
// `repeat` counts identical requests (a deterministic replay asks for the n-th answer).
struct ModelCallRecord {
  std::string request_hash;  // SHA-256 hex of the canonical request (images as their hashes)
  int repeat = 0;
  std::string model;
  std::string request_json;  // the request with every image replaced by its blob hash
  std::string response_json;
  int http_status = 0;
  double latency_ms = 0;
  int64_t prompt_tokens = 0, completion_tokens = 0;
  std::optional<int64_t> episode_id;  // the episode that made the call, when known
  std::string created_at;             // set by the store (UTC) when written
};

// The matrix of a sweep (`horti-bench sweep`) as it was last run. Key: name.
struct SweepRecord {
  std::string name;
  std::string matrix_hash;  // SHA-256 hex of matrix_json
  std::string matrix_json;  // the matrix's canonical JSON
  std::string created_at;   // set by the store (UTC): when the sweep was first recorded
  std::string updated_at;   // set by the store (UTC): when its matrix was last recorded
};

// Which finished episodes LoadEpisodes returns; an empty list matches everything.
struct EpisodeFilter {
  std::vector<int64_t> run_ids;
  std::vector<std::string> envs;
  std::vector<std::string> agents;
  std::vector<std::string> modes;
  std::vector<std::string> maps;
  std::vector<std::string> labels;
  std::optional<bool> few_shot;
};

// A finished episode with the run's fields joined: what metrics and reports need.
struct EpisodeRow {
  int64_t episode_id = 0;
  int64_t run_id = 0;
  std::string source;
  std::string task_id;
  std::string env;
  int category = 0;
  int repeat = 0;
  std::string agent;
  std::string model;
  std::string operator_name;
  std::string prompt_pack;
  std::string mode;
  std::string map;
  bool few_shot = false;
  std::string label;       // the run's label ("" when none, and in schema versions < 4)
  std::string suite_hash;  // the episode's suite
  Termination termination = Termination::kSuccess;
  bool success = false;
  double completion = 0;  // 0..1
  int tool_calls = 0;
  double traveled_m = 0;
  std::optional<double> shortest_m;  // NULL in the database (and in schema versions < 3): nullopt
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
  int64_t total_tokens = 0;
  double wall_s = 0;
  std::string error;
};

class Store {
 public:
  // Opens the database at `path`, creating it (and its schema) when absent; WAL journal, foreign
  // keys on. Throws InputError naming the file when it is not a SQLite database, is corrupt, is
  // not a horti-bench results database, or has a schema newer than kSchemaVersion (or older with
  // no migration).
  static Store Open(const std::string& path);
  // Opens an existing database for reading only; the write methods then throw InputError. Same
  // checks as Open; a missing file is an InputError.
  static Store OpenReadOnly(const std::string& path);

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();

  const std::string& path() const;

  // Runs ----------------------------------------------------------------------------------------
  // Returns the run whose key is RunKey(record), creating it when there is none (for --resume:
  // the same configuration gives the same run id).
  RunHandle FindOrCreateRun(const RunRecord& record);
  std::vector<RunRow> LoadRuns() const;  // ordered by id

  // Episodes ------------------------------------------------------------------------------------
  // Starts the episode (run_id, task_id, repeat) and returns its id. An unfinished episode with
  // that key (its process was killed) is deleted first, with its subgoals, steps and captures, in
  // the same transaction: an episode is never resumed half-way, it restarts from scratch. A
  // finished one without a scored outcome (infra_error, sim_error, cost_cap) is run again the same
  // way. Either way the old attempt's outcome (termination or "unfinished", error, tool calls,
  // tokens, times) is first copied into retried_attempts. Throws InternalError when that key
  // already has a scored outcome (skip FinishedEpisodeKeys on resume) or the run does not exist.
  int64_t BeginEpisode(const EpisodeRecord& record);
  // The keys of the run's finished episodes, sorted.
  std::vector<EpisodeKey> FinishedEpisodeKeys(int64_t run_id) const;
  // The keys of the run's finished episodes without a scored outcome (!IsScored), sorted (a
  // subset of FinishedEpisodeKeys).
  std::vector<EpisodeKey> UnscoredEpisodeKeys(int64_t run_id) const;
  // Attempts of the run's episodes that ended without a scored outcome and were begun again (the
  // retried_attempts table), oldest first.
  std::vector<RetriedAttempt> LoadRetriedAttempts(int64_t run_id) const;
  // Tokens the run has spent: its episodes (finished or not; the steps of an unfinished one) and
  // its retried attempts (killed ones included). {prompt, completion}.
  std::pair<int64_t, int64_t> RunTokens(int64_t run_id) const;
  // Records the outcome; throws InternalError for an unknown or already finished episode, or a
  // completion outside [0, 1].
  void FinishEpisode(int64_t episode_id, const OutcomeRecord& outcome);

  // Subgoals and steps --------------------------------------------------------------------------
  // The episode's subgoals, all pending (once, at the start).
  void RecordSubgoals(int64_t episode_id, const std::vector<SubgoalRecord>& subgoals);
  // Marks subgoal `index` achieved or skipped at step `step`.
  void MarkSubgoal(int64_t episode_id, int index, SubgoalStatus state, int step);
  // Appends one step, committed before returning.
  void AppendStep(const StepRow& step);

  // Captures and blobs --------------------------------------------------------------------------
  // Stores `bytes` once under their SHA-256 and returns the hash (a second call with the same
  // bytes stores nothing).
  std::string PutBlob(std::string_view bytes, const std::string& mime);
  std::string PutBlob(const std::vector<uint8_t>& bytes, const std::string& mime);
  std::optional<Blob> GetBlob(const std::string& sha256) const;
  // A tip-camera capture of `episode_id` at `step`: the image (a blob hash from PutBlob) and the
  // judge's ground truth for it.
  void AddCapture(int64_t episode_id, int step, const std::string& blob_sha256,
                  const std::string& ground_truth_json);

  // Model calls ---------------------------------------------------------------------------------
  // Records a model call; an existing (request_hash, repeat) is replaced.
  void PutModelCall(const ModelCallRecord& call);
  std::optional<ModelCallRecord> FindModelCall(const std::string& request_hash, int repeat) const;

  // Sweeps --------------------------------------------------------------------------------------
  // The sweep named `name`; nullopt when there is none (always in a database older than version
  // 5, which is read as it is).
  std::optional<SweepRecord> FindSweep(const std::string& name) const;
  // Records the sweep's matrix (name, matrix_hash, matrix_json), replacing the one recorded under
  // that name before; created_at is kept.
  void PutSweep(const SweepRecord& sweep);

  // Reading -------------------------------------------------------------------------------------
  // Finished episodes matching `filter`, ordered by episode id (the order they were begun).
  std::vector<EpisodeRow> LoadEpisodes(const EpisodeFilter& filter = {}) const;
  std::vector<SubgoalRow> LoadSubgoals(int64_t episode_id) const;
  std::vector<StepRow> LoadSteps(int64_t episode_id) const;
  std::vector<CaptureRow> LoadCaptures(int64_t episode_id) const;
  // Episodes begun but never finished (killed processes), all runs.
  int64_t CountUnfinishedEpisodes() const;
  // "ok", or SQLite's integrity_check findings.
  std::string IntegrityCheck() const;

 private:
  struct Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace horti::store
