// The judge's supervisor on real photographs: the expert drives a two-photo task and asks the
// supervisor after each of its tip photos.

#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "harness/episode/expert_factory.h"
#include "harness/episode/supervisor.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"
#include "tasks/suite.h"

namespace horti::episode {
namespace {

constexpr char kAsk[] = "ask_or_notify_human";

// The expert, with a question to the supervisor after every tip photo; the replies are kept.
class AskingAfterPhotos : public agent::Agent {
 public:
  AskingAfterPhotos(std::unique_ptr<agent::Agent> expert, std::vector<std::string>* replies)
      : expert_(std::move(expert)), replies_(replies) {}
  void Begin(const agent::EpisodeStart& start) override { expert_->Begin(start); }
  agent::Turn Next() override {
    if (!ask_) return expert_->Next();
    ask_ = false;
    asking_ = true;
    agent::Turn t;
    t.call = {"", kAsk, R"({"message": "Is this photo good?", "reasoning": "check"})", "check"};
    return t;
  }
  void Observe(const agent::ToolCall& call, const agent::Observation& o) override {
    if (asking_ && call.name == kAsk) {
      asking_ = false;
      replies_->push_back(o.text);
      return;
    }
    expert_->Observe(call, o);
    ask_ = call.name == "capture_tip_camera_image";
  }
  void Notify(const std::string& message) override { expert_->Notify(message); }

 private:
  std::unique_ptr<agent::Agent> expert_;
  std::vector<std::string>* replies_;
  bool ask_ = false, asking_ = false;
};

TEST(ExpertSupervisorTest, ConfirmsTheExpertsPhotosAndNamesTheNextPart) {
  const tasks::Suite suite =
      tasks::LoadSuite(std::string(HORTI_SOURCE_DIR) + "/tasks/suites/mono.json");
  const tasks::Task* task = nullptr;
  for (const tasks::Task& t : suite.tasks) {
    if (t.navigation.size() == 1 && t.inspection.size() == 2) {
      task = &t;
      break;
    }
  }
  ASSERT_NE(task, nullptr);
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene(task->env));
  sim::World world(scene);
  sim::Renderer renderer(world);
  const perception::SemanticMap map = perception::BuildGroundTruthMap(scene);
  Workbench bench{world, renderer, map};
  const AgentFactory expert = MakeExpertFactory();
  std::vector<std::string> replies;
  const EpisodeOutcome out = RunEpisode(
      *task, bench,
      [&](const EpisodeView& view) {
        return std::make_unique<AskingAfterPhotos>(expert(view), &replies);
      },
      RunnerOptions{}, nullptr);
  ASSERT_TRUE(out.success) << ToString(out.termination) << " " << out.message;
  // The last photo ends the episode; every photo before it was answered.
  ASSERT_GE(replies.size(), 1u);
  const int plant = out.subgoals[0].plant_id;
  const std::string name = MapPlantNames(scene.metadata, map).Name(plant);
  const std::string& first = replies.front();
  EXPECT_EQ(first.rfind("The operator replied: Done: 2 of 3 parts of the task (go to a ", 0), 0u)
      << first;
  EXPECT_NE(first.find("Your last photo counted: photograph "), std::string::npos) << first;
  EXPECT_NE(first.find("Now: photograph "), std::string::npos) << first;
  EXPECT_NE(first.find(" on " + name + "."), std::string::npos) << first;
  const std::string without_map_ids = std::regex_replace(first, std::regex(R"(map id \d+)"), "");
  EXPECT_FALSE(std::regex_search(without_map_ids, std::regex(R"(\b(plant|object|cluster) \d)")))
      << first;
}

}  // namespace
}  // namespace horti::episode
