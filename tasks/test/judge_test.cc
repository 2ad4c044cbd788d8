#include "tasks/judge.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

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
  // Centroid 200 px right of centre: outside the middle half (+-160 px).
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
  auto two = Capture(truss);
  // The truss drawn alone: both fruits' discs side by side.
  const double r = std::sqrt(6000 / M_PI);
  two.clusters.push_back(
      {truss[0].cluster_id, plant.id, {12000, 12000, 279.5 - r, 239.5 - r, 359.5 + r, 239.5 + r}});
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

// The capture pose of a photo taken at `base` with the arm's joints at `joint` each.
CaptureTruth TakenFrom(CaptureTruth c, const BasePose& base, double joint = 0.1) {
  c.pose = CapturePose{base, std::vector<double>(6, joint)};
  return c;
}

TEST_F(JudgeTest, TwoPlantsHalfAMetreApartAreReachedOneAtATime) {
  // The two tomato plants nearest to each other, and a pose 0.6 m from the first that has both
  // within reach and in front: today's issue example, where one pose reached both.
  const scenes::PlantInfo *a = nullptr, *b = nullptr;
  double best = 1e9;
  for (const auto& p : meta().plants) {
    for (const auto& q : meta().plants) {
      const double d = (p.position_W - q.position_W).head<2>().norm();
      if (p.crop == "tomato" && q.crop == "tomato" && p.id < q.id && d < best) {
        best = d;
        a = &p;
        b = &q;
      }
    }
  }
  ASSERT_NE(a, nullptr);
  ASSERT_LT(best, 0.8);
  const Eigen::Vector2d ab = (b->position_W - a->position_W).head<2>().normalized();
  const Eigen::Vector2d side(-ab.y(), ab.x());
  // Beside the first plant, looking at it and diagonally towards the second.
  const Eigen::Vector2d at = a->position_W.head<2>() - 0.45 * side - 0.3 * ab;
  const Eigen::Vector2d to_mid = 0.5 * (a->position_W + b->position_W).head<2>() - at;
  const BasePose pose{at.x(), at.y(), std::atan2(to_mid.y(), to_mid.x()) * 180 / M_PI};
  const JudgeOptions o;
  ASSERT_TRUE(BindingDistance(*a, pose, o) && BindingDistance(*b, pose, o))
      << "both plants in reach and in front";
  Task t;
  t.id = "t";
  t.env = "complex_poly";
  t.prompt = "Go to two tomato plants and photograph a leaf on each.";
  t.navigation = {{"tomato", {}}, {"tomato", {}}};
  t.inspection = {{0, "leaf", ""}, {1, "leaf", ""}};
  Judge judge(t, meta());
  EXPECT_EQ(judge.Observe(1, pose, nullptr).achieved, std::vector<int>{0});
  EXPECT_EQ(judge.states()[0].plant_id, a->id) << "the nearer plant";
  EXPECT_TRUE(judge.Observe(2, pose, nullptr).achieved.empty()) << "one pose, one plant";
  EXPECT_TRUE(judge.Observe(3, pose, nullptr).achieved.empty());
  EXPECT_EQ(judge.bound_plants()[1], -1);
}

TEST_F(JudgeTest, ARepeatedCaptureCountsOnce) {
  // A ripe tomato and a leaf in one image: the photo achieves one of the two inspections, and
  // the same photo taken again from the same pose achieves nothing more.
  const auto& plant = PlantOf("tomato");
  Task t = OneTomato("ripe");
  t.inspection.push_back({0, "leaf", ""});
  Judge judge(t, meta());
  judge.Observe(1, Facing(plant), nullptr);
  CaptureObject leaf;
  for (const auto& g : meta().geoms) {
    if (g.plant_id == plant.id && g.part == scenes::Part::kLeaf) {
      leaf = {g.object_id, plant.id, "leaf", "", "", -1, 0, 0, 0};
      break;
    }
  }
  const CaptureTruth both =
      Capture({Sized(Fruit(plant.id, "red"), kCloseUp), Sized(leaf, kCloseUp, 10, 10)});
  const CaptureTruth photo = TakenFrom(both, Facing(plant));
  EXPECT_EQ(judge.Observe(2, Facing(plant), &photo).achieved, std::vector<int>{1});
  EXPECT_TRUE(judge.RepeatsCountedCapture(*photo.pose));
  EXPECT_TRUE(judge.Observe(3, Facing(plant), &photo).achieved.empty()) << "the same image";
  // Within the tolerances it is still the same image.
  CaptureTruth nudged = photo;
  nudged.pose->arm_joints_rad[3] += 0.0005;
  EXPECT_TRUE(judge.Observe(4, Facing(plant), &nudged).achieved.empty());
  // The arm moved: a new photo, which may count.
  const CaptureTruth moved = TakenFrom(both, Facing(plant), 0.2);
  EXPECT_FALSE(judge.RepeatsCountedCapture(*moved.pose));
  EXPECT_EQ(judge.Observe(5, Facing(plant), &moved).achieved, std::vector<int>{2});
  EXPECT_TRUE(judge.AllAchieved());
}

TEST_F(JudgeTest, ARepeatOfAPhotoThatAchievedNothingIsJudgedAfresh) {
  const auto& plant = PlantOf("tomato");
  Judge judge(OneTomato("ripe"), meta());
  const CaptureTruth photo =
      TakenFrom(Capture({Sized(Fruit(plant.id, "red"), kCloseUp)}), Facing(plant));
  // Before the plant is reached the photo counts for nothing; once it is, the same photo does.
  EXPECT_TRUE(judge.Observe(1, Facing(plant, 2.0), &photo).achieved.empty());
  EXPECT_EQ(judge.Observe(2, Facing(plant), nullptr).achieved, std::vector<int>{0});
  EXPECT_EQ(judge.Observe(3, Facing(plant), &photo).achieved, std::vector<int>{1});
}

TEST_F(JudgeTest, TwoSegmentsOfOneStemAreOneStem) {
  // "Take pictures of two main stems": the segments of the tomato's main stem are one object, so
  // a second photo of it, of another segment, is the same stem.
  const auto& plant = PlantOf("tomato");
  std::map<int, int> segments;  // stem object -> geoms
  for (const auto& g : meta().geoms) {
    if (g.plant_id == plant.id && g.part == scenes::Part::kStem) ++segments[g.object_id];
  }
  int main_stem = -1, other_stem = -1;
  for (const auto& [object, count] : segments) {
    if (count > 1 && main_stem < 0) main_stem = object;
    if (count == 1 && other_stem < 0) other_stem = object;
  }
  ASSERT_GE(main_stem, 0) << "the main stem's segments share one object";
  ASSERT_GE(other_stem, 0);
  const int stems = static_cast<int>(segments.size());
  for (const PlantTargets& p : TargetInventory(meta())) {
    if (p.plant_id == plant.id) {
      EXPECT_EQ(p.Count("stem", ""), stems);
    }
  }
  Task t = OneTomato("");
  t.inspection = {{0, "stem", ""}, {0, "stem", ""}};
  Judge judge(t, meta());
  judge.Observe(1, Facing(plant), nullptr);
  const CaptureObject stem = Sized({main_stem, plant.id, "stem", "", "", -1}, kCloseUp);
  const CaptureTruth low = TakenFrom(Capture({stem}), Facing(plant), 0.1);
  const CaptureTruth high = TakenFrom(Capture({stem}), Facing(plant), 0.3);
  EXPECT_EQ(judge.Observe(2, Facing(plant), &low).achieved, std::vector<int>{1});
  EXPECT_TRUE(judge.Observe(3, Facing(plant), &high).achieved.empty()) << "the same stem";
  const CaptureObject stalk = Sized({other_stem, plant.id, "stem", "", "", -1}, kCloseUp);
  const CaptureTruth second = TakenFrom(Capture({stalk}), Facing(plant), 0.5);
  EXPECT_EQ(judge.Observe(4, Facing(plant), &second).achieved, std::vector<int>{2});
}

TEST_F(JudgeTest, AnOrderedTasksSecondPlantIsNotReachedBeforeTheFirst) {
  const auto& tomato = PlantOf("tomato");
  const auto& pepper = PlantOf("bell_pepper");
  Task t;
  t.id = "t";
  t.env = "complex_poly";
  t.prompt =
      "Drive to a tomato plant and a bell pepper plant in turn and photograph a leaf on "
      "each.";
  t.navigation = {{"tomato", {}}, {"bell_pepper", {}}};
  t.inspection = {{0, "leaf", ""}, {1, "leaf", ""}};
  CaptureObject pepper_leaf, tomato_leaf;
  for (const auto& g : meta().geoms) {
    if (g.part != scenes::Part::kLeaf) continue;
    if (g.plant_id == pepper.id) pepper_leaf = {g.object_id, pepper.id, "leaf", "", "", -1, 0};
    if (g.plant_id == tomato.id) tomato_leaf = {g.object_id, tomato.id, "leaf", "", "", -1, 0};
  }
  const CaptureTruth at_pepper = TakenFrom(Capture({Sized(pepper_leaf, kCloseUp)}), Facing(pepper));
  const CaptureTruth at_tomato = TakenFrom(Capture({Sized(tomato_leaf, kCloseUp)}), Facing(tomato));
  {
    // Unordered: the pepper plant first is fine.
    Judge judge(t, meta());
    EXPECT_EQ(judge.Observe(1, Facing(pepper), nullptr).achieved, std::vector<int>{2});
    EXPECT_EQ(judge.Observe(2, Facing(pepper), &at_pepper).achieved, std::vector<int>{3});
  }
  t.ordered = true;
  Judge judge(t, meta());
  EXPECT_TRUE(judge.Observe(1, Facing(pepper), nullptr).achieved.empty())
      << "not before the tomato";
  EXPECT_FALSE(judge.GroupOpen(1));
  EXPECT_EQ(judge.Observe(2, Facing(tomato), nullptr).achieved, std::vector<int>{0});
  // The tomato plant is reached but its leaf is still pending: the pepper plant waits.
  EXPECT_TRUE(judge.Observe(3, Facing(pepper), nullptr).achieved.empty());
  EXPECT_EQ(judge.Observe(4, Facing(tomato), &at_tomato).achieved, std::vector<int>{1});
  EXPECT_EQ(judge.Observe(5, Facing(pepper), nullptr).achieved, std::vector<int>{2});
  EXPECT_EQ(judge.Observe(6, Facing(pepper), &at_pepper).achieved, std::vector<int>{3});
  // A skipped subgoal is resolved: the next plant's subgoals open.
  Judge skipping(t, meta());
  skipping.Skip(0, 9);
  EXPECT_FALSE(skipping.GroupOpen(1)) << "the tomato's leaf is still pending";
  skipping.Skip(1, 18);
  EXPECT_EQ(skipping.Observe(19, Facing(pepper), nullptr).achieved, std::vector<int>{2});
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
