#include "harness/sim/world.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "harness/sim/internal/mujoco_guard.h"
#include "scenes/builtin_scenes.h"

namespace horti::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

scenes::Scene Build(const std::string& env) {
  return scenes::BuildScene(scenes::LoadBuiltinScene(env));
}

// Fails the test on any simulator warning raised while it ran.
class WorldTest : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const auto& w : internal::TakeThreadWarnings()) ADD_FAILURE() << "MuJoCo warning: " << w;
  }
};

Eigen::Vector3d SitePos(const World& world, const char* name) {
  const int id = mj_name2id(world.model(), mjOBJ_SITE, name);
  EXPECT_GE(id, 0);
  const double* p = world.data()->site_xpos + 3 * id;
  return {p[0], p[1], p[2]};
}

TEST_F(WorldTest, EveryBuiltinCompilesAndEveryGeomHasMetadata) {
  for (const std::string& env : scenes::BuiltinSceneNames()) {
    World world(Build(env));
    EXPECT_EQ(world.geom_count(), static_cast<int>(world.scene().metadata.geoms.size())) << env;
    for (int g = 0; g < world.geom_count(); ++g) {
      EXPECT_STREQ(mj_id2name(world.model(), mjOBJ_GEOM, g), world.GeomSemantics(g).name.c_str());
    }
    EXPECT_GE(world.CameraId("front"), 0);
    EXPECT_GE(world.CameraId("tip"), 0);
    EXPECT_GE(world.CameraId("overview"), 0);
    // No contacts: plants never enter MuJoCo's collision pipeline.
    for (int g = 0; g < world.model()->ngeom; ++g) {
      EXPECT_EQ(world.model()->geom_contype[g], 0);
      EXPECT_EQ(world.model()->geom_conaffinity[g], 0);
    }
  }
}

TEST_F(WorldTest, BasePoseMovesTheFrontCamera) {
  World world(Build("complex_poly"));
  world.SetBasePose({1.0, -0.25, 90});
  const BasePose p = world.base_pose();
  EXPECT_DOUBLE_EQ(p.x_m, 1.0);
  EXPECT_DOUBLE_EQ(p.y_m, -0.25);
  EXPECT_NEAR(p.yaw_deg, 90, 1e-12);
  const Eigen::Isometry3d X_WC = world.CameraPose(world.CameraId("front"));
  // Facing +y: the optical axis (C's z) points north, tilted down by the camera's pitch, and image
  // right (C's x) points east.
  const double pitch = world.scene().robot.front_camera_pitch_deg * M_PI / 180;
  // (The MJCF stores the camera axes with 5 decimals.)
  EXPECT_NEAR(X_WC.linear().col(2).y(), std::cos(pitch), 1e-5);
  EXPECT_NEAR(X_WC.linear().col(2).z(), -std::sin(pitch), 1e-5);
  EXPECT_NEAR(X_WC.linear().col(0).x(), 1.0, 1e-9);
  EXPECT_NEAR(X_WC.linear().col(1).z(), -std::cos(pitch),
              1e-5);  // image down is (mostly) world down
  EXPECT_NEAR(X_WC.translation().x(), 1.0, 1e-9);
  EXPECT_NEAR(X_WC.translation().y(), -0.25 + 0.271, 1e-9);
  EXPECT_NEAR(X_WC.translation().z(), 0.5, 1e-9);
}

TEST_F(WorldTest, NamedArmConfigurations) {
  World world(Build("complex_poly"));
  world.SetBasePose({0, 0, 0});
  world.SetArmConfiguration("home");
  Eigen::Isometry3d X_WT = world.CameraPose(world.CameraId("tip"));
  EXPECT_NEAR(X_WT.linear().col(2).z(), -1.0, 1e-6) << "home: tip camera looks down";
  EXPECT_LT(X_WT.translation().z(), 1.2);
  world.SetArmConfiguration("scanning");
  X_WT = world.CameraPose(world.CameraId("tip"));
  EXPECT_NEAR(X_WT.linear().col(2).x(), 1.0, 1e-6) << "scanning: tip camera looks forward";
  EXPECT_NEAR(X_WT.linear().col(1).z(), -1.0, 1e-6) << "scanning: image upright";
  EXPECT_THROW(world.SetArmConfiguration("dancing"), InputError);
}

TEST_F(WorldTest, ArmJointsAreClampedToLimits) {
  World world(Build("complex_poly"));
  world.SetArmJoints({0, 10, -10, 0, 0, 0});
  const auto q = world.arm_joints();
  EXPECT_NEAR(q[1], world.scene().robot.upper[1], 1e-12);
  EXPECT_NEAR(q[2], world.scene().robot.lower[2], 1e-12);
}

// Planar inverse kinematics for a forward-looking tip camera at height h, d metres ahead of the
// mast.
bool ForwardLookingPose(const scenes::RobotSpec& s, double d, double h, std::array<double, 6>& q) {
  // The wrist (start of wrist1) sits 2 * wrist_link + camera offset behind the camera.
  const double back = 2 * s.wrist_link_m + s.camera_offset_m;
  const double wx = d - back, wz = h - s.shoulder_height_m;
  const double l1 = s.upper_arm_m, l2 = s.forearm_m;
  const double r2 = wx * wx + wz * wz;
  const double c = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2);
  if (std::abs(c) > 1) return false;
  const double q3 = std::acos(c);  // elbow bent "forward"
  // Angles measured from vertical (the arm's zero pose points up), positive tilting forward.
  const double phi = std::atan2(wx, wz);
  const double q2 = phi - std::atan2(l2 * std::sin(q3), l1 + l2 * std::cos(q3));
  const double q4 = M_PI / 2 - q2 - q3;
  q = {0, q2, q3, q4, 0, 0};
  for (int i = 0; i < 6; ++i)
    if (q[i] < s.lower[i] || q[i] > s.upper[i]) return false;
  return true;
}

TEST_F(WorldTest, ArmReachesFruitFromPointThreeToOnePointEightMetres) {
  // A plant 0.6 m ahead of the base centre, photographed from 0.3 m: the camera at 0.3 m ahead.
  World world(Build("complex_poly"));
  world.SetBasePose({0, 0, 0});
  const scenes::RobotSpec& s = world.scene().robot;
  for (double h : {0.3, 0.6, 1.0, 1.4, 1.8}) {
    std::array<double, 6> q{};
    const double d = 0.3 - s.mast_x_m;
    ASSERT_TRUE(ForwardLookingPose(s, d, h, q)) << "cannot reach h=" << h;
    world.SetArmJoints(q);
    const Eigen::Vector3d p = SitePos(world, "tip_camera");
    EXPECT_NEAR(p.x(), 0.3, 1e-6) << h;
    EXPECT_NEAR(p.z(), h, 1e-6) << h;
    EXPECT_NEAR(world.CameraPose(world.CameraId("tip")).linear().col(2).x(), 1.0, 1e-6);
  }
}

TEST_F(WorldTest, MalformedModelIsAClearError) {
  scenes::Scene scene = Build("complex_poly");
  scene.mjcf.replace(scene.mjcf.find("<worldbody>"), 11,
                     "<worldbody><geom type=\"sphere\" size=\"-1\"/>");
  try {
    World world(std::move(scene));
    FAIL();
  } catch (const InternalError& e) {
    EXPECT_NE(std::string(e.what()).find("does not compile"), std::string::npos) << e.what();
  }
}

void RaiseMujocoError(void*) { mju_error("deliberate failure for the test"); }

TEST_F(WorldTest, MujocoErrorsBecomeExceptionsNotExits) {
  try {
    internal::GuardedMujocoCall(RaiseMujocoError, nullptr, "testing");
    FAIL();
  } catch (const InternalError& e) {
    EXPECT_STREQ(e.what(), "testing: MuJoCo error: deliberate failure for the test");
  }
  // The process is still usable afterwards.
  World world(Build("mono"));
  EXPECT_GT(world.geom_count(), 0);
}

TEST_F(WorldTest, WarningsAreRecordedNotLost) {
  internal::InstallMujocoHooks();
  mju_warning("a warning for the test");
  auto w = internal::TakeThreadWarnings();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("a warning for the test"), std::string::npos);
}

// The robot-only kinematics after the first pass must leave the scene's data exactly as a full
// pass would: every pose the renderer, the cameras, the collision checks and the Jacobians read.
TEST_F(WorldTest, RobotOnlyKinematicsEqualFullKinematicsBitForBit) {
  for (const std::string& env : scenes::BuiltinSceneNames()) {
    World world(Build(env));
    ASSERT_TRUE(world.robot_only_kinematics()) << env;
    const mjModel* m = world.model();
    mjData* full = mj_makeData(m);
    const std::array<BasePose, 3> poses = {{{0.4, -1.2, 37}, {-2.0, 1.5, -120}, {0, 0, 90}}};
    const std::array<std::array<double, 6>, 3> arms = {
        {{0.3, -0.8, 1.9, 0.2, -0.7, 1.1}, {-2.5, 1.1, -2.0, 3.0, 1.8, -3.0}, {0, 0, 0, 0, 0, 0}}};
    for (size_t k = 0; k < poses.size(); ++k) {
      world.SetBasePose(poses[k]);
      world.SetArmJoints(arms[k]);
      mj_copyData(full, m, world.data());
      mj_kinematics(m, full);
      mj_comPos(m, full);
      mj_camlight(m, full);
      const mjData* d = world.data();
      auto same = [&](const mjtNum* a, const mjtNum* b, int n, const char* what) {
        EXPECT_EQ(std::memcmp(a, b, sizeof(mjtNum) * n), 0) << env << " pose " << k << ": " << what;
      };
      same(d->xpos, full->xpos, 3 * m->nbody, "xpos");
      same(d->xquat, full->xquat, 4 * m->nbody, "xquat");
      same(d->xmat, full->xmat, 9 * m->nbody, "xmat");
      same(d->xipos, full->xipos, 3 * m->nbody, "xipos");
      same(d->ximat, full->ximat, 9 * m->nbody, "ximat");
      same(d->xanchor, full->xanchor, 3 * m->njnt, "xanchor");
      same(d->xaxis, full->xaxis, 3 * m->njnt, "xaxis");
      same(d->geom_xpos, full->geom_xpos, 3 * m->ngeom, "geom_xpos");
      same(d->geom_xmat, full->geom_xmat, 9 * m->ngeom, "geom_xmat");
      same(d->site_xpos, full->site_xpos, 3 * m->nsite, "site_xpos");
      same(d->site_xmat, full->site_xmat, 9 * m->nsite, "site_xmat");
      same(d->cam_xpos, full->cam_xpos, 3 * m->ncam, "cam_xpos");
      same(d->cam_xmat, full->cam_xmat, 9 * m->ncam, "cam_xmat");
      same(d->light_xpos, full->light_xpos, 3 * m->nlight, "light_xpos");
      same(d->light_xdir, full->light_xdir, 3 * m->nlight, "light_xdir");
      // Every body's subtree centre but the world body's (the whole scene's centre of mass).
      same(d->subtree_com + 3, full->subtree_com + 3, 3 * (m->nbody - 1), "subtree_com");
      same(d->cinert, full->cinert, 10 * m->nbody, "cinert");
      same(d->cdof, full->cdof, 6 * m->nv, "cdof");
    }
    mj_deleteData(full);
  }
}

// A scene whose robot differs from the robot model's (here: an extra moving body) keeps full
// kinematics rather than copying poses it cannot map.
TEST_F(WorldTest, SceneWithOtherMovingBodiesKeepsFullKinematics) {
  scenes::Scene scene = Build("mono");
  const std::string close = "  </worldbody>";
  const size_t at = scene.mjcf.rfind(close);
  ASSERT_NE(at, std::string::npos);
  scene.mjcf.insert(at,
                    "    <body name=\"cart\"><joint name=\"cart_x\" type=\"slide\"/><geom "
                    "name=\"cart\" type=\"box\" size=\"0.1 0.1 0.1\"/></body>\n");
  scenes::GeomInfo cart;
  cart.name = "cart";
  scene.metadata.geoms.push_back(cart);
  World world(std::move(scene));
  EXPECT_FALSE(world.robot_only_kinematics());
  world.SetBasePose({0.5, 0.5, 10});
  EXPECT_NEAR(world.base_pose().x_m, 0.5, 1e-12);
}

}  // namespace
}  // namespace horti::sim
