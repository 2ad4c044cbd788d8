#include "tasks/judge_rules.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.h"

namespace horti::tasks {
namespace {

// A small scene: plants 1 and 2 in row 0, plant 3 in row 1, all tomatoes; a few fruit geoms.
scenes::SceneMetadata SmallScene() {
  scenes::SceneMetadata m;
  m.scene = "small";
  for (int id = 1; id <= 3; ++id) {
    scenes::PlantInfo p;
    p.id = id;
    p.crop = "tomato";
    p.row_id = id == 3 ? 1 : 0;
    p.position_W = Eigen::Vector3d(id, id == 3 ? 2.0 : 0.0, 0);
    m.plants.push_back(p);
  }
  auto fruit = [&](int plant, int object, int cluster, const std::string& color,
                   const std::string& ripeness) {
    scenes::GeomInfo g;
    g.plant_id = plant;
    g.object_id = object;
    g.cluster_id = cluster;
    g.part = scenes::Part::kFruit;
    g.color = color;
    g.ripeness = ripeness;
    m.geoms.push_back(g);
  };
  fruit(1, 10, 100, "red", "ripe");
  fruit(1, 11, 100, "green", "unripe");
  fruit(1, 12, 101, "green", "unripe");
  fruit(2, 20, 200, "red", "ripe");
  return m;
}

Task TwoPlantsInDifferentRows() {
  Task t;
  t.id = "t";
  t.navigation = {{"tomato", {"", "", true}}, {"tomato", {"", "", true}}};
  t.inspection = {{0, "fruit", "ripe"}, {1, "fruit", ""}};
  return t;
}

TEST(JudgeRulesTest, WrapDegMapsEveryAngleIntoOneTurn) {
  EXPECT_DOUBLE_EQ(WrapDeg(190), -170);
  EXPECT_DOUBLE_EQ(WrapDeg(-190), 170);
  EXPECT_DOUBLE_EQ(WrapDeg(180), -180);
  EXPECT_DOUBLE_EQ(WrapDeg(725), 5);
}

TEST(JudgeRulesTest, APlantBindsToOneSubgoalAndRowsStayDistinctWhereAsked) {
  const scenes::SceneMetadata m = SmallScene();
  const Task task = TwoPlantsInDifferentRows();
  const std::vector<int> bound = {1, -1};
  EXPECT_FALSE(PlantFree(bound, 1, 1));
  EXPECT_TRUE(PlantFree(bound, 1, 0));  // its own subgoal
  EXPECT_TRUE(PlantFree(bound, 2, 1));
  EXPECT_FALSE(RowFree(task, m, bound, 2, 1)) << "plant 2 shares plant 1's row";
  EXPECT_TRUE(RowFree(task, m, bound, 3, 1));
  Task any_row = task;
  any_row.navigation[1].selector.different_row = false;
  EXPECT_TRUE(RowFree(any_row, m, bound, 2, 1));
  // A shorter `bound` (the generator's partial assignment) holds nothing for the rest.
  EXPECT_TRUE(RowFree(task, m, {}, 2, 1));
}

TEST(JudgeRulesTest, BindingNeedsReachAndTheFrontCone) {
  scenes::PlantInfo p;
  p.position_W = Eigen::Vector3d(1, 0, 0);
  const JudgeOptions o;
  EXPECT_NEAR(BindingDistance(p, {0.2, 0, 0}, o).value(), 0.8, 1e-12);
  EXPECT_FALSE(BindingDistance(p, {-0.1, 0, 0}, o)) << "1.1 m: out of reach";
  EXPECT_FALSE(BindingDistance(p, {0.2, 0, 180}, o)) << "behind the robot";
  EXPECT_TRUE(BindingDistance(p, {0.2, 0, 44}, o));
  EXPECT_FALSE(BindingDistance(p, {0.2, 0, 46}, o));
}

TEST(JudgeRulesTest, BindingTakesTheFirstPendingSubgoalAndTheNearestFreePlant) {
  const scenes::SceneMetadata m = SmallScene();
  Task task = TwoPlantsInDifferentRows();
  task.navigation[0].selector.different_row = false;
  task.navigation[1].selector.different_row = false;
  const std::vector<std::vector<int>> accepted = {{1, 2, 3}, {1, 2, 3}};
  // Between plants 1 (x = 1) and 2 (x = 2), nearer 2, facing east.
  const BasePose base{1.6, 0, 0};
  auto b = BindingAt(task, m, accepted, {-1, -1}, {1, 1}, base, {});
  ASSERT_TRUE(b);
  EXPECT_EQ(b->navigation, 0);
  EXPECT_EQ(b->plant_id, 2);
  // Subgoal 0 holds plant 2, the only plant in front: nothing binds subgoal 1 there.
  b = BindingAt(task, m, accepted, {2, -1}, {0, 1}, base, {});
  EXPECT_FALSE(b);
  // Facing west, plant 1 is in front.
  b = BindingAt(task, m, accepted, {2, -1}, {0, 1}, {1.6, 0, 180}, {});
  ASSERT_TRUE(b);
  EXPECT_EQ(b->navigation, 1);
  EXPECT_EQ(b->plant_id, 1);
}

TEST(JudgeRulesTest, OnePoseReachesOnePlantTheNearestInFrontOfAnyCrop) {
  // The example: two tomato plants 0.5 m apart, both within 1 m and in front of one
  // pose. Only the nearer one is reached there.
  scenes::SceneMetadata m;
  for (int id = 1; id <= 3; ++id) {
    scenes::PlantInfo p;
    p.id = id;
    p.crop = id == 3 ? "eggplant" : "tomato";
    p.position_W = Eigen::Vector3d(id == 2 ? 1.5 : 1.0, id == 3 ? -0.3 : 0.0, 0);
    m.plants.push_back(p);
  }
  const JudgeOptions o;
  Task task;
  task.navigation = {{"tomato", {}}, {"tomato", {}}};
  task.inspection = {{0, "fruit", ""}, {1, "fruit", ""}};
  const std::vector<std::vector<int>> accepted = {{1, 2}, {1, 2}};
  const BasePose base{0.6, 0, 0};  // 0.4 m from plant 1, 0.9 m from plant 2, facing both
  ASSERT_TRUE(BindingDistance(m.plants[1], base, o)) << "plant 2 is in reach and in front";
  EXPECT_EQ(FacedPlant(m, base, o), 1);
  auto b = BindingAt(task, m, accepted, {-1, -1}, {1, 1}, base, o);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->navigation, 0);
  EXPECT_EQ(b->plant_id, 1);
  // Plant 1 bound: the same pose binds nothing else, though plant 2 is in reach and free.
  EXPECT_FALSE(BindingAt(task, m, accepted, {1, -1}, {0, 1}, base, o));
  // Past plant 1, plant 2 is the one faced.
  b = BindingAt(task, m, accepted, {1, -1}, {0, 1}, {1.2, 0.3, -45}, o);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->navigation, 1);
  EXPECT_EQ(b->plant_id, 2);
  // A nearer plant of another crop in front hides a tomato plant behind it.
  const BasePose towards_eggplant{0.6, -0.3, 0};
  EXPECT_EQ(FacedPlant(m, towards_eggplant, o), 3);
  EXPECT_FALSE(BindingAt(task, m, accepted, {-1, -1}, {1, 1}, towards_eggplant, o));
  // Nothing in reach and in front.
  EXPECT_FALSE(FacedPlant(m, {0.6, 0, 180}, o));
}

TEST(JudgeRulesTest, AnOrderedTaskOpensEachPlantsSubgoalsAfterThoseBeforeIt) {
  Task task = TwoPlantsInDifferentRows();  // order: nav 0, insp 0, nav 1, insp 1
  EXPECT_TRUE(GroupOpen(task, {0, 0, 0, 0}, 1)) << "unordered: always open";
  task.ordered = true;
  EXPECT_TRUE(GroupOpen(task, {0, 0, 0, 0}, 0));
  EXPECT_FALSE(GroupOpen(task, {0, 0, 0, 0}, 1));
  EXPECT_FALSE(GroupOpen(task, {1, 0, 0, 0}, 1)) << "plant 1's photo is still pending";
  EXPECT_TRUE(GroupOpen(task, {1, 1, 0, 0}, 1)) << "achieved or skipped: resolved";
}

TEST(JudgeRulesTest, CapturesRepeatWithinTheTolerancesOfBaseAndEveryJoint) {
  const JudgeOptions o;  // 1 mm, 0.1 degree, 0.001 rad
  const CapturePose a{{1.0, 2.0, 179.95}, {0.1, -0.2, 0.3, 0.0, 0.5, 0.0}};
  CapturePose b = a;
  EXPECT_TRUE(SameCapturePose(a, b, o));
  b.base.yaw_deg = -179.99;  // across the wrap
  b.base.x_m += 0.0009;
  b.arm_joints_rad[4] += 0.0009;
  EXPECT_TRUE(SameCapturePose(a, b, o));
  CapturePose moved = a;
  moved.arm_joints_rad[2] += 0.002;  // the tip moved: another image
  EXPECT_FALSE(SameCapturePose(a, moved, o));
  moved = a;
  moved.base.y_m += 0.002;
  EXPECT_FALSE(SameCapturePose(a, moved, o));
  moved = a;
  moved.base.yaw_deg -= 0.2;
  EXPECT_FALSE(SameCapturePose(a, moved, o));
  moved = a;
  moved.arm_joints_rad.pop_back();
  EXPECT_FALSE(SameCapturePose(a, moved, o));
}

TEST(JudgeRulesTest, ClusterTargetsAreUnionsWithTheColourOfTheirMostVisibleFruit) {
  CaptureTruth c{640, 480, {}, {}};
  c.objects.push_back({10, 1, "fruit", "red", "ripe", 100, 4000, 10, 0});
  c.objects.push_back({11, 1, "fruit", "green", "unripe", 100, 6000, -20, 0});
  c.objects.push_back({12, 1, "leaf", "", "", 100, 9000, 0, 0});
  c.objects.push_back({20, 2, "fruit", "red", "ripe", 200, 9000, 0, 0});
  const std::vector<CaptureTarget> clusters = CaptureTargets(c, "fruit_cluster", 1);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].key, "cluster 100");
  EXPECT_EQ(clusters[0].pixels, 10000) << "the two fruits, not the leaf";
  EXPECT_DOUBLE_EQ(clusters[0].dx, (10 * 4000 - 20 * 6000) / 10000.0);
  EXPECT_EQ(clusters[0].color, "green");
  const std::vector<CaptureTarget> fruit = CaptureTargets(c, "fruit", 1);
  ASSERT_EQ(fruit.size(), 2u);
  EXPECT_EQ(fruit[0].key, "object 11") << "most pixels first";
  EXPECT_TRUE(CaptureTargets(c, "lettuce_head", 1).empty());
  EXPECT_TRUE(IsUnionMember("lettuce_head", "leaf"));
  EXPECT_FALSE(IsUnionMember("fruit_cluster", "leaf"));
  EXPECT_TRUE(UnionNeedsCore("lettuce_head"));
}

TEST(JudgeRulesTest, ATargetPassesOnAttributeThenFramingThenCentre) {
  const JudgeOptions o;
  // A tomato 86 px across (1.9% of the image), wholly in view and unhidden: a person's close-up.
  CaptureTarget t{"object 1", "fruit", 5800, 0, 0, "red", "ripe", {}};
  t.outline = {5800, 5800, 276.5, 196.5, 362.5, 282.5, false};
  EXPECT_EQ(AssessTarget(t, "ripe", 640, 480, o), TargetFault::kNone);
  EXPECT_EQ(AssessTarget(t, "unripe", 640, 480, o), TargetFault::kAttribute);
  const Framing f = FramingOf(t, 640, 480);
  EXPECT_DOUBLE_EQ(f.in_frame, 1.0);
  EXPECT_DOUBLE_EQ(f.unoccluded, 1.0);
  EXPECT_NEAR(f.extent, 86.0 / 480, 1e-9);
  // The same tomato 40% hidden: still mostly visible; 45% hidden: not.
  t.pixels = 3500;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNone);
  t.pixels = 3190;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kHidden);
  t.pixels = 5800;
  // A fifth of it beyond the border.
  t.outline.full_px = 7250;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kCropped);
  t.outline.full_px = 5800;
  t.outline.clipped = true;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kCropped);
  t.outline.clipped = false;
  // 50 px across: a speck at 10% of the image's height.
  t.outline = {1960, 1960, 294.5, 214.5, 344.5, 264.5, false};
  t.pixels = 1960;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kTooSmall);
  // Never drawn alone (fewer pixels than a silhouette is drawn for): a speck.
  t.outline = {};
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kTooSmall);
  // Filling half the image.
  t.outline = {153600, 153600, 100, 20, 540, 460, false};
  t.pixels = 153600;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kTooClose);
  // Off centre: beyond the middle half, 0.25 * 640 = 160 px.
  t.outline = {5800, 5800, 276.5, 196.5, 362.5, 282.5, false};
  t.pixels = 5800;
  t.dx = 161;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kOffCentre);
  t.dx = 160;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNone);
}

TEST(JudgeRulesTest, ASliverIsTooSmallHoweverFarItSpans) {
  const JudgeOptions o;
  // A leaf seen edge-on: its box spans 40% of the image's height, but it shows 0.5% of the image.
  CaptureTarget t{"object 3", "leaf", 1536, 0, 0, "", "", {}};
  t.outline = {1536, 1536, 300, 144, 330, 336, false};
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kTooSmall);
  // Face-on, 1.5% of the image over the same span: a close-up.
  t.pixels = 4608;
  t.outline = {4608, 4608, 280, 144, 360, 336, false};
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNone);
}

TEST(JudgeRulesTest, ATargetDwarfedByAnotherOfItsKindIsNotTheSubject) {
  const JudgeOptions o;
  CaptureTarget t{"object 1", "fruit", 5800, 0, 0, "red", "ripe", {}};
  t.outline = {5800, 5800, 276.5, 196.5, 362.5, 282.5, false};
  t.rival_pixels = 3 * 5800;  // a tomato three times as large beside it: still a subject
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNone);
  t.rival_pixels = 3 * 5800 + 1;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNotSubject);
  // Stems are photographed among others: no subject rule.
  t.part = "stem";
  t.outline = {20000, 10000, 300, -480, 340, 960, false};
  t.pixels = 9000;
  t.rival_pixels = 90000;
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNone);
}

TEST(JudgeRulesTest, RivalsAreTheOtherTargetsOfThePartOnAnyPlant) {
  CaptureTruth c{640, 480, {}, {}};
  c.objects.push_back({10, 1, "fruit", "red", "ripe", -1, 4000, 0, 0});
  c.objects.push_back({11, 1, "fruit", "green", "unripe", -1, 1000, 0, 0});
  c.objects.push_back({20, 2, "fruit", "red", "ripe", -1, 9000, 0, 0});
  c.objects.push_back({21, 2, "leaf", "", "", -1, 50000, 0, 0});
  const std::vector<CaptureTarget> t = CaptureTargets(c, "fruit", 1);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].rival_pixels, 9000) << "plant 2's tomato; the leaf is another part";
  EXPECT_EQ(t[1].rival_pixels, 9000);
  c.objects.pop_back();
  c.objects.erase(c.objects.begin() + 2);
  EXPECT_EQ(CaptureTargets(c, "fruit", 1)[0].rival_pixels, 1000) << "its own plant's other fruit";
}

TEST(JudgeRulesTest, AStemMayRunOnPastTheFrame) {
  const JudgeOptions o;
  // A stem crossing the image top to bottom, twice as long as the image holds.
  CaptureTarget t{"object 7", "stem", 9000, 0, 0, "", "", {}};
  t.outline = {20000, 10000, 300, -480, 340, 960, false};
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kNone);
  t.part = "fruit";
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kCropped) << "a fruit may not";
  t.part = "stem";
  t.pixels = 5000;  // half of what the frame holds of it hidden
  EXPECT_EQ(AssessTarget(t, "", 640, 480, o), TargetFault::kHidden);
}

TEST(JudgeRulesTest, ACaptureTargetTakesItsOutline) {
  CaptureTruth c{640, 480, {}, {}};
  CaptureObject fruit{10, 1, "fruit", "red", "ripe", 100, 4000, 10, 0};
  fruit.outline = {4100, 4100, 0, 0, 70, 70, false};
  c.objects.push_back(fruit);
  c.clusters.push_back({100, 1, {9000, 8000, -10, 0, 120, 90, false}});
  EXPECT_DOUBLE_EQ(CaptureTargets(c, "fruit", 1).at(0).outline.full_px, 4100);
  EXPECT_EQ(CaptureTargets(c, "fruit", 1).at(0).part, "fruit");
  EXPECT_DOUBLE_EQ(CaptureTargets(c, "fruit_cluster", 1).at(0).outline.in_frame_px, 8000);
}

TEST(JudgeRulesTest, InventoryCountsDistinctTargetsAndDemandsAreMetOnlyInFull) {
  const std::vector<PlantTargets> inventory = TargetInventory(SmallScene());
  ASSERT_EQ(inventory.size(), 2u);
  const PlantTargets& p1 = inventory[0];
  EXPECT_EQ(p1.plant_id, 1);
  EXPECT_EQ(p1.Count("fruit", ""), 3);
  EXPECT_EQ(p1.Count("fruit", "ripe"), 1);
  EXPECT_EQ(p1.Count("fruit_cluster", ""), 2);
  EXPECT_EQ(p1.Count("fruit_cluster", "green"), 2) << "a cluster counts when one fruit has it";
  EXPECT_EQ(p1.Count("leaf", ""), 0);
  const InspectionSubgoal ripe{0, "fruit", "ripe"}, any{0, "fruit", ""};
  EXPECT_TRUE(Offers(&p1, DemandOf({&ripe, &any})));
  EXPECT_FALSE(Offers(&p1, DemandOf({&ripe, &ripe})));
  EXPECT_FALSE(Offers(nullptr, DemandOf({&any})));
  EXPECT_TRUE(Offers(nullptr, DemandOf({})));
}

TEST(JudgeRulesTest, OptionsOutOfRangeNameTheField) {
  JudgeOptions o;
  o.central_fraction = 1.5;
  try {
    o.Validate("judge.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("central_fraction"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos) << e.what();
  }
  o = {};
  o.repeat_joint_rad = -0.01;
  try {
    o.Validate("judge.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("repeat_joint_rad"), std::string::npos) << e.what();
  }
}

TEST(JudgeRulesTest, AStemOfSeveralSegmentsIsOneTarget) {
  // Plant 1's main stem in three segments (one object), and a leaf stalk of its own.
  scenes::SceneMetadata m;
  scenes::PlantInfo p;
  p.id = 1;
  p.crop = "tomato";
  m.plants.push_back(p);
  for (int object : {5, 5, 5, 6}) {
    scenes::GeomInfo g;
    g.plant_id = 1;
    g.object_id = object;
    g.part = scenes::Part::kStem;
    m.geoms.push_back(g);
  }
  const std::vector<PlantTargets> inventory = TargetInventory(m);
  ASSERT_EQ(inventory.size(), 1u);
  EXPECT_EQ(inventory[0].Count("stem", ""), 2);
  const InspectionSubgoal stem{0, "stem", ""};
  EXPECT_TRUE(Offers(&inventory[0], DemandOf({&stem, &stem})));
  EXPECT_FALSE(Offers(&inventory[0], DemandOf({&stem, &stem, &stem})));
}

}  // namespace
}  // namespace horti::tasks
