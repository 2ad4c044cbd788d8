#include "harness/store/authors_import.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "core/error.h"

namespace horti::store {
namespace {

namespace fs = std::filesystem;

constexpr const char* kRecord = R"(- agent_mode: navigation_manipulation_mode_v3
  completeness_score: 75
  environment_name: greenhouse11
  load_gt_objects: true
  reset_cause: 1
  robot_orientation: (-0.0000, 0.0000, 0.9967, -0.0810)
  robot_position: (-2.6351, 1.2862, 0.1299)
  task_category: 1
  task_id: '20250922_122157'
  task_prompt: Photograph a ripe tomato and a leaf.
  tool_calls_count: 21
  total_tokens: 51234
  traveled_distance: 12.5
  use_demonstrations: false
  user_name: jose
)";

class AuthorsImportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("authors_import_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  // The error message of importing `yaml` as the VLM file, or "" when it is accepted.
  std::string ImportError(const std::string& yaml) {
    Store store = Store::Open((dir_ / "bad.sqlite").string());
    try {
      ImportAuthorsRelease(store, "", Write("vlm.yaml", yaml));
    } catch (const InputError& e) {
      EXPECT_TRUE(store.LoadEpisodes().empty()) << "nothing is written on bad input";
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(AuthorsImportTest, MapsFieldsAndIsIdempotent) {
  const std::string human = Write("human.yaml", std::string(kRecord) + kRecord);
  std::string vlm_text = kRecord;
  vlm_text.replace(vlm_text.find("completeness_score: 75"), 22, "completeness_score: 100");
  vlm_text.replace(vlm_text.find("reset_cause: 1"), 14, "reset_cause: 0");
  const std::string vlm = Write("vlm.yaml", vlm_text);
  Store store = Store::Open((dir_ / "seed.sqlite").string());
  const AuthorsImportSummary summary = ImportAuthorsRelease(store, human, vlm);
  EXPECT_EQ(summary.episodes_read, 3);
  EXPECT_EQ(summary.episodes_added, 3);
  EXPECT_EQ(summary.runs, 2);
  const std::vector<EpisodeRow> rows = store.LoadEpisodes();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].agent, "human");
  EXPECT_EQ(rows[0].model, "");
  EXPECT_EQ(rows[0].env, "mono");
  EXPECT_EQ(rows[0].mode, "robot_centric");
  EXPECT_EQ(rows[0].map, "gt");
  EXPECT_EQ(rows[0].category, 1);
  EXPECT_EQ(rows[0].operator_name, "jose");
  EXPECT_FALSE(rows[0].success);
  EXPECT_EQ(rows[0].termination, Termination::kOperatorStopped);
  EXPECT_DOUBLE_EQ(rows[0].completion, 0.75);
  EXPECT_EQ(rows[0].tool_calls, 21);
  EXPECT_DOUBLE_EQ(rows[0].traveled_m, 12.5);
  EXPECT_EQ(rows[0].total_tokens, 51234);
  EXPECT_EQ(rows[0].repeat, 0);
  EXPECT_EQ(rows[1].repeat, 1) << "the same task twice in a run";
  EXPECT_EQ(rows[2].agent, "vlm");
  EXPECT_EQ(rows[2].model, "gpt-4.1");
  EXPECT_TRUE(rows[2].success);
  EXPECT_EQ(rows[2].termination, Termination::kSuccess);
  EXPECT_EQ(rows[2].source, "authors-release");

  const AuthorsImportSummary again = ImportAuthorsRelease(store, human, vlm);
  EXPECT_EQ(again.episodes_added, 0);
  EXPECT_EQ(store.LoadEpisodes().size(), 3u);
}

TEST_F(AuthorsImportTest, BadRecordsNameFileRecordAndField) {
  auto with = [](const std::string& from, const std::string& to) {
    std::string text = kRecord;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  EXPECT_NE(ImportError(with("greenhouse11", "greenhouse99")).find("[0].environment_name"),
            std::string::npos);
  EXPECT_NE(ImportError(with("completeness_score: 75", "completeness_score: 175"))
                .find("[0].completeness_score: must be in [0, 100], got 175"),
            std::string::npos);
  EXPECT_NE(ImportError(with("user_name: jose", "user_name: jose\n  colour: red"))
                .find("[0].colour: unknown key (known: agent_mode, "),
            std::string::npos);
  EXPECT_NE(ImportError(with("  tool_calls_count: 21\n", "")).find("[0].tool_calls_count: missing"),
            std::string::npos);
  EXPECT_NE(ImportError(with("load_gt_objects: true", "load_gt_objects: maybe"))
                .find("load_gt_objects: must be true or false"),
            std::string::npos);
  EXPECT_NE(ImportError(with("_v3", "_v9")).find("unknown mode"), std::string::npos);
  EXPECT_NE(
      ImportError(with("traveled_distance: 12.5", "traveled_distance: -1")).find("must be >= 0"),
      std::string::npos);
  EXPECT_NE(ImportError(std::string(kRecord) + "- [1, 2]\n").find("vlm.yaml: [1]"),
            std::string::npos);
  EXPECT_NE(ImportError("a: [").find("vlm.yaml: malformed YAML at line 1"), std::string::npos);
  EXPECT_EQ(ImportError(kRecord), "");
}

TEST(AuthorsReleaseTest, ImportsAllReleasedEpisodes) {
  const fs::path release = fs::path(HORTI_SHARED_DIR) / "seed" / "authors-release";
  if (!fs::exists(release / "human_tasks_summary.yaml")) {
    GTEST_SKIP() << "the authors' release is not at " << release;
  }
  const fs::path db = fs::temp_directory_path() / ("authors_release_" + std::to_string(getpid()));
  fs::remove(db);
  {
    Store store = Store::Open(db.string());
    const AuthorsImportSummary s =
        ImportAuthorsRelease(store, (release / "human_tasks_summary.yaml").string(),
                             (release / "vlm_tasks_summary.yaml").string());
    EXPECT_EQ(s.episodes_added, 573);
    const std::vector<EpisodeRow> rows = store.LoadEpisodes();
    std::map<std::string, int> by_agent;
    for (const EpisodeRow& e : rows) ++by_agent[e.agent];
    EXPECT_EQ(by_agent["human"], 254);
    EXPECT_EQ(by_agent["vlm"], 319);
  }
  fs::remove(db);
}

}  // namespace
}  // namespace horti::store
