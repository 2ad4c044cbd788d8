#include "tasks/task.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "tasks/internal/task_json.h"

namespace horti::tasks {
namespace {

// Two plants, three inspections listed out of judging order (the second plant's comes first).
Task TwoPlantTask() {
  Task t;
  t.id = "t-01";
  t.env = "mono";
  t.category = Category::kMultiplePlantsMultipleTargets;
  t.prompt =
      "Go to two tomato plants; photograph a leaf on the second and two tomatoes on the first.";
  t.start = {1.25, -2.5, 90};
  t.navigation = {{"tomato", {"northernmost", "", false}}, {"tomato", {}}};
  t.inspection = {{1, "leaf", ""}, {0, "fruit", "ripe"}, {0, "fruit", "unripe"}};
  return t;
}

// The message of the InputError that `f` throws; fails the test when it throws nothing.
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

std::string ValidateError(const Task& t) {
  return ErrorOf([&] { Validate(t, "suite.json", "tasks[3]"); });
}

TEST(TaskTest, CategoryNamesAreThePapers) {
  EXPECT_STREQ(CategoryName(Category::kSinglePlantSingleTarget), "single plant, single target");
  EXPECT_STREQ(CategoryName(Category::kSinglePlantMultipleTargets),
               "single plant, multiple targets");
  EXPECT_STREQ(CategoryName(Category::kMultiplePlantsSingleTarget),
               "multiple plants, single target");
  EXPECT_STREQ(CategoryName(Category::kMultiplePlantsMultipleTargets),
               "multiple plants, multiple targets");
  // The enum's numbers are the authors' category numbers.
  EXPECT_EQ(static_cast<int>(Category::kSinglePlantSingleTarget), 0);
  EXPECT_EQ(static_cast<int>(Category::kMultiplePlantsMultipleTargets), 3);
}

TEST(TaskTest, SubgoalOrderPutsEachPlantsInspectionsRightAfterIt) {
  const std::vector<SubgoalRef> order = SubgoalOrder(TwoPlantTask());
  using K = SubgoalRef::Kind;
  const std::vector<std::pair<K, int>> expected = {
      {K::kNavigation, 0}, {K::kInspection, 1}, {K::kInspection, 2},
      {K::kNavigation, 1}, {K::kInspection, 0},
  };
  ASSERT_EQ(order.size(), expected.size());
  for (size_t i = 0; i < order.size(); ++i) {
    EXPECT_EQ(order[i].kind, expected[i].first) << "position " << i;
    EXPECT_EQ(order[i].index, expected[i].second) << "position " << i;
  }
}

TEST(TaskTest, DescribesEverySubgoalInOneLine) {
  Task t = TwoPlantTask();
  using K = SubgoalRef::Kind;
  EXPECT_EQ(Describe(t, {K::kNavigation, 0}),
            "navigate to a tomato plant in the northernmost row (plant 1)");
  EXPECT_EQ(Describe(t, {K::kNavigation, 1}), "navigate to a tomato plant (plant 2)");
  EXPECT_EQ(Describe(t, {K::kInspection, 0}), "photograph a leaf on plant 2");
  EXPECT_EQ(Describe(t, {K::kInspection, 1}), "photograph a ripe fruit on plant 1");
  EXPECT_EQ(Describe(t, {K::kInspection, 2}), "photograph an unripe fruit on plant 1");
  t.navigation[0] = {"eggplant", {}};
  EXPECT_EQ(Describe(t, {K::kNavigation, 0}), "navigate to an eggplant plant (plant 1)");
  t.navigation[1] = {"bell_pepper", {"", "easternmost", true}};
  EXPECT_EQ(Describe(t, {K::kNavigation, 1}),
            "navigate to the easternmost bell pepper plant (in a row of its own) (plant 2)");
  t.inspection[0].part = "fruit_cluster";
  EXPECT_EQ(Describe(t, {K::kInspection, 0}), "photograph a fruit cluster on plant 2");
}

TEST(TaskTest, CategoryFollowsPlantsAndTargetsPerPlant) {
  Task t;
  t.navigation = {{"tomato", {}}};
  t.inspection = {{0, "leaf", ""}};
  EXPECT_EQ(CategoryOf(t), Category::kSinglePlantSingleTarget);
  t.inspection.push_back({0, "stem", ""});
  EXPECT_EQ(CategoryOf(t), Category::kSinglePlantMultipleTargets);
  t.navigation.push_back({"lettuce", {}});
  t.inspection = {{0, "leaf", ""}, {1, "lettuce_head", ""}};
  EXPECT_EQ(CategoryOf(t), Category::kMultiplePlantsSingleTarget);
  t.inspection.push_back({1, "lettuce_head", ""});
  EXPECT_EQ(CategoryOf(t), Category::kMultiplePlantsMultipleTargets);
  // The category is what the subgoals imply, not the field that claims one.
  EXPECT_EQ(CategoryOf(TwoPlantTask()), Category::kMultiplePlantsMultipleTargets);
}

TEST(TaskTest, ValidTaskPasses) { EXPECT_NO_THROW(Validate(TwoPlantTask(), "suite.json", "")); }

TEST(TaskTest, ValidationErrorsNameTheFileTheFieldAndTheValue) {
  Task t = TwoPlantTask();
  t.navigation[1].crop = "cucumber";
  EXPECT_EQ(ValidateError(t),
            "suite.json: tasks[3].navigation[1].crop: unknown value \"cucumber\" (expected one of "
            "tomato, bell_pepper, eggplant, strawberry, lettuce)");

  t = TwoPlantTask();
  t.inspection[2].part = "root";
  EXPECT_EQ(ValidateError(t),
            "suite.json: tasks[3].inspection[2].part: unknown value \"root\" (expected one of "
            "fruit, fruit_cluster, leaf, stem, lettuce_head)");

  t = TwoPlantTask();
  t.inspection[1].attribute = "blue";
  EXPECT_NE(ValidateError(t).find("tasks[3].inspection[1].attribute: unknown value \"blue\""),
            std::string::npos);
  EXPECT_NE(ValidateError(t).find(", or empty)"), std::string::npos) << "empty is allowed";

  t = TwoPlantTask();
  t.navigation[0].selector.row = "top";
  EXPECT_NE(ValidateError(t).find("tasks[3].navigation[0].selector.row: unknown value \"top\""),
            std::string::npos);

  t = TwoPlantTask();
  t.navigation[0].selector.plant = "middle";  // a row selector, not a plant selector
  EXPECT_NE(
      ValidateError(t).find("tasks[3].navigation[0].selector.plant: unknown value \"middle\""),
      std::string::npos);

  t = TwoPlantTask();
  t.inspection[0].navigation = 2;
  EXPECT_EQ(ValidateError(t),
            "suite.json: tasks[3].inspection[0].navigation: must index a navigation subgoal "
            "(0..1), got 2");
  t.inspection[0].navigation = -1;
  EXPECT_NE(ValidateError(t).find("got -1"), std::string::npos);

  t = TwoPlantTask();
  t.inspection.erase(t.inspection.begin());  // plant 2 loses its only inspection
  EXPECT_EQ(ValidateError(t), "suite.json: tasks[3].navigation[1]: has no inspection subgoal");

  t = TwoPlantTask();
  t.id.clear();
  EXPECT_EQ(ValidateError(t), "suite.json: tasks[3].id: must not be empty");
  t = TwoPlantTask();
  t.prompt.clear();
  EXPECT_EQ(ValidateError(t), "suite.json: tasks[3].prompt: must not be empty");
  t = TwoPlantTask();
  t.navigation.clear();
  t.inspection.clear();
  EXPECT_EQ(ValidateError(t),
            "suite.json: tasks[3].navigation: needs at least one navigation subgoal");

  // Without a prefix the field stands alone.
  t = TwoPlantTask();
  t.id.clear();
  EXPECT_EQ(ErrorOf([&] { Validate(t, "suite.json", ""); }), "suite.json: id: must not be empty");
}

TEST(TaskTest, JsonHasAStableKeyOrderAndOmitsEmptyOptionalFields) {
  const std::string json = TaskToJson(TwoPlantTask(), -1);
  EXPECT_EQ(
      json,
      R"({"id":"t-01","env":"mono","category":3,"prompt":"Go to two tomato plants; photograph )"
      R"(a leaf on the second and two tomatoes on the first.","start":{"x_m":1.25,"y_m":-2.5,)"
      R"("yaw_deg":90.0},"navigation":[{"crop":"tomato","selector":{"row":"northernmost"}},)"
      R"({"crop":"tomato"}],"inspection":[{"navigation":1,"part":"leaf"},{"navigation":0,)"
      R"("part":"fruit","attribute":"ripe"},{"navigation":0,"part":"fruit","attribute":)"
      R"("unripe"}]})");
}

TEST(TaskTest, JsonRoundTripKeepsEveryField) {
  Task t = TwoPlantTask();
  t.navigation[1].selector = {"middle", "westernmost", true};
  t.notes = {"start moved 0.1 m to free floor", "prompt from the episode summaries"};
  t.ordered = true;
  const std::string json = TaskToJson(t);
  EXPECT_NE(json.find("\"ordered\": true"), std::string::npos) << json;
  const Task back = internal::TaskFromJson(nlohmann::json::parse(json), "suite.json", "tasks[0]");
  EXPECT_EQ(back.id, t.id);
  EXPECT_EQ(back.env, t.env);
  EXPECT_EQ(back.category, t.category);
  EXPECT_EQ(back.prompt, t.prompt);
  EXPECT_EQ(back.start.x_m, t.start.x_m);
  EXPECT_EQ(back.start.y_m, t.start.y_m);
  EXPECT_EQ(back.start.yaw_deg, t.start.yaw_deg);
  ASSERT_EQ(back.navigation.size(), 2u);
  EXPECT_EQ(back.navigation[0].selector.row, "northernmost");
  EXPECT_EQ(back.navigation[1].selector.row, "middle");
  EXPECT_EQ(back.navigation[1].selector.plant, "westernmost");
  EXPECT_TRUE(back.navigation[1].selector.different_row);
  ASSERT_EQ(back.inspection.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.inspection[i].navigation, t.inspection[i].navigation);
    EXPECT_EQ(back.inspection[i].part, t.inspection[i].part);
    EXPECT_EQ(back.inspection[i].attribute, t.inspection[i].attribute);
  }
  EXPECT_EQ(back.notes, t.notes);
  EXPECT_TRUE(back.ordered);
  EXPECT_EQ(TaskToJson(back), json);
  // Without the key (every file written before it existed, and every unordered task): unordered.
  nlohmann::json j = nlohmann::json::parse(json);
  j.erase("ordered");
  EXPECT_FALSE(internal::TaskFromJson(j, "suite.json", "tasks[0]").ordered);
}

TEST(TaskTest, JsonRoundsTheStartPoseToMillimetresAndHundredthsOfADegree) {
  Task t = TwoPlantTask();
  t.start = {1.23456, -0.0004, 12.3456};
  const nlohmann::json j = nlohmann::json::parse(TaskToJson(t));
  EXPECT_DOUBLE_EQ(j["start"]["x_m"].get<double>(), 1.235);
  EXPECT_DOUBLE_EQ(j["start"]["y_m"].get<double>(), 0);
  EXPECT_DOUBLE_EQ(j["start"]["yaw_deg"].get<double>(), 12.35);
}

TEST(TaskTest, ReadingJsonIsStrictAndNamesTheField) {
  auto read_error = [](nlohmann::json j) {
    return ErrorOf([&] { internal::TaskFromJson(j, "suite.json", "tasks[2]"); });
  };
  const nlohmann::json good = nlohmann::json::parse(TaskToJson(TwoPlantTask()));

  nlohmann::json j = good;
  j["colour"] = "red";
  EXPECT_EQ(read_error(j), "suite.json: tasks[2].colour: unknown key");
  j = good;
  j["navigation"][0]["selector"]["side"] = "left";
  EXPECT_EQ(read_error(j), "suite.json: tasks[2].navigation[0].selector.side: unknown key");
  j = good;
  j["ordered"] = "yes";
  EXPECT_NE(read_error(j).find("suite.json: tasks[2].ordered: must be true or false"),
            std::string::npos)
      << read_error(j);
  j = good;
  j["category"] = 4;
  EXPECT_EQ(read_error(j), "suite.json: tasks[2].category: must be 0..3, got 4");
  j = good;
  j.erase("prompt");
  EXPECT_EQ(read_error(j), "suite.json: tasks[2].prompt: missing required key");
  j = good;
  j["start"]["x_m"] = "east";
  EXPECT_EQ(read_error(j), "suite.json: tasks[2].start.x_m: must be a number, got \"east\"");
  j = good;
  j["inspection"][1]["navigation"] = 1.5;
  EXPECT_EQ(read_error(j),
            "suite.json: tasks[2].inspection[1].navigation: must be an integer, got 1.5");
  // What reads is also validated.
  j = good;
  j["inspection"][0]["part"] = "root";
  EXPECT_NE(read_error(j).find("suite.json: tasks[2].inspection[0].part: unknown value \"root\""),
            std::string::npos);
}

TEST(TaskTest, VocabularyListsTheJudgesNames) {
  EXPECT_EQ(PartNames(),
            (std::vector<std::string>{"fruit", "fruit_cluster", "leaf", "stem", "lettuce_head"}));
  EXPECT_EQ(AttributeNames().size(), 8u);
  for (const auto& a : AttributeNames()) EXPECT_FALSE(a.empty());
  EXPECT_EQ(RowSelectorNames(), (std::vector<std::string>{"northernmost", "southernmost", "middle",
                                                          "easternmost", "westernmost"}));
  EXPECT_EQ(PlantSelectorNames(), (std::vector<std::string>{"easternmost", "westernmost",
                                                            "northernmost", "southernmost"}));
}

}  // namespace
}  // namespace horti::tasks
