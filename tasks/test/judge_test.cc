#include "tasks/judge.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "scenes/builtin_scenes.h"
#include "tasks/plant_selection.h"

namespace horti::tasks {
namespace {

class JudgeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new scenes::Scene(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
  }
  static void TearDownTestSuite() { delete scene_; }
  const scenes::SceneMetadata& meta() const { return scene_->metadata; }

  const scenes::PlantInfo& PlantOf(const std::string& crop, int nth = 0) const {
    int seen = 0;
    for (const auto& p : meta().plants) {
      if (p.crop == crop && seen++ == nth) return p;
    }
    ADD_FAILURE() << "no " << crop << " plant #" << nth;
    return meta().plants.front();
  }
  // A fruit object of `plant` with the colour, as the segmentation would report it.
  CaptureObject Fruit(int plant_id, const std::string& color, int skip = 0) const {
    for (const auto& g : meta().geoms) {
      if (g.plant_id == plant_id && g.part == scenes::Part::kFruit && g.color == color &&
          skip-- == 0) {
        return {g.object_id, plant_id, "fruit", g.color, g.ripeness, g.cluster_id, 0, 0, 0};
      }
    }
    ADD_FAILURE() << "plant " << plant_id << " has no " << color << " fruit";
    return {};
  }
  // The pose 0.7 m south of the plant, facing it.
  static BasePose Facing(const scenes::PlantInfo& p, double distance = 0.7) {
    return {p.position_W.x(), p.position_W.y() - distance, 90.0};
  }
  static CaptureTruth Capture(std::vector<CaptureObject> objects) {
    return {640, 480, std::move(objects)};
  }
  // A round target of `pixels`, wholly in view, its centre (dx, dy) from the image's.
  static CaptureObject Sized(CaptureObject o, int pixels, double dx = 0, double dy = 0) {
    o.pixels = pixels;
    o.centroid_dx_px = dx;
    o.centroid_dy_px = dy;
    const double r = std::sqrt(pixels / M_PI);
    o.outline = {double(pixels), double(pixels), 319.5 + dx - r, 239.5 + dy - r,
                 319.5 + dx + r, 239.5 + dy + r, false};
    return o;
  }
  static Task OneTomato(const std::string& attribute) {
    Task t;
    t.id = "t";
    t.env = "complex_poly";
    t.prompt = "Go to a tomato plant and photograph a " + attribute + " tomato.";
    t.navigation = {{"tomato", {}}};
    t.inspection = {{0, "fruit", attribute}};
    return t;
  }
  static scenes::Scene* scene_;
};
scenes::Scene* JudgeTest::scene_ = nullptr;

constexpr int kCloseUp = 30000;  // ~10% of 640x480

TEST_F(JudgeTest, AcceptsACentredCloseUpOfARipeTomatoOnTheBoundPlant) {
  const auto& plant = PlantOf("tomato");
  Judge judge(OneTomato("ripe"), meta());
  EXPECT_EQ(judge.Current(), 0);
  StepVerdict v = judge.Observe(1, Facing(plant), nullptr);
  ASSERT_EQ(v.achieved, std::vector<int>{0});
  EXPECT_EQ(judge.states()[0].plant_id, plant.id);
  EXPECT_EQ(v.current, 1);
  const auto capture = Capture({Sized(Fruit(plant.id, "red"), kCloseUp, 20, -15)});
  v = judge.Observe(2, Facing(plant), &capture);
  ASSERT_EQ(v.achieved, std::vector<int>{1});
  EXPECT_TRUE(judge.AllAchieved());
  EXPECT_FALSE(v.current.has_value());
  EXPECT_DOUBLE_EQ(judge.Completion(), 1.0);
  EXPECT_EQ(judge.states()[1].step, 2);
}

TEST_F(JudgeTest, RejectsTheWrongAttribute) {
  const auto& plant = PlantOf("tomato");
  Judge judge(OneTomato("ripe"), meta());
  judge.Observe(1, Facing(plant), nullptr);
  const auto capture = Capture({Sized(Fruit(plant.id, "green"), kCloseUp)});
  EXPECT_TRUE(judge.Observe(2, Facing(plant), &capture).achieved.empty());
  EXPECT_NE(judge.Assess(capture, 0, plant.id).find("not ripe"), std::string::npos);
}

TEST_F(JudgeTest, RejectsAFruitOfAnotherPlant) {
  const auto& plant = PlantOf("tomato", 0);
  const auto& other = PlantOf("tomato", 1);
  Judge judge(OneTomato("ripe"), meta());
  judge.Observe(1, Facing(plant), nullptr);
  ASSERT_EQ(judge.states()[0].plant_id, plant.id);
  const auto capture = Capture({Sized(Fruit(other.id, "red"), kCloseUp)});
  EXPECT_TRUE(judge.Observe(2, Facing(plant), &capture).achieved.empty());
}

TEST_F(JudgeTest, RejectsBackgroundOnlyTooSmallAndOffCentre) {
  const auto& plant = PlantOf("tomato");
  Judge judge(OneTomato("ripe"), meta());
  judge.Observe(1, Facing(plant), nullptr);
  const CaptureTruth background = Capture({});
  EXPECT_TRUE(judge.Observe(2, Facing(plant), &background).achieved.empty());
  EXPECT_NE(judge.Assess(background, 0, plant.id).find("no fruit"), std::string::npos);
  // 0.5% of the image (a 44 px disc, 9% of the image's height): a distant shot, not a close-up.
  const auto small = Capture({Sized(Fruit(plant.id, "red"), 1536)});
  EXPECT_TRUE(judge.Observe(3, Facing(plant), &small).achieved.empty());
  EXPECT_NE(judge.Assess(small, 0, plant.id).find("too small"), std::string::npos)
      << judge.Assess(small, 0, plant.id);
  // Centroid 200 px right of centre: outside the middle 60% (+-192 px).
  const auto off = Capture({Sized(Fruit(plant.id, "red"), kCloseUp, 200, 0)});
  EXPECT_TRUE(judge.Observe(4, Facing(plant), &off).achieved.empty());
  EXPECT_NE(judge.Assess(off, 0, plant.id).find("not in the middle"), std::string::npos);
  // Half of it behind leaves.
  auto hidden_fruit = Sized(Fruit(plant.id, "red"), kCloseUp);
  hidden_fruit.pixels = kCloseUp / 2;
  const auto hidden = Capture({hidden_fruit});
  EXPECT_TRUE(judge.Observe(5, Facing(plant), &hidden).achieved.empty());
  EXPECT_NE(judge.Assess(hidden, 0, plant.id).find("hidden"), std::string::npos);
  // Its right third beyond the image border.
  auto cut_fruit = Sized(Fruit(plant.id, "red"), kCloseUp);
  cut_fruit.outline.full_px = 1.5 * kCloseUp;
  const auto cut = Capture({cut_fruit});
  EXPECT_TRUE(judge.Observe(6, Facing(plant), &cut).achieved.empty());
  EXPECT_NE(judge.Assess(cut, 0, plant.id).find("cut off"), std::string::npos);
  // A tomato filling half the frame.
  const auto near = Capture({Sized(Fruit(plant.id, "red"), 160000)});
  EXPECT_TRUE(judge.Observe(7, Facing(plant), &near).achieved.empty());
  EXPECT_NE(judge.Assess(near, 0, plant.id).find("fills the frame"), std::string::npos);
  EXPECT_EQ(judge.Current(), 1);
}

TEST_F(JudgeTest, CountsAnObjectOnceAndACaptureForOneSubgoal) {
  const auto& plant = PlantOf("tomato");
  Task t = OneTomato("ripe");
  t.inspection.push_back({0, "fruit", "ripe"});  // "two ripe tomatoes"
  Judge judge(t, meta());
  judge.Observe(1, Facing(plant), nullptr);
  const auto first = Capture({Sized(Fruit(plant.id, "red", 0), kCloseUp)});
  EXPECT_EQ(judge.Observe(2, Facing(plant), &first).achieved.size(), 1u);
  // The same tomato again: rejected.
  EXPECT_TRUE(judge.Observe(3, Facing(plant), &first).achieved.empty());
  // Two new ripe tomatoes in one photo: one subgoal per capture.
  const auto both = Capture(
      {Sized(Fruit(plant.id, "red", 1), kCloseUp), Sized(Fruit(plant.id, "red", 2), kCloseUp)});
  EXPECT_EQ(judge.Observe(4, Facing(plant), &both).achieved.size(), 1u);
  EXPECT_TRUE(judge.AllAchieved());
}

TEST_F(JudgeTest, NavigationNeedsThePlantInReachAndInFront) {
  const auto& plant = PlantOf("tomato");
  Judge judge(OneTomato("ripe"), meta());
  BasePose behind = Facing(plant);
  behind.yaw_deg = -90;  // facing away
  EXPECT_TRUE(judge.Observe(1, behind, nullptr).achieved.empty());
  EXPECT_TRUE(judge.Observe(2, Facing(plant, 1.3), nullptr).achieved.empty());
  // A capture before the plant is bound does not count.
  const auto capture = Capture({Sized(Fruit(plant.id, "red"), kCloseUp)});
  EXPECT_TRUE(judge.Observe(3, behind, &capture).achieved.empty());
  EXPECT_EQ(judge.Observe(4, Facing(plant, 0.9), nullptr).achieved, std::vector<int>{0});
}

TEST_F(JudgeTest, WrongCropDoesNotBind) {
  const auto& pepper = PlantOf("bell_pepper");
  Judge judge(OneTomato("ripe"), meta());
  EXPECT_TRUE(judge.Observe(1, Facing(pepper), nullptr).achieved.empty());
}

TEST_F(JudgeTest, TwoPlantsBindDistinctPlantsOnePerStep) {
  Task t;
  t.id = "t";
  t.env = "complex_poly";
  t.prompt = "p";
  t.navigation = {{"tomato", {}}, {"tomato", {}}};
  t.inspection = {{0, "leaf", ""}, {1, "stem", ""}};
  Judge judge(t, meta());
  const auto& a = PlantOf("tomato", 0);
  EXPECT_EQ(judge.Observe(1, Facing(a), nullptr).achieved, std::vector<int>{0});
  // Still at the same plant: the second subgoal needs another plant.
  const std::vector<int> again = judge.Observe(2, Facing(a, 0.3), nullptr).achieved;
  for (int idx : again) EXPECT_NE(judge.states()[idx].plant_id, a.id);
  EXPECT_EQ(judge.order()[2].kind, SubgoalRef::Kind::kNavigation);
}

TEST_F(JudgeTest, SkipMovesTheCurrentSubgoalAndSkippedNavigationCanStillBePhotographed) {
  const auto& plant = PlantOf("tomato");
  Judge judge(OneTomato("ripe"), meta());
  judge.Skip(0, 9);
  EXPECT_EQ(judge.states()[0].status, SubgoalState::Status::kSkipped);
  EXPECT_EQ(judge.Current(), 1);
  const auto capture = Capture({Sized(Fruit(plant.id, "red"), kCloseUp)});
  EXPECT_EQ(judge.Observe(10, Facing(plant, 3.0), &capture).achieved, std::vector<int>{1});
  EXPECT_EQ(judge.achieved_count(), 1);
  EXPECT_DOUBLE_EQ(judge.Completion(), 0.5);
  EXPECT_TRUE(judge.AllResolved());
  EXPECT_FALSE(judge.AllAchieved());
}

TEST_F(JudgeTest, ClustersAreTheUnionOfTheirFruits) {
  const auto& plant = PlantOf("tomato");
  Task t = OneTomato("ripe");
  t.inspection = {{0, "fruit_cluster", ""}};
  Judge judge(t, meta());
  judge.Observe(1, Facing(plant), nullptr);
  // Find two fruits of one truss; each alone is too small, together they pass.
  std::vector<CaptureObject> truss;
  for (const auto& g : meta().geoms) {
    if (g.plant_id == plant.id && g.part == scenes::Part::kFruit && g.cluster_id >= 0 &&
        (truss.empty() || truss[0].cluster_id == g.cluster_id) &&
        (truss.empty() || truss.back().object_id != g.object_id) && truss.size() < 2) {
      truss.push_back(Sized({g.object_id, plant.id, "fruit", g.color, g.ripeness, g.cluster_id},
                            6000, truss.empty() ? -40 : 40, 0));
    }
  }
  ASSERT_EQ(truss.size(), 2u);
  const auto one = Capture({truss[0]});
  EXPECT_TRUE(judge.Observe(2, Facing(plant), &one).achieved.empty());
  const auto two = Capture(truss);
  EXPECT_EQ(judge.Observe(3, Facing(plant), &two).achieved, std::vector<int>{1});
  EXPECT_EQ(judge.states()[1].target, "cluster " + std::to_string(truss[0].cluster_id));
}

TEST_F(JudgeTest, SelectorsRestrictThePlants) {
  NavigationSubgoal nav{"bell_pepper", {}};
  const auto all = AcceptedPlants(nav, meta());
  nav.selector.row = "northernmost";
  const auto north = AcceptedPlants(nav, meta());
  ASSERT_FALSE(north.empty());
  EXPECT_LT(north.size(), all.size());
  double min_north_y = 1e9;
  for (int id : north) min_north_y = std::min(min_north_y, FindPlant(meta(), id)->position_W.y());
  for (int id : all) {
    if (std::find(north.begin(), north.end(), id) == north.end()) {
      EXPECT_LT(FindPlant(meta(), id)->position_W.y(), min_north_y);
    }
  }
  nav.selector.plant = "easternmost";
  const auto east = AcceptedPlants(nav, meta());
  ASSERT_EQ(east.size(), 1u);
  for (int id : north) {
    EXPECT_LE(FindPlant(meta(), id)->position_W.x(), FindPlant(meta(), east[0])->position_W.x());
  }
}

TEST_F(JudgeTest, OptionsAreValidated) {
  JudgeOptions o;
  EXPECT_NO_THROW(o.Validate("judge"));
  o.framing["leaf"].max_area = 1.5;
  try {
    o.Validate("judge");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("framing.leaf.max_area"), std::string::npos) << e.what();
  }
  o = JudgeOptions();
  o.framing.erase("fruit");
  EXPECT_THROW(o.Validate("judge"), InputError);
}

}  // namespace
}  // namespace horti::tasks
