#include "harness/perception/views.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "harness/perception/camera_geometry.h"
#include "harness/perception/map_builder.h"
#include "scenes/builtin_scenes.h"

namespace horti::perception {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 6 m x 6 m map around the origin at 5 cm, all free; tests add cells and objects.
SemanticMap FreeMap() {
  SemanticMap m;
  m.scene = "test_room";
  m.mode = "gt";
  m.grid = MakeGrid(-3, -3, 120, 120, 0.05, Cell::kFree);
  m.inflated = m.grid;
  return m;
}

MapObject Object(int id, const std::string& label, double x, double y, double radius_m = 0.25) {
  MapObject o;
  o.id = id;
  o.label = label;
  o.position_W = {x, y, 0};
  o.radius_m = radius_m;
  return o;
}

// Marks every cell whose centre lies in [x0, x1) x [y0, y1) of both grids.
void SetBox(SemanticMap& m, double x0, double y0, double x1, double y1, Cell c) {
  for (int iy = 0; iy < m.grid.height; ++iy) {
    for (int ix = 0; ix < m.grid.width; ++ix) {
      const Eigen::Vector2d p = m.grid.CenterOf(ix, iy);
      if (p.x() < x0 || p.x() >= x1 || p.y() < y0 || p.y() >= y1) continue;
      m.grid.Set(ix, iy, c);
      m.inflated.Set(ix, iy, c);
    }
  }
}

const uint8_t* Pixel(const ViewImage& v, int u, int row) {
  return &v.rgb[(static_cast<size_t>(row) * v.width + u) * 3];
}

const uint8_t* Pixel(const ViewImage& v, const Eigen::Vector2d& uv) {
  return Pixel(v, static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
}

using PixelTest = std::function<bool(const uint8_t*)>;

// The tomato and lettuce colours blended over a free (white) cell, and nothing else in the views.
bool Reddish(const uint8_t* p) { return p[0] > p[1] + 60 && p[0] > p[2] + 60; }
bool Greenish(const uint8_t* p) { return p[1] > p[0] + 40 && p[1] > p[2] + 40; }
bool Dark(const uint8_t* p) { return p[0] < 100 && p[1] < 100 && p[2] < 100; }

struct Blob {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2d min{1e9, 1e9}, max{-1e9, -1e9};
  int count = 0;
  // The centre of the bounding box: robust to labels drawn over part of a disc.
  Eigen::Vector2d Center() const { return 0.5 * (min + max); }
};

// Pixels passing `test` within `radius` pixels of `around` (or anywhere when radius < 0).
Blob FindBlob(const ViewImage& v, const PixelTest& test, Eigen::Vector2d around = {0, 0},
              double radius = -1) {
  Blob b;
  for (int row = 0; row < v.height; ++row) {
    for (int u = 0; u < v.width; ++u) {
      if (radius >= 0 && (Eigen::Vector2d(u, row) - around).norm() > radius) continue;
      if (!test(Pixel(v, u, row))) continue;
      b.centroid += Eigen::Vector2d(u, row);
      b.min = b.min.cwiseMin(Eigen::Vector2d(u, row));
      b.max = b.max.cwiseMax(Eigen::Vector2d(u, row));
      ++b.count;
    }
  }
  if (b.count > 0) b.centroid /= b.count;
  return b;
}

// ---- global map ---------------------------------------------------------------------------

TEST(GlobalMapTest, DrawsObjectsInTheirColourAtTheirPositionNorthUp) {
  SemanticMap map = FreeMap();
  map.objects = {Object(7, "tomato plant", 1.5, 2.0), Object(9, "lettuce plant", -1.0, -1.5)};
  const sim::BasePose robot{0, 0, 30};
  const GlobalMapOptions options;
  const ViewImage view = RenderGlobalMap(map, robot, options);
  ASSERT_EQ(view.rgb.size(), static_cast<size_t>(view.width) * view.height * 3);
  const double r_px = 0.25 * options.pixels_per_m;

  const Eigen::Vector2d tomato_px = GlobalMapPixel(map, robot, options, {1.5, 2.0});
  const Eigen::Vector2d lettuce_px = GlobalMapPixel(map, robot, options, {-1.0, -1.5});
  const Blob red = FindBlob(view, Reddish, tomato_px, 1.5 * r_px);
  const Blob green = FindBlob(view, Greenish, lettuce_px, 1.5 * r_px);
  // Most of the disc is in the label's colour (the id sits on top of its centre).
  EXPECT_GT(red.count, 0.7 * kPi * r_px * r_px);
  EXPECT_GT(green.count, 0.7 * kPi * r_px * r_px);
  EXPECT_NEAR(red.centroid.x(), tomato_px.x(), 2.0);
  EXPECT_NEAR(red.centroid.y(), tomato_px.y(), 2.0);
  EXPECT_NEAR(green.centroid.x(), lettuce_px.x(), 2.0);
  EXPECT_NEAR(green.centroid.y(), lettuce_px.y(), 2.0);
  EXPECT_TRUE(Reddish(Pixel(view, tomato_px + Eigen::Vector2d(0.6 * r_px, 0))));

  // North up, east right, at the chosen scale: the tomato is 2.5 m east and 3.5 m north.
  EXPECT_NEAR(red.centroid.x() - green.centroid.x(), 2.5 * options.pixels_per_m, 3.0);
  EXPECT_NEAR(green.centroid.y() - red.centroid.y(), 3.5 * options.pixels_per_m, 3.0);
}

TEST(GlobalMapTest, ShadesOccupiedFreeAndUnknownCells) {
  SemanticMap map = FreeMap();
  SetBox(map, 2.0, -2.5, 2.6, -1.9, Cell::kOccupied);
  SetBox(map, -2.6, 1.9, -2.0, 2.5, Cell::kUnknown);
  const GlobalMapOptions options;
  const sim::BasePose robot{0, 0, 0};
  const ViewImage view = RenderGlobalMap(map, robot, options);
  const auto at = [&](double x, double y) {
    return Pixel(view, GlobalMapPixel(map, robot, options, {x, y}));
  };
  EXPECT_TRUE(Dark(at(2.3, -2.2)));
  const uint8_t* unknown = at(-2.3, 2.2);
  EXPECT_TRUE(unknown[0] >= 120 && unknown[0] <= 200) << int{unknown[0]};
  const uint8_t* free = at(-1.73, -2.23);  // between grid lines
  EXPECT_GE(free[0], 250);
  EXPECT_GE(free[2], 250);
  // Grid lines every 0.5 m.
  const uint8_t* line = at(-1.5, -2.23);
  EXPECT_LT(line[0], 240);
}

TEST(GlobalMapTest, RobotArrowPointsAlongItsHeading) {
  SemanticMap map = FreeMap();
  const GlobalMapOptions options;
  const auto blue = [](const uint8_t* p) { return p[2] > 200 && p[0] < 80; };
  for (double yaw : {0.0, 90.0, -45.0, 180.0}) {
    const sim::BasePose robot{0.4, -0.6, yaw};
    const ViewImage view = RenderGlobalMap(map, robot, options);
    const double a = yaw * kPi / 180;
    const Eigen::Vector2d p(0.4, -0.6), fwd(std::cos(a), std::sin(a)), left(-fwd.y(), fwd.x());
    // In robot coordinates (forward, left) in metres.
    const auto at = [&](double f, double l) {
      return Pixel(view, GlobalMapPixel(map, robot, options, p + f * fwd + l * left));
    };
    // An arrowhead at the chassis' size: tip 0.3 m ahead, wings 0.2 m behind, notched at the back.
    EXPECT_TRUE(blue(at(0.2, 0))) << yaw;
    EXPECT_FALSE(blue(at(-0.2, 0))) << yaw;
    EXPECT_TRUE(blue(at(-0.12, 0.1))) << yaw;
    EXPECT_TRUE(blue(at(-0.12, -0.1))) << yaw;
    EXPECT_FALSE(blue(at(0.2, 0.12))) << yaw;
  }
}

TEST(GlobalMapTest, TextListsConventionPoseAndEveryObject) {
  SemanticMap map = FreeMap();
  map.objects = {Object(7, "tomato plant", 1.5, 2.0), Object(9, "lettuce plant", -1.0, -1.5, 0.3)};
  map.objects[1].confidence = 0.85;
  const ViewImage view = RenderGlobalMap(map, {0.25, -0.5, 90});
  EXPECT_NE(view.text.find("x east to the right, y north up, metres"), std::string::npos);
  EXPECT_NE(view.text.find("(0.25, -0.5) m, heading 90 deg"), std::string::npos) << view.text;
  EXPECT_NE(view.text.find("id 7: tomato plant at (1.5, 2), radius 0.25, confidence 1\n"),
            std::string::npos)
      << view.text;
  EXPECT_NE(view.text.find("id 9: lettuce plant at (-1, -1.5), radius 0.3, confidence 0.85\n"),
            std::string::npos);
}

TEST(GlobalMapTest, PixelHelperIsMetricNorthUp) {
  const SemanticMap map = FreeMap();
  const GlobalMapOptions options;
  const Eigen::Vector2d a = GlobalMapPixel(map, {}, options, {0.5, 0.5});
  const Eigen::Vector2d b = GlobalMapPixel(map, {}, options, {1.5, 1.5});
  EXPECT_NEAR(b.x() - a.x(), options.pixels_per_m, 1e-9);
  EXPECT_NEAR(a.y() - b.y(), options.pixels_per_m, 1e-9);
}

TEST(GlobalMapTest, RejectsBadInput) {
  SemanticMap empty;
  EXPECT_THROW(RenderGlobalMap(empty, {}), InputError);
  GlobalMapOptions bad;
  bad.grid_step_m = 0;
  EXPECT_THROW(RenderGlobalMap(FreeMap(), {}, bad), InputError);
  bad = {};
  bad.pixels_per_m = 5000;  // a 6 m map would be 30000 pixels wide
  EXPECT_THROW(RenderGlobalMap(FreeMap(), {}, bad), InputError);
}

// ---- robot-centric map --------------------------------------------------------------------

TEST(RobotCentricTest, ForwardIsUpAndLeftIsLeftForAnyHeading) {
  const RobotCentricOptions options;
  const double ppm = options.size_px / options.window_m;
  const double c = (options.size_px - 1) / 2.0;
  for (double yaw : {0.0, 90.0, -135.0, 200.0, 33.0}) {
    const double a = yaw * kPi / 180;
    const Eigen::Vector2d p(0.3, -0.2), fwd(std::cos(a), std::sin(a)), left(-fwd.y(), fwd.x());
    SemanticMap map = FreeMap();
    const Eigen::Vector2d ahead = p + 1.0 * fwd, to_left = p + 1.0 * left, right = p - 1.2 * left;
    map.objects = {Object(1, "tomato plant", ahead.x(), ahead.y()),
                   Object(2, "lettuce plant", to_left.x(), to_left.y()),
                   Object(3, "eggplant plant", right.x(), right.y())};
    const ViewImage view = RenderRobotCentricMap(map, {p.x(), p.y(), yaw}, options);
    ASSERT_EQ(view.width, options.size_px);
    ASSERT_EQ(view.height, options.size_px + 48);  // the caption strip below the map

    const Blob red = FindBlob(view, Reddish);
    const Blob green = FindBlob(view, Greenish);
    ASSERT_GT(red.count, 1000) << yaw;
    ASSERT_GT(green.count, 1000) << yaw;
    // 1 m straight ahead: above the centre; 1 m to the left: left of the centre.
    EXPECT_NEAR(red.Center().x(), c, 1.5) << yaw;
    EXPECT_NEAR(red.Center().y(), c - ppm, 1.5) << yaw;
    EXPECT_NEAR(green.Center().x(), c - ppm, 1.5) << yaw;
    EXPECT_NEAR(green.Center().y(), c, 1.5) << yaw;
    EXPECT_LT(green.max.x(), view.width / 2.0);

    EXPECT_NE(view.text.find("id 1: tomato plant, 1 m away, bearing 0 deg (straight ahead)"),
              std::string::npos)
        << view.text;
    EXPECT_NE(view.text.find("id 2: lettuce plant, 1 m away, bearing +90 deg (left)"),
              std::string::npos)
        << view.text;
    EXPECT_NE(view.text.find("id 3: eggplant plant, 1.2 m away, bearing -90 deg (right)"),
              std::string::npos)
        << view.text;
  }
}

TEST(RobotCentricTest, RotatesOccupancyWithTheRobot) {
  SemanticMap map = FreeMap();
  SetBox(map, -0.2, 1.3, 0.2, 1.7, Cell::kOccupied);  // 1.5 m north of the origin
  SetBox(map, 1.3, -0.2, 1.7, 0.2, Cell::kOccupied);  // 1.5 m east
  const RobotCentricOptions options;
  const double ppm = options.size_px / options.window_m;
  const double c = (options.size_px - 1) / 2.0;
  // Facing north: north is ahead (up), east is to the right.
  const ViewImage view = RenderRobotCentricMap(map, {0, 0, 90}, options);
  EXPECT_TRUE(Dark(Pixel(view, {c + 8, c - 1.5 * ppm + 8})));
  EXPECT_TRUE(Dark(Pixel(view, {c + 1.5 * ppm + 8, c + 8})));
  EXPECT_FALSE(Dark(Pixel(view, {c - 1.5 * ppm + 8, c + 8})));  // west, on the left, is free
}

TEST(RobotCentricTest, ListsOnlyObjectsInTheWindowNearestFirst) {
  SemanticMap map = FreeMap();
  map.objects = {Object(1, "tomato plant", 1.8, 0), Object(2, "tomato plant", 0.5, 0.5),
                 Object(3, "tomato plant", 2.5, 2.5)};  // outside the 4 m window
  const ViewImage view = RenderRobotCentricMap(map, {0, 0, 0});
  const size_t near = view.text.find("id 2:");
  const size_t far = view.text.find("id 1:");
  ASSERT_NE(near, std::string::npos);
  ASSERT_NE(far, std::string::npos);
  EXPECT_LT(near, far);
  EXPECT_EQ(view.text.find("id 3:"), std::string::npos);
  EXPECT_NE(view.text.find("bearing +45 deg (left)"), std::string::npos);
  EXPECT_NE(view.text.find("Objects in view: 2"), std::string::npos);
}

TEST(RobotCentricTest, RejectsBadOptions) {
  RobotCentricOptions bad;
  bad.window_m = -1;
  EXPECT_THROW(RenderRobotCentricMap(FreeMap(), {}, bad), InputError);
  bad = {};
  bad.angle_step_deg = 0;
  EXPECT_THROW(RenderRobotCentricMap(FreeMap(), {}, bad), InputError);
}

// ---- polar actions ------------------------------------------------------------------------

TEST(PolarActionsTest, IdsFollowAngleThenDistanceOnAFreeMap) {
  const sim::BasePose robot{0.2, -0.1, 30};
  const std::vector<PolarAction> actions = CandidatePolarActions(FreeMap(), robot);
  ASSERT_EQ(actions.size(), 7u * 4u);  // -60..60 step 20, 0.5..2 step 0.5
  for (size_t i = 0; i < actions.size(); ++i) {
    const PolarAction& a = actions[i];
    EXPECT_EQ(a.id, static_cast<int>(i) + 1);
    EXPECT_NEAR(a.angle_deg, -60 + 20 * static_cast<int>(i / 4), 1e-9);
    EXPECT_NEAR(a.distance_m, 0.5 + 0.5 * static_cast<int>(i % 4), 1e-9);
    const double h = (robot.yaw_deg + a.angle_deg) * kPi / 180;
    EXPECT_NEAR(a.end_W.x(), robot.x_m + a.distance_m * std::cos(h), 1e-9);
    EXPECT_NEAR(a.end_W.y(), robot.y_m + a.distance_m * std::sin(h), 1e-9);
  }
}

TEST(PolarActionsTest, DropsMovesThroughOccupiedCells) {
  SemanticMap map = FreeMap();
  SetBox(map, 1.0, -0.1, 1.05, 0.1, Cell::kOccupied);  // a one-cell wall 1 m ahead
  const std::vector<PolarAction> actions = CandidatePolarActions(map, {0, 0, 0});
  auto has = [&](double angle, double distance) {
    for (const auto& a : actions)
      if (std::abs(a.angle_deg - angle) < 1e-9 && std::abs(a.distance_m - distance) < 1e-9)
        return true;
    return false;
  };
  EXPECT_TRUE(has(0, 0.5));
  EXPECT_FALSE(has(0, 1.0));  // ends in the wall
  ASSERT_EQ(map.inflated.AtWorld(1.5, 0), Cell::kFree);
  EXPECT_FALSE(has(0, 1.5));  // ends on free floor behind the wall
  EXPECT_FALSE(has(0, 2.0));
  EXPECT_TRUE(has(20, 2.0));  // passes north of the wall
  EXPECT_TRUE(has(-20, 2.0));
  for (size_t i = 0; i < actions.size(); ++i) EXPECT_EQ(actions[i].id, static_cast<int>(i) + 1);
}

TEST(PolarActionsTest, KeptEndPointsAreFreeAndTheGridEdgeBlocks) {
  SemanticMap map = FreeMap();
  // A scatter of occupied and unknown patches.
  for (int k = 0; k < 40; ++k) {
    const double x = -2.5 + 0.13 * ((k * 37) % 40), y = -2.5 + 0.13 * ((k * 11) % 40);
    SetBox(map, x, y, x + 0.15, y + 0.15, k % 3 ? Cell::kOccupied : Cell::kUnknown);
  }
  int kept = 0;
  for (double yaw = -180; yaw < 180; yaw += 45) {
    for (const PolarAction& a : CandidatePolarActions(map, {-0.3, 0.4, yaw})) {
      EXPECT_EQ(map.inflated.AtWorld(a.end_W.x(), a.end_W.y()), Cell::kFree);
      ++kept;
    }
  }
  EXPECT_GT(kept, 20);
  // 0.8 m from the grid's east edge, facing east: only 0.5 m fits straight ahead.
  const std::vector<PolarAction> edge = CandidatePolarActions(FreeMap(), {2.2, 0, 0});
  for (const PolarAction& a : edge) EXPECT_LT(a.end_W.x(), 3.0);
  int straight = 0;
  for (const PolarAction& a : edge) straight += std::abs(a.angle_deg) < 1e-9;
  EXPECT_EQ(straight, 1);
}

TEST(PolarActionsTest, RejectsBadOptions) {
  PolarOptions bad;
  bad.angle_step_deg = 0;
  EXPECT_THROW(CandidatePolarActions(FreeMap(), {}, bad), InputError);
  bad = {};
  bad.max_distance_m = 0.2;
  EXPECT_THROW(CandidatePolarActions(FreeMap(), {}, bad), InputError);
  SemanticMap no_inflated = FreeMap();
  no_inflated.inflated = {};
  EXPECT_THROW(CandidatePolarActions(no_inflated, {}), InputError);
}

// A front camera 0.5 m above the origin, looking along +x and pitched 20 degrees down, over a
// uniform image: built by hand, no renderer.
sim::Frame SyntheticFrame(int width = 640, int height = 480) {
  sim::Frame f;
  f.camera = "front";
  f.intrinsics = {width, height, 500, 500, (width - 1) / 2.0, (height - 1) / 2.0, 51, 0.05, 20};
  Eigen::Matrix3d R_level;
  R_level.col(0) = Eigen::Vector3d(0, -1, 0);  // optical x: right of +x is -y
  R_level.col(1) = Eigen::Vector3d(0, 0, -1);  // optical y: down
  R_level.col(2) = Eigen::Vector3d(1, 0, 0);   // optical z: forward
  f.X_WC.linear() = R_level * Eigen::AngleAxisd(-20 * kPi / 180, Eigen::Vector3d::UnitX()).matrix();
  f.X_WC.translation() = Eigen::Vector3d(0, 0, 0.5);
  f.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < f.rgb.size(); i += 3) {
    f.rgb[i] = 60;
    f.rgb[i + 1] = 110;
    f.rgb[i + 2] = 70;
  }
  return f;
}

// The bounding box of the pixels that differ from `f`'s image.
cv::Rect ChangedBox(const ViewImage& v, const sim::Frame& f) {
  const cv::Mat a(v.height, v.width, CV_8UC3, const_cast<uint8_t*>(v.rgb.data()));
  const cv::Mat b(v.height, v.width, CV_8UC3, const_cast<uint8_t*>(f.rgb.data()));
  cv::Mat diff, mask;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, mask, cv::COLOR_RGB2GRAY);
  std::vector<cv::Point> points;
  cv::findNonZero(mask, points);
  return points.empty() ? cv::Rect() : cv::boundingRect(points);
}

TEST(PolarRenderTest, MarkerIsCentredOnTheProjectedEndPoint) {
  const sim::Frame frame = SyntheticFrame();
  // The pitch puts floor points 0.9 m .. far ahead in view.
  for (const Eigen::Vector2d& end :
       {Eigen::Vector2d(1.5, 0.3), Eigen::Vector2d(1.1, -0.4), Eigen::Vector2d(2.7, 0.9)}) {
    const std::vector<PolarAction> actions = {{7, 20, 1.5, end}};
    const ViewImage view = RenderPolarActions(frame, actions);
    ASSERT_EQ(view.width, 640);
    const auto p = WorldToPixel(frame.intrinsics, frame.X_WC, {end.x(), end.y(), 0});
    ASSERT_TRUE(p.has_value());
    ASSERT_GE(p->x(), 20);
    ASSERT_LT(p->y(), 460);
    const cv::Rect box = ChangedBox(view, frame);
    ASSERT_FALSE(box.empty());
    EXPECT_NEAR(box.x + (box.width - 1) / 2.0, p->x(), 1.0) << end.transpose();
    EXPECT_NEAR(box.y + (box.height - 1) / 2.0, p->y(), 1.0) << end.transpose();
    EXPECT_LT(box.width, 40);  // one marker, nothing else drawn
    // White fill around the number, dark outline.
    const uint8_t* fill = Pixel(view, {p->x() - 9, p->y()});
    EXPECT_GE(fill[0], 240);
    EXPECT_NE(view.text.find("id 7: turn 20 deg left, then forward 1.5 m"), std::string::npos);
  }
}

TEST(PolarRenderTest, ActionsOutsideTheImageAreListedButNotDrawn) {
  const sim::Frame frame = SyntheticFrame();
  const std::vector<PolarAction> actions = {{1, -40, 1.0, {-1.0, 0.0}},  // behind the camera
                                            {2, 40, 1.0, {1.0, 3.0}},    // far to the left
                                            {3, 0, 2.0, {2.0, 0.0}}};
  const ViewImage view = RenderPolarActions(frame, actions);
  EXPECT_NE(view.text.find("id 1: turn 40 deg right, then forward 1 m"), std::string::npos);
  EXPECT_NE(view.text.find("id 2: turn 40 deg left, then forward 1 m"), std::string::npos);
  EXPECT_NE(view.text.find("id 3: turn 0 deg, then forward 2 m"), std::string::npos);
  EXPECT_NE(view.text.find("Not drawn (outside the image): 2\n"), std::string::npos) << view.text;
  EXPECT_NE(view.text.find("Not drawn (behind the camera): 1\n"), std::string::npos);
  const cv::Rect box = ChangedBox(view, frame);
  EXPECT_LT(box.width, 40);  // only marker 3
  const auto p3 = WorldToPixel(frame.intrinsics, frame.X_WC, {2, 0, 0});
  EXPECT_NEAR(box.x + (box.width - 1) / 2.0, p3->x(), 1.0);
}

TEST(PolarRenderTest, RejectsAFrameWithoutRgb) {
  sim::Frame frame = SyntheticFrame();
  frame.rgb.clear();
  try {
    RenderPolarActions(frame, {});
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no RGB image"), std::string::npos) << e.what();
  }
  frame = SyntheticFrame();
  frame.rgb.resize(100);
  EXPECT_THROW(RenderPolarActions(frame, {}), InputError);
  EXPECT_THROW(RenderTipGrid(frame), InputError);
}

// ---- tip grid -----------------------------------------------------------------------------

TEST(TipGridTest, ChangesGridLinesAndLabelsOnly) {
  sim::Frame tip = SyntheticFrame();
  tip.camera = "tip";
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      uint8_t* p = &tip.rgb[(static_cast<size_t>(v) * 640 + u) * 3];
      p[0] = static_cast<uint8_t>(20 + (u * 7 + v * 3) % 200);
      p[1] = static_cast<uint8_t>(20 + (u * 2 + v * 5) % 200);
      p[2] = static_cast<uint8_t>(20 + (u + v) % 200);
    }
  }
  const ViewImage view = RenderTipGrid(tip);
  ASSERT_EQ(view.width, 640);
  ASSERT_EQ(view.height, 480);
  const auto raw = [&](int u, int v) { return &tip.rgb[(static_cast<size_t>(v) * 640 + u) * 3]; };
  const auto changed = [&](int u, int v) {
    return !std::equal(raw(u, v), raw(u, v) + 3, Pixel(view, u, v));
  };
  int line_pixels = 0, other_pixels = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      if (v < 24 || u < 44) continue;  // the label bands
      const bool on_line = u % 80 <= 1 || v % 80 <= 1;
      if (on_line) {
        EXPECT_TRUE(changed(u, v)) << u << "," << v;
        ++line_pixels;
      } else {
        ASSERT_FALSE(changed(u, v)) << u << "," << v;
        ++other_pixels;
      }
    }
  }
  EXPECT_GT(line_pixels, 10000);
  EXPECT_GT(other_pixels, 200000);
  // Labels: the "160" on the top edge and the "240" on the left edge change pixels off the lines.
  int label_top = 0, label_left = 0;
  for (int v = 2; v < 20; ++v)
    for (int u = 145; u < 175; ++u) label_top += u % 80 > 1 && changed(u, v);
  for (int v = 230; v < 250; ++v)
    for (int u = 2; u < 40; ++u) label_left += v % 80 > 1 && u % 80 > 1 && changed(u, v);
  EXPECT_GT(label_top, 50);
  EXPECT_GT(label_left, 50);
  EXPECT_NE(view.text.find("640 x 480 pixels"), std::string::npos);
  EXPECT_NE(view.text.find("every 80 px"), std::string::npos);
  EXPECT_NE(view.text.find("Pixel (0, 0) is the top-left corner; x grows to the right"),
            std::string::npos);
}

// ---- encoding and determinism -------------------------------------------------------------

ViewImage SampleGlobal() {
  SemanticMap map = FreeMap();
  SetBox(map, 2.0, -2.5, 2.6, -1.9, Cell::kOccupied);
  map.objects = {Object(1, "tomato plant", 1.5, 2.0), Object(2, "lettuce plant", -1.0, -1.5),
                 Object(3, "basil", 0.5, -2.0)};
  return RenderGlobalMap(map, {0, 0, 45});
}

TEST(EncodeViewTest, PngDecodesToTheSamePixels) {
  const ViewImage view = SampleGlobal();
  const std::vector<uint8_t> png = EncodeView(view, ImageFormat::kPng);
  const cv::Mat bgr = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_EQ(bgr.cols, view.width);
  ASSERT_EQ(bgr.rows, view.height);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ASSERT_TRUE(rgb.isContinuous());
  EXPECT_TRUE(std::equal(view.rgb.begin(), view.rgb.end(), rgb.data));
}

TEST(EncodeViewTest, JpegDecodesToAnApproximateImage) {
  const ViewImage view = SampleGlobal();
  const std::vector<uint8_t> jpeg = EncodeView(view, ImageFormat::kJpeg, 95);
  ASSERT_GE(jpeg.size(), 2u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
  const cv::Mat bgr = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  ASSERT_EQ(bgr.cols, view.width);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const cv::Mat original(view.height, view.width, CV_8UC3, const_cast<uint8_t*>(view.rgb.data()));
  EXPECT_LT(cv::norm(rgb, original, cv::NORM_L1) / view.rgb.size(), 3.0);
  EXPECT_THROW(EncodeView(view, ImageFormat::kJpeg, 0), InputError);
  ViewImage broken = view;
  broken.rgb.pop_back();
  EXPECT_THROW(EncodeView(broken, ImageFormat::kPng), InputError);
}

TEST(DeterminismTest, SameInputSameBytes) {
  SemanticMap map = FreeMap();
  SetBox(map, 1.0, -0.1, 1.05, 0.1, Cell::kOccupied);
  map.objects = {Object(1, "tomato plant", 1.5, 0.5), Object(2, "strawberry plant", 0.5, -1.0)};
  const sim::BasePose robot{0.1, 0.2, 12};
  const sim::Frame frame = SyntheticFrame();
  const auto all = [&] {
    std::vector<ViewImage> v;
    v.push_back(RenderGlobalMap(map, robot));
    v.push_back(RenderRobotCentricMap(map, robot));
    v.push_back(RenderPolarActions(frame, CandidatePolarActions(map, robot)));
    v.push_back(RenderTipGrid(frame));
    return v;
  };
  const std::vector<ViewImage> a = all(), b = all();
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].rgb, b[i].rgb) << i;
    EXPECT_EQ(a[i].text, b[i].text) << i;
    EXPECT_EQ(EncodeView(a[i], ImageFormat::kPng), EncodeView(b[i], ImageFormat::kPng)) << i;
  }
}

TEST(LabelColorTest, KnownLabelsHaveFixedDistinctColours) {
  EXPECT_EQ(LabelColor("tomato plant"), (std::array<uint8_t, 3>{215, 35, 35}));
  EXPECT_NE(LabelColor("lettuce plant"), LabelColor("tomato plant"));
  EXPECT_EQ(LabelColor("basil"), LabelColor(std::string("bas") + "il"));
}

}  // namespace
}  // namespace horti::perception

namespace horti::perception {
namespace {

// Ids listed on the text's "Not drawn" lines.
std::set<int> NotDrawn(const std::string& text) {
  std::set<int> ids;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("Not drawn", 0) != 0) continue;
    std::string list = line.substr(line.find(':') + 1);
    for (char& c : list)
      if (!std::isdigit(static_cast<unsigned char>(c))) c = ' ';
    std::istringstream nums(list);
    int id;
    while (nums >> id) ids.insert(id);
  }
  return ids;
}

TEST(PolarRenderTest, DrawnMarkersBackProjectOntoTheirEndPoints) {
  const scenes::Scene scene = scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly"));
  const SemanticMap map = BuildGroundTruthMap(scene);
  sim::World world(scene);
  sim::Renderer renderer(world);
  int checked = 0;
  for (const sim::BasePose& pose :
       {sim::BasePose{0, 0, 90}, sim::BasePose{0, -1.75, 180}, sim::BasePose{-3.8, -1.75, 0}}) {
    world.SetBasePose(pose);
    const sim::Frame frame = renderer.Render(world, {"front", 640, 480, true, true, false});
    const auto actions = CandidatePolarActions(map, pose);
    const ViewImage view = RenderPolarActions(frame, actions);
    const std::set<int> hidden = NotDrawn(view.text);
    for (const PolarAction& a : actions) {
      if (hidden.count(a.id)) continue;
      const auto px = WorldToPixel(frame.intrinsics, frame.X_WC, {a.end_W.x(), a.end_W.y(), 0});
      ASSERT_TRUE(px.has_value());
      const Eigen::Vector3d p = FramePixelToWorld(frame, static_cast<int>(std::lround(px->x())),
                                                  static_cast<int>(std::lround(px->y())));
      EXPECT_LT((p - Eigen::Vector3d(a.end_W.x(), a.end_W.y(), 0)).norm(), 0.10)
          << "action " << a.id << " from (" << pose.x_m << ", " << pose.y_m << ", " << pose.yaw_deg
          << ")";
      ++checked;
    }
  }
  EXPECT_GE(checked, 10) << "too few drawn markers to check";
}

}  // namespace
}  // namespace horti::perception
