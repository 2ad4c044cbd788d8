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
  EXPECT_EQ(few.demonstrations.size(), 6u);
  EXPECT_NE(zero.Hash(), few.Hash());
  EXPECT_EQ(zero.Hash().size(), 64u);
  EXPECT_EQ(zero.Hash(), LoadPromptPack("zero_shot").Hash());
}

TEST(PromptPack, SystemMessageHoldsTheModeAndItsExamples) {
  const PromptPack few = LoadPromptPack("few_shot");
  const std::string polar = few.SystemMessage("polar", "noisy");
  const std::string centric = few.SystemMessage("robot_centric", "noisy");
  EXPECT_NE(polar.find("execute_action_id"), std::string::npos);
  EXPECT_EQ(polar.find("rotate_robot_and_move_forward"), std::string::npos);
  EXPECT_NE(centric.find("rotate_robot_and_move_forward"), std::string::npos);
  EXPECT_NE(polar.find("Example 5: The target is partly out of view"), std::string::npos);
  EXPECT_EQ(LoadPromptPack("zero_shot").SystemMessage("polar", "gt").find("Examples"),
            std::string::npos);
  EXPECT_EQ(few.TaskMessage("Photograph the eggplant."), "Task: Photograph the eggplant.");
}

// Polar mode serves no robot-centric map, so no example of the pack may lean on one.
TEST(PromptPack, PolarExamplesNeverReferToTheLocalMap) {
  const PromptPack few = LoadPromptPack("few_shot");
  for (const char* map : {"gt", "noisy"}) {
    const std::string polar = few.SystemMessage("polar", map);
    const std::string centric = few.SystemMessage("robot_centric", map);
    const std::string examples = polar.substr(polar.find("Examples"));
    for (const char* word : {"local map", "robot-centric", "robot centric"}) {
      EXPECT_EQ(examples.find(word), std::string::npos) << map << ": " << word;
    }
    EXPECT_NE(centric.find("the local map puts it about 1.8 m away"), std::string::npos) << map;
    EXPECT_NE(polar.find("A plant is ahead but out of the arm's reach"), std::string::npos) << map;
  }
}

// The ground-truth map is exact: its prompt warns of no detector errors, the noisy map's does.
TEST(PromptPack, SystemMessageDependsOnTheMap) {
  const PromptPack zero = LoadPromptPack("zero_shot");
  for (const char* mode : {"polar", "robot_centric"}) {
    const std::string gt = zero.SystemMessage(mode, "gt");
    const std::string noisy = zero.SystemMessage(mode, "noisy");
    for (const char* warning :
         {"mislabelled", "missing", "may not exist", "the map may be wrong"}) {
      EXPECT_EQ(gt.find(warning), std::string::npos) << mode << ": " << warning;
      EXPECT_NE(noisy.find(warning), std::string::npos) << mode << ": " << warning;
    }
    EXPECT_NE(gt.find("true position and with its true label"), std::string::npos) << mode;
  }
  // The false-positive example is a noisy map's.
  const PromptPack few = LoadPromptPack("few_shot");
  EXPECT_EQ(few.SystemMessage("polar", "gt").find("false positive"), std::string::npos);
  EXPECT_NE(few.SystemMessage("polar", "noisy").find("false positive"), std::string::npos);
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
  EXPECT_NE(p.SystemMessage("polar", "gt").find("Only polar"), std::string::npos);
  EXPECT_EQ(p.SystemMessage("robot_centric", "gt").find("Only polar"), std::string::npos);
}

TEST(PromptPack, MapTextsAndExamplesAreOptionalAndFollowTheMap) {
  const PromptPack plain = ParsePromptPack(kMinimal, "plain.yaml");
  EXPECT_EQ(plain.SystemMessage("polar", "gt"), plain.SystemMessage("polar", "noisy"));
  const PromptPack p = ParsePromptPack(std::string(kMinimal) + R"(
maps: {gt: "The map is exact.", noisy: "The map may be wrong."}
demonstrations:
  - {title: Only noisy, maps: [noisy], text: "x"}
)",
                                       "p.yaml");
  const std::string gt = p.SystemMessage("polar", "gt");
  const std::string noisy = p.SystemMessage("polar", "noisy");
  EXPECT_EQ(gt, "Call tools. Say ALL DONE at the end.\n\nThe map is exact.\n\nUse markers.");
  EXPECT_NE(noisy.find("The map may be wrong.\n\nUse markers."), std::string::npos) << noisy;
  EXPECT_NE(noisy.find("Example 1: Only noisy"), std::string::npos) << noisy;
  EXPECT_NE(plain.Hash(), p.Hash());
  EXPECT_NE(ErrorOf(std::string(kMinimal) + "maps: {gt: a, noisy: b, fuzzy: c}\n")
                .find("maps.fuzzy: unknown key"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(std::string(kMinimal) + "demonstrations:\n  - {title: t, text: x, maps: [blurry]}\n")
          .find("demonstrations[0].maps: unknown map 'blurry' (known: gt, noisy)"),
      std::string::npos);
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
