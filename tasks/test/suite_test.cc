#include "tasks/suite.h"

#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"

namespace horti::tasks {
namespace {

using nlohmann::ordered_json;

Task SmallTask(const std::string& id) {
  Task t;
  t.id = id;
  t.env = "mono";
  t.category = Category::kSinglePlantSingleTarget;
  t.prompt = "Go to a tomato plant and photograph a ripe tomato.";
  t.start = {-1.5, 2.25, 45};
  t.navigation = {{"tomato", {}}};
  t.inspection = {{0, "fruit", "ripe"}};
  return t;
}

Suite SmallSuite() {
  Suite s;
  s.name = "mono_small";
  s.env = "mono";
  s.origin = "generated";
  s.generator = GeneratorRecord{7, {1, 1, 0, 0}};
  s.tasks = {SmallTask("mono-c0-01"), SmallTask("mono-c0-02")};
  s.tasks[1].inspection[0] = {0, "leaf", ""};
  s.unannotated = {{"x-1", 2, "Go somewhere nice.", "names neither a plant nor a target"}};
  return s;
}

std::string ErrorOf(const std::string& json, bool check_hash = true) {
  try {
    ParseSuite(json, "suite.json", check_hash);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for " << json.substr(0, 200);
  return "";
}

// The suite's JSON with `edit` applied; its content hash no longer matches (parse it with
// check_hash = false to see the edit's own error).
template <typename F>
std::string Edited(F edit) {
  ordered_json j = ordered_json::parse(SuiteToJson(SmallSuite()));
  edit(j);
  return j.dump(2);
}

TEST(SuiteTest, JsonStartsWithFormatVersionAndHash) {
  const std::string json = SuiteToJson(SmallSuite());
  ASSERT_FALSE(json.empty());
  EXPECT_EQ(json.back(), '\n');
  const ordered_json j = ordered_json::parse(json);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"format", "schema_version", "content_hash", "name",
                                            "env", "origin", "generator", "tasks", "unannotated"}));
  EXPECT_EQ(j["format"], "horti-bench task suite");
  EXPECT_EQ(j["schema_version"], kSuiteSchemaVersion);
  EXPECT_EQ(j["content_hash"], SuiteHash(SmallSuite()));
  // Optional parts are left out, not written empty.
  Suite bare = SmallSuite();
  bare.generator.reset();
  bare.unannotated.clear();
  const ordered_json b = ordered_json::parse(SuiteToJson(bare));
  EXPECT_FALSE(b.contains("generator"));
  EXPECT_FALSE(b.contains("unannotated"));
}

TEST(SuiteTest, HashIsSixteenHexDigitsAndPinned) {
  const std::string hash = SuiteHash(SmallSuite());
  ASSERT_EQ(hash.size(), 16u);
  for (char c : hash) EXPECT_TRUE(std::isxdigit(c) && !std::isupper(c)) << hash;
  // Stored results name the suite that ran by this hash: a change to the hashing would orphan
  // them, so the value of a fixed suite is pinned.
  EXPECT_EQ(hash, "a880ea9672a36606");
}

TEST(SuiteTest, HashChangesWithAnyContent) {
  const std::string base = SuiteHash(SmallSuite());
  EXPECT_EQ(SuiteHash(SmallSuite()), base);
  auto changed = [&](auto edit) {
    Suite s = SmallSuite();
    edit(s);
    return SuiteHash(s) != base;
  };
  EXPECT_TRUE(changed([](Suite& s) { s.name = "other"; }));
  EXPECT_TRUE(changed([](Suite& s) { s.tasks[0].prompt += " Now."; }));
  EXPECT_TRUE(changed([](Suite& s) { s.tasks[1].start.yaw_deg = 46; }));
  EXPECT_TRUE(changed([](Suite& s) { s.tasks[0].inspection[0].attribute = "unripe"; }));
  EXPECT_TRUE(changed([](Suite& s) { std::swap(s.tasks[0], s.tasks[1]); }));
  EXPECT_TRUE(changed([](Suite& s) { s.generator->seed = 8; }));
  EXPECT_TRUE(changed([](Suite& s) { s.generator.reset(); }));
  EXPECT_TRUE(changed([](Suite& s) { s.unannotated[0].reason = "?"; }));
  EXPECT_TRUE(changed([](Suite& s) { s.tasks[0].notes.push_back("moved"); }));
  EXPECT_TRUE(changed([](Suite& s) { s.tasks[1].ordered = true; }));
}

TEST(SuiteTest, SaveAndLoadRoundTrip) {
  const Suite s = SmallSuite();
  const auto path = std::filesystem::temp_directory_path() / "horti_suite_test.json";
  std::ofstream(path) << SuiteToJson(s);
  const Suite back = LoadSuite(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(back.env, s.env);
  EXPECT_EQ(back.origin, s.origin);
  ASSERT_TRUE(back.generator.has_value());
  EXPECT_EQ(back.generator->seed, 7u);
  EXPECT_EQ(back.generator->counts, (std::array<int, 4>{1, 1, 0, 0}));
  ASSERT_EQ(back.tasks.size(), 2u);
  EXPECT_EQ(back.tasks[1].id, "mono-c0-02");
  EXPECT_EQ(back.tasks[1].inspection[0].part, "leaf");
  ASSERT_EQ(back.unannotated.size(), 1u);
  EXPECT_EQ(back.unannotated[0].id, "x-1");
  EXPECT_EQ(back.unannotated[0].category, 2);
  EXPECT_EQ(back.unannotated[0].prompt, "Go somewhere nice.");
  EXPECT_EQ(back.unannotated[0].reason, "names neither a plant nor a target");
  EXPECT_EQ(SuiteToJson(back), SuiteToJson(s));
}

TEST(SuiteTest, CommittedSuitesLoadWithTheirHashes) {
  const std::filesystem::path dir = std::filesystem::path(HORTI_SOURCE_DIR) / "tasks/suites";
  int loaded = 0;
  for (const char* env : {"complex_poly", "mono", "simple_poly"}) {
    const Suite s = LoadSuite(dir / (std::string(env) + ".json"));
    EXPECT_EQ(s.env, env);
    EXPECT_EQ(s.origin, "generated");
    EXPECT_EQ(s.tasks.size(), 60u);
    ++loaded;
  }
  EXPECT_EQ(loaded, 3);
}

TEST(SuiteTest, AHandEditNeedsARehash) {
  const std::string edited = Edited([](ordered_json& j) { j["tasks"][0]["prompt"] = "Hi."; });
  const std::string error = ErrorOf(edited);
  EXPECT_EQ(error.rfind("suite.json: content_hash: is " + SuiteHash(SmallSuite()) +
                            " but the content hashes to ",
                        0),
            0u)
      << error;
  EXPECT_NE(error.find("tasks rehash"), std::string::npos) << error;
  Suite s;
  ASSERT_NO_THROW(s = ParseSuite(edited, "suite.json", /*check_hash=*/false));
  EXPECT_EQ(s.tasks[0].prompt, "Hi.");
}

TEST(SuiteTest, BadFilesAreRejectedNamingFileAndField) {
  EXPECT_EQ(ErrorOf("{\"format\": ").rfind("suite.json: not valid JSON: ", 0), 0u);
  EXPECT_EQ(ErrorOf("[]"), "suite.json: must be an object, got []");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["format"] = "a suite"; }), false),
            "suite.json: format: must be \"horti-bench task suite\"");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["schema_version"] = 2; }), false),
            "suite.json: schema_version: unsupported version 2 (this build reads 1)");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["origin"] = "mine"; }), false),
            "suite.json: origin: must be \"generated\" or \"authors\", got \"mine\"");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) {
                      j["generator"]["counts"] = {1, 2, 3};
                    }),
                    false),
            "suite.json: generator.counts: must list 4 counts");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["generator"]["counts"][2] = -1; }), false),
            "suite.json: generator.counts[2]: must be an integer >= 0");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["generator"]["seed"] = -3; }), false),
            "suite.json: generator.seed: must be >= 0");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["tasks"][1]["env"] = "simple_poly"; }), false),
            "suite.json: tasks[1].env: \"simple_poly\" differs from the suite's env \"mono\"");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["tasks"][1]["id"] = "mono-c0-01"; }), false),
            "suite.json: tasks[1].id: duplicate task id \"mono-c0-01\"");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["author"] = "me"; }), false),
            "suite.json: author: unknown key");
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j["unannotated"][0]["note"] = "?"; }), false),
            "suite.json: unannotated[0].note: unknown key");
  EXPECT_EQ(
      ErrorOf(Edited([](ordered_json& j) { j["tasks"][0]["navigation"][0]["crop"] = "kale"; }),
              false)
          .rfind("suite.json: tasks[0].navigation[0].crop: unknown value \"kale\"", 0),
      0u);
  EXPECT_EQ(ErrorOf(Edited([](ordered_json& j) { j.erase("tasks"); }), false),
            "suite.json: tasks: missing required key");
}

TEST(SuiteTest, AMissingFileIsNamed) {
  try {
    LoadSuite("/nonexistent/suite.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/suite.json: cannot read task suite");
  }
}

}  // namespace
}  // namespace horti::tasks
