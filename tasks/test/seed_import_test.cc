#include "tasks/seed_import.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "scenes/builtin_scenes.h"
#include "scenes/scene.h"
#include "tasks/prompt_parser.h"

namespace horti::tasks {
namespace {

namespace fs = std::filesystem;

// A directory of its own per test, removed afterwards.
class SeedImportTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / (std::string("horti_seed_import_test_") +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  fs::path dir_;
};

// One summary entry in the authors' layout (every key their files have).
std::string Summary(const std::string& world, const std::string& id, int category,
                    const std::string& position, const std::string& orientation,
                    const std::string& prompt) {
  return "- agent_mode: navigation_manipulation_mode_v2\n"
         "  completeness_score: 100\n"
         "  environment_name: " +
         world +
         "\n"
         "  load_gt_objects: false\n"
         "  reset_cause: 0\n"
         "  robot_orientation: " +
         orientation + "\n  robot_position: " + position +
         "\n  task_category: " + std::to_string(category) + "\n  task_id: '" + id +
         "'\n  task_prompt: " + prompt +
         "\n"
         "  tool_calls_count: 9\n"
         "  total_tokens: 0\n"
         "  traveled_distance: 7.5\n"
         "  use_demonstrations: false\n"
         "  user_name: someone\n";
}

std::string Entry(const std::string& world, const std::string& id, int category,
                  const std::string& prompt) {
  return R"({"task_id": ")" + id + R"(", "environment_name": ")" + world +
         R"(", "task_category": )" + std::to_string(category) + R"(, "task_prompt": ")" + prompt +
         R"("})";
}

const Suite& SuiteOf(const std::vector<Suite>& suites, const std::string& env) {
  auto it =
      std::find_if(suites.begin(), suites.end(), [&](const Suite& s) { return s.env == env; });
  if (it == suites.end()) ADD_FAILURE() << "no suite for " << env;
  return *it;
}

const Task* TaskOf(const Suite& suite, const std::string& id) {
  for (const Task& t : suite.tasks)
    if (t.id == id) return &t;
  return nullptr;
}

bool HasNote(const Task& t, const std::string& part) {
  return std::any_of(t.notes.begin(), t.notes.end(),
                     [&](const std::string& n) { return n.find(part) != std::string::npos; });
}

// The message of the InputError the import throws (fails the test when it throws nothing).
std::string ImportError(const fs::path& prompts, const fs::path& summaries) {
  try {
    ImportAuthorsSuites(prompts, summaries);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST_F(SeedImportTest, ImportsASmallReleaseOneSuitePerEnv) {
  const std::string ripe = "Move to a tomato plant and get a photo of a ripe tomato.";
  const std::string leaf = "Go to a tomato plant and photograph a leaf.";
  const fs::path prompts = Write(
      "prompts.json",
      "{\"greenhouse11\": {\"category_0\": [" + Entry("greenhouse11", "t2", 0, leaf) + ", " +
          Entry("greenhouse11", "t1", 0, ripe) + ", " +
          Entry("greenhouse11", "vague", 0, "Have a look around the greenhouse.") + ", " +
          Entry("greenhouse11", "nopose", 0, ripe) + "], \"category_1\": [" +
          Entry("greenhouse11", "onetarget", 1, leaf) + "]}, \"greenhouse12\": {\"category_0\": [" +
          Entry("greenhouse12", "pepper", 0,
                "Go to a bell pepper plant and photograph a yellow pepper.") +
          "]}}");
  const std::string free_floor = "(-3.3000, 0.2500, 0.1299)";
  const std::string facing_north = "(0.0000, 0.0000, 0.7071, 0.7071)";  // x, y, z, w
  const fs::path summaries =
      Write("summaries.yaml",
            Summary("greenhouse11", "t1", 0, free_floor, facing_north, ripe) +
                // A later episode of the same task does not change its start.
                Summary("greenhouse11", "t1", 0, "(1.0000, 1.0000, 0.1299)", facing_north, ripe) +
                // A stem of mono's first row: the start must move to free floor.
                Summary("greenhouse11", "t2", 0, "(-2.5000, -2.0000, 0.1299)",
                        "(0.0000, 0.0000, 0.0000, 1.0000)", leaf) +
                Summary("greenhouse11", "vague", 0, free_floor, facing_north, "Look.") +
                Summary("greenhouse11", "onetarget", 1, free_floor, facing_north, leaf) +
                Summary("greenhouse11", "summaryonly", 3, free_floor, facing_north,
                        "Go to a tomato plant and photograph a stem.") +
                Summary("greenhouse12", "pepper", 0, free_floor, facing_north, "x"));

  const std::vector<Suite> suites = ImportAuthorsSuites(prompts, summaries);
  ASSERT_EQ(suites.size(), 2u);
  const Suite& mono = SuiteOf(suites, "mono");
  EXPECT_EQ(mono.name, "authors_mono");
  EXPECT_EQ(mono.origin, "authors");
  EXPECT_FALSE(mono.generator.has_value());

  // Ids, prompts and categories kept; ordered by category, then id.
  std::vector<std::string> ids;
  for (const Task& t : mono.tasks) ids.push_back(t.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"t1", "t2", "onetarget", "summaryonly"}));

  const Task& t1 = *TaskOf(mono, "t1");
  EXPECT_EQ(t1.prompt, ripe);
  EXPECT_EQ(t1.env, "mono");
  EXPECT_EQ(t1.category, Category::kSinglePlantSingleTarget);
  ASSERT_EQ(t1.navigation.size(), 1u);
  EXPECT_EQ(t1.navigation[0].crop, "tomato");
  ASSERT_EQ(t1.inspection.size(), 1u);
  EXPECT_EQ(t1.inspection[0].part, "fruit");
  EXPECT_EQ(t1.inspection[0].attribute, "ripe");
  // The first summary's pose; the heading is the quaternion's rotation about z.
  EXPECT_NEAR(t1.start.x_m, -3.3, 1e-9);
  EXPECT_NEAR(t1.start.y_m, 0.25, 1e-9);
  EXPECT_NEAR(t1.start.yaw_deg, 90, 1e-9);
  EXPECT_TRUE(t1.notes.empty());

  // A start pose the robot cannot stand at moves to the nearest free floor, and says by how much.
  const Task& t2 = *TaskOf(mono, "t2");
  EXPECT_TRUE(HasNote(t2, "start moved ")) << testing::PrintToString(t2.notes);
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("mono"));
  EXPECT_TRUE(scenes::PoseConflict(scene, -2.5, -2.0, 0).has_value());
  EXPECT_FALSE(scenes::PoseConflict(scene, t2.start.x_m, t2.start.y_m, t2.start.yaw_deg))
      << t2.start.x_m << ", " << t2.start.y_m;
  EXPECT_LE(std::hypot(t2.start.x_m + 2.5, t2.start.y_m + 2.0), 1.0 + 1e-9);

  // The authors' category is kept even where the subgoals say otherwise, with a note.
  const Task& one = *TaskOf(mono, "onetarget");
  EXPECT_EQ(one.category, Category::kSinglePlantMultipleTargets);
  EXPECT_TRUE(HasNote(one, "single plant, single target")) << testing::PrintToString(one.notes);

  // A task found only in the summaries is imported too, and says so.
  const Task& extra = *TaskOf(mono, "summaryonly");
  EXPECT_EQ(extra.category, Category::kMultiplePlantsMultipleTargets);
  EXPECT_EQ(extra.prompt, "Go to a tomato plant and photograph a stem.");
  EXPECT_TRUE(HasNote(extra, "prompt from the episode summaries"));

  // Prompts the parser cannot annotate, and tasks without a start pose, are listed with a reason.
  ASSERT_EQ(mono.unannotated.size(), 2u);
  std::map<std::string, Unannotated> unannotated;
  for (const Unannotated& u : mono.unannotated) unannotated[u.id] = u;
  ASSERT_TRUE(unannotated.count("vague"));
  EXPECT_EQ(unannotated["vague"].prompt, "Have a look around the greenhouse.");
  EXPECT_EQ(unannotated["vague"].reason, ParsePrompt("Have a look around the greenhouse.").problem);
  EXPECT_FALSE(unannotated["vague"].reason.empty());
  ASSERT_TRUE(unannotated.count("nopose"));
  EXPECT_EQ(unannotated["nopose"].reason, "no episode summary gives its start pose");

  // simple_poly has orange bell peppers and no yellow ones: the authors' "yellow pepper" is mapped.
  const Suite& simple = SuiteOf(suites, "simple_poly");
  ASSERT_EQ(simple.tasks.size(), 1u);
  ASSERT_EQ(simple.tasks[0].inspection.size(), 1u);
  EXPECT_EQ(simple.tasks[0].inspection[0].attribute, "orange");
  EXPECT_TRUE(HasNote(simple.tasks[0], "orange bell peppers"));

  // What it writes reads back.
  for (const Suite& s : suites)
    EXPECT_EQ(SuiteToJson(ParseSuite(SuiteToJson(s), s.name)), SuiteToJson(s));
}

TEST_F(SeedImportTest, MalformedInputNamesTheFileAndField) {
  const fs::path empty_summaries = Write("empty.yaml", "[]\n");
  const fs::path no_prompt =
      Write("no_prompt.json",
            R"({"greenhouse10": {"category_0": [{"task_id": "a", "task_category": 0}]}})");
  EXPECT_EQ(ImportError(no_prompt, empty_summaries),
            no_prompt.string() +
                ": greenhouse10.category_0[0]: needs task_id (text), task_category (integer) and "
                "task_prompt (text)");
  const fs::path not_json = Write("not.json", "{\"greenhouse10\": ");
  EXPECT_EQ(ImportError(not_json, empty_summaries).rfind(not_json.string() + ": not valid JSON", 0),
            0u);
  const fs::path not_list = Write("not_list.json", R"({"greenhouse10": {"category_0": 3}})");
  EXPECT_EQ(ImportError(not_list, empty_summaries),
            not_list.string() + ": greenhouse10.category_0: must be a list of tasks");
  const fs::path unknown_world = Write(
      "world.json",
      "{\"greenhouse99\": {\"category_0\": [" +
          Entry("greenhouse99", "a", 0, "Go to a tomato plant and photograph a leaf.") + "]}}");
  EXPECT_EQ(
      ImportError(unknown_world, empty_summaries),
      unknown_world.string() + ": greenhouse99: unknown world (expected greenhouse10, 11 or 12)");

  // Summaries: the file and the entry's field are named.
  const fs::path prompts = Write("prompts.json", R"({"greenhouse10": {"category_0": []}})");
  const fs::path short_position = Write(
      "short.yaml",
      Summary("greenhouse10", "x", 0, "(1.0, 2.0)", "(0.0000, 0.0000, 0.0000, 1.0000)", "Look."));
  std::string error = ImportError(prompts, short_position);
  EXPECT_NE(error.find(short_position.string()), std::string::npos) << error;
  EXPECT_NE(error.find("[0].robot_position"), std::string::npos) << error;
  EXPECT_NE(error.find("(1.0, 2.0)"), std::string::npos) << error;

  const fs::path no_id = Write("no_id.yaml", "- robot_position: (1, 2, 0)\n");
  error = ImportError(prompts, no_id);
  EXPECT_NE(error.find(no_id.string()), std::string::npos) << error;
  EXPECT_NE(error.find("task_id"), std::string::npos) << error;

  const fs::path not_yaml = Write("bad.yaml", "- task_id: [unclosed\n");
  error = ImportError(prompts, not_yaml);
  EXPECT_NE(error.find(not_yaml.string()), std::string::npos) << error;

  const fs::path missing = dir_ / "missing.json";
  error = ImportError(missing, empty_summaries);
  EXPECT_EQ(error, missing.string() + ": cannot read prompts file");
}

// The authors' release lives beside the repository, never in it.
const fs::path kRelease = fs::path(HORTI_SHARED_DIR) / "seed/authors-release";

TEST(SeedImportReleaseTest, ImportsTheAuthorsRelease) {
  const fs::path prompts = kRelease / "unique_tasks_prompts.json";
  const fs::path summaries = kRelease / "human_tasks_summary.yaml";
  if (!fs::exists(prompts) || !fs::exists(summaries)) {
    GTEST_SKIP() << "the authors' release is not at " << kRelease
                 << " (needs unique_tasks_prompts.json and human_tasks_summary.yaml)";
  }
  const std::vector<Suite> suites = ImportAuthorsSuites(prompts, summaries);
  ASSERT_EQ(suites.size(), 3u);
  // One suite per env, in the order of the authors' worlds.
  EXPECT_EQ(suites[0].name, "authors_complex_poly");
  EXPECT_EQ(suites[1].name, "authors_mono");
  EXPECT_EQ(suites[2].name, "authors_simple_poly");
  std::map<int, int> per_category;
  int annotated = 0, unannotated = 0, from_summaries = 0;
  for (const Suite& s : suites) {
    annotated += static_cast<int>(s.tasks.size());
    unannotated += static_cast<int>(s.unannotated.size());
    for (const Task& t : s.tasks) {
      ++per_category[static_cast<int>(t.category)];
      if (HasNote(t, "prompt from the episode summaries")) {
        ++from_summaries;
        EXPECT_EQ(t.category, Category::kMultiplePlantsMultipleTargets) << t.id;
      }
      EXPECT_NO_THROW(Validate(t, s.name, t.id));
    }
    for (const Unannotated& u : s.unannotated) EXPECT_FALSE(u.reason.empty()) << u.id;
  }
  // 165 prompts in the prompts file plus 32 category-3 tasks found only in the summaries.
  EXPECT_EQ(annotated + unannotated, 197);
  EXPECT_GE(annotated, 194);
  // The tasks found only in the summaries are the authors' category 3.
  EXPECT_GT(from_summaries, 0);
  EXPECT_EQ(from_summaries, per_category[3]);
  // Importing twice gives the same suites, byte for byte.
  const std::vector<Suite> again = ImportAuthorsSuites(prompts, summaries);
  ASSERT_EQ(again.size(), suites.size());
  for (size_t i = 0; i < suites.size(); ++i) {
    EXPECT_EQ(SuiteHash(again[i]), SuiteHash(suites[i])) << suites[i].name;
  }
}

}  // namespace
}  // namespace horti::tasks
