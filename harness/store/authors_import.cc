#include "harness/store/authors_import.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "core/authors_worlds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/sha256.h"
#include "core/yaml_reader.h"

namespace horti::store {
namespace {

constexpr const char* kFields[] = {"agent_mode",        "completeness_score", "environment_name",
                                   "load_gt_objects",   "reset_cause",        "robot_orientation",
                                   "robot_position",    "task_category",      "task_id",
                                   "task_prompt",       "tool_calls_count",   "total_tokens",
                                   "traveled_distance", "use_demonstrations", "user_name"};

// The authors ran the VLM agent on GPT-4.1 through OpenAI's API (paper, "VLM agent").
constexpr const char* kAuthorsModel = "gpt-4.1";

// Checks that a record has only the release's fields; each is then read once it is needed.
void CheckRecord(const YamlNode& record) {
  if (!record.IsMap()) record.Fail("must be a mapping of the release's fields");
  record.ForbidUnknownKeys({std::begin(kFields), std::end(kFields)});
}

std::vector<AuthorsEpisode> ReadFile(const std::string& path, const std::string& agent) {
  const std::string text = ReadFileOrThrow(path, "authors' task summary");
  const YamlNode root = ParseYaml(text, path);
  if (!root.IsSequence()) root.Fail("must be a list of episode records");
  const std::string file = std::filesystem::path(path).filename().string();
  const std::string file_hash = Sha256Hex(text);
  std::vector<AuthorsEpisode> episodes;
  const std::vector<YamlNode> records = root.Items();
  for (size_t i = 0; i < records.size(); ++i) {
    const YamlNode& r = records[i];
    CheckRecord(r);
    AuthorsEpisode e;
    const std::string world = r.Get<std::string>("environment_name");
    const std::string env = EnvOfAuthorsWorld(world);
    if (env.empty()) {
      r.At("environment_name")
          .Fail("unknown world '" + world +
                "' (expected greenhouse10, greenhouse11 or greenhouse12)");
    }
    const std::string agent_mode = r.Get<std::string>("agent_mode");
    const std::string mode = ModeForAuthorsAgentMode(agent_mode);
    if (mode.empty()) r.At("agent_mode").Fail("unknown mode '" + agent_mode + "'");
    const int64_t score = r.At("completeness_score").InRange<int64_t>(0, 100);
    const int64_t reset_cause = r.At("reset_cause").InRange<int64_t>(0, 2);
    const bool gt = r.Get<bool>("load_gt_objects");
    const bool demos = r.Get<bool>("use_demonstrations");

    RunRecord& run = e.run;
    run.source = "authors-release";
    run.agent = agent;
    run.model = agent == "vlm" ? kAuthorsModel : "";
    run.mode = mode;
    run.map = gt ? "gt" : "noisy";
    run.few_shot = demos;
    run.suite_hash = file_hash;
    run.config_json = nlohmann::json{
        {"file", file},
        {"agent_mode", agent_mode},
        {"load_gt_objects", gt},
        {"use_demonstrations",
         demos}}.dump();

    EpisodeRecord& ep = e.episode;
    ep.task_id = r.Get<std::string>("task_id");
    if (ep.task_id.empty()) r.At("task_id").Fail("must not be empty");
    ep.env = env;
    ep.category = static_cast<int>(r.At("task_category").InRange<int64_t>(0, 3));
    ep.prompt = r.Get<std::string>("task_prompt");
    ep.suite_hash = file_hash;
    ep.operator_name = r.Get<std::string>("user_name");
    nlohmann::json original;
    for (const char* field : kFields) original[field] = r.Get<std::string>(field);
    original["file"] = file;
    original["index"] = i;
    ep.extra_json = original.dump();

    OutcomeRecord& o = e.outcome;
    o.success = score == 100;
    o.termination = o.success ? Termination::kSuccess : Termination::kOperatorStopped;
    if (o.success && reset_cause != 0) {
      r.At("reset_cause")
          .Fail("a complete episode (completeness_score 100) must have reset_cause 0, got " +
                std::to_string(reset_cause));
    }
    o.completion = static_cast<double>(score) / 100.0;
    o.tool_calls = static_cast<int>(r.At("tool_calls_count").InRange<int64_t>(0, 1000000));
    o.traveled_m = r.At("traveled_distance").AtLeast(0.0);
    o.total_tokens = r.At("total_tokens").AtLeast<int64_t>(0);
    episodes.push_back(std::move(e));
  }
  return episodes;
}

}  // namespace

std::string ModeForAuthorsAgentMode(const std::string& agent_mode) {
  if (agent_mode == "navigation_manipulation_mode_v1") return "v1";
  if (agent_mode == "navigation_manipulation_mode_v2") return "polar";
  if (agent_mode == "navigation_manipulation_mode_v3") return "robot_centric";
  return "";
}

std::vector<AuthorsEpisode> ReadAuthorsRelease(const std::string& human_yaml,
                                               const std::string& vlm_yaml) {
  std::vector<AuthorsEpisode> episodes;
  if (!human_yaml.empty()) episodes = ReadFile(human_yaml, "human");
  if (!vlm_yaml.empty()) {
    std::vector<AuthorsEpisode> vlm = ReadFile(vlm_yaml, "vlm");
    std::move(vlm.begin(), vlm.end(), std::back_inserter(episodes));
  }
  return episodes;
}

AuthorsImportSummary ImportAuthorsRelease(Store& store, const std::string& human_yaml,
                                          const std::string& vlm_yaml) {
  return ImportAuthorsEpisodes(store, ReadAuthorsRelease(human_yaml, vlm_yaml));
}

AuthorsImportSummary ImportAuthorsEpisodes(Store& store, std::vector<AuthorsEpisode> episodes) {
  // A run's envs are those its episodes visit.
  std::map<std::string, std::set<std::string>> envs_by_run;
  for (AuthorsEpisode& e : episodes) envs_by_run[RunKey(e.run)].insert(e.episode.env);
  for (AuthorsEpisode& e : episodes) {
    const auto& envs = envs_by_run[RunKey(e.run)];
    e.run.envs.assign(envs.begin(), envs.end());
  }

  AuthorsImportSummary summary;
  summary.episodes_read = static_cast<int>(episodes.size());
  std::map<std::string, int64_t> run_ids;  // by run key
  std::map<int64_t, std::set<EpisodeKey>> finished;
  std::map<std::tuple<int64_t, std::string>, int> repeats;
  for (const AuthorsEpisode& e : episodes) {
    const std::string key = RunKey(e.run);
    auto run = run_ids.find(key);
    if (run == run_ids.end()) {
      const RunHandle handle = store.FindOrCreateRun(e.run);
      run = run_ids.emplace(key, handle.run.id).first;
      const std::vector<EpisodeKey> done = store.FinishedEpisodeKeys(handle.run.id);
      finished[handle.run.id] = std::set<EpisodeKey>(done.begin(), done.end());
    }
    EpisodeRecord record = e.episode;
    record.run_id = run->second;
    record.repeat = repeats[{record.run_id, record.task_id}]++;
    if (finished[record.run_id].count({record.task_id, record.repeat}) != 0) continue;
    const int64_t id = store.BeginEpisode(record);
    store.FinishEpisode(id, e.outcome);
    ++summary.episodes_added;
  }
  summary.runs = static_cast<int>(run_ids.size());
  return summary;
}

}  // namespace horti::store
