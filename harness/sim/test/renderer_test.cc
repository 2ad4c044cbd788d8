#include "harness/sim/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "core/error.h"
#include "harness/sim/internal/mujoco_guard.h"
#include "scenes/builtin_scenes.h"

namespace horti::sim {
namespace {

// A small greenhouse written inline: one wall 2 m ahead of the robot's front camera, one tomato.
scenes::SceneSpec SmallSpec() {
  return scenes::ParseSceneSpec(R"(name: small
seed: 5
walls:
  - {name: east, center: [3, 0], yaw_deg: 90, length_m: 6, thickness_m: 0.2}
  - {name: west, center: [-3, 0], yaw_deg: 90, length_m: 6, thickness_m: 0.2}
  - {name: north, center: [0, 3], length_m: 6, thickness_m: 0.2, height_m: 0.3}
  - {name: south, center: [0, -3], length_m: 6, thickness_m: 0.2}
plants:
  - {crop: tomato, position: [0, 1.2]}
)",
                                "small.yaml");
}

class RendererTest : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const auto& w : internal::TakeThreadWarnings()) ADD_FAILURE() << "MuJoCo warning: " << w;
  }
};

// Projects a world point into the frame; false when behind the camera.
bool Project(const Frame& f, const Eigen::Vector3d& p_W, double& u, double& v, double& z) {
  const Eigen::Vector3d p_C = f.X_WC.inverse() * p_W;
  if (p_C.z() <= 0) return false;
  u = f.intrinsics.fx * p_C.x() / p_C.z() + f.intrinsics.cx;
  v = f.intrinsics.fy * p_C.y() / p_C.z() + f.intrinsics.cy;
  z = p_C.z();
  return true;
}

TEST_F(RendererTest, DepthOfAKnownWallIsAccurate) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  const double pitch = world.scene().robot.front_camera_pitch_deg * M_PI / 180;
  // Close enough that the tilted optical axis meets the wall before the floor.
  for (double x : {1.2, 1.6, 2.0}) {
    world.SetBasePose({x, -1.0, 0});  // facing +x, the east wall's inner face at x = 2.9
    const Frame f = renderer.Render(world, {"front", 640, 480, false, true, false});
    // Along the optical axis, which meets the wall after (2.9 - camera x) / cos(pitch).
    const double expected = (2.9 - f.X_WC.translation().x()) / std::cos(pitch);
    EXPECT_NEAR(f.depth_m[240 * 640 + 320], expected, 0.01) << "robot at x=" << x;
    // Any pixel on the wall back-projects (depth, intrinsics and pose together) onto its face.
    for (const auto& [u, v] : std::vector<std::pair<int, int>>{{600, 100}, {30, 60}, {320, 200}}) {
      const float d = f.depth_m[v * 640 + u];
      const Eigen::Vector3d p_C((u - f.intrinsics.cx) / f.intrinsics.fx * d,
                                (v - f.intrinsics.cy) / f.intrinsics.fy * d, d);
      EXPECT_NEAR((f.X_WC * p_C).x(), 2.9, 0.01)
          << "pixel " << u << "," << v << " robot at x=" << x;
    }
  }
}

TEST_F(RendererTest, SegmentationCarriesTheFruitAtItsProjectedCentre) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  world.SetBasePose({0, 0.45, 90});
  world.SetArmConfiguration("scanning");
  int checked = 0;
  for (const char* camera : {"front", "tip"}) {
    const Frame f = renderer.Render(world, {camera, 640, 480, true, true, true});
    for (int g = 0; g < world.geom_count(); ++g) {
      const scenes::GeomInfo& info = world.GeomSemantics(g);
      if (info.part != scenes::Part::kFruit) continue;
      double u, v, z;
      if (!Project(f, info.position_W, u, v, z)) continue;
      const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
      if (iu < 0 || iv < 0 || iu >= 640 || iv >= 480) continue;
      const size_t px = static_cast<size_t>(iv) * 640 + iu;
      // Skip fruits hidden behind something nearer than the fruit's front surface.
      if (f.depth_m[px] < z - 0.05) continue;
      ASSERT_GE(f.geom_ids[px], 0) << info.name;
      EXPECT_EQ(world.GeomSemantics(f.geom_ids[px]).object_id, info.object_id)
          << camera << ": pixel (" << iu << ", " << iv << ") of " << info.name << " shows "
          << world.GeomSemantics(f.geom_ids[px]).name;
      ++checked;
    }
  }
  EXPECT_GE(checked, 3) << "too few visible fruits to check";
}

TEST_F(RendererTest, BackgroundAndWallsAreLabelled) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  world.SetBasePose({1.6, -1.0, 0});
  const Frame f = renderer.Render(world, {"front", 320, 240, false, false, true});
  const int centre = f.geom_ids[120 * 320 + 160];
  ASSERT_GE(centre, 0);
  EXPECT_EQ(world.GeomSemantics(centre).name, "wall/east");
  EXPECT_EQ(world.GeomSemantics(f.geom_ids[239 * 320 + 160]).part, scenes::Part::kFloor);
  world.SetBasePose({-1.5, -1.0, 90});
  const Frame north = renderer.Render(world, {"front", 320, 240, false, true, true});
  EXPECT_EQ(north.geom_ids[160], -1) << "sky above the 0.3 m north wall is background";
  EXPECT_EQ(north.depth_m[160], 0.0f) << "no return from the sky";
}

TEST_F(RendererTest, SamePoseSamePixels) {
  World world(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
  Renderer a(world);
  Renderer b(world);
  world.SetBasePose({0, -1.75, 180});
  const RenderRequest req{"front", 320, 240, true, true, true};
  const Frame fa = a.Render(world, req);
  const Frame fa2 = a.Render(world, req);
  const Frame fb = b.Render(world, req);
  EXPECT_EQ(fa.rgb, fa2.rgb);
  EXPECT_EQ(fa.rgb, fb.rgb);
  EXPECT_EQ(fa.depth_m, fb.depth_m);
  EXPECT_EQ(fa.geom_ids, fb.geom_ids);
}

double MeanAbsDiff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::abs(int(a[i]) - int(b[i]));
  return sum / a.size();
}

TEST_F(RendererTest, ImagesChangeWhenBaseAndArmMove) {
  World world(scenes::BuildScene(scenes::LoadBuiltinScene("complex_poly")));
  Renderer renderer(world);
  world.SetBasePose({0, -1.75, 180});
  world.SetArmConfiguration("scanning");
  const Frame front0 = renderer.Render(world, {"front", 320, 240});
  const Frame tip0 = renderer.Render(world, {"tip", 320, 240});
  world.SetBasePose({0, -1.75, 160});
  const Frame front1 = renderer.Render(world, {"front", 320, 240});
  const Frame tip1 = renderer.Render(world, {"tip", 320, 240});
  EXPECT_GT(MeanAbsDiff(front0.rgb, front1.rgb), 2.0);
  EXPECT_GT(MeanAbsDiff(tip0.rgb, tip1.rgb), 2.0);
  auto q = world.arm_joints();
  q[1] += 0.3;
  world.SetArmJoints(q);
  const Frame front2 = renderer.Render(world, {"front", 320, 240});
  const Frame tip2 = renderer.Render(world, {"tip", 320, 240});
  EXPECT_GT(MeanAbsDiff(tip1.rgb, tip2.rgb), 2.0) << "tip camera follows the arm";
  EXPECT_EQ(front1.rgb, front2.rgb) << "front camera is fixed on the base";
}

TEST_F(RendererTest, IntrinsicsMatchTheProjection) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  const CameraIntrinsics k = renderer.Intrinsics(world, "front", 640, 480);
  EXPECT_NEAR(k.fy, 240 / std::tan(55.0 / 2 * M_PI / 180), 1e-9);
  EXPECT_DOUBLE_EQ(k.fx, k.fy);
  EXPECT_DOUBLE_EQ(k.cx, 319.5);
  EXPECT_NEAR(k.znear_m, 0.01, 1e-6);
  EXPECT_NEAR(k.zfar_m, 50, 1e-4);
}

TEST_F(RendererTest, BadRequestsAreInputErrors) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  EXPECT_THROW(renderer.Render(world, {"side", 640, 480}), InputError);
  EXPECT_THROW(renderer.Render(world, {"front", 8, 8}), InputError);
  EXPECT_THROW(renderer.Render(world, {"front", 4000, 480}), InputError);
}

// The pixels of each object in a segmentation frame, by object id.
std::map<int, int> PixelsByObject(const World& world, const Frame& f) {
  std::map<int, int> px;
  for (int32_t g : f.geom_ids) {
    if (g >= 0 && world.GeomSemantics(g).plant_id >= 0) ++px[world.GeomSemantics(g).object_id];
  }
  return px;
}

// The geoms of one object.
std::vector<int> GeomsOf(const World& world, int object_id) {
  std::vector<int> geoms;
  for (int g = 0; g < world.geom_count(); ++g) {
    if (world.GeomSemantics(g).plant_id >= 0 && world.GeomSemantics(g).object_id == object_id) {
      geoms.push_back(g);
    }
  }
  return geoms;
}

TEST_F(RendererTest, ASilhouetteIsWhatTheCameraSeesWithNothingInFront) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  world.SetBasePose({0, 0.45, 90});
  world.SetArmConfiguration("scanning");
  const Frame f = renderer.Render(world, {"tip", 640, 480, false, false, true});
  const std::map<int, int> seen = PixelsByObject(world, f);
  std::vector<std::vector<int>> groups;
  std::vector<int> objects;
  for (const auto& [object, px] : seen) {
    if (px < 300) continue;
    objects.push_back(object);
    groups.push_back(GeomsOf(world, object));
  }
  ASSERT_GE(objects.size(), 3u);
  const std::vector<Silhouette> alone = renderer.Silhouettes(world, {"tip", 640, 480}, groups);
  ASSERT_EQ(alone.size(), groups.size());
  int whole = 0;
  for (size_t i = 0; i < objects.size(); ++i) {
    const Silhouette& s = alone[i];
    const double seen_px = seen.at(objects[i]);
    // Nothing hides an object from itself: what is seen is at most its silhouette in the frame
    // (a pixel or so of rasterisation along the rim aside), and the frame holds at most the whole.
    EXPECT_LE(seen_px, s.in_frame_px * 1.02 + 20) << "object " << objects[i];
    EXPECT_LE(s.in_frame_px, s.full_px) << "object " << objects[i];
    EXPECT_LE(s.x0, s.x1);
    if (s.in_frame_px == s.full_px && s.x0 > 0 && s.x1 < 639 && s.y0 > 0 && s.y1 < 479) ++whole;
  }
  EXPECT_GE(whole, 1) << "some object lies wholly inside the frame";
  // Narrowing the field (widen 1) measures only the frame: the full silhouette is the in-frame
  // part.
  const std::vector<Silhouette> frame_only =
      renderer.Silhouettes(world, {"tip", 640, 480}, groups, 1.0);
  for (size_t i = 0; i < objects.size(); ++i) {
    EXPECT_NEAR(frame_only[i].full_px, alone[i].in_frame_px, 0.02 * alone[i].in_frame_px + 20);
  }
  // An empty group, or one of ids the model does not have, draws nothing.
  const auto none = renderer.Silhouettes(world, {"tip", 640, 480}, {{}, {-3, 1 << 30}});
  EXPECT_TRUE(none[0].empty());
  EXPECT_TRUE(none[1].empty());
  EXPECT_THROW(renderer.Silhouettes(world, {"tip", 640, 480}, groups, 0.5), InputError);
  // The renderer still draws the whole scene afterwards, pixel for pixel.
  const Frame again = renderer.Render(world, {"tip", 640, 480, false, false, true});
  EXPECT_EQ(again.geom_ids, f.geom_ids);
}

TEST_F(RendererTest, SilhouettesReachBeyondTheFrame) {
  World world(scenes::BuildScene(SmallSpec()));
  Renderer renderer(world);
  // The east wall seen from the front camera fills the frame and goes on past every side.
  world.SetBasePose({1.6, -1.0, 0});
  const int wall = world.GeomId("wall/east");
  ASSERT_GE(wall, 0);
  const auto s = renderer.Silhouettes(world, {"front", 320, 240}, {{wall}}).at(0);
  EXPECT_GT(s.full_px, s.in_frame_px);
  EXPECT_LT(s.x0, 0);
  EXPECT_GT(s.x1, 319);
}

}  // namespace
}  // namespace horti::sim
