#include "harness/tools/tool_schema.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/rng.h"
#include "harness/tools/argument_validation.h"

namespace horti::tools {
namespace {

using nlohmann::json;

const std::filesystem::path kAuthorsTools =
    std::filesystem::path(HORTI_SHARED_DIR) / "seed" / "authors-release" / "tools.json";

TEST(ToolSchemaTest, SchemasEqualTheAuthorsNamesParametersTypesEnumsAndRequired) {
  if (!std::filesystem::exists(kAuthorsTools))
    GTEST_SKIP() << "authors' tools not available: " << kAuthorsTools;
  std::ifstream in(kAuthorsTools);
  const json theirs = json::parse(in);
  std::set<std::string> their_names;
  for (const json& t : theirs["tools"]) {
    const std::string name = t["name"];
    their_names.insert(name);
    const ToolSchema* ours = FindToolSchema(name);
    ASSERT_NE(ours, nullptr) << name;
    const json mine = json::parse(ToOpenAiToolJson(*ours))["function"]["parameters"];
    const json& params = t["parameters"];
    EXPECT_EQ(mine["required"], params["required"]) << name;
    EXPECT_EQ(mine["additionalProperties"], false) << name;
    ASSERT_EQ(mine["properties"].size(), params["properties"].size()) << name;
    for (auto it = params["properties"].begin(); it != params["properties"].end(); ++it) {
      ASSERT_TRUE(mine["properties"].contains(it.key())) << name << "." << it.key();
      const json& p = mine["properties"][it.key()];
      EXPECT_EQ(p["type"], it.value()["type"]) << name << "." << it.key();
      EXPECT_EQ(p.value("enum", json()), it.value().value("enum", json()))
          << name << "." << it.key();
      EXPECT_NE(p["description"], it.value()["description"])
          << "descriptions are our own: " << name;
    }
  }
  std::set<std::string> ours;
  for (const ToolSchema& s : AllToolSchemas()) ours.insert(s.name);
  EXPECT_EQ(ours, their_names);
  const std::pair<Mode, const char*> modes[] = {
      {Mode::kPolar, "navigation_manipulation_mode_v2_tools"},
      {Mode::kRobotCentric, "navigation_manipulation_mode_v3_tools"}};
  for (const auto& [mode, key] : modes) {
    EXPECT_EQ(json(ModeToolNames(mode)), theirs["modes"][key]) << ToString(mode);
  }
}

TEST(ToolSchemaTest, ModesServeOpenAiFunctionTools) {
  for (Mode mode : {Mode::kPolar, Mode::kRobotCentric}) {
    const json tools = json::parse(ModeToolsJson(mode));
    ASSERT_EQ(tools.size(), 10u);
    for (const json& t : tools) {
      EXPECT_EQ(t["type"], "function");
      EXPECT_EQ(t["function"]["parameters"]["type"], "object");
      EXPECT_TRUE(t["function"].contains("description"));
    }
  }
  EXPECT_EQ(json::parse(ModeToolsJson(Mode::kPolar))[0]["function"]["name"],
            "get_occupancy_map_with_objects");
  // navigate_to_image_point exists but is in neither mode.
  for (Mode mode : {Mode::kPolar, Mode::kRobotCentric}) {
    for (const auto& n : ModeToolNames(mode)) EXPECT_NE(n, "navigate_to_image_point");
  }
}

Validation Check(const std::string& tool, const std::string& args) {
  return ValidateArguments(*FindToolSchema(tool), args);
}

TEST(ArgumentValidationTest, AcceptsWellFormedCalls) {
  EXPECT_TRUE(Check("rotate_robot", R"({"angle": 45, "direction": "left", "reasoning": "r"})").ok);
  EXPECT_TRUE(
      Check("rotate_robot", R"({"angle": 20.5, "direction": "right", "reasoning": ""})").ok);
  EXPECT_TRUE(
      Check("navigate_to_map_point", R"({"x": -1.5, "y": 2, "object_name": "", "reasoning": "r"})")
          .ok);
  EXPECT_TRUE(Check("execute_action_id", R"({"action_id": 3, "reasoning": "r"})").ok);
  EXPECT_TRUE(Check("execute_action_id", R"({"action_id": 3.0, "reasoning": "r"})").ok);
}

TEST(ArgumentValidationTest, NamesTheFieldOfEveryViolation) {
  struct Case {
    const char *tool, *args, *field, *message;
  };
  const Case cases[] = {
      {"rotate_robot", R"({"angle": 10, "direction": "left", "reasoning": "r"})", "angle",
       "must be >= 20, got 10"},
      {"rotate_robot", R"({"angle": 200, "direction": "left", "reasoning": "r"})", "angle",
       "must be <= 180, got 200"},
      {"rotate_robot", R"({"angle": "45", "direction": "left", "reasoning": "r"})", "angle",
       "must be a number, got \"45\""},
      {"rotate_robot", R"({"angle": 45, "direction": "up", "reasoning": "r"})", "direction",
       "must be one of left, right"},
      {"rotate_robot", R"({"angle": 45, "reasoning": "r"})", "direction",
       "missing required argument"},
      {"rotate_robot", R"({"angle": 45, "direction": "left", "reasoning": "r", "speed": 2})",
       "speed", "unknown argument"},
      {"rotate_robot_and_move_forward",
       R"({"angle": 0, "direction": "clockwise", "distance": 7, "reasoning": "r"})", "distance",
       "must be <= 5"},
      {"execute_action_id", R"({"action_id": 2.5, "reasoning": "r"})", "action_id",
       "must be a whole number"},
      {"execute_action_id", R"({"action_id": 0, "reasoning": "r"})", "action_id", "must be >= 1"},
      {"capture_tip_camera_image", R"([1, 2])", "arguments", "must be a JSON object"},
      {"capture_tip_camera_image", R"({"reasoning": )", "arguments", "not valid JSON"},
      {"capture_tip_camera_image", R"({})", "reasoning", "missing required argument"},
      {"ask_or_notify_human", R"({"reasoning": "r", "message": null})", "message",
       "must be a string, got null"},
  };
  for (const Case& c : cases) {
    const Validation v = Check(c.tool, c.args);
    EXPECT_FALSE(v.ok) << c.tool << " " << c.args;
    EXPECT_EQ(v.field, c.field) << c.tool << " " << c.args;
    EXPECT_NE(v.message.find(c.message), std::string::npos) << v.message;
  }
}

// A random JSON value of any type, sometimes nested.
json RandomValue(Rng& rng, int depth) {
  switch (rng.UniformInt(0, depth > 1 ? 6 : 8)) {
    case 0:
      return nullptr;
    case 1:
      return rng.Bernoulli(0.5);
    case 2:
      return rng.UniformInt(-1000, 1000);
    case 3:
      return rng.Uniform(-1e6, 1e6);
    case 4:
      return std::string(static_cast<size_t>(rng.UniformInt(0, 12)),
                         static_cast<char>(rng.UniformInt(32, 126)));
    case 5:
      return rng.Bernoulli(0.5) ? json(1e308) : json(-0.0);
    case 6:
      return "left";
    case 7:
      return json::array({RandomValue(rng, depth + 1), RandomValue(rng, depth + 1)});
    default:
      return json{{"k", RandomValue(rng, depth + 1)}};
  }
}

TEST(ArgumentValidationTest, FuzzedArgumentsNeverCrashAndAlwaysNameAField) {
  Rng rng(2024);
  const auto& schemas = AllToolSchemas();
  int errors = 0, accepted = 0;
  for (int i = 0; i < 14000; ++i) {
    const ToolSchema& s = schemas[rng.UniformInt(0, static_cast<int>(schemas.size()) - 1)];
    std::string text;
    json args = json::object();
    if (rng.Bernoulli(0.1)) {
      // Raw text: truncated or garbled JSON.
      text = std::string(static_cast<size_t>(rng.UniformInt(0, 30)),
                         static_cast<char>(rng.UniformInt(32, 126)));
    } else {
      for (const ParamSpec& p : s.params) {
        if (rng.Bernoulli(0.85))
          args[p.name] = rng.Bernoulli(0.5) ? RandomValue(rng, 0)
                                            : json(p.enum_values.empty() ? json(rng.Uniform(0, 200))
                                                                         : json(p.enum_values[0]));
        if (p.type == ParamSpec::Type::kString && p.enum_values.empty() && rng.Bernoulli(0.5))
          args[p.name] = "text";
      }
      if (rng.Bernoulli(0.1))
        args["extra_" + std::to_string(rng.UniformInt(0, 9))] = RandomValue(rng, 0);
      text = rng.Bernoulli(0.05) ? json::array({args}).dump() : args.dump();
    }
    Validation v;
    ASSERT_NO_THROW(v = ValidateArguments(s, text)) << s.name << " " << text;
    if (v.ok) {
      ++accepted;
      const json parsed = json::parse(text);
      for (const auto& r : s.required) EXPECT_TRUE(parsed.contains(r)) << s.name << " " << text;
      continue;
    }
    ++errors;
    ASSERT_FALSE(v.field.empty()) << text;
    bool known_field = v.field == "arguments";
    for (const ParamSpec& p : s.params) known_field |= v.field == p.name;
    known_field |= v.field.rfind("extra_", 0) == 0;
    EXPECT_TRUE(known_field) << v.field << " for " << s.name << " " << text;
    EXPECT_FALSE(v.message.empty());
  }
  EXPECT_GE(errors, 10000);
  EXPECT_GT(accepted, 100) << "the generator also produces valid calls";
}

}  // namespace
}  // namespace horti::tools
