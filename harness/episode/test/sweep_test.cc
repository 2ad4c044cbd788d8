#include "harness/episode/sweep.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "harness/episode/run.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

// The message of the InputError that parsing `text` throws ("" when it parses).
std::string ParseError(const std::string& text, SweepChecks checks = {},
                       const std::optional<std::string>& models = std::nullopt) {
  try {
    ParseSweepMatrix(text, "m.yaml", checks, models);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kStudy = R"(name: study
envs: [mono, simple_poly]
categories: [0, 3]
episodes: 3
repeats: 2
maps: [gt, noisy]
modes: [polar]
prompts: [zero_shot, few_shot]
models:
  - {label: a, mock: {policy: expert}}
  - {label: b, base_url: "http://127.0.0.1:9/v1", model: local-vlm, temperature: 0}
baselines: [expert]
)";

TEST(SweepMatrixTest, ExpandsModelAndBaselineCellsOverOneTaskSelectionPerEnv) {
  const SweepMatrix m = ParseSweepMatrix(kStudy, "m.yaml", {});
  ASSERT_EQ(m.models.size(), 2u);
  EXPECT_EQ(m.models[0].vlm.model, "mock-a") << "a mock is named after its label";
  EXPECT_TRUE(m.models[0].mock);
  EXPECT_EQ(m.models[1].vlm.base_url, "http://127.0.0.1:9/v1");
  EXPECT_EQ(*m.models[1].vlm.sampling.temperature, 0);
  const std::vector<SweepCell> cells = ExpandSweep(m);
  // 2 models x 2 prompts x 1 mode x 2 maps x 2 envs + 1 baseline x 1 x 2 x 2.
  ASSERT_EQ(cells.size(), 16u + 4u);
  EXPECT_EQ(cells[0].label, "study/a/zero_shot/polar/gt");
  EXPECT_EQ(cells[0].env, "mono");
  EXPECT_EQ(cells[1].label, "study/a/zero_shot/polar/gt");
  EXPECT_EQ(cells[1].env, "simple_poly");
  EXPECT_EQ(cells[2].label, "study/a/zero_shot/polar/noisy");
  EXPECT_EQ(cells[4].label, "study/a/few_shot/polar/gt");
  EXPECT_TRUE(cells[4].prompt.few_shot);
  EXPECT_EQ(cells[8].label, "study/b/zero_shot/polar/gt");
  EXPECT_EQ(cells[16].label, "study/expert/polar/gt");
  EXPECT_EQ(cells[16].agent, AgentKind::kExpert);
  EXPECT_EQ(cells[19].label, "study/expert/polar/noisy");
  std::map<std::string, std::vector<std::string>> tasks_of_env;
  std::set<std::pair<std::string, std::string>> keys;
  for (const SweepCell& c : cells) {
    EXPECT_EQ(c.repeats, 2);
    EXPECT_EQ(c.episodes(), 6);
    EXPECT_TRUE(keys.insert({c.label, c.env}).second) << "duplicate cell " << c.label;
    auto [it, added] = tasks_of_env.emplace(c.env, c.task_ids);
    EXPECT_EQ(it->second, c.task_ids) << "every cell of an env runs the same tasks";
  }
  // The first three tasks of categories 0 and 3, in suite order.
  EXPECT_EQ(tasks_of_env["mono"],
            (std::vector<std::string>{"mono-c0-01", "mono-c0-02", "mono-c0-03"}));
}

TEST(SweepMatrixTest, StudiesInheritTheTopLevelAxesAndSelectPerCategory) {
  const SweepMatrix m = ParseSweepMatrix(R"(name: paper
prompts: [zero_shot]
models: [{label: vlm, mock: {}}]
studies:
  - {name: noiseless, envs: [mono, complex_poly], categories: [1], episodes: 2}
  - name: noisy
    envs: [complex_poly]
    episodes_per_category: 2
    maps: [noisy]
    modes: [polar, robot_centric]
    prompts: [zero_shot, few_shot]
    baselines: [expert]
)",
                                         "m.yaml", {});
  const std::vector<SweepCell> cells = ExpandSweep(m);
  ASSERT_EQ(cells.size(), 2u + 4u + 2u);
  EXPECT_EQ(cells[0].label, "paper/vlm/zero_shot/robot_centric/gt");
  EXPECT_EQ(cells[0].study, "noiseless");
  EXPECT_EQ(cells[0].task_ids, (std::vector<std::string>{"mono-c1-01", "mono-c1-02"}));
  EXPECT_EQ(cells[2].label, "paper/vlm/zero_shot/polar/noisy");
  EXPECT_EQ(cells[2].study, "noisy");
  ASSERT_EQ(cells[2].task_ids.size(), 8u) << "two of each of the four categories";
  EXPECT_EQ(cells[2].task_ids[0], "complex_poly-c0-01");
  EXPECT_EQ(cells[2].task_ids[2], "complex_poly-c1-01");
  EXPECT_EQ(cells[6].label, "paper/expert/polar/noisy");
}

TEST(SweepMatrixTest, BadMatricesNameFileFieldAndLine) {
  struct Case {
    std::string text, error;
  };
  const std::string head = "name: s\nenvs: [mono]\nprompts: [zero_shot]\n";
  const std::string mock = "models: [{label: m, mock: {}}]\n";
  const std::vector<Case> cases = {
      {head + mock + "episodez: 3\n", "m.yaml: episodez: unknown key .*\\(line 5\\)"},
      {"name: s\nenvs: [mono, jungle]\n" + mock,
       "m.yaml: envs\\[1\\]: unknown environment 'jungle' \\(known: .*\\) \\(line 2\\)"},
      {"name: s\nenvs: [mono]\nprompts: [zero_shot, chatty.yaml]\n" + mock,
       "m.yaml: prompts\\[1\\]: 'chatty.yaml' is neither a built-in prompt pack .*\\(line 3\\)"},
      {head + "baselines: [expert, oracle]\n",
       "m.yaml: baselines\\[1\\]: unknown baseline agent 'oracle' .*\\(line 4\\)"},
      {head + "modes: [polar, sideways]\n" + mock, "m.yaml: modes\\[1\\]: unknown mode 'sideways'"},
      {head + "maps: [gt, blurry]\n" + mock, "m.yaml: maps\\[1\\]: 'blurry' is neither gt, noisy"},
      {head + "models: []\n", "m.yaml: models: must not be empty \\(line 4\\)"},
      {"name: s\nenvs: []\n" + mock, "m.yaml: envs: must not be empty \\(line 2\\)"},
      {head + "models:\n  - {label: m, mock: {}}\n  - {label: m, model: x, base_url: "
              "'http://h/v1'}\n",
       "m.yaml: models\\[1\\].label: duplicate label 'm' \\(line 6\\)"},
      {head + "models: [{label: 'a/b', mock: {}}]\n",
       "m.yaml: models\\[0\\].label: may hold letters, digits"},
      {head + "max_cost_usd: 5\nmodels: [{label: q, model: qwen, base_url: 'http://h/v1'}]\n",
       "m.yaml: models\\[0\\].model: the price table has no price for 'qwen'.* \\(line 5\\)"},
      {head + "models: [{label: q, model: qwen, base_url: 'http://h/v1', api_key_env: NO_KEY}]\n",
       "m.yaml: models\\[0\\].api_key_env: the variable NO_KEY is not set \\(line 4\\)"},
      {head + "models: [{label: o, model: gpt-4.1}]\n",
       "m.yaml: models\\[0\\]: OPENAI_API_KEY: not set"},
      {head + "episodes: 2\nepisodes_per_category: 1\n" + mock,
       "m.yaml: episodes_per_category: give episodes or episodes_per_category, not both"},
      {"name: s\nenvs: [mono]\n" + mock, "m.yaml: missing required key 'prompts'"},
      {"name: s\nenvs: [mono]\n", "m.yaml: runs nothing: give models or baselines"},
      {"envs: [mono]\nbaselines: [expert]\n", "m.yaml: name: missing required key"},
      {head + mock + "models2: 1\n", "unknown key"},
      {head + "categories: [0, 4]\n" + mock, "m.yaml: categories\\[1\\]: must be in \\[0, 3\\]"},
      {head + mock + "studies:\n  - {name: a, baselines: [expert]}\n  - {name: a, envs: [mono]}\n",
       "m.yaml: studies\\[1\\].name: duplicate study name 'a'"},
      {head + mock + "studies:\n  - {name: a}\n  - {name: b, categories: [0]}\n",
       "the cell s/m/zero_shot/robot_centric/gt on mono is in studies 'a' and 'b'"},
      {head + "models: [{label: m, mock: {policy: oracle}}]\n",
       "m.yaml: models\\[0\\].mock.policy: unknown mock policy 'oracle'"},
      {head + "models: [{label: m, mock: {}, base_url: 'http://h/v1'}]\n",
       "m.yaml: models\\[0\\].base_url: a mock model has no base_url"},
      {head + "models: [{label: m, model: x, base_url: 'http://h/v1', temperature: 3}]\n",
       "m.yaml: models\\[0\\].temperature: must be in \\[0, 2\\], got 3"},
      {head + "models:\n  - {label: a, model: x, base_url: 'http://h/v1', max_concurrency: 2}\n"
              "  - {label: b, model: y, base_url: 'http://h/v1'}\n",
       "m.yaml: models\\[1\\]: max_concurrency 4 differs from 2 of model 'a' on the same base_url"},
  };
  SweepChecks checks;
  checks.priced = [](const std::string& model) { return model == "gpt-4.1"; };
  checks.getenv = [](const char*) -> const char* { return nullptr; };
  for (const Case& c : cases) {
    const std::string error = ParseError(c.text, checks);
    EXPECT_TRUE(std::regex_search(error, std::regex(c.error)))
        << "matrix:\n"
        << c.text << "\nerror: " << error << "\nexpected /" << c.error << "/";
  }
}

TEST(SweepMatrixTest, SuiteFilesAreRelativeToTheMatrixAndEverySelectionHoldsATask) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("sweep_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "sub");
  tasks::Suite suite = tasks::LoadSuite(std::string(HORTI_SOURCE_DIR) + "/tasks/suites/mono.json");
  suite.name = "mono_c0";
  std::erase_if(suite.tasks,
                [](const tasks::Task& t) { return static_cast<int>(t.category) != 0; });
  {
    std::ofstream out(dir / "sub" / "mono_c0.json");
    out << tasks::SuiteToJson(suite);
  }
  const std::string matrix = (dir / "m.yaml").string();
  const std::string text =
      "name: s\nenvs: [mono]\nsuite: {mono: sub/mono_c0.json}\nbaselines: [expert]\n";
  const std::vector<SweepCell> cells = ExpandSweep(ParseSweepMatrix(text, matrix, {}));
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].suite_file, (dir / "sub" / "mono_c0.json").string());
  EXPECT_EQ(cells[0].task_ids.size(), suite.tasks.size());
  try {
    ParseSweepMatrix(text + "categories: [1, 2]\n", matrix, {});
    ADD_FAILURE() << "a selection without tasks parsed";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              matrix + ": categories: selects no task of mono's suite 'mono_c0' (line 5)");
  }
  std::filesystem::remove_all(dir);
}

TEST(SweepMatrixTest, ADryRunWarnsOfAMissingKeyAndModelsCanBeReplaced) {
  const std::string text =
      "name: s\nenvs: [mono]\nprompts: [zero_shot]\nmax_cost_usd: 5\n"
      "models: [{label: o, model: gpt-4.1, api_key_env: NO_KEY}]\n";
  SweepChecks checks;
  checks.getenv = [](const char*) -> const char* { return nullptr; };
  checks.require_api_keys = false;
  const SweepMatrix m = ParseSweepMatrix(text, "m.yaml", checks);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("NO_KEY is not set"), std::string::npos);
  const SweepMatrix replaced =
      ParseSweepMatrix(text, "m.yaml", checks, "[{label: local, mock: {seed: 2}}]");
  ASSERT_EQ(replaced.models.size(), 1u);
  EXPECT_EQ(replaced.models[0].label, "local");
  EXPECT_TRUE(replaced.warnings.empty());
  EXPECT_NE(ParseError(text, checks, "[{label: x}]").find("--models: [0]"), std::string::npos);
}

TEST(SweepMatrixTest, FlawsAreCanonicalAndTheirErrorsNameTheField) {
  SweepChecks checks;
  checks.canonical_flaws = [](const std::string& text, uint64_t seed) -> std::string {
    if (text.find("bad") != std::string::npos) throw InputError("bad: unknown kind 'bad'");
    return text == "b=1,a=1" ? "a=1,b=1 seed " + std::to_string(seed) : text;
  };
  const std::string head = "name: s\nenvs: [mono]\nprompts: [zero_shot]\nmodels:\n";
  const SweepMatrix m =
      ParseSweepMatrix(head + "  - {label: f, model: custom, mock: {flaws: 'b=1,a=1', seed: 7}}\n",
                       "m.yaml", checks);
  ASSERT_TRUE(m.models[0].mock);
  EXPECT_EQ(m.models[0].mock->flaws, "a=1,b=1 seed 7");
  EXPECT_EQ(m.models[0].mock->seed, 7u);
  EXPECT_EQ(m.models[0].vlm.model, "custom");
  EXPECT_EQ(ParseError(head + "  - {label: f, mock: {flaws: 'bad=1'}}\n", checks),
            "m.yaml: models[0].mock.flaws: bad: unknown kind 'bad' (line 5)");
}

TEST(SweepMatrixTest, CanonicalJsonIgnoresLayoutAndWhatMayChangeAndNamesWhatChanged) {
  const std::string a = CanonicalSweepJson(ParseSweepMatrix(kStudy, "m.yaml", {}));
  std::string reformatted = std::string("# a comment\n") + kStudy + "jobs: 4\nmax_cost_usd: 0\n";
  EXPECT_EQ(CanonicalSweepJson(ParseSweepMatrix(reformatted, "m.yaml", {})), a);
  std::string changed = kStudy;
  changed.replace(changed.find("temperature: 0"), 14, "temperature: 1");
  changed.replace(changed.find("episodes: 3"), 11, "episodes: 4");
  const std::string b = CanonicalSweepJson(ParseSweepMatrix(changed, "m.yaml", {}));
  EXPECT_NE(a, b);
  EXPECT_EQ(DescribeSweepChange(a, b), "model 'b': sampling changed; episodes changed");
  EXPECT_EQ(DescribeSweepChange(a, a), "");
}

TEST(InterleavedOrderTest, EveryRunsKthEpisodeBeforeAnyRunsNext) {
  // Run 0 has finished positions 0 and 1, run 1 only 0 (it was in flight at 1), run 2 has fewer
  // episodes.
  const std::vector<std::vector<int>> positions = {{2, 3, 4}, {1, 2, 3, 4}, {0, 1}};
  const std::vector<std::pair<size_t, size_t>> order = InterleavedOrder(positions);
  const std::vector<std::pair<size_t, size_t>> expected = {{2, 0}, {1, 0}, {2, 1}, {0, 0}, {1, 1},
                                                           {0, 1}, {1, 2}, {0, 2}, {1, 3}};
  EXPECT_EQ(order, expected);
  EXPECT_TRUE(InterleavedOrder({}).empty());
}

}  // namespace
}  // namespace horti::episode
