#include "harness/store/store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <utility>

#include "core/error.h"
#include "core/sha256.h"
#include "harness/store/internal/schema.h"
#include "harness/store/internal/sqlite.h"

namespace horti::store {
namespace {

using internal::Database;
using internal::Statement;
using internal::Transaction;

// The termination stored in retried_attempts for an attempt whose process was killed (written by
// BeginEpisode's SQL).
constexpr const char* kUnfinished = "unfinished";

std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string EnvsJson(const std::vector<std::string>& envs) { return nlohmann::json(envs).dump(); }

std::vector<std::string> EnvsFromJson(const std::string& text) {
  return nlohmann::json::parse(text).get<std::vector<std::string>>();
}

// Appends " AND column IN (?, ?, ...)" for a non-empty list and remembers the values to bind.
template <typename T>
void AddInClause(std::string& sql, const char* column, const std::vector<T>& values,
                 std::vector<std::string>& text_binds, std::vector<int64_t>& int_binds) {
  if (values.empty()) return;
  sql += std::string(" AND ") + column + " IN (";
  for (size_t i = 0; i < values.size(); ++i) {
    sql += i == 0 ? "?" : ", ?";
    if constexpr (std::is_same_v<T, int64_t>) {
      int_binds.push_back(values[i]);
    } else {
      text_binds.push_back(values[i]);
    }
  }
  sql += ")";
}

RunRow ReadRun(const Statement& s) {
  RunRow row;
  row.id = s.Int("id");
  row.run_key = s.Text("run_key");
  RunRecord& r = row.record;
  r.source = s.Text("source");
  r.agent = s.Text("agent");
  r.model = s.Text("model");
  r.prompt_pack = s.Text("prompt_pack");
  r.prompt_pack_hash = s.Text("prompt_pack_hash");
  r.mode = s.Text("mode");
  r.map = s.Text("map");
  r.few_shot = s.Int("few_shot") != 0;
  r.envs = EnvsFromJson(s.Text("envs"));
  r.suite_hash = s.Text("suite_hash");
  r.seed = static_cast<uint64_t>(s.Int("seed"));
  r.config_json = s.Text("config_json");
  r.label = s.Text("label");
  r.git_commit = s.Text("git_commit");
  r.mujoco_version = s.Text("mujoco_version");
  row.created_at = s.Text("created_at");
  return row;
}

// The runs columns ReadRun reads; a database older than version 4 has no label.
std::string RunColumns(int version) {
  return std::string(
             "id, run_key, source, agent, model, prompt_pack, prompt_pack_hash, mode, map, "
             "few_shot, envs, suite_hash, seed, config_json, git_commit, mujoco_version, "
             "created_at, ") +
         (version >= 4 ? "label" : "'' AS label");
}

}  // namespace

std::string RunKey(const RunRecord& r) {
  // nlohmann::json objects keep their keys sorted, so dump() is canonical.
  nlohmann::json key = {
      {"key_version", 1},
      {"source", r.source},
      {"agent", r.agent},
      {"model", r.model},
      {"prompt_pack", r.prompt_pack},
      {"prompt_pack_hash", r.prompt_pack_hash},
      {"mode", r.mode},
      {"map", r.map},
      {"few_shot", r.few_shot},
      {"envs", r.envs},
      {"suite_hash", r.suite_hash},
      {"seed", r.seed},
      {"config_json", r.config_json},
  };
  // A label joined the key in schema version 4; runs without one keep the keys they had.
  if (!r.label.empty()) key["label"] = r.label;
  return Sha256Hex(key.dump());
}

struct Store::Impl {
  Impl(const std::string& path, Database::Access access) : db(path, access) {}
  mutable Database db;
  bool read_only = false;
  int version = kSchemaVersion;  // the database's schema version (older ones are read as they are)

  void RequireWritable() const {
    if (read_only) throw InputError(db.path(), "", "opened read-only; cannot write");
  }

  // Throws InternalError unless `episode_id` exists and is unfinished.
  void RequireOpenEpisode(int64_t episode_id, const char* what) const {
    Statement s(db, "SELECT finished FROM episodes WHERE id = ?");
    s.Bind(1, episode_id);
    if (!s.Step()) {
      throw InternalError(db.path() + ": " + what + ": no episode with id " +
                          std::to_string(episode_id));
    }
    if (s.Int("finished") != 0) {
      throw InternalError(db.path() + ": " + what + ": episode " + std::to_string(episode_id) +
                          " is already finished");
    }
  }
};

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

const std::string& Store::path() const { return impl_->db.path(); }

Store Store::Open(const std::string& path) {
  auto impl = std::make_unique<Impl>(path, Database::Access::kReadWrite);
  impl->version = internal::PrepareSchema(impl->db, /*writable=*/true);
  return Store(std::move(impl));
}

Store Store::OpenReadOnly(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(path, "", "no such results database");
  }
  auto impl = std::make_unique<Impl>(path, Database::Access::kReadOnly);
  impl->read_only = true;
  impl->version = internal::PrepareSchema(impl->db, /*writable=*/false);
  return Store(std::move(impl));
}

RunHandle Store::FindOrCreateRun(const RunRecord& record) {
  impl_->RequireWritable();
  const std::string key = RunKey(record);
  Database& db = impl_->db;
  Transaction tx(db);
  RunHandle handle;
  {
    Statement insert(db,
                     "INSERT OR IGNORE INTO runs (run_key, source, agent, model, prompt_pack, "
                     "prompt_pack_hash, mode, map, few_shot, envs, suite_hash, seed, config_json, "
                     "git_commit, mujoco_version, created_at, label) "
                     "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    insert.Bind(1, key)
        .Bind(2, record.source)
        .Bind(3, record.agent)
        .Bind(4, record.model)
        .Bind(5, record.prompt_pack)
        .Bind(6, record.prompt_pack_hash)
        .Bind(7, record.mode)
        .Bind(8, record.map)
        .Bind(9, record.few_shot ? 1 : 0)
        .Bind(10, EnvsJson(record.envs))
        .Bind(11, record.suite_hash)
        .Bind(12, static_cast<int64_t>(record.seed))
        .Bind(13, record.config_json)
        .Bind(14, record.git_commit)
        .Bind(15, record.mujoco_version)
        .Bind(16, UtcNow())
        .Bind(17, record.label);
    insert.Run();
    handle.created = db.Changes() > 0;
  }
  Statement select(db, "SELECT " + RunColumns(impl_->version) + " FROM runs WHERE run_key = ?");
  select.Bind(1, key);
  HORTI_CHECK(select.Step(), "the run just inserted is missing");
  handle.run = ReadRun(select);
  tx.Commit();
  return handle;
}

std::vector<RunRow> Store::LoadRuns() const {
  Statement s(impl_->db, "SELECT " + RunColumns(impl_->version) + " FROM runs ORDER BY id");
  std::vector<RunRow> runs;
  while (s.Step()) runs.push_back(ReadRun(s));
  return runs;
}

int64_t Store::BeginEpisode(const EpisodeRecord& r) {
  impl_->RequireWritable();
  Database& db = impl_->db;
  Transaction tx(db);
  {
    Statement run(db, "SELECT 1 FROM runs WHERE id = ?");
    run.Bind(1, r.run_id);
    if (!run.Step()) {
      throw InternalError(db.path() + ": BeginEpisode: no run with id " + std::to_string(r.run_id));
    }
  }
  {
    Statement existing(db,
                       "SELECT id, finished, termination FROM episodes WHERE run_id = ? AND "
                       "task_id = ? AND repeat = ?");
    existing.Bind(1, r.run_id).Bind(2, r.task_id).Bind(3, r.repeat);
    if (existing.Step()) {
      const int64_t old_id = existing.Int("id");
      if (existing.Int("finished") != 0) {
        const Termination ended =
            ParseTermination(existing.Text("termination"), db.path(),
                             "episodes[" + std::to_string(old_id) + "].termination");
        if (IsScored(ended)) {
          throw InternalError(db.path() + ": BeginEpisode: episode (run " +
                              std::to_string(r.run_id) + ", task " + r.task_id + ", repeat " +
                              std::to_string(r.repeat) + ") is already finished");
        }
        // A fault or the spending cap ended it: keep what happened, then run it again.
        Statement keep(db,
                       "INSERT INTO retried_attempts (run_id, task_id, repeat, termination, "
                       "error, tool_calls, prompt_tokens, completion_tokens, wall_s, started_at, "
                       "finished_at, retried_at) "
                       "SELECT run_id, task_id, repeat, termination, error, tool_calls, "
                       "prompt_tokens, completion_tokens, wall_s, started_at, finished_at, ? "
                       "FROM episodes WHERE id = ?");
        keep.Bind(1, UtcNow()).Bind(2, old_id).Run();
      } else {
        // A killed process left it half-written: keep how far it got and what it spent (from its
        // steps), then start it again.
        Statement keep(db,
                       "INSERT INTO retried_attempts (run_id, task_id, repeat, termination, "
                       "error, tool_calls, prompt_tokens, completion_tokens, wall_s, started_at, "
                       "finished_at, retried_at) "
                       "SELECT e.run_id, e.task_id, e.repeat, 'unfinished', "
                       "'the process ended during the episode', count(s.idx), "
                       "coalesce(sum(s.prompt_tokens), 0), coalesce(sum(s.completion_tokens), 0), "
                       "NULL, e.started_at, NULL, ? FROM episodes e "
                       "LEFT JOIN steps s ON s.episode_id = e.id WHERE e.id = ?");
        keep.Bind(1, UtcNow()).Bind(2, old_id).Run();
      }
      // Its subgoals, steps and captures go with it (ON DELETE CASCADE; its model calls stay,
      // unlinked).
      Statement erase(db, "DELETE FROM episodes WHERE id = ?");
      erase.Bind(1, old_id).Run();
    }
  }
  Statement insert(db,
                   "INSERT INTO episodes (run_id, task_id, repeat, env, category, seed, prompt, "
                   "subgoals_json, suite_hash, operator, extra_json, started_at) "
                   "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  insert.Bind(1, r.run_id)
      .Bind(2, r.task_id)
      .Bind(3, r.repeat)
      .Bind(4, r.env)
      .Bind(5, r.category)
      .Bind(6, static_cast<int64_t>(r.seed))
      .Bind(7, r.prompt)
      .Bind(8, r.subgoals_json)
      .Bind(9, r.suite_hash)
      .Bind(10, r.operator_name)
      .Bind(11, r.extra_json)
      .Bind(12, UtcNow());
  insert.Run();
  const int64_t id = db.LastInsertRowId();
  tx.Commit();
  return id;
}

std::vector<EpisodeKey> Store::FinishedEpisodeKeys(int64_t run_id) const {
  Statement s(impl_->db,
              "SELECT task_id, repeat FROM episodes WHERE run_id = ? AND finished = 1 "
              "ORDER BY task_id, repeat");
  s.Bind(1, run_id);
  std::vector<EpisodeKey> keys;
  while (s.Step()) keys.push_back({s.Text("task_id"), static_cast<int>(s.Int("repeat"))});
  return keys;
}

std::vector<EpisodeKey> Store::UnscoredEpisodeKeys(int64_t run_id) const {
  Statement s(impl_->db,
              "SELECT task_id, repeat, termination FROM episodes WHERE run_id = ? AND finished = 1 "
              "ORDER BY task_id, repeat");
  s.Bind(1, run_id);
  std::vector<EpisodeKey> keys;
  while (s.Step()) {
    const Termination ended =
        ParseTermination(s.Text("termination"), impl_->db.path(), "episodes.termination");
    if (!IsScored(ended)) {
      keys.push_back({s.Text("task_id"), static_cast<int>(s.Int("repeat"))});
    }
  }
  return keys;
}

std::vector<RetriedAttempt> Store::LoadRetriedAttempts(int64_t run_id) const {
  Statement s(impl_->db,
              "SELECT task_id, repeat, termination, coalesce(error, '') AS error, "
              "coalesce(tool_calls, 0) AS tool_calls, started_at, "
              "coalesce(finished_at, '') AS finished_at, retried_at, "
              "coalesce(prompt_tokens, 0) AS prompt_tokens, "
              "coalesce(completion_tokens, 0) AS completion_tokens "
              "FROM retried_attempts WHERE run_id = ? ORDER BY id");
  s.Bind(1, run_id);
  std::vector<RetriedAttempt> attempts;
  while (s.Step()) {
    RetriedAttempt a;
    a.task_id = s.Text("task_id");
    a.repeat = static_cast<int>(s.Int("repeat"));
    const std::string termination = s.Text("termination");
    if (termination != kUnfinished) {
      a.termination =
          ParseTermination(termination, impl_->db.path(), "retried_attempts.termination");
    }
    a.error = s.Text("error");
    a.tool_calls = static_cast<int>(s.Int("tool_calls"));
    a.started_at = s.Text("started_at");
    a.finished_at = s.Text("finished_at");
    a.retried_at = s.Text("retried_at");
    a.prompt_tokens = s.Int("prompt_tokens");
    a.completion_tokens = s.Int("completion_tokens");
    attempts.push_back(std::move(a));
  }
  return attempts;
}

std::pair<int64_t, int64_t> Store::RunTokens(int64_t run_id) const {
  // A finished episode's totals; for one still in flight (or killed), its steps' tokens.
  Statement s(impl_->db,
              "SELECT coalesce(sum(p), 0) AS prompt, coalesce(sum(c), 0) AS completion FROM ("
              "SELECT prompt_tokens AS p, completion_tokens AS c FROM episodes "
              "WHERE run_id = ?1 AND finished = 1 "
              "UNION ALL SELECT s.prompt_tokens, s.completion_tokens FROM steps s "
              "JOIN episodes e ON e.id = s.episode_id WHERE e.run_id = ?1 AND e.finished = 0 "
              "UNION ALL SELECT prompt_tokens, completion_tokens FROM retried_attempts "
              "WHERE run_id = ?1)");
  s.Bind(1, run_id);
  HORTI_CHECK(s.Step(), "an aggregate query returns a row");
  return {s.Int("prompt"), s.Int("completion")};
}

void Store::FinishEpisode(int64_t episode_id, const OutcomeRecord& o) {
  impl_->RequireWritable();
  if (!(o.completion >= 0 && o.completion <= 1)) {
    throw InternalError(impl_->db.path() + ": FinishEpisode: completion " +
                        std::to_string(o.completion) + " is outside [0, 1]");
  }
  Database& db = impl_->db;
  Transaction tx(db);
  impl_->RequireOpenEpisode(episode_id, "FinishEpisode");
  Statement s(db,
              "UPDATE episodes SET finished = 1, termination = ?, success = ?, completion = ?, "
              "tool_calls = ?, traveled_m = ?, prompt_tokens = ?, completion_tokens = ?, "
              "total_tokens = ?, wall_s = ?, error = ?, finished_at = ?, shortest_m = ? "
              "WHERE id = ?");
  const int64_t total =
      o.total_tokens != 0 ? o.total_tokens : o.prompt_tokens + o.completion_tokens;
  s.Bind(1, ToString(o.termination))
      .Bind(2, o.success ? 1 : 0)
      .Bind(3, o.completion)
      .Bind(4, o.tool_calls)
      .Bind(5, o.traveled_m)
      .Bind(6, o.prompt_tokens)
      .Bind(7, o.completion_tokens)
      .Bind(8, total)
      .Bind(9, o.wall_s)
      .Bind(10, o.error)
      .Bind(11, UtcNow());
  if (o.shortest_m) {
    s.Bind(12, *o.shortest_m);
  } else {
    s.BindNull(12);
  }
  s.Bind(13, episode_id);
  s.Run();
  tx.Commit();
}

void Store::RecordSubgoals(int64_t episode_id, const std::vector<SubgoalRecord>& subgoals) {
  impl_->RequireWritable();
  Database& db = impl_->db;
  Transaction tx(db);
  impl_->RequireOpenEpisode(episode_id, "RecordSubgoals");
  Statement s(db,
              "INSERT INTO subgoals (episode_id, idx, kind, description, state) "
              "VALUES (?, ?, ?, ?, 'pending')");
  for (const SubgoalRecord& g : subgoals) {
    s.Reset();
    s.Bind(1, episode_id).Bind(2, g.index).Bind(3, g.kind).Bind(4, g.description);
    s.Run();
  }
  tx.Commit();
}

void Store::MarkSubgoal(int64_t episode_id, int index, SubgoalStatus state, int step) {
  impl_->RequireWritable();
  Database& db = impl_->db;
  Statement s(db, "UPDATE subgoals SET state = ?, step = ? WHERE episode_id = ? AND idx = ?");
  s.Bind(1, ToString(state)).Bind(2, step).Bind(3, episode_id).Bind(4, index);
  s.Run();
  if (db.Changes() == 0) {
    throw InternalError(db.path() + ": MarkSubgoal: episode " + std::to_string(episode_id) +
                        " has no subgoal " + std::to_string(index));
  }
}

void Store::AppendStep(const StepRow& r) {
  impl_->RequireWritable();
  // One statement is its own transaction in SQLite (autocommit): committed when Run() returns.
  Statement s(impl_->db,
              "INSERT INTO steps (episode_id, idx, tool, arguments_json, reasoning, status, "
              "result_text, ok, latency_ms, x_m, y_m, yaw_deg, traveled_m, prompt_tokens, "
              "completion_tokens) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.Bind(1, r.episode_id)
      .Bind(2, r.index)
      .Bind(3, r.tool)
      .Bind(4, r.arguments_json)
      .Bind(5, r.reasoning)
      .Bind(6, ToString(r.status))
      .Bind(7, r.result_text)
      .Bind(8, r.ok ? 1 : 0)
      .Bind(9, r.latency_ms)
      .Bind(10, r.x_m)
      .Bind(11, r.y_m)
      .Bind(12, r.yaw_deg)
      .Bind(13, r.traveled_m)
      .Bind(14, r.prompt_tokens)
      .Bind(15, r.completion_tokens);
  s.Run();
}

std::string Store::PutBlob(std::string_view bytes, const std::string& mime) {
  impl_->RequireWritable();
  const std::string sha = Sha256Hex(bytes);
  Statement s(impl_->db,
              "INSERT OR IGNORE INTO blobs (sha256, mime, size, bytes) VALUES (?, ?, ?, ?)");
  s.Bind(1, sha).Bind(2, mime).Bind(3, static_cast<int64_t>(bytes.size()));
  s.BindBlob(4, bytes.data(), bytes.size());
  s.Run();
  return sha;
}

std::string Store::PutBlob(const std::vector<uint8_t>& bytes, const std::string& mime) {
  return PutBlob(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), mime);
}

std::optional<Blob> Store::GetBlob(const std::string& sha256) const {
  Statement s(impl_->db, "SELECT sha256, mime, bytes FROM blobs WHERE sha256 = ?");
  s.Bind(1, sha256);
  if (!s.Step()) return std::nullopt;
  return Blob{s.Text("sha256"), s.Text("mime"), s.Blob("bytes")};
}

void Store::AddCapture(int64_t episode_id, int step, const std::string& blob_sha256,
                       const std::string& ground_truth_json) {
  impl_->RequireWritable();
  Statement s(impl_->db,
              "INSERT INTO captures (episode_id, step, blob_sha256, ground_truth_json) "
              "VALUES (?, ?, ?, ?)");
  s.Bind(1, episode_id).Bind(2, step).Bind(3, blob_sha256).Bind(4, ground_truth_json);
  s.Run();
}

void Store::PutModelCall(const ModelCallRecord& c) {
  impl_->RequireWritable();
  Statement s(impl_->db,
              "INSERT OR REPLACE INTO model_calls (request_hash, repeat, model, request_json, "
              "response_json, http_status, latency_ms, prompt_tokens, completion_tokens, "
              "episode_id, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.Bind(1, c.request_hash)
      .Bind(2, c.repeat)
      .Bind(3, c.model)
      .Bind(4, c.request_json)
      .Bind(5, c.response_json)
      .Bind(6, c.http_status)
      .Bind(7, c.latency_ms)
      .Bind(8, c.prompt_tokens)
      .Bind(9, c.completion_tokens);
  if (c.episode_id) {
    s.Bind(10, *c.episode_id);
  } else {
    s.BindNull(10);
  }
  s.Bind(11, UtcNow());
  s.Run();
}

std::optional<ModelCallRecord> Store::FindModelCall(const std::string& request_hash,
                                                    int repeat) const {
  Statement s(impl_->db,
              "SELECT request_hash, repeat, model, request_json, response_json, http_status, "
              "latency_ms, prompt_tokens, completion_tokens, episode_id, created_at "
              "FROM model_calls WHERE request_hash = ? AND repeat = ?");
  s.Bind(1, request_hash).Bind(2, repeat);
  if (!s.Step()) return std::nullopt;
  ModelCallRecord c;
  c.request_hash = s.Text("request_hash");
  c.repeat = static_cast<int>(s.Int("repeat"));
  c.model = s.Text("model");
  c.request_json = s.Text("request_json");
  c.response_json = s.Text("response_json");
  c.http_status = static_cast<int>(s.Int("http_status"));
  c.latency_ms = s.Double("latency_ms");
  c.prompt_tokens = s.Int("prompt_tokens");
  c.completion_tokens = s.Int("completion_tokens");
  if (!s.IsNull("episode_id")) c.episode_id = s.Int("episode_id");
  c.created_at = s.Text("created_at");
  return c;
}

std::optional<SweepRecord> Store::FindSweep(const std::string& name) const {
  if (impl_->version < 5) return std::nullopt;  // version 5 added the sweeps table
  Statement s(impl_->db,
              "SELECT name, matrix_hash, matrix_json, created_at, updated_at FROM sweeps WHERE "
              "name = ?");
  s.Bind(1, name);
  if (!s.Step()) return std::nullopt;
  SweepRecord r;
  r.name = s.Text("name");
  r.matrix_hash = s.Text("matrix_hash");
  r.matrix_json = s.Text("matrix_json");
  r.created_at = s.Text("created_at");
  r.updated_at = s.Text("updated_at");
  return r;
}

void Store::PutSweep(const SweepRecord& sweep) {
  impl_->RequireWritable();
  const std::string now = UtcNow();
  Statement s(impl_->db,
              "INSERT INTO sweeps (name, matrix_hash, matrix_json, created_at, updated_at) "
              "VALUES (?, ?, ?, ?, ?) ON CONFLICT (name) DO UPDATE SET "
              "matrix_hash = excluded.matrix_hash, matrix_json = excluded.matrix_json, "
              "updated_at = excluded.updated_at");
  s.Bind(1, sweep.name)
      .Bind(2, sweep.matrix_hash)
      .Bind(3, sweep.matrix_json)
      .Bind(4, now)
      .Bind(5, now);
  s.Run();
}

std::vector<EpisodeRow> Store::LoadEpisodes(const EpisodeFilter& f) const {
  // Version 3 added shortest_m; older databases are read as they are.
  std::string sql =
      std::string(
          "SELECT e.id, e.run_id, r.source, e.task_id, e.env, e.category, e.repeat, r.agent, "
          "r.model, e.operator, r.prompt_pack, r.mode, r.map, r.few_shot, e.termination, "
          "e.success, e.completion, e.tool_calls, e.traveled_m, e.prompt_tokens, "
          "e.completion_tokens, e.total_tokens, e.wall_s, e.error, ") +
      (impl_->version >= 3 ? "e.shortest_m" : "NULL AS shortest_m") +
      (impl_->version >= 4 ? ", r.label" : ", '' AS label") + ", e.suite_hash" +
      " FROM episodes e JOIN runs r ON r.id = e.run_id WHERE e.finished = 1";
  std::vector<std::string> text_binds;
  std::vector<int64_t> int_binds;
  AddInClause(sql, "e.run_id", f.run_ids, text_binds, int_binds);
  AddInClause(sql, "e.env", f.envs, text_binds, int_binds);
  AddInClause(sql, "r.agent", f.agents, text_binds, int_binds);
  AddInClause(sql, "r.mode", f.modes, text_binds, int_binds);
  AddInClause(sql, "r.map", f.maps, text_binds, int_binds);
  if (impl_->version >= 4) AddInClause(sql, "r.label", f.labels, text_binds, int_binds);
  // Before version 4 no run has a label: only a filter that admits "" matches.
  if (impl_->version < 4 && !f.labels.empty() &&
      std::find(f.labels.begin(), f.labels.end(), "") == f.labels.end()) {
    sql += " AND 0";
  }
  if (f.few_shot) sql += *f.few_shot ? " AND r.few_shot = 1" : " AND r.few_shot = 0";
  sql += " ORDER BY e.id";
  Statement s(impl_->db, sql);
  // Integer parameters (run ids) come first in the SQL, then the text ones.
  int index = 1;
  for (int64_t value : int_binds) s.Bind(index++, value);
  for (const std::string& value : text_binds) s.Bind(index++, value);
  std::vector<EpisodeRow> rows;
  while (s.Step()) {
    EpisodeRow e;
    e.episode_id = s.Int("id");
    e.run_id = s.Int("run_id");
    e.source = s.Text("source");
    e.task_id = s.Text("task_id");
    e.env = s.Text("env");
    e.category = static_cast<int>(s.Int("category"));
    e.repeat = static_cast<int>(s.Int("repeat"));
    e.agent = s.Text("agent");
    e.model = s.Text("model");
    e.operator_name = s.Text("operator");
    e.prompt_pack = s.Text("prompt_pack");
    e.mode = s.Text("mode");
    e.map = s.Text("map");
    e.few_shot = s.Int("few_shot") != 0;
    e.label = s.Text("label");
    e.suite_hash = s.Text("suite_hash");
    e.termination = ParseTermination(s.Text("termination"), impl_->db.path(),
                                     "episodes[" + std::to_string(e.episode_id) + "].termination");
    e.success = s.Int("success") != 0;
    e.completion = s.Double("completion");
    e.tool_calls = static_cast<int>(s.Int("tool_calls"));
    e.traveled_m = s.Double("traveled_m");
    if (!s.IsNull("shortest_m")) e.shortest_m = s.Double("shortest_m");
    e.prompt_tokens = s.Int("prompt_tokens");
    e.completion_tokens = s.Int("completion_tokens");
    e.total_tokens = s.Int("total_tokens");
    e.wall_s = s.Double("wall_s");
    e.error = s.Text("error");
    rows.push_back(std::move(e));
  }
  return rows;
}

std::vector<SubgoalRow> Store::LoadSubgoals(int64_t episode_id) const {
  Statement s(impl_->db,
              "SELECT idx, kind, description, state, step FROM subgoals WHERE episode_id = ? "
              "ORDER BY idx");
  s.Bind(1, episode_id);
  std::vector<SubgoalRow> rows;
  while (s.Step()) {
    SubgoalRow row;
    row.subgoal = {static_cast<int>(s.Int("idx")), s.Text("kind"), s.Text("description")};
    row.state = ParseSubgoalStatus(s.Text("state"), impl_->db.path(), "subgoals.state");
    if (!s.IsNull("step")) row.step = static_cast<int>(s.Int("step"));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<StepRow> Store::LoadSteps(int64_t episode_id) const {
  Statement s(impl_->db,
              "SELECT episode_id, idx, tool, arguments_json, reasoning, status, result_text, ok, "
              "latency_ms, x_m, y_m, yaw_deg, traveled_m, prompt_tokens, completion_tokens "
              "FROM steps WHERE episode_id = ? ORDER BY idx");
  s.Bind(1, episode_id);
  std::vector<StepRow> steps;
  while (s.Step()) {
    StepRow r;
    r.episode_id = s.Int("episode_id");
    r.index = static_cast<int>(s.Int("idx"));
    r.tool = s.Text("tool");
    r.arguments_json = s.Text("arguments_json");
    r.reasoning = s.Text("reasoning");
    r.status = ParseStepStatus(s.Text("status"), impl_->db.path(), "steps.status");
    r.result_text = s.Text("result_text");
    r.ok = s.Int("ok") != 0;
    r.latency_ms = s.Double("latency_ms");
    r.x_m = s.Double("x_m");
    r.y_m = s.Double("y_m");
    r.yaw_deg = s.Double("yaw_deg");
    r.traveled_m = s.Double("traveled_m");
    r.prompt_tokens = s.Int("prompt_tokens");
    r.completion_tokens = s.Int("completion_tokens");
    steps.push_back(std::move(r));
  }
  return steps;
}

std::vector<CaptureRow> Store::LoadCaptures(int64_t episode_id) const {
  Statement s(impl_->db,
              "SELECT step, blob_sha256, ground_truth_json FROM captures WHERE episode_id = ? "
              "ORDER BY id");
  s.Bind(1, episode_id);
  std::vector<CaptureRow> rows;
  while (s.Step()) {
    rows.push_back(
        {static_cast<int>(s.Int("step")), s.Text("blob_sha256"), s.Text("ground_truth_json")});
  }
  return rows;
}

int64_t Store::CountUnfinishedEpisodes() const {
  Statement s(impl_->db, "SELECT count(*) AS n FROM episodes WHERE finished = 0");
  s.Step();
  return s.Int("n");
}

std::string Store::IntegrityCheck() const {
  Statement s(impl_->db, "PRAGMA integrity_check");
  std::string out;
  while (s.Step()) {
    if (!out.empty()) out += "\n";
    out += s.Text("integrity_check");
  }
  return out;
}

}  // namespace horti::store
