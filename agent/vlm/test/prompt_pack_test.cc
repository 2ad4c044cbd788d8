#include "agent/vlm/prompt_pack.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace horti::agent::vlm {
namespace {

const char* kMinimal = R"(
name: tiny
version: 2
completion_marker: "ALL DONE"
system: "Call tools. Say ALL DONE at the end."
modes: {polar: "Use markers.", robot_centric: ""}
skip_message: "Skipped."
nudge_message: "Call a tool."
)";

std::string ErrorOf(const std::string& yaml) {
  try {
    ParsePromptPack(yaml, "packs/bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PromptPack, BuiltinPacksLoadFromTheBinary) {
  EXPECT_EQ(BuiltinPromptPackNames(), (std::vector<std::string>{"few_shot", "zero_shot"}));
  const PromptPack zero = LoadPromptPack("zero_shot");
  EXPECT_EQ(zero.name, "zero_shot");
  EXPECT_EQ(zero.source, "builtin:zero_shot");
  EXPECT_EQ(zero.completion_marker, "TASK COMPLETE");
  EXPECT_TRUE(zero.demonstrations.empty());
  const PromptPack few = LoadPromptPack("few_shot");
  EXPECT_EQ(few.name, "few_shot");
  EXPECT_EQ(few.system, zero.system);  // from its base
  EXPECT_EQ(few.demonstrations.size(), 5u);
  EXPECT_NE(zero.Hash(), few.Hash());
  EXPECT_EQ(zero.Hash().size(), 64u);
  EXPECT_EQ(zero.Hash(), LoadPromptPack("zero_shot").Hash());
}

TEST(PromptPack, SystemMessageHoldsTheModeAndItsExamples) {
  const PromptPack few = LoadPromptPack("few_shot");
  const std::string polar = few.SystemMessage("polar");
  const std::string centric = few.SystemMessage("robot_centric");
  EXPECT_NE(polar.find("execute_action_id"), std::string::npos);
  EXPECT_EQ(polar.find("rotate_robot_and_move_forward"), std::string::npos);
  EXPECT_NE(centric.find("rotate_robot_and_move_forward"), std::string::npos);
  EXPECT_NE(polar.find("Example 5: The target is partly out of view"), std::string::npos);
  EXPECT_EQ(LoadPromptPack("zero_shot").SystemMessage("polar").find("Examples"), std::string::npos);
  EXPECT_EQ(few.TaskMessage("Photograph the eggplant."), "Task: Photograph the eggplant.");
}

TEST(PromptPack, HashIgnoresLayoutAndComments) {
  const PromptPack a = ParsePromptPack(kMinimal, "a.yaml");
  const PromptPack b = ParsePromptPack(std::string("# a comment\n") + kMinimal, "b.yaml");
  EXPECT_EQ(a.Hash(), b.Hash());
  const PromptPack c = ParsePromptPack(
      std::string(kMinimal).replace(std::string(kMinimal).find("Skipped."), 8, "Moved on."), "c");
  EXPECT_NE(a.Hash(), c.Hash());
}

TEST(PromptPack, DemonstrationsCanBeLimitedToAMode) {
  const PromptPack p = ParsePromptPack(std::string(kMinimal) + R"(
demonstrations:
  - {title: Only polar, modes: [polar], text: "x"}
)",
                                       "p.yaml");
  EXPECT_NE(p.SystemMessage("polar").find("Only polar"), std::string::npos);
  EXPECT_EQ(p.SystemMessage("robot_centric").find("Only polar"), std::string::npos);
}

TEST(PromptPack, RejectsBadPacksNamingFileAndField) {
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "tone: friendly\n")
                .rfind("packs/bad.yaml: tone: unknown key", 0),
            0u)
      << ErrorOf(std::string(kMinimal) + "tone: friendly\n");
  std::string no_system = kMinimal;
  no_system.erase(no_system.find("system:"), no_system.find("modes:") - no_system.find("system:"));
  EXPECT_EQ(ErrorOf(no_system), "packs/bad.yaml: system: missing required key (line 2)");
  std::string no_marker = kMinimal;
  no_marker.replace(no_marker.find("Say ALL DONE"), 12, "Stop");
  EXPECT_NE(ErrorOf(no_marker).find("system: does not mention the completion marker 'ALL DONE'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "task_template: \"Do it\"\n")
                .find("task_template: must contain {task}, got 'Do it'"),
            std::string::npos);
  std::string bad_version = kMinimal;
  bad_version.replace(bad_version.find("version: 2"), 10, "version: two");
  EXPECT_NE(ErrorOf(bad_version).find("version: must be an integer, got 'two' (line 3)"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(std::string(kMinimal) + "demonstrations:\n  - {title: t, text: x, modes: [flying]}\n")
          .find("demonstrations[0].modes: unknown mode 'flying'"),
      std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "demonstrations:\n  - {title: t, txt: x}\n")
                .find("demonstrations[0].txt: unknown key"),
            std::string::npos);
  std::string bad_mode = kMinimal;
  bad_mode.replace(bad_mode.find("robot_centric"), 13, "satellite");
  EXPECT_NE(ErrorOf(bad_mode).find("modes.satellite: unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf("name: [unclosed").find("packs/bad.yaml: malformed YAML at line 1"),
            std::string::npos);
}

TEST(PromptPack, FilesMayExtendAnotherPack) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("horti_packs_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "mine.yaml") << "name: mine\nversion: 1\nbase: zero_shot\n"
                                      "nudge_message: \"Please call a tool.\"\n";
  std::ofstream(dir / "child.yaml") << "name: child\nversion: 1\nbase: mine.yaml\n";
  const PromptPack mine = LoadPromptPack((dir / "mine.yaml").string());
  EXPECT_EQ(mine.nudge_message, "Please call a tool.");
  EXPECT_EQ(mine.system, LoadPromptPack("zero_shot").system);
  const PromptPack child = LoadPromptPack((dir / "child.yaml").string());
  EXPECT_EQ(child.nudge_message, "Please call a tool.");
  EXPECT_EQ(child.name, "child");
  std::filesystem::remove_all(dir);
  try {
    LoadPromptPack("three_shot");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--prompt: 'three_shot' is neither a built-in pack"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace horti::agent::vlm
