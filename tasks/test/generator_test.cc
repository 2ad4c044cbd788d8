#include "tasks/generator.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "scenes/builtin_scenes.h"
#include "tasks/judge.h"
#include "tasks/prompt_parser.h"
#include "tasks/seed_import.h"

namespace horti::tasks {
namespace {

const scenes::Scene& SceneOf(const std::string& env) {
  static std::map<std::string, scenes::Scene>* cache = new std::map<std::string, scenes::Scene>();
  auto it = cache->find(env);
  if (it == cache->end()) {
    it = cache->emplace(env, scenes::BuildScene(scenes::LoadBuiltinScene(env))).first;
  }
  return it->second;
}

class GeneratorEnvTest : public ::testing::TestWithParam<std::string> {};

TEST_P(GeneratorEnvTest, DefaultSuiteHasThePapersCountsAndOnlyFeasibleParseableTasks) {
  const scenes::Scene& scene = SceneOf(GetParam());
  const Suite suite = GenerateSuite(scene, {});
  ASSERT_EQ(suite.tasks.size(), 60u);
  std::array<int, 4> counts{};
  for (const Task& t : suite.tasks) {
    ++counts[static_cast<int>(t.category)];
    EXPECT_EQ(CategoryOf(t), t.category) << t.id;
    EXPECT_NO_THROW(Validate(t, "suite", t.id));
    EXPECT_FALSE(FeasibleAssignment(t, scene.metadata).empty()) << t.id;
    // The prompt says exactly what the subgoals say.
    const ParsedPrompt p = ParsePrompt(t.prompt);
    ASSERT_TRUE(p.annotated) << t.prompt << ": " << p.problem;
    ASSERT_EQ(p.navigation.size(), t.navigation.size()) << t.prompt;
    ASSERT_EQ(p.inspection.size(), t.inspection.size()) << t.prompt;
    EXPECT_EQ(p.ordered, t.ordered) << t.prompt;
    for (size_t i = 0; i < t.inspection.size(); ++i) {
      EXPECT_EQ(p.inspection[i].part, t.inspection[i].part) << t.prompt;
      EXPECT_EQ(p.inspection[i].attribute, t.inspection[i].attribute) << t.prompt;
      EXPECT_EQ(p.inspection[i].navigation, t.inspection[i].navigation) << t.prompt;
    }
    // The start pose is free floor, clear of every plant.
    EXPECT_FALSE(scenes::PoseConflict(scene, t.start.x_m, t.start.y_m, t.start.yaw_deg)) << t.id;
    for (const auto& plant : scene.metadata.plants) {
      EXPECT_GE(std::hypot(plant.position_W.x() - t.start.x_m, plant.position_W.y() - t.start.y_m),
                0.8)
          << t.id;
    }
    // Multi-plant tasks need as many plants as they name; the judge agrees they exist.
    Judge judge(t, scene.metadata);
    for (size_t n = 0; n < t.navigation.size(); ++n) EXPECT_FALSE(judge.AcceptedPlants(n).empty());
    // The robot does not start at a plant the task asks for: no navigation subgoal is reached
    // before the agent acts.
    const StepVerdict at_start =
        judge.Observe(0, {t.start.x_m, t.start.y_m, t.start.yaw_deg}, nullptr);
    EXPECT_TRUE(at_start.achieved.empty()) << t.id << " starts within reach of a plant it asks for";
  }
  EXPECT_EQ(counts, (std::array<int, 4>{20, 20, 10, 10}));
}

TEST_P(GeneratorEnvTest, IsDeterministicAndTheCommittedSuiteRegeneratesByteForByte) {
  const scenes::Scene& scene = SceneOf(GetParam());
  const std::string a = SuiteToJson(GenerateSuite(scene, {}));
  EXPECT_EQ(a, SuiteToJson(GenerateSuite(scene, {})));
  const std::filesystem::path committed =
      std::filesystem::path(HORTI_SOURCE_DIR) / "tasks/suites" / (GetParam() + ".json");
  EXPECT_TRUE(a == ReadFileOrThrow(committed, "suite"))
      << committed << " is stale; regenerate it with: horti-bench tasks generate --env "
      << GetParam() << " --out tasks/suites/" << GetParam() << ".json";
  // Another seed gives other tasks.
  GeneratorOptions other;
  other.seed = 2;
  EXPECT_NE(a, SuiteToJson(GenerateSuite(scene, other)));
}

INSTANTIATE_TEST_SUITE_P(Envs, GeneratorEnvTest,
                         ::testing::Values("complex_poly", "mono", "simple_poly"));

TEST(GeneratorTest, UsesManySentenceFramesPerCategory) {
  GeneratorOptions options;
  options.counts = {120, 120, 120, 120};
  const Suite suite = GenerateSuite(SceneOf("simple_poly"), options);
  // Frames differ in their wording outside the plant and target phrases; count distinct openings
  // and distinct joining words as a lower bound on the frames in use.
  std::array<std::set<std::string>, 4> shapes;
  for (const Task& t : suite.tasks) {
    std::string shape;
    for (const char* marker : {"Use the tip camera",
                               "I need",
                               "Please",
                               "Inspect",
                               "Your task",
                               "Head over",
                               "Take the robot",
                               "Go and check",
                               "Find",
                               "Visit",
                               "Go around",
                               "One after another",
                               "Drive to",
                               "Make a tour",
                               "Check",
                               ", then",
                               ". ",
                               "pictures:",
                               "photos:",
                               "At the",
                               "from each",
                               "on the first",
                               "per plant"}) {
      if (t.prompt.find(marker) != std::string::npos) shape += std::string(marker) + "|";
    }
    if (shape.empty()) shape = t.prompt.substr(0, t.prompt.find(' '));
    shapes[static_cast<int>(t.category)].insert(shape);
  }
  for (int c = 0; c < 4; ++c) EXPECT_GE(shapes[c].size(), 12u) << "category " << c;
  // The frames that say the plants come one after the other make ordered tasks; no other does.
  int ordered = 0;
  for (const Task& t : suite.tasks) {
    const bool says_so = t.prompt.rfind("One after another", 0) == 0 ||
                         t.prompt.find(" in turn and ") != std::string::npos;
    EXPECT_EQ(t.ordered, says_so) << t.prompt;
    ordered += t.ordered;
  }
  EXPECT_GT(ordered, 0);
}

TEST(GeneratorTest, RejectsBadCounts) {
  GeneratorOptions o;
  o.counts = {0, 0, 0, 0};
  EXPECT_THROW(o.Validate(), InputError);
  o.counts = {-1, 2, 2, 2};
  EXPECT_THROW(o.Validate(), InputError);
}

TEST(SuiteTest, RoundTripsAndChecksItsHash) {
  const Suite suite = GenerateSuite(SceneOf("mono"), {});
  const std::string json = SuiteToJson(suite);
  const Suite back = ParseSuite(json, "mono.json");
  EXPECT_EQ(SuiteToJson(back), json);
  std::string edited = json;
  const size_t at = edited.find("\"prompt\": \"") + 11;
  edited.insert(at, "Now: ");
  try {
    ParseSuite(edited, "mono.json");
    FAIL() << "an edited suite must not load";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mono.json: content_hash"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(ParseSuite(edited, "mono.json", /*check_hash=*/false));
  std::string bad = json;
  bad.replace(bad.find("\"part\": \"leaf\""), 14, "\"part\": \"root\"");
  try {
    ParseSuite(bad, "mono.json", false);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(".part: unknown value \"root\""), std::string::npos)
        << e.what();
  }
}

const std::filesystem::path kSeed =
    std::filesystem::path(HORTI_SHARED_DIR) / "seed/authors-release";

TEST(SeedImportTest, ImportsTheAuthorsTasksAsOneSuitePerEnv) {
  if (!std::filesystem::exists(kSeed / "unique_tasks_prompts.json")) {
    GTEST_SKIP() << "authors' release not found at " << kSeed;
  }
  const std::vector<Suite> suites =
      ImportAuthorsSuites(kSeed / "unique_tasks_prompts.json", kSeed / "human_tasks_summary.yaml");
  ASSERT_EQ(suites.size(), 3u);
  int tasks = 0, unannotated = 0;
  for (const Suite& s : suites) {
    tasks += static_cast<int>(s.tasks.size());
    unannotated += static_cast<int>(s.unannotated.size());
    EXPECT_EQ(s.origin, "authors");
    EXPECT_EQ(SuiteToJson(ParseSuite(SuiteToJson(s), s.name)), SuiteToJson(s));
    const scenes::Scene& scene = SceneOf(s.env);
    for (const Task& t : s.tasks) {
      EXPECT_FALSE(scenes::PoseConflict(scene, t.start.x_m, t.start.y_m, t.start.yaw_deg)) << t.id;
    }
  }
  // 165 prompts in the prompts file plus the 32 category-3 tasks found only in the summaries.
  EXPECT_EQ(tasks + unannotated, 197);
  EXPECT_LE(unannotated, 3);
  // The first task of the release: greenhouse10, a ripe tomato, start pose from the summary.
  const Suite& complex = *std::find_if(suites.begin(), suites.end(),
                                       [](const Suite& s) { return s.env == "complex_poly"; });
  const Task& first = *std::find_if(complex.tasks.begin(), complex.tasks.end(),
                                    [](const Task& t) { return t.id == "20250922_122157"; });
  EXPECT_NEAR(first.start.x_m, -2.635, 1e-3);
  EXPECT_NEAR(first.start.y_m, 1.286, 1e-3);
  EXPECT_NEAR(std::abs(first.start.yaw_deg), 170.7, 0.1);
  ASSERT_EQ(first.inspection.size(), 1u);
  EXPECT_EQ(first.inspection[0].attribute, "ripe");
  // simple_poly's "yellow peppers" are its orange ones.
  const Suite& simple = *std::find_if(suites.begin(), suites.end(),
                                      [](const Suite& s) { return s.env == "simple_poly"; });
  int mapped = 0;
  for (const Task& t : simple.tasks) {
    for (const auto& i : t.inspection) mapped += i.attribute == "orange";
    for (const auto& i : t.inspection) EXPECT_NE(i.attribute, "yellow") << t.id;
  }
  EXPECT_GT(mapped, 0);
}

TEST(SeedImportTest, NamesTheFileAndFieldOfBadInput) {
  const auto dir = std::filesystem::temp_directory_path() / "horti_seed_import_test";
  std::filesystem::create_directories(dir);
  const auto prompts = dir / "prompts.json";
  const auto summaries = dir / "summaries.yaml";
  std::ofstream(prompts)
      << R"({"greenhouse10": {"category_0": [{"task_id": "a", "task_category": 0}]}})";
  std::ofstream(summaries) << "[]\n";
  try {
    ImportAuthorsSuites(prompts, summaries);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("prompts.json: greenhouse10.category_0[0]"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(prompts) << R"({"greenhouse10": {"category_0": []}})";
  std::ofstream(summaries)
      << "- task_id: x\n  robot_position: (1, 2)\n  robot_orientation: (0, 0, 0, 1)\n";
  try {
    ImportAuthorsSuites(prompts, summaries);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("summaries.yaml: [0].robot_position: expected 3 numbers"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace horti::tasks
