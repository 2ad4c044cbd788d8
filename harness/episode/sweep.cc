#include "harness/episode/sweep.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "agent/vlm/prompt_pack.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/sha256.h"
#include "core/yaml_reader.h"
#include "harness/episode/run.h"
#include "scenes/builtin_scenes.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

// The axes a study sets, or inherits from the top level.
const std::vector<std::string> kAxisKeys = {
    "envs",    "suite", "categories", "episodes", "episodes_per_category",
    "repeats", "maps",  "modes",      "prompts",  "baselines"};
const std::vector<std::string> kTopKeys = {
    "name",    "envs", "suite",      "categories", "episodes",     "episodes_per_category",
    "repeats", "maps", "modes",      "prompts",    "models",       "baselines",
    "studies", "seed", "supervisor", "early_stop", "max_cost_usd", "jobs"};
const std::vector<std::string> kModelKeys = {
    "label", "model", "base_url",   "api_key_env",         "mock", "max_concurrency", "temperature",
    "top_p", "seed",  "max_tokens", "episode_token_budget"};
const std::vector<std::string> kMockKeys = {"policy", "flaws", "seed"};

std::string Joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// Throws unless `text` is a usable name part: letters, digits and . _ - + : @ only, so that a
// label splits on '/'.
void CheckNamePart(const YamlNode& node, const std::string& text) {
  if (text.empty()) node.Fail("must not be empty");
  if (text.size() > 40) node.Fail("must be at most 40 characters, got '" + text + "'");
  for (char c : text) {
    if (!std::isalnum(static_cast<unsigned char>(c)) &&
        std::string("._-+:@").find(c) == std::string::npos) {
      node.Fail("may hold letters, digits and . _ - + : @ only (it is part of run labels), got '" +
                text + "'");
    }
  }
}

// The items of a list that must not be empty.
std::vector<YamlNode> NonEmptyItems(const YamlNode& node) {
  std::vector<YamlNode> items = node.Items();
  if (items.empty()) node.Fail("must not be empty");
  return items;
}

// A relative path in the matrix is relative to the matrix's directory.
std::string Resolve(const std::string& path, const std::string& base_dir) {
  const fs::path p(path);
  if (p.is_absolute() || base_dir.empty()) return path;
  return (fs::path(base_dir) / p).lexically_normal().string();
}

// Where a study's axis is: the study's own key, else the top level's.
class AxisSource {
 public:
  AxisSource(const YamlNode& top, const std::optional<YamlNode>& study)
      : top_(top), study_(study) {}
  std::optional<YamlNode> Find(const std::string& key) const {
    if (study_) {
      if (std::optional<YamlNode> own = study_->Find(key)) return own;
    }
    return top_.Find(key);
  }
  // `key` of a pair of keys that go together (episodes, episodes_per_category): a study that
  // gives either takes neither from the top level.
  std::optional<YamlNode> FindOfPair(const std::string& key, const std::string& other) const {
    if (study_ && (study_->Has(key) || study_->Has(other))) return study_->Find(key);
    return top_.Find(key);
  }
  // Throws "missing required key" at the study (or the top level).
  [[noreturn]] void Missing(const std::string& key) const {
    (study_ ? *study_ : top_)
        .FailAt(key, std::string("missing required key") +
                         (study_ ? " (give it here or at the top level)" : ""));
  }

 private:
  const YamlNode& top_;
  std::optional<YamlNode> study_;
};

std::vector<std::string> ParseEnvs(const YamlNode& node) {
  const std::vector<std::string> known = scenes::BuiltinSceneNames();
  std::vector<std::string> envs;
  for (const YamlNode& item : NonEmptyItems(node)) {
    const std::string env = item.As<std::string>();
    if (std::find(known.begin(), known.end(), env) == known.end()) {
      item.Fail("unknown environment '" + env + "' (known: " + Joined(known) + ")");
    }
    if (std::find(envs.begin(), envs.end(), env) != envs.end()) item.Fail("'" + env + "' twice");
    envs.push_back(env);
  }
  return envs;
}

std::vector<int> ParseCategories(const YamlNode& node) {
  std::vector<int> categories;
  for (const YamlNode& item : NonEmptyItems(node)) {
    const int c = item.InRange<int>(0, 3);
    if (std::find(categories.begin(), categories.end(), c) != categories.end()) {
      item.Fail(std::to_string(c) + " twice");
    }
    categories.push_back(c);
  }
  return categories;
}

std::vector<SweepMap> ParseMaps(const YamlNode& node, const std::string& base_dir) {
  std::vector<SweepMap> maps;
  for (const YamlNode& item : NonEmptyItems(node)) {
    const std::string text = item.As<std::string>();
    SweepMap m;
    if (text == ToString(MapKind::kGroundTruth) || text == ToString(MapKind::kNoisy)) {
      m.spec = m.label = text;
      m.kind = text == ToString(MapKind::kNoisy) ? MapKind::kNoisy : MapKind::kGroundTruth;
    } else {
      m.spec = Resolve(text, base_dir);
      if (!fs::is_regular_file(m.spec)) {
        item.Fail("'" + text + "' is neither gt, noisy nor a map file (" + m.spec + ")");
      }
      m.kind = MapKind::kNoisy;
      m.label = fs::path(text).stem().string();
      CheckNamePart(item, m.label);
    }
    for (const SweepMap& other : maps) {
      if (other.label == m.label) item.Fail("map '" + m.label + "' twice");
    }
    maps.push_back(m);
  }
  return maps;
}

std::vector<Mode> ParseModes(const YamlNode& node) {
  std::vector<Mode> modes;
  for (const YamlNode& item : NonEmptyItems(node)) {
    const std::string text = item.As<std::string>();
    std::optional<Mode> mode;
    for (Mode m : {Mode::kPolar, Mode::kRobotCentric}) {
      if (text == ToString(m)) mode = m;
    }
    if (!mode) item.Fail("unknown mode '" + text + "' (known: polar, robot_centric)");
    if (std::find(modes.begin(), modes.end(), *mode) != modes.end()) {
      item.Fail("'" + text + "' twice");
    }
    modes.push_back(*mode);
  }
  return modes;
}

std::vector<SweepPrompt> ParsePrompts(const YamlNode& node, const std::string& base_dir) {
  const std::vector<std::string> builtin = agent::vlm::BuiltinPromptPackNames();
  std::vector<SweepPrompt> prompts;
  for (const YamlNode& item : NonEmptyItems(node)) {
    const std::string text = item.As<std::string>();
    SweepPrompt p;
    p.load = text;
    if (std::find(builtin.begin(), builtin.end(), text) == builtin.end()) {
      p.load = Resolve(text, base_dir);
      if (!fs::is_regular_file(p.load)) {
        item.Fail("'" + text + "' is neither a built-in prompt pack (" + Joined(builtin) +
                  ") nor a file (" + p.load + ")");
      }
    }
    const agent::vlm::PromptPack pack = agent::vlm::LoadPromptPack(p.load);
    p.name = pack.name;
    p.hash = pack.Hash();
    p.few_shot = !pack.demonstrations.empty();
    p.completion_marker = pack.completion_marker;
    CheckNamePart(item, p.name);
    for (const SweepPrompt& other : prompts) {
      if (other.name == p.name) {
        item.Fail("a second pack named '" + p.name + "' (cells are labelled by pack name)");
      }
    }
    prompts.push_back(p);
  }
  return prompts;
}

std::vector<AgentKind> ParseBaselines(const YamlNode& node) {
  std::vector<AgentKind> agents;
  for (const YamlNode& item : NonEmptyItems(node)) {
    const std::string text = item.As<std::string>();
    std::optional<AgentKind> agent;
    for (AgentKind a : {AgentKind::kExpert, AgentKind::kRandom}) {
      if (text == ToString(a)) agent = a;
    }
    if (!agent) item.Fail("unknown baseline agent '" + text + "' (known: expert, random)");
    if (std::find(agents.begin(), agents.end(), *agent) != agents.end()) {
      item.Fail("'" + text + "' twice");
    }
    agents.push_back(*agent);
  }
  return agents;
}

// `suite: {env: file}`: every env named must be one of the study's.
std::map<std::string, std::string> ParseSuites(const YamlNode& node,
                                               const std::vector<std::string>& envs,
                                               const std::string& base_dir) {
  std::map<std::string, std::string> suites;
  for (const auto& [env, file] : node.Entries()) {
    if (std::find(envs.begin(), envs.end(), env) == envs.end()) {
      file.Fail("'" + env + "' is not one of the envs (" + Joined(envs) + ")");
    }
    const std::string path = Resolve(file.As<std::string>(), base_dir);
    if (!fs::is_regular_file(path)) file.Fail("no suite file '" + path + "'");
    suites[env] = path;
  }
  return suites;
}

// The tasks a study selects from an env's suite, in suite order.
std::vector<std::string> SelectStudyTasks(const SweepStudy& s, const tasks::Suite& suite) {
  std::vector<std::string> ids;
  std::map<int, int> per_category;
  for (const tasks::Task& t : suite.tasks) {
    const int category = static_cast<int>(t.category);
    if (!s.categories.empty() &&
        std::find(s.categories.begin(), s.categories.end(), category) == s.categories.end()) {
      continue;
    }
    if (s.episodes_per_category > 0 && per_category[category]++ >= s.episodes_per_category) {
      continue;
    }
    ids.push_back(t.id);
    if (s.episodes > 0 && static_cast<int>(ids.size()) >= s.episodes) break;
  }
  return ids;
}

tasks::Suite LoadStudySuite(const SweepStudy& s, const std::string& env) {
  RunSpec spec;
  spec.env = env;
  const auto it = s.suites.find(env);
  if (it != s.suites.end()) spec.suite_file = it->second;
  return LoadRunSuite(spec);
}

// Every env's selection must hold a task.
void CheckSelections(const AxisSource& axes, const SweepStudy& s) {
  for (const std::string& env : s.envs) {
    const tasks::Suite suite = LoadStudySuite(s, env);
    if (!SelectStudyTasks(s, suite).empty()) continue;
    std::optional<YamlNode> at = axes.Find("categories");
    if (!at) at = axes.Find("envs");
    at->Fail("selects no task of " + env + "'s suite '" + suite.name + "'");
  }
}

SweepStudy ParseStudy(const AxisSource& axes, const std::string& base_dir) {
  SweepStudy s;
  const std::optional<YamlNode> envs = axes.Find("envs");
  if (!envs) axes.Missing("envs");
  s.envs = ParseEnvs(*envs);
  if (const auto n = axes.Find("suite")) s.suites = ParseSuites(*n, s.envs, base_dir);
  if (const auto n = axes.Find("categories")) s.categories = ParseCategories(*n);
  const std::optional<YamlNode> episodes = axes.FindOfPair("episodes", "episodes_per_category");
  const std::optional<YamlNode> per_category = axes.FindOfPair("episodes_per_category", "episodes");
  if (episodes) s.episodes = episodes->AtLeast<int>(0);
  if (per_category) s.episodes_per_category = per_category->AtLeast<int>(0);
  if (s.episodes > 0 && s.episodes_per_category > 0) {
    per_category->Fail("give episodes or episodes_per_category, not both");
  }
  if (const auto n = axes.Find("repeats")) s.repeats = n->InRange<int>(1, 100);
  if (const auto n = axes.Find("maps")) {
    s.maps = ParseMaps(*n, base_dir);
  } else {
    s.maps = {
        {ToString(MapKind::kGroundTruth), ToString(MapKind::kGroundTruth), MapKind::kGroundTruth}};
  }
  s.modes = {Mode::kRobotCentric};
  if (const auto n = axes.Find("modes")) s.modes = ParseModes(*n);
  s.prompts = {};
  if (const auto n = axes.Find("prompts")) s.prompts = ParsePrompts(*n, base_dir);
  if (const auto n = axes.Find("baselines")) s.baselines = ParseBaselines(*n);
  CheckSelections(axes, s);
  return s;
}

// The sampling and limit keys of a model entry.
void ParseModelOptions(const YamlNode& entry, agent::vlm::VlmAgentOptions& o) {
  if (const auto n = entry.Find("max_concurrency")) o.max_concurrency = n->InRange<int>(0, 256);
  if (const auto n = entry.Find("temperature")) o.sampling.temperature = n->InRange<double>(0, 2);
  if (const auto n = entry.Find("top_p")) {
    o.sampling.top_p = n->InRange<double>(0, 1);
    if (*o.sampling.top_p == 0) n->Fail("must be in (0, 1], got 0");
  }
  if (const auto n = entry.Find("seed")) o.sampling.seed = n->AtLeast<int64_t>(0);
  if (const auto n = entry.Find("max_tokens")) o.sampling.max_tokens = n->AtLeast<int64_t>(1);
  if (const auto n = entry.Find("episode_token_budget")) {
    o.episode_token_budget = n->AtLeast<int64_t>(0);
  }
}

SweepMock ParseMock(const YamlNode& node, const SweepChecks& checks) {
  node.ForbidUnknownKeys(kMockKeys);
  SweepMock m;
  if (const auto n = node.Find("policy")) {
    m.policy = n->As<std::string>();
    if (m.policy != "expert") n->Fail("unknown mock policy '" + m.policy + "' (known: expert)");
  }
  if (const auto n = node.Find("seed")) m.seed = n->As<uint64_t>();
  if (const auto n = node.Find("flaws")) {
    m.flaws = n->As<std::string>();
    if (checks.canonical_flaws) {
      try {
        m.flaws = checks.canonical_flaws(m.flaws, m.seed);
      } catch (const InputError& e) {
        n->Fail(e.what());
      }
    }
  }
  return m;
}

// Records a problem with the API key: an error, or a dry run's warning.
void KeyProblem(const YamlNode& node, const std::string& problem, const SweepChecks& checks,
                SweepMatrix& matrix) {
  if (checks.require_api_keys) node.Fail(problem);
  matrix.warnings.push_back(node.source() + ": " + node.path() + ": " + problem + " (line " +
                            std::to_string(node.line()) + ")");
}

// The endpoint and key of a model that is not a mock.
void CheckEndpoint(const YamlNode& entry, const SweepModel& m, const SweepChecks& checks,
                   SweepMatrix& matrix) {
  const auto getenv = checks.getenv ? checks.getenv : [](const char* n) { return std::getenv(n); };
  if (const auto n = entry.Find("api_key_env")) {
    const char* value = getenv(m.vlm.api_key_env.c_str());
    if (!value || !*value) {
      KeyProblem(*n, "the variable " + m.vlm.api_key_env + " is not set", checks, matrix);
    }
    return;
  }
  try {
    agent::vlm::ResolveEndpoint(m.vlm, getenv);
  } catch (const InputError& e) {
    KeyProblem(entry.Find("base_url") ? *entry.Find("base_url") : entry,
               std::string(e.what()) + "; name the variable with api_key_env", checks, matrix);
  }
}

SweepModel ParseModel(const YamlNode& entry, const SweepChecks& checks, bool cost_cap,
                      SweepMatrix& matrix) {
  entry.ForbidUnknownKeys(kModelKeys);
  SweepModel m;
  m.line = entry.line();
  const YamlNode label = entry.At("label");
  m.label = label.As<std::string>();
  CheckNamePart(label, m.label);
  ParseModelOptions(entry, m.vlm);
  if (const auto n = entry.Find("api_key_env")) m.vlm.api_key_env = n->As<std::string>();
  if (const auto mock = entry.Find("mock")) {
    for (const char* key : {"base_url", "api_key_env"}) {
      if (entry.Has(key)) entry.At(key).Fail("a mock model has no " + std::string(key));
    }
    m.mock = ParseMock(*mock, checks);
    // Mocks are told apart by model name too (in `compare --by model`, the price table, the
    // model-call log).
    m.vlm.model = entry.Get<std::string>("model", "mock-" + m.label);
    return m;
  }
  const YamlNode model = entry.At("model");
  m.vlm.model = model.As<std::string>();
  if (m.vlm.model.empty()) model.Fail("must not be empty");
  if (const auto n = entry.Find("base_url")) {
    m.vlm.base_url = n->As<std::string>();
    if (m.vlm.base_url.rfind("http://", 0) != 0 && m.vlm.base_url.rfind("https://", 0) != 0) {
      n->Fail("must start with http:// or https://, got '" + m.vlm.base_url + "'");
    }
  }
  if (cost_cap && checks.priced && !checks.priced(m.vlm.model)) {
    model.Fail("the price table has no price for '" + m.vlm.model +
               "', which max_cost_usd needs (give --prices FILE with its prices)");
  }
  CheckEndpoint(entry, m, checks, matrix);
  return m;
}

std::vector<SweepModel> ParseModels(const YamlNode& node, const SweepChecks& checks, bool cost_cap,
                                    SweepMatrix& matrix) {
  std::vector<SweepModel> models;
  std::map<std::string, std::pair<int, std::string>> concurrency;  // base_url -> (limit, label)
  for (const YamlNode& entry : NonEmptyItems(node)) {
    SweepModel m = ParseModel(entry, checks, cost_cap, matrix);
    for (const SweepModel& other : models) {
      if (other.label == m.label) {
        entry.At("label").Fail("duplicate label '" + m.label + "'");
      }
    }
    if (!m.mock) {
      // One endpoint has one limit on requests in flight, shared by all its cells.
      const auto [it, added] =
          concurrency.emplace(m.vlm.base_url, std::pair{m.vlm.max_concurrency, m.label});
      if (!added && it->second.first != m.vlm.max_concurrency) {
        (entry.Find("max_concurrency") ? *entry.Find("max_concurrency") : entry)
            .Fail("max_concurrency " + std::to_string(m.vlm.max_concurrency) + " differs from " +
                  std::to_string(it->second.first) + " of model '" + it->second.second +
                  "' on the same base_url");
      }
    }
    models.push_back(std::move(m));
  }
  return models;
}

void ParseStudies(const YamlNode& root, const std::string& base_dir, SweepMatrix& matrix) {
  const std::optional<YamlNode> studies = root.Find("studies");
  if (!studies) {
    matrix.studies.push_back(ParseStudy(AxisSource(root, std::nullopt), base_dir));
    return;
  }
  std::vector<std::string> known = kAxisKeys;
  known.insert(known.begin(), "name");
  for (const YamlNode& node : NonEmptyItems(*studies)) {
    node.ForbidUnknownKeys(known);
    const YamlNode name = node.At("name");
    SweepStudy study = ParseStudy(AxisSource(root, node), base_dir);
    study.name = name.As<std::string>();
    CheckNamePart(name, study.name);
    for (const SweepStudy& other : matrix.studies) {
      if (other.name == study.name) name.Fail("duplicate study name '" + study.name + "'");
    }
    matrix.studies.push_back(std::move(study));
  }
}

// Every study must run something, and a study with models needs prompts.
void CheckStudiesRunSomething(const YamlNode& root, const SweepMatrix& matrix) {
  for (size_t i = 0; i < matrix.studies.size(); ++i) {
    const SweepStudy& s = matrix.studies[i];
    const std::string where =
        matrix.studies.size() > 1 || !s.name.empty() ? "studies[" + std::to_string(i) + "]" : "";
    if (matrix.models.empty() && s.baselines.empty()) {
      if (where.empty()) root.Fail("runs nothing: give models or baselines");
      root.FailAt(where, "runs nothing: give models or baselines");
    }
    if (!matrix.models.empty() && s.prompts.empty()) {
      if (where.empty()) root.Fail("missing required key 'prompts' (the models need one)");
      root.FailAt(where, "missing required key 'prompts' (the models need one)");
    }
  }
}

ordered_json SamplingJson(const agent::vlm::VlmAgentOptions& o) {
  ordered_json j = ordered_json::object();
  if (o.sampling.temperature) j["temperature"] = *o.sampling.temperature;
  if (o.sampling.top_p) j["top_p"] = *o.sampling.top_p;
  if (o.sampling.seed) j["seed"] = *o.sampling.seed;
  if (o.sampling.max_tokens) j["max_tokens"] = *o.sampling.max_tokens;
  if (o.episode_token_budget) j["episode_token_budget"] = o.episode_token_budget;
  return j;
}

ordered_json ModelJson(const SweepModel& m) {
  ordered_json j;
  j["label"] = m.label;
  j["model"] = m.vlm.model;
  if (m.mock) {
    j["mock"] = {{"policy", m.mock->policy}, {"flaws", m.mock->flaws}, {"seed", m.mock->seed}};
  } else {
    j["base_url"] = m.vlm.base_url;
  }
  j["sampling"] = SamplingJson(m.vlm);
  return j;
}

std::string FileHash(const std::string& path) { return Sha256Hex(ReadFileOrThrow(path, "file")); }

ordered_json StudyJson(const SweepStudy& s) {
  ordered_json j;
  j["name"] = s.name;
  j["envs"] = s.envs;
  ordered_json suites = ordered_json::object();
  for (const auto& [env, file] : s.suites) suites[env] = FileHash(file);
  j["suites"] = suites;
  j["categories"] = s.categories;
  j["episodes"] = s.episodes;
  j["episodes_per_category"] = s.episodes_per_category;
  j["repeats"] = s.repeats;
  ordered_json maps = ordered_json::array();
  for (const SweepMap& m : s.maps) {
    maps.push_back(m.spec == m.label ? m.label : m.label + ":" + FileHash(m.spec));
  }
  j["maps"] = maps;
  ordered_json modes = ordered_json::array();
  for (Mode m : s.modes) modes.push_back(ToString(m));
  j["modes"] = modes;
  ordered_json prompts = ordered_json::array();
  for (const SweepPrompt& p : s.prompts) prompts.push_back(p.name + ":" + p.hash);
  j["prompts"] = prompts;
  ordered_json baselines = ordered_json::array();
  for (AgentKind a : s.baselines) baselines.push_back(ToString(a));
  j["baselines"] = baselines;
  return j;
}

// What differs between two lists of objects identified by `key`.
void DescribeListChange(const std::string& what, const nlohmann::json& a, const nlohmann::json& b,
                        const std::string& key, std::vector<std::string>& out) {
  std::map<std::string, nlohmann::json> old_items, new_items;
  std::vector<std::string> order;
  for (const auto& item : a) old_items[item.value(key, "")] = item;
  for (const auto& item : b) {
    new_items[item.value(key, "")] = item;
    order.push_back(item.value(key, ""));
  }
  for (const auto& [name, item] : old_items) {
    if (!new_items.count(name)) out.push_back(what + " '" + name + "' removed");
  }
  for (const std::string& name : order) {
    const auto it = old_items.find(name);
    if (it == old_items.end()) {
      out.push_back(what + " '" + name + "' added");
      continue;
    }
    std::vector<std::string> keys;
    for (const auto& [k, v] : new_items[name].items()) {
      if (!it->second.contains(k) || it->second[k] != v) keys.push_back(k);
    }
    if (keys.empty()) continue;
    // A matrix without studies has one, unnamed.
    out.push_back((name.empty() ? "" : what + " '" + name + "': ") + Joined(keys) + " changed");
  }
}

}  // namespace

SweepMatrix ParseSweepMatrix(const std::string& yaml_text, const std::string& source,
                             const SweepChecks& checks,
                             const std::optional<std::string>& models_override) {
  const YamlNode root = ParseYaml(yaml_text, source);
  if (root.IsNull()) root.Fail("an empty matrix (it needs at least name and envs)");
  root.ForbidUnknownKeys(kTopKeys);
  const std::string base_dir = fs::path(source).parent_path().string();
  SweepMatrix m;
  m.source = source;
  const YamlNode name = root.At("name");
  m.name = name.As<std::string>();
  CheckNamePart(name, m.name);
  if (const auto n = root.Find("seed")) m.seed = n->As<uint64_t>();
  if (const auto n = root.Find("supervisor")) {
    const std::string text = n->As<std::string>();
    if (text != ToString(SupervisorKind::kJudge) &&
        text != ToString(SupervisorKind::kAcknowledge)) {
      n->Fail("unknown supervisor '" + text + "' (known: judge, acknowledge)");
    }
    m.supervisor = text == ToString(SupervisorKind::kJudge) ? SupervisorKind::kJudge
                                                            : SupervisorKind::kAcknowledge;
  }
  if (const auto n = root.Find("early_stop")) m.early_stop = n->InRange<int>(0, 1000);
  if (const auto n = root.Find("max_cost_usd")) m.max_cost_usd = n->AtLeast<double>(0);
  if (const auto n = root.Find("jobs")) m.jobs = n->InRange<int>(1, 64);
  if (models_override) {
    const YamlNode models = ParseYaml(*models_override, "--models");
    m.models = ParseModels(models, checks, m.max_cost_usd > 0, m);
  } else if (const auto n = root.Find("models")) {
    m.models = ParseModels(*n, checks, m.max_cost_usd > 0, m);
  }
  ParseStudies(root, base_dir, m);
  CheckStudiesRunSomething(root, m);
  ExpandSweep(m);  // the task selections and cells are checked here, before anything runs
  return m;
}

SweepMatrix LoadSweepMatrix(const std::string& path, const SweepChecks& checks,
                            const std::optional<std::string>& models_override) {
  return ParseSweepMatrix(ReadFileOrThrow(path, "sweep matrix"), path, checks, models_override);
}

std::vector<SweepCell> ExpandSweep(const SweepMatrix& matrix) {
  std::vector<SweepCell> cells;
  std::map<std::pair<std::string, std::string>, std::string> study_of;  // (label, env) -> study
  for (const SweepStudy& s : matrix.studies) {
    std::map<std::string, std::vector<std::string>> tasks_of;
    for (const std::string& env : s.envs) {
      const tasks::Suite suite = LoadStudySuite(s, env);
      tasks_of[env] = SelectStudyTasks(s, suite);
    }
    auto add = [&](SweepCell cell) {
      cell.study = s.name;
      const auto suite = s.suites.find(cell.env);
      if (suite != s.suites.end()) cell.suite_file = suite->second;
      cell.task_ids = tasks_of[cell.env];
      cell.repeats = s.repeats;
      const auto [it, added] = study_of.emplace(std::pair{cell.label, cell.env}, s.name);
      if (!added) {
        throw InputError(matrix.source, "studies",
                         "the cell " + cell.label + " on " + cell.env + " is in studies '" +
                             it->second + "' and '" + s.name + "'");
      }
      cells.push_back(std::move(cell));
    };
    for (size_t model = 0; model < matrix.models.size(); ++model) {
      for (const SweepPrompt& prompt : s.prompts) {
        for (Mode mode : s.modes) {
          for (const SweepMap& map : s.maps) {
            for (const std::string& env : s.envs) {
              SweepCell c;
              c.label = matrix.name + "/" + matrix.models[model].label + "/" + prompt.name + "/" +
                        ToString(mode) + "/" + map.label;
              c.env = env;
              c.agent = AgentKind::kVlm;
              c.model = static_cast<int>(model);
              c.prompt = prompt;
              c.mode = mode;
              c.map = map;
              add(std::move(c));
            }
          }
        }
      }
    }
    for (AgentKind agent : s.baselines) {
      for (Mode mode : s.modes) {
        for (const SweepMap& map : s.maps) {
          for (const std::string& env : s.envs) {
            SweepCell c;
            c.label = matrix.name + "/" + ToString(agent) + "/" + ToString(mode) + "/" + map.label;
            c.env = env;
            c.agent = agent;
            c.mode = mode;
            c.map = map;
            add(std::move(c));
          }
        }
      }
    }
  }
  for (const SweepCell& c : cells) ValidateRunLabel(c.label, matrix.source + ": name");
  return cells;
}

std::string CanonicalSweepJson(const SweepMatrix& matrix) {
  ordered_json j;
  j["name"] = matrix.name;
  j["seed"] = matrix.seed;
  j["supervisor"] = ToString(matrix.supervisor);
  j["early_stop"] = matrix.early_stop;
  ordered_json models = ordered_json::array();
  for (const SweepModel& m : matrix.models) models.push_back(ModelJson(m));
  j["models"] = models;
  ordered_json studies = ordered_json::array();
  for (const SweepStudy& s : matrix.studies) studies.push_back(StudyJson(s));
  j["studies"] = studies;
  return j.dump();
}

std::string DescribeSweepChange(const std::string& old_json, const std::string& new_json) {
  nlohmann::json a, b;
  try {
    a = nlohmann::json::parse(old_json);
    b = nlohmann::json::parse(new_json);
  } catch (const nlohmann::json::exception&) {
    return old_json == new_json ? "" : "the matrix";
  }
  std::vector<std::string> out;
  for (const auto& [key, value] : b.items()) {
    if (a.contains(key) && a[key] == value) continue;
    if ((key == "models" || key == "studies") && a.contains(key) && a[key].is_array() &&
        value.is_array()) {
      DescribeListChange(key == "models" ? "model" : "study", a[key], value,
                         key == "models" ? "label" : "name", out);
    } else {
      out.push_back(key);
    }
  }
  std::string text;
  for (const std::string& item : out) text += (text.empty() ? "" : "; ") + item;
  return text;
}

}  // namespace horti::episode
