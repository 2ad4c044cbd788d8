#include "harness/store/store.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/error.h"
#include "core/sha256.h"
#include "harness/store/internal/sqlite.h"

namespace horti::store {
namespace {

namespace fs = std::filesystem;

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("store_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "results.sqlite").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  static RunRecord ExampleRun() {
    RunRecord r;
    r.agent = "vlm";
    r.model = "gpt-4.1";
    r.prompt_pack = "paper";
    r.prompt_pack_hash = Sha256Hex("pack");
    r.mode = "robot_centric";
    r.map = "gt";
    r.envs = {"complex_poly", "mono"};
    r.suite_hash = Sha256Hex("suite");
    r.seed = 7;
    r.config_json = R"({"jobs":2})";
    r.git_commit = "abc123";
    r.mujoco_version = "2.3.7";
    return r;
  }

  static EpisodeRecord ExampleEpisode(int64_t run_id, const std::string& task, int repeat) {
    EpisodeRecord e;
    e.run_id = run_id;
    e.task_id = task;
    e.env = "mono";
    e.category = 1;
    e.repeat = repeat;
    e.seed = 11;
    e.prompt = "Go to a tomato plant and photograph a ripe tomato and a leaf.";
    e.subgoals_json = R"([{"kind":"navigation"},{"kind":"active_vision"}])";
    e.suite_hash = Sha256Hex("suite");
    e.operator_name = "ana";
    return e;
  }

  static StepRow ExampleStep(int64_t episode_id, int index) {
    StepRow s;
    s.episode_id = episode_id;
    s.index = index;
    s.tool = "navigate_to_map_point";
    s.arguments_json = R"({"x":1.5,"y":-2})";
    s.reasoning = "the tomato plant is at (1.5, -2)";
    s.status = StepStatus::kOk;
    s.result_text = "arrived";
    s.ok = true;
    s.latency_ms = 12.5;
    s.x_m = 1.4;
    s.y_m = -1.9;
    s.yaw_deg = 90;
    s.traveled_m = 3.25 * (index + 1);
    s.prompt_tokens = 1000 + index;
    s.completion_tokens = 50;
    return s;
  }

  // Counts rows with the C API, independently of Store.
  int64_t CountRows(const std::string& table) const {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open_v2(path_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    const std::string sql = "SELECT count(*) FROM " + table;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(s), SQLITE_ROW);
    const int64_t n = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    sqlite3_close(db);
    return n;
  }

  static std::string ReadBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(StoreTest, RoundTrip) {
  Store store = Store::Open(path_);
  const RunHandle run = store.FindOrCreateRun(ExampleRun());
  EXPECT_TRUE(run.created);
  EXPECT_EQ(run.run.run_key, RunKey(ExampleRun()));
  EXPECT_EQ(run.run.record.envs, ExampleRun().envs);
  EXPECT_EQ(run.run.record.git_commit, "abc123");
  EXPECT_EQ(run.run.created_at.size(), 20u);  // 2025-10-02T13:54:26Z

  const int64_t id = store.BeginEpisode(ExampleEpisode(run.run.id, "t1", 0));
  store.RecordSubgoals(id, {{0, "navigation", "reach a tomato plant"},
                            {1, "active_vision", "photograph a ripe tomato"}});
  store.AppendStep(ExampleStep(id, 0));
  store.MarkSubgoal(id, 0, SubgoalStatus::kAchieved, 0);
  store.AppendStep(ExampleStep(id, 1));
  const std::string png("\x89PNG\r\n\x1a\n\0\1\2", 11);
  const std::string sha = store.PutBlob(png, "image/png");
  EXPECT_EQ(sha, Sha256Hex(png));
  EXPECT_EQ(store.PutBlob(std::vector<uint8_t>(png.begin(), png.end()), "image/png"), sha);
  store.AddCapture(id, 1, sha, R"({"objects":[{"plant":"tomato_3"}]})");
  store.MarkSubgoal(id, 1, SubgoalStatus::kSkipped, 1);
  EXPECT_TRUE(store.LoadEpisodes().empty()) << "an unfinished episode is not returned";
  OutcomeRecord outcome;
  outcome.termination = Termination::kAllSkipped;
  outcome.success = false;
  outcome.completion = 0.5;
  outcome.tool_calls = 2;
  outcome.traveled_m = 6.5;
  outcome.shortest_m = 4.25;
  outcome.prompt_tokens = 2001;
  outcome.completion_tokens = 100;
  outcome.wall_s = 3.5;
  store.FinishEpisode(id, outcome);

  EXPECT_EQ(CountRows("blobs"), 1);
  const std::vector<EpisodeRow> rows = store.LoadEpisodes();
  ASSERT_EQ(rows.size(), 1u);
  const EpisodeRow& e = rows[0];
  EXPECT_EQ(e.episode_id, id);
  EXPECT_EQ(e.task_id, "t1");
  EXPECT_EQ(e.env, "mono");
  EXPECT_EQ(e.category, 1);
  EXPECT_EQ(e.agent, "vlm");
  EXPECT_EQ(e.model, "gpt-4.1");
  EXPECT_EQ(e.prompt_pack, "paper");
  EXPECT_EQ(e.mode, "robot_centric");
  EXPECT_EQ(e.map, "gt");
  EXPECT_FALSE(e.few_shot);
  EXPECT_EQ(e.operator_name, "ana");
  EXPECT_EQ(e.termination, Termination::kAllSkipped);
  EXPECT_DOUBLE_EQ(e.completion, 0.5);
  EXPECT_EQ(e.tool_calls, 2);
  EXPECT_DOUBLE_EQ(e.traveled_m, 6.5);
  ASSERT_TRUE(e.shortest_m);
  EXPECT_DOUBLE_EQ(*e.shortest_m, 4.25);
  EXPECT_EQ(e.total_tokens, 2101);
  EXPECT_DOUBLE_EQ(e.wall_s, 3.5);

  const std::vector<StepRow> steps = store.LoadSteps(id);
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[1].tool, "navigate_to_map_point");
  EXPECT_EQ(steps[1].arguments_json, R"({"x":1.5,"y":-2})");
  EXPECT_DOUBLE_EQ(steps[1].traveled_m, 6.5);
  EXPECT_EQ(steps[1].prompt_tokens, 1001);
  const std::vector<SubgoalRow> subgoals = store.LoadSubgoals(id);
  ASSERT_EQ(subgoals.size(), 2u);
  EXPECT_EQ(subgoals[0].state, SubgoalStatus::kAchieved);
  EXPECT_EQ(subgoals[1].state, SubgoalStatus::kSkipped);
  EXPECT_EQ(subgoals[1].step, 1);
  const std::vector<CaptureRow> captures = store.LoadCaptures(id);
  ASSERT_EQ(captures.size(), 1u);
  const std::optional<Blob> blob = store.GetBlob(captures[0].blob_sha256);
  ASSERT_TRUE(blob.has_value());
  EXPECT_EQ(blob->bytes, png);
  EXPECT_EQ(blob->mime, "image/png");

  ModelCallRecord call;
  call.request_hash = Sha256Hex("request");
  call.model = "gpt-4.1";
  call.request_json = R"({"messages":[{"image":"sha256:)" + sha + R"("}]})";
  call.response_json = R"({"choices":[]})";
  call.http_status = 200;
  call.latency_ms = 812;
  call.prompt_tokens = 1500;
  call.completion_tokens = 40;
  call.episode_id = id;
  store.PutModelCall(call);
  call.repeat = 1;
  call.response_json = R"({"choices":[1]})";
  store.PutModelCall(call);
  const std::optional<ModelCallRecord> found = store.FindModelCall(call.request_hash, 1);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->response_json, R"({"choices":[1]})");
  EXPECT_EQ(found->episode_id, id);
  EXPECT_FALSE(store.FindModelCall(call.request_hash, 2).has_value());
  EXPECT_EQ(store.FindModelCall(call.request_hash, 0)->response_json, R"({"choices":[]})");

  // Filters.
  EpisodeFilter filter;
  filter.envs = {"complex_poly"};
  EXPECT_TRUE(store.LoadEpisodes(filter).empty());
  filter.envs = {"mono", "complex_poly"};
  filter.run_ids = {run.run.id};
  filter.few_shot = false;
  EXPECT_EQ(store.LoadEpisodes(filter).size(), 1u);
  filter.few_shot = true;
  EXPECT_TRUE(store.LoadEpisodes(filter).empty());
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST_F(StoreTest, SameConfigurationIsTheSameRun) {
  Store store = Store::Open(path_);
  const RunHandle a = store.FindOrCreateRun(ExampleRun());
  RunRecord rebuilt = ExampleRun();
  rebuilt.git_commit = "def456";  // provenance is not part of the key
  const RunHandle b = store.FindOrCreateRun(rebuilt);
  EXPECT_FALSE(b.created);
  EXPECT_EQ(a.run.id, b.run.id);
  EXPECT_EQ(b.run.record.git_commit, "abc123") << "the stored provenance is returned";
  RunRecord other = ExampleRun();
  other.mode = "polar";
  EXPECT_NE(store.FindOrCreateRun(other).run.id, a.run.id);
  EXPECT_EQ(store.LoadRuns().size(), 2u);
  EXPECT_EQ(RunKey(ExampleRun()), RunKey(rebuilt));
  EXPECT_NE(RunKey(ExampleRun()), RunKey(other));
  EXPECT_EQ(RunKey(ExampleRun()).size(), 64u);
}

TEST_F(StoreTest, UnfinishedEpisodeRestartsFromScratch) {
  int64_t run_id = 0;
  int64_t first = 0;
  {
    Store store = Store::Open(path_);
    run_id = store.FindOrCreateRun(ExampleRun()).run.id;
    const int64_t done = store.BeginEpisode(ExampleEpisode(run_id, "t0", 0));
    store.FinishEpisode(done, {});
    first = store.BeginEpisode(ExampleEpisode(run_id, "t1", 0));
    store.RecordSubgoals(first, {{0, "navigation", "reach"}});
    for (int i = 0; i < 3; ++i) store.AppendStep(ExampleStep(first, i));
    store.AddCapture(first, 2, store.PutBlob(std::string("img"), "image/png"), "{}");
    // The process "dies" here: the episode is never finished.
  }
  Store store = Store::Open(path_);
  EXPECT_EQ(store.CountUnfinishedEpisodes(), 1);
  const std::vector<EpisodeKey> keys = store.FinishedEpisodeKeys(run_id);
  ASSERT_EQ(keys.size(), 1u);
  EXPECT_EQ(keys[0], (EpisodeKey{"t0", 0}));
  const int64_t second = store.BeginEpisode(ExampleEpisode(run_id, "t1", 0));
  EXPECT_NE(second, first);
  EXPECT_EQ(store.CountUnfinishedEpisodes(), 1);
  EXPECT_TRUE(store.LoadSteps(first).empty());
  EXPECT_TRUE(store.LoadSubgoals(first).empty());
  EXPECT_TRUE(store.LoadCaptures(first).empty());
  EXPECT_EQ(CountRows("steps"), 0);
  EXPECT_EQ(CountRows("captures"), 0);
  EXPECT_EQ(CountRows("blobs"), 1) << "blobs are shared and stay";
  // How far the killed attempt got is kept.
  const std::vector<RetriedAttempt> killed = store.LoadRetriedAttempts(run_id);
  ASSERT_EQ(killed.size(), 1u);
  EXPECT_EQ(killed[0].task_id, "t1");
  EXPECT_FALSE(killed[0].termination.has_value());
  EXPECT_EQ(killed[0].tool_calls, 3);
  EXPECT_EQ(killed[0].prompt_tokens, 1000 + 1001 + 1002);
  EXPECT_EQ(killed[0].completion_tokens, 150);
  EXPECT_TRUE(killed[0].finished_at.empty());
  store.AppendStep(ExampleStep(second, 0));
  store.FinishEpisode(second, {});
  EXPECT_EQ(store.FinishedEpisodeKeys(run_id).size(), 2u);
  EXPECT_THROW(store.BeginEpisode(ExampleEpisode(run_id, "t1", 0)), InternalError);
  EXPECT_THROW(store.FinishEpisode(second, {}), InternalError);
  EXPECT_THROW(store.AppendStep(ExampleStep(second, 0)), InternalError)
      << "a duplicate step index violates the key";
  OutcomeRecord bad;
  bad.completion = 1.5;
  const int64_t third = store.BeginEpisode(ExampleEpisode(run_id, "t2", 0));
  EXPECT_THROW(store.FinishEpisode(third, bad), InternalError);
  EXPECT_THROW(store.MarkSubgoal(third, 4, SubgoalStatus::kAchieved, 0), InternalError);
}

TEST_F(StoreTest, FaultedEpisodeRunsAgainAndItsFaultIsKept) {
  Store store = Store::Open(path_);
  const int64_t run_id = store.FindOrCreateRun(ExampleRun()).run.id;
  const int64_t scored = store.BeginEpisode(ExampleEpisode(run_id, "t0", 0));
  OutcomeRecord failed;
  failed.termination = Termination::kStepCap;
  store.FinishEpisode(scored, failed);
  const int64_t first = store.BeginEpisode(ExampleEpisode(run_id, "t1", 0));
  for (int i = 0; i < 4; ++i) store.AppendStep(ExampleStep(first, i));
  OutcomeRecord fault;
  fault.termination = Termination::kInfraError;
  fault.tool_calls = 4;
  fault.error = "model server: HTTP 503 after 5 attempts";
  store.FinishEpisode(first, fault);
  EXPECT_EQ(store.FinishedEpisodeKeys(run_id).size(), 2u);
  EXPECT_EQ(store.UnscoredEpisodeKeys(run_id), (std::vector<EpisodeKey>{{"t1", 0}}));
  EXPECT_TRUE(store.LoadRetriedAttempts(run_id).empty());

  // A scored outcome is never replaced, whatever it was.
  EXPECT_THROW(store.BeginEpisode(ExampleEpisode(run_id, "t0", 0)), InternalError);
  const int64_t second = store.BeginEpisode(ExampleEpisode(run_id, "t1", 0));
  EXPECT_NE(second, first);
  EXPECT_TRUE(store.LoadSteps(first).empty()) << "the faulted attempt's steps go with it";
  EXPECT_TRUE(store.UnscoredEpisodeKeys(run_id).empty());
  EXPECT_EQ(store.FinishedEpisodeKeys(run_id), (std::vector<EpisodeKey>{{"t0", 0}}));
  std::vector<RetriedAttempt> kept = store.LoadRetriedAttempts(run_id);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].task_id, "t1");
  EXPECT_EQ(kept[0].repeat, 0);
  EXPECT_EQ(kept[0].termination, Termination::kInfraError);
  EXPECT_EQ(kept[0].error, fault.error);
  EXPECT_EQ(kept[0].tool_calls, 4);
  EXPECT_FALSE(kept[0].started_at.empty());
  EXPECT_FALSE(kept[0].finished_at.empty());
  EXPECT_FALSE(kept[0].retried_at.empty());

  // A second fault, then a scored outcome: both faults stay on record, in order.
  fault.termination = Termination::kSimError;
  fault.error = "MuJoCo: simulation unstable";
  store.FinishEpisode(second, fault);
  const int64_t third = store.BeginEpisode(ExampleEpisode(run_id, "t1", 0));
  store.AppendStep(ExampleStep(third, 0));
  store.FinishEpisode(third, {});
  kept = store.LoadRetriedAttempts(run_id);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[1].termination, Termination::kSimError);
  EXPECT_EQ(kept[1].error, "MuJoCo: simulation unstable");
  EXPECT_EQ(store.LoadEpisodes().size(), 2u);
  EXPECT_EQ(CountRows("steps"), 1);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST_F(StoreTest, RunTokensCountEveryAttempt) {
  Store store = Store::Open(path_);
  const int64_t run_id = store.FindOrCreateRun(ExampleRun()).run.id;
  RunRecord other_run = ExampleRun();
  other_run.seed = 8;
  const int64_t other = store.FindOrCreateRun(other_run).run.id;
  EXPECT_EQ(store.RunTokens(run_id), (std::pair<int64_t, int64_t>{0, 0}));
  OutcomeRecord spent;
  spent.prompt_tokens = 3000;
  spent.completion_tokens = 120;
  store.FinishEpisode(store.BeginEpisode(ExampleEpisode(run_id, "done", 0)), spent);
  store.FinishEpisode(store.BeginEpisode(ExampleEpisode(other, "done", 0)), spent);
  // Cut by the cap, then run again: the cut attempt's spend still counts.
  OutcomeRecord capped = spent;
  capped.termination = Termination::kCostCap;
  capped.prompt_tokens = 500;
  capped.completion_tokens = 20;
  store.FinishEpisode(store.BeginEpisode(ExampleEpisode(run_id, "capped", 0)), capped);
  EXPECT_EQ(store.UnscoredEpisodeKeys(run_id), (std::vector<EpisodeKey>{{"capped", 0}}));
  const int64_t again = store.BeginEpisode(ExampleEpisode(run_id, "capped", 0));
  // In flight: its stored steps count (1000 + 1001 prompt, 50 + 50 completion).
  store.AppendStep(ExampleStep(again, 0));
  store.AppendStep(ExampleStep(again, 1));
  EXPECT_EQ(store.RunTokens(run_id),
            (std::pair<int64_t, int64_t>{3000 + 500 + 2001, 120 + 20 + 100}));
  EXPECT_EQ(store.RunTokens(other), (std::pair<int64_t, int64_t>{3000, 120}));
  ASSERT_EQ(store.LoadRetriedAttempts(run_id).size(), 1u);
  EXPECT_EQ(store.LoadRetriedAttempts(run_id)[0].termination, Termination::kCostCap);
  EXPECT_EQ(store.LoadRetriedAttempts(run_id)[0].prompt_tokens, 500);
  EXPECT_EQ(store.LoadRetriedAttempts(run_id)[0].completion_tokens, 20);
}

TEST_F(StoreTest, VersionOneDatabaseIsMigratedInPlace) {
  int64_t run_id = 0;
  {
    Store store = Store::Open(path_);
    run_id = store.FindOrCreateRun(ExampleRun()).run.id;
    const int64_t id = store.BeginEpisode(ExampleEpisode(run_id, "t0", 0));
    store.AppendStep(ExampleStep(id, 0));
    OutcomeRecord fault;
    fault.termination = Termination::kInfraError;
    fault.error = "timeout";
    store.FinishEpisode(id, fault);
  }
  // Version 2 is version 1 plus retried_attempts, version 3 adds episodes.shortest_m, version 4
  // runs.label, version 5 sweeps: take them away to get a version 1 file.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "DROP TABLE sweeps; DROP TABLE retried_attempts; ALTER TABLE episodes "
                           "DROP COLUMN "
                           "shortest_m; ALTER TABLE runs DROP COLUMN label; UPDATE meta SET value "
                           "= '1' WHERE key = "
                           "'schema_version'; PRAGMA user_version = 1;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  EXPECT_EQ(Store::OpenReadOnly(path_).LoadEpisodes().size(), 1u) << "read as it is";
  {
    Store store = Store::Open(path_);
    EXPECT_EQ(store.UnscoredEpisodeKeys(run_id), (std::vector<EpisodeKey>{{"t0", 0}}));
    store.FinishEpisode(store.BeginEpisode(ExampleEpisode(run_id, "t0", 0)), {});
    EXPECT_EQ(store.LoadRetriedAttempts(run_id).size(), 1u);
    EXPECT_EQ(store.IntegrityCheck(), "ok");
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT (SELECT user_version FROM pragma_user_version), "
                               "(SELECT value FROM meta WHERE key = 'schema_version')",
                               -1, &s, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), kSchemaVersion);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 1))),
            std::to_string(kSchemaVersion));
  sqlite3_finalize(s);
  sqlite3_close(db);
}

TEST_F(StoreTest, VersionTwoDatabaseGainsTheShortestPathColumn) {
  int64_t run_id = 0;
  {
    Store store = Store::Open(path_);
    run_id = store.FindOrCreateRun(ExampleRun()).run.id;
    OutcomeRecord done;
    done.success = true;
    done.traveled_m = 3;
    store.FinishEpisode(store.BeginEpisode(ExampleEpisode(run_id, "t0", 0)), done);
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "DROP TABLE sweeps; ALTER TABLE episodes DROP COLUMN shortest_m; "
                           "ALTER TABLE runs DROP "
                           "COLUMN label; UPDATE meta SET value = '2' WHERE key = "
                           "'schema_version'; PRAGMA user_version = 2;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  // Read as it is: its episodes have no shortest path.
  {
    const std::vector<EpisodeRow> old = Store::OpenReadOnly(path_).LoadEpisodes();
    ASSERT_EQ(old.size(), 1u);
    EXPECT_FALSE(old[0].shortest_m);
    EXPECT_DOUBLE_EQ(old[0].traveled_m, 3);
  }
  // Migrated by a writer: old episodes keep NULL, new ones store theirs.
  Store store = Store::Open(path_);
  OutcomeRecord next;
  next.shortest_m = 1.5;
  store.FinishEpisode(store.BeginEpisode(ExampleEpisode(run_id, "t1", 0)), next);
  const std::vector<EpisodeRow> rows = store.LoadEpisodes();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].shortest_m);
  ASSERT_TRUE(rows[1].shortest_m);
  EXPECT_DOUBLE_EQ(*rows[1].shortest_m, 1.5);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST_F(StoreTest, LabelsSeparateRunsAndVersionThreeDatabasesGainThem) {
  int64_t unlabelled = 0;
  std::string unlabelled_key;
  {
    Store store = Store::Open(path_);
    const RunHandle run = store.FindOrCreateRun(ExampleRun());
    unlabelled = run.run.id;
    unlabelled_key = run.run.run_key;
    store.FinishEpisode(store.BeginEpisode(ExampleEpisode(unlabelled, "t0", 0)), {});
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "DROP TABLE sweeps; ALTER TABLE runs DROP COLUMN label; UPDATE meta "
                           "SET value = '3' "
                           "WHERE key = 'schema_version'; PRAGMA user_version = 3;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  {
    const Store old = Store::OpenReadOnly(path_);
    ASSERT_EQ(old.LoadRuns().size(), 1u);
    EXPECT_EQ(old.LoadRuns()[0].record.label, "");
    EXPECT_EQ(old.LoadEpisodes()[0].label, "");
    EpisodeFilter by_label;
    by_label.labels = {"baseline"};
    EXPECT_TRUE(old.LoadEpisodes(by_label).empty());
  }
  Store store = Store::Open(path_);
  // An unlabelled run keeps its key across the migration (--resume still finds it).
  const RunHandle again = store.FindOrCreateRun(ExampleRun());
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.run.id, unlabelled);
  EXPECT_EQ(RunKey(ExampleRun()), unlabelled_key);
  // The same configuration under a label is another run.
  RunRecord labelled = ExampleRun();
  labelled.label = "baseline";
  const RunHandle b = store.FindOrCreateRun(labelled);
  EXPECT_TRUE(b.created);
  EXPECT_NE(b.run.id, unlabelled);
  EXPECT_EQ(b.run.record.label, "baseline");
  store.FinishEpisode(store.BeginEpisode(ExampleEpisode(b.run.id, "t0", 0)), {});
  EpisodeFilter by_label;
  by_label.labels = {"baseline"};
  const std::vector<EpisodeRow> rows = store.LoadEpisodes(by_label);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].run_id, b.run.id);
  EXPECT_EQ(rows[0].label, "baseline");
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST_F(StoreTest, SweepsKeepTheirLatestMatrixAndVersionFourDatabasesGainThem) {
  {
    Store store = Store::Open(path_);
    store.FindOrCreateRun(ExampleRun());
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "DROP TABLE sweeps; UPDATE meta SET value = '4' WHERE key = "
                           "'schema_version'; PRAGMA user_version = 4;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  EXPECT_FALSE(Store::OpenReadOnly(path_).FindSweep("study")) << "read as it is";
  Store store = Store::Open(path_);
  EXPECT_FALSE(store.FindSweep("study"));
  SweepRecord sweep;
  sweep.name = "study";
  sweep.matrix_hash = "aaa";
  sweep.matrix_json = R"({"name":"study"})";
  store.PutSweep(sweep);
  const std::optional<SweepRecord> first = store.FindSweep("study");
  ASSERT_TRUE(first);
  EXPECT_EQ(first->matrix_hash, "aaa");
  EXPECT_EQ(first->matrix_json, sweep.matrix_json);
  EXPECT_FALSE(first->created_at.empty());
  sweep.matrix_hash = "bbb";
  store.PutSweep(sweep);
  const std::optional<SweepRecord> second = store.FindSweep("study");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->matrix_hash, "bbb");
  EXPECT_EQ(second->created_at, first->created_at);
  EXPECT_FALSE(store.FindSweep("other"));
  EXPECT_THROW(Store::OpenReadOnly(path_).PutSweep(sweep), InputError);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST_F(StoreTest, TwoProcessesWriteConcurrently) {
  int64_t run_id = 0;
  {
    Store store = Store::Open(path_);
    run_id = store.FindOrCreateRun(ExampleRun()).run.id;
  }
  constexpr int kSteps = 150;
  pid_t children[2];
  for (int c = 0; c < 2; ++c) {
    children[c] = fork();
    ASSERT_GE(children[c], 0);
    if (children[c] == 0) {
      int rc = 0;
      try {
        Store store = Store::Open(path_);
        const int64_t id =
            store.BeginEpisode(ExampleEpisode(run_id, "task" + std::to_string(c), 0));
        for (int i = 0; i < kSteps; ++i) store.AppendStep(ExampleStep(id, i));
        store.PutBlob(std::string("shared image"), "image/png");
        store.FinishEpisode(id, {});
      } catch (const std::exception& e) {
        std::fprintf(stderr, "child %d: %s\n", c, e.what());
        rc = 1;
      }
      _exit(rc);
    }
  }
  for (pid_t child : children) {
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  Store store = Store::Open(path_);
  EXPECT_EQ(store.LoadEpisodes().size(), 2u);
  EXPECT_EQ(CountRows("steps"), 2 * kSteps);
  EXPECT_EQ(CountRows("blobs"), 1);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST_F(StoreTest, KilledWriterLosesOnlyTheStepInFlight) {
  int64_t run_id = 0;
  {
    Store store = Store::Open(path_);
    run_id = store.FindOrCreateRun(ExampleRun()).run.id;
  }
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipe_fds[0]);
    Store store = Store::Open(path_);
    const int64_t id = store.BeginEpisode(ExampleEpisode(run_id, "killed", 0));
    for (int i = 0;; ++i) {
      store.AppendStep(ExampleStep(id, i));
      // Tell the parent this step is committed.
      const int32_t done = i + 1;
      if (write(pipe_fds[1], &done, sizeof(done)) != sizeof(done)) _exit(1);
    }
  }
  close(pipe_fds[1]);
  int32_t committed = 0;
  while (committed < 200) {
    int32_t value = 0;
    ASSERT_EQ(read(pipe_fds[0], &value, sizeof(value)), static_cast<ssize_t>(sizeof(value)));
    committed = value;
  }
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status));
  // The child ran on while the parent read: the last report still in the pipe is the number of
  // steps it saw committed before it died.
  for (int32_t value = 0; read(pipe_fds[0], &value, sizeof(value)) == sizeof(value);) {
    committed = value;
  }
  close(pipe_fds[0]);

  Store store = Store::Open(path_);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
  EXPECT_EQ(store.CountUnfinishedEpisodes(), 1);
  const int64_t rows = CountRows("steps");
  EXPECT_GE(rows, committed) << "every step reported committed survives";
  EXPECT_LE(rows, committed + 1) << "at most the step in flight beyond the last report";
  // The episode restarts cleanly.
  const int64_t again = store.BeginEpisode(ExampleEpisode(run_id, "killed", 0));
  EXPECT_EQ(CountRows("steps"), 0);
  store.FinishEpisode(again, {});
  EXPECT_EQ(store.LoadEpisodes().size(), 1u);
}

// Sets PRAGMA user_version behind the store's back.
void SetUserVersion(const std::string& path, int version) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const std::string sql = "PRAGMA user_version = " + std::to_string(version);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
}

TEST_F(StoreTest, NewerSchemaIsRefusedAndLeftAlone) {
  {
    Store store = Store::Open(path_);
    const int64_t run = store.FindOrCreateRun(ExampleRun()).run.id;
    store.FinishEpisode(store.BeginEpisode(ExampleEpisode(run, "t", 0)), {});
  }
  SetUserVersion(path_, kSchemaVersion + 1);
  const std::string before = ReadBytes(path_);
  try {
    Store::Open(path_);
    FAIL() << "a newer schema was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Store::OpenReadOnly(path_), InputError);
  EXPECT_EQ(ReadBytes(path_), before);
  SetUserVersion(path_, 0);
  EXPECT_THROW(Store::Open(path_), InputError);
  SetUserVersion(path_, kSchemaVersion);
  EXPECT_EQ(Store::Open(path_).LoadEpisodes().size(), 1u) << "the data survived the refusals";
}

TEST_F(StoreTest, NotADatabaseIsAnInputErrorAndUntouched) {
  const std::string text = "task_id,success\nt1,1\n" + std::string(4096, 'x');
  std::ofstream(path_) << text;
  try {
    Store::Open(path_);
    FAIL() << "a text file was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a SQLite database"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Store::OpenReadOnly(path_), InputError);
  EXPECT_EQ(ReadBytes(path_), text);
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
}

TEST_F(StoreTest, ForeignSqliteDatabaseIsRefused) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE photos (id INTEGER); INSERT INTO photos VALUES (1);",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  try {
    Store::Open(path_);
    FAIL() << "another application's database was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a horti-bench results database"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(CountRows("photos"), 1);
}

TEST_F(StoreTest, CorruptDatabaseIsAnInputError) {
  {
    Store store = Store::Open(path_);
    const int64_t run = store.FindOrCreateRun(ExampleRun()).run.id;
    for (int t = 0; t < 50; ++t) {
      const int64_t id = store.BeginEpisode(ExampleEpisode(run, "t" + std::to_string(t), 0));
      for (int i = 0; i < 20; ++i) store.AppendStep(ExampleStep(id, i));
      store.FinishEpisode(id, {});
    }
  }
  // Checkpointed on close; overwrite the pages after the header with garbage.
  std::string bytes = ReadBytes(path_);
  ASSERT_GT(bytes.size(), 8192u);
  for (size_t i = 4096; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 131);
  std::ofstream(path_, std::ios::binary) << bytes;
  EXPECT_THROW(
      {
        Store store = Store::OpenReadOnly(path_);
        store.LoadEpisodes();
      },
      InputError);
}

TEST_F(StoreTest, ReadOnlyRefusesWrites) {
  EXPECT_THROW(Store::OpenReadOnly(path_), InputError) << "missing file";
  EXPECT_FALSE(fs::exists(path_));
  { Store::Open(path_).FindOrCreateRun(ExampleRun()); }
  Store store = Store::OpenReadOnly(path_);
  EXPECT_EQ(store.LoadRuns().size(), 1u);
  EXPECT_THROW(store.FindOrCreateRun(ExampleRun()), InputError);
  EXPECT_THROW(store.PutBlob(std::string("x"), "image/png"), InputError);
}

TEST_F(StoreTest, StatementReadsColumnsByNameAndAbortsOnAnUnknownOne) {
  internal::Database db(path_, internal::Database::Access::kReadWrite);
  internal::Statement s(db, "SELECT 7 AS seven, 'x' AS text, NULL AS missing, 1 AS a, 2 AS a");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.Int("seven"), 7);
  EXPECT_EQ(s.Text("text"), "x");
  EXPECT_TRUE(s.IsNull("missing"));
  EXPECT_FALSE(s.IsNull("seven"));
  EXPECT_DEATH(s.Int("eight"), "result column 'eight' is not returned by 'SELECT 7 AS seven");
  EXPECT_DEATH(s.Int("a"), "result column 'a' is returned twice by");
}

}  // namespace
}  // namespace horti::store
