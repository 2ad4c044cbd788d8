#include "harness/episode/supervisor.h"

#include <gtest/gtest.h>

#include <regex>

#include "core/text_format.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::episode {
namespace {

using tasks::CaptureObject;
using tasks::CaptureTruth;

class SupervisorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new scenes::Scene(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
    map_ = new perception::SemanticMap(perception::BuildGroundTruthMap(*scene_));
  }
  static void TearDownTestSuite() {
    delete map_;
    delete scene_;
  }
  static const scenes::PlantInfo& Plant(const std::string& name) {
    for (const auto& p : scene_->metadata.plants) {
      if (p.name == name) return p;
    }
    throw std::runtime_error("no plant " + name);
  }
  // Go to a tomato plant and photograph a ripe fruit on it.
  static tasks::Task RipeTomato() {
    tasks::Task t;
    t.id = "ripe-tomato";
    t.env = "complex_poly";
    t.prompt = "Go to a tomato plant and photograph a ripe tomato.";
    t.start = {0, -3.2, 180};
    t.navigation = {{"tomato", {}}};
    t.inspection = {{0, "fruit", "ripe"}};
    return t;
  }
  // A pose 0.7 m south of the plant, facing it: the judge binds the plant there.
  static tasks::BasePose InFrontOf(const scenes::PlantInfo& p) {
    return {p.position_W.x(), p.position_W.y() - 0.7, 90};
  }
  // A capture showing one object of `plant`.
  static CaptureTruth Showing(const scenes::PlantInfo& plant, const std::string& part,
                              const std::string& ripeness, int pixels, double dx = 0) {
    CaptureTruth truth;
    truth.width = 640;
    truth.height = 480;
    CaptureObject o;
    o.object_id = 4242;
    o.plant_id = plant.id;
    o.part = part;
    o.color = ripeness == "ripe" ? "red" : "green";
    o.ripeness = ripeness;
    o.pixels = pixels;
    o.centroid_dx_px = dx;
    truth.objects.push_back(o);
    return truth;
  }
  // What the reply must never hold: a scene plant or object id outside "map id N", a cluster or
  // object number, or a position (a plant's coordinates).
  static void ExpectNothingTheAgentCannotKnow(const std::string& reply) {
    static const std::regex kRawId(R"(\b(plant|object|cluster|id) \d+)");
    std::string without_map_ids = std::regex_replace(reply, std::regex(R"(map id \d+)"), "");
    EXPECT_FALSE(std::regex_search(without_map_ids, kRawId)) << reply;
    EXPECT_EQ(reply.find("4242"), std::string::npos) << reply;
    for (const auto& p : scene_->metadata.plants) {
      for (double v : {p.position_W.x(), p.position_W.y()}) {
        if (std::abs(v) < 0.05) continue;  // "0" and "-0" appear in percentages and counts
        EXPECT_EQ(reply.find("(" + FormatNumber(v, 2)), std::string::npos) << reply;
        EXPECT_EQ(reply.find(FormatNumber(v, 2) + " m"), std::string::npos) << reply;
      }
    }
  }
  static scenes::Scene* scene_;
  static perception::SemanticMap* map_;
};
scenes::Scene* SupervisorTest::scene_ = nullptr;
perception::SemanticMap* SupervisorTest::map_ = nullptr;

TEST_F(SupervisorTest, NamesPlantsAsTheGroundTruthMapDoes) {
  const MapPlantNames names(scene_->metadata, *map_);
  const scenes::PlantInfo& tomato = Plant("tomato_03");
  EXPECT_EQ(names.Name(tomato.id), "the tomato plant with map id " + std::to_string(tomato.id));
  const scenes::PlantInfo& eggplant = Plant("eggplant_01");
  EXPECT_EQ(names.Name(eggplant.id),
            "the eggplant plant with map id " + std::to_string(eggplant.id));
  EXPECT_TRUE(names.Knows(tomato.id));
  EXPECT_FALSE(names.Knows(9999));
}

TEST_F(SupervisorTest, NamesPlantsAsANoisyMapDoes) {
  const scenes::PlantInfo& a = Plant("tomato_01");
  const scenes::PlantInfo& b = Plant("tomato_02");
  const scenes::PlantInfo& c = Plant("tomato_03");
  perception::SemanticMap noisy;
  noisy.mode = "noisy";
  perception::MapObject oa;
  oa.id = 7;
  oa.label = "tomato plant";
  oa.position_W = a.position_W + Eigen::Vector3d(0.1, -0.05, 0.4);
  perception::MapObject ob = oa;
  ob.id = 8;
  ob.label = "bell pepper plant";
  ob.position_W = b.position_W + Eigen::Vector3d(-0.12, 0, 0);
  noisy.objects = {oa, ob};
  const MapPlantNames names(scene_->metadata, noisy);
  EXPECT_EQ(names.Name(a.id), "the tomato plant with map id 7");
  EXPECT_EQ(names.Name(b.id),
            "the tomato plant with map id 8, which the map labels bell pepper plant");
  EXPECT_EQ(names.Name(c.id), "a tomato plant the map does not show");

  // The supervisor uses those names, never the scene's plant ids.
  tasks::Judge judge(RipeTomato(), scene_->metadata);
  judge.Observe(1, InFrontOf(a), nullptr);
  ASSERT_EQ(judge.bound_plants()[0], a.id);
  const std::string reply = JudgeReply(judge, names, std::nullopt);
  EXPECT_NE(reply.find("photograph a ripe fruit on the tomato plant with map id 7"),
            std::string::npos)
      << reply;
  ExpectNothingTheAgentCannotKnow(reply);
}

TEST_F(SupervisorTest, SaysWhatIsDoneAndWhatIsNext) {
  const MapPlantNames names(scene_->metadata, *map_);
  const scenes::PlantInfo& tomato = Plant("tomato_03");
  const std::string name = names.Name(tomato.id);
  tasks::Judge judge(RipeTomato(), scene_->metadata);
  EXPECT_EQ(JudgeReply(judge, names, std::nullopt),
            "Done: 0 of 2 parts of the task. Now: go to a tomato plant. Not reached yet: the "
            "robot has to stand close to such a plant, facing it.");
  judge.Observe(1, InFrontOf(tomato), nullptr);
  ASSERT_EQ(judge.bound_plants()[0], tomato.id);
  const std::string reply = JudgeReply(judge, names, std::nullopt);
  EXPECT_EQ(reply, "Done: 1 of 2 parts of the task (go to a tomato plant: " + name +
                       "). Now: photograph a ripe fruit on " + name +
                       ". No photo has been taken yet.");
  ExpectNothingTheAgentCannotKnow(reply);
  judge.Skip(1, 2);
  EXPECT_EQ(JudgeReply(judge, names, std::nullopt),
            "Done: 1 of 2 parts of the task (go to a tomato plant: " + name +
                "). Skipped: photograph a ripe fruit on " + name + ". Nothing is left to do.");
}

// A photo the judge rejects: the reply gives the judge's own reason (Judge::Assess), in the
// agent's terms.
TEST_F(SupervisorTest, SaysWhyTheLastPhotoDidNotCount) {
  const MapPlantNames names(scene_->metadata, *map_);
  const scenes::PlantInfo& tomato = Plant("tomato_03");
  const scenes::PlantInfo& other = Plant("tomato_04");
  tasks::Judge judge(RipeTomato(), scene_->metadata);
  judge.Observe(1, InFrontOf(tomato), nullptr);
  const std::vector<CaptureTruth> photos = {
      Showing(tomato, "fruit", "ripe", 40),          // a speck
      Showing(tomato, "fruit", "unripe", 40000),     // the wrong ripeness
      Showing(tomato, "fruit", "ripe", 40000, 300),  // at the image's edge
      Showing(other, "fruit", "ripe", 40000),        // another plant's fruit
  };
  for (const CaptureTruth& photo : photos) {
    const std::string reason = judge.Assess(photo, 0, tomato.id);
    ASSERT_FALSE(reason.empty()) << "the judge accepts a photo meant to be rejected";
    EXPECT_TRUE(judge.Observe(2, InFrontOf(tomato), &photo).achieved.empty());
    const std::string reply = JudgeReply(judge, names, JudgedPhoto{photo, {}});
    const std::string said = "Your last photo does not do it: ";
    const size_t at = reply.find(said);
    ASSERT_NE(at, std::string::npos) << reply;
    // The judge's reason, with the plant named as the map names it.
    std::string expected = reason;
    const std::string raw = "plant " + std::to_string(tomato.id);
    if (expected.find(raw) != std::string::npos) {
      expected.replace(expected.find(raw), raw.size(), names.Name(tomato.id));
    }
    EXPECT_EQ(reply.substr(at + said.size()), expected + ".") << reply;
    ExpectNothingTheAgentCannotKnow(reply);
  }
}

TEST_F(SupervisorTest, ConfirmsAPhotoThatCountedAndMovesOn) {
  const MapPlantNames names(scene_->metadata, *map_);
  const scenes::PlantInfo& tomato = Plant("tomato_03");
  tasks::Task task = RipeTomato();
  task.navigation.push_back({"bell_pepper", {}});
  task.inspection.push_back({1, "leaf", ""});
  tasks::Judge judge(task, scene_->metadata);
  judge.Observe(1, InFrontOf(tomato), nullptr);
  // The judge's state after a counted photo, as the runner tells the supervisor of it.
  JudgeSupervisor supervisor(judge, names);
  const CaptureTruth photo = Showing(tomato, "fruit", "ripe", 40000);
  supervisor.OnPhoto({photo, {1}});
  const std::string reply = supervisor.Reply("Is this photo good?");
  EXPECT_NE(reply.find("Your last photo counted: photograph a ripe fruit on " +
                       names.Name(tomato.id) + "."),
            std::string::npos)
      << reply;
  EXPECT_NE(reply.find("Now: "), std::string::npos) << reply;
  ExpectNothingTheAgentCannotKnow(reply);
}

TEST_F(SupervisorTest, SkipMessageSaysTheConfiguredCountAndTheMapsName) {
  const MapPlantNames names(scene_->metadata, *map_);
  const scenes::PlantInfo& tomato = Plant("tomato_03");
  tasks::Judge judge(RipeTomato(), scene_->metadata);
  EXPECT_EQ(SkipMessage(9, judge, 0, names),
            "9 tool calls have passed without completing the current part of the task (go to a "
            "tomato plant). Skip it and continue with the next part of the task; do not come back "
            "to it.");
  judge.Observe(1, InFrontOf(tomato), nullptr);
  const std::string message = SkipMessage(5, judge, 1, names);
  EXPECT_EQ(message.rfind("5 tool calls have passed", 0), 0u) << message;
  EXPECT_NE(message.find("(photograph a ripe fruit on the tomato plant with map id " +
                         std::to_string(tomato.id) + ")"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find("plant 1"), std::string::npos) << message;
  EXPECT_EQ(SkipMessage(1, judge, 1, names).rfind("1 tool call has passed", 0), 0u);
}

TEST_F(SupervisorTest, DescribesSelectorsAsThePromptDoes) {
  const MapPlantNames names(scene_->metadata, *map_);
  tasks::Task task = RipeTomato();
  task.navigation[0].crop = "bell_pepper";
  task.navigation[0].selector = {"northernmost", "easternmost", false};
  task.inspection[0] = {0, "leaf", ""};
  tasks::Judge judge(task, scene_->metadata);
  EXPECT_EQ(SubgoalWords(judge, 0, names),
            "go to the easternmost bell pepper plant in the northernmost row");
  EXPECT_EQ(SubgoalWords(judge, 1, names),
            "photograph a leaf on the easternmost bell pepper plant in the northernmost row");
}

}  // namespace
}  // namespace horti::episode
