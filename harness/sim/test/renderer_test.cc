#include "harness/sim/renderer.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace horti::sim
