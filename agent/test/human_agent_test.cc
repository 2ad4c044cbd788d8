#include "agent/human_agent.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "harness/tools/tool_schema.h"

namespace horti::agent {
namespace {

EpisodeStart Start() {
  EpisodeStart s;
  s.task_id = "cat0_01";
  s.env = "complex_poly";
  s.mode = Mode::kPolar;
  s.task_prompt = "Photograph a ripe tomato.";
  for (const std::string& name : tools::ModeToolNames(Mode::kPolar)) {
    s.tools.push_back(*tools::FindToolSchema(name));
  }
  return s;
}

TEST(HumanAgent, ReadsCallsFromTheTerminal) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("horti_human_" + std::to_string(getpid()));
  std::istringstream in(
      "help\n"
      "help rotate_robot\n"
      "\n"
      "jump around\n"
      "rotate_robot angle=10 direction=left\n"
      "rotate_robot angle=ten direction=left\n"
      "rotate_robot {\"angle\": 30\n"
      "rotate_robot angle=30 direction=left reasoning=\"the plant is behind me\"\n"
      "capture_tip_camera_image {\"reasoning\": \"close-up\"}\n"
      "done photographed the tomato\n"
      "get_occupancy_map_with_objects\n");
  std::ostringstream out;
  HumanAgent agent(in, out, {dir.string()});
  agent.Begin(Start());
  EXPECT_NE(out.str().find("Photograph a ripe tomato."), std::string::npos);

  Turn t = agent.Next();
  ASSERT_EQ(t.kind, Turn::Kind::kToolCall);
  EXPECT_EQ(t.call.name, "rotate_robot");
  EXPECT_EQ(t.call.arguments_json,
            R"({"angle":30,"direction":"left","reasoning":"the plant is behind me"})");
  EXPECT_EQ(t.call.reasoning, "the plant is behind me");
  const std::string shown = out.str();
  EXPECT_NE(shown.find("configuration_mode (one of home_position, scanning_position)"),
            std::string::npos);
  EXPECT_NE(shown.find("Turns the robot base in place"), std::string::npos);  // help NAME
  EXPECT_NE(shown.find("unknown command or tool 'jump'"), std::string::npos);
  EXPECT_NE(shown.find("not sent: angle"), std::string::npos);  // below the minimum
  EXPECT_NE(shown.find("angle: expected a number, got 'ten'"), std::string::npos);
  agent.Observe(t.call, {StepStatus::kOk, "turned 30 degrees left", std::nullopt});

  t = agent.Next();
  ASSERT_EQ(t.kind, Turn::Kind::kToolCall);
  EXPECT_EQ(t.call.name, "capture_tip_camera_image");
  agent.Observe(t.call,
                {StepStatus::kOk, "a tip image", Image{"image/png", 1, 1, {0x89, 'P', 'N', 'G'}}});
  const std::filesystem::path image = dir / "step_002_capture_tip_camera_image.png";
  EXPECT_TRUE(std::filesystem::exists(image));
  EXPECT_NE(out.str().find("image: " + image.string() + " (1x1)"), std::string::npos);

  t = agent.Next();
  EXPECT_EQ(t.kind, Turn::Kind::kDone);
  EXPECT_EQ(t.message, "photographed the tomato");

  t = agent.Next();  // a call without arguments gets the default reasoning
  ASSERT_EQ(t.kind, Turn::Kind::kToolCall);
  EXPECT_EQ(t.call.arguments_json, R"({"reasoning":"human operator"})");
  EXPECT_EQ(agent.Next().kind, Turn::Kind::kDone);  // end of input
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace horti::agent
