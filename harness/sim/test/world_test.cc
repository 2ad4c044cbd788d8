#include "harness/sim/world.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/error.h"
#include "harness/sim/internal/mujoco_guard.h"
#include "harness/sim/internal/raw_access.h"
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
  const int id = mj_name2id(internal::RawAccess::Model(world), mjOBJ_SITE, name);
  EXPECT_GE(id, 0);
  const double* p = internal::RawAccess::Data(world)->site_xpos + 3 * id;
  return {p[0], p[1], p[2]};
}

TEST_F(WorldTest, EveryBuiltinCompilesAndEveryGeomHasMetadata) {
  for (const std::string& env : scenes::BuiltinSceneNames()) {
    World world(Build(env));
    EXPECT_EQ(world.geom_count(), static_cast<int>(world.scene().metadata.geoms.size())) << env;
    for (int g = 0; g < world.geom_count(); ++g) {
      EXPECT_STREQ(mj_id2name(internal::RawAccess::Model(world), mjOBJ_GEOM, g),
                   world.GeomSemantics(g).name.c_str());
    }
    EXPECT_GE(world.CameraId("front"), 0);
    EXPECT_GE(world.CameraId("tip"), 0);
    EXPECT_GE(world.CameraId("overview"), 0);
    // No contacts: plants never enter MuJoCo's collision pipeline.
    for (int g = 0; g < internal::RawAccess::Model(world)->ngeom; ++g) {
      EXPECT_EQ(internal::RawAccess::Model(world)->geom_contype[g], 0);
      EXPECT_EQ(internal::RawAccess::Model(world)->geom_conaffinity[g], 0);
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
    const mjModel* m = internal::RawAccess::Model(world);
    mjData* full = mj_makeData(m);
    const std::array<BasePose, 3> poses = {{{0.4, -1.2, 37}, {-2.0, 1.5, -120}, {0, 0, 90}}};
    const std::array<std::array<double, 6>, 3> arms = {
        {{0.3, -0.8, 1.9, 0.2, -0.7, 1.1}, {-2.5, 1.1, -2.0, 3.0, 1.8, -3.0}, {0, 0, 0, 0, 0, 0}}};
    for (size_t k = 0; k < poses.size(); ++k) {
      world.SetBasePose(poses[k]);
      world.SetArmJoints(arms[k]);
      mj_copyData(full, m, internal::RawAccess::Data(world));
      mj_kinematics(m, full);
      mj_comPos(m, full);
      mj_camlight(m, full);
      const mjData* d = internal::RawAccess::Data(world);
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

// The mutable state two worlds of one model must agree on bit for bit: joints, every pose that
// kinematics computes, camera poses.
void ExpectSameState(const World& a, const World& b, const std::string& what) {
  const mjModel* m = internal::RawAccess::Model(a);
  ASSERT_EQ(m, internal::RawAccess::Model(b)) << what;
  const mjData* da = internal::RawAccess::Data(a);
  const mjData* db = internal::RawAccess::Data(b);
  auto same = [&](const mjtNum* x, const mjtNum* y, int n, const char* field) {
    EXPECT_EQ(std::memcmp(x, y, sizeof(mjtNum) * n), 0) << what << ": " << field;
  };
  same(da->qpos, db->qpos, m->nq, "qpos");
  same(da->xpos, db->xpos, 3 * m->nbody, "xpos");
  same(da->xquat, db->xquat, 4 * m->nbody, "xquat");
  same(da->xmat, db->xmat, 9 * m->nbody, "xmat");
  same(da->geom_xpos, db->geom_xpos, 3 * m->ngeom, "geom_xpos");
  same(da->geom_xmat, db->geom_xmat, 9 * m->ngeom, "geom_xmat");
  same(da->site_xpos, db->site_xpos, 3 * m->nsite, "site_xpos");
  same(da->site_xmat, db->site_xmat, 9 * m->nsite, "site_xmat");
  same(da->cam_xpos, db->cam_xpos, 3 * m->ncam, "cam_xpos");
  same(da->cam_xmat, db->cam_xmat, 9 * m->ncam, "cam_xmat");
  same(da->cdof, db->cdof, 6 * m->nv, "cdof");
}

TEST_F(WorldTest, ScratchCopyHasTheSourceStateAndSharesTheModel) {
  World world(Build("complex_poly"));
  world.SetBasePose({0.4, -1.2, 37});
  world.SetArmJoints({0.3, -0.8, 1.9, 0.2, -0.7, 1.1});
  // Creation and resync times, printed for the record (not asserted: machines differ).
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  Clock::time_point t = Clock::now();
  World scratch = world.MakeScratch();
  const double scratch_ms = ms_since(t);
  t = Clock::now();
  for (int i = 0; i < 10; ++i) scratch.CopyStateFrom(world);
  const double resync_ms = ms_since(t) / 10;
  const scenes::Scene scene = world.scene();
  t = Clock::now();
  World built(scene);
  const double build_ms = ms_since(t);
  std::printf(
      "complex_poly: MakeScratch %.2f ms, CopyStateFrom %.3f ms, World(scene) %.1f ms, "
      "mjData buffer %d + stack %d bytes\n",
      scratch_ms, resync_ms, build_ms, internal::RawAccess::Model(world)->nbuffer,
      internal::RawAccess::Model(world)->nstack * static_cast<int>(sizeof(mjtNum)));
  EXPECT_TRUE(scratch.SharesModelWith(world));
  EXPECT_FALSE(built.SharesModelWith(world));
  EXPECT_EQ(&scratch.scene(), &world.scene());
  EXPECT_EQ(scratch.robot_only_kinematics(), world.robot_only_kinematics());
  ExpectSameState(world, scratch, "fresh copy");
  // Derived answers are equal too.
  const int front = world.CameraId("front");
  EXPECT_TRUE(scratch.CameraPose(front).isApprox(world.CameraPose(front), 0));
  const int tip = world.SiteId("tip_camera");
  EXPECT_EQ(scratch.ArmSiteJacobian(tip), world.ArmSiteJacobian(tip));

  // Both go on from the same state the same way (the robot-only kinematics state was copied).
  world.SetArmJoints({-2.5, 1.1, -2.0, 3.0, 1.8, -3.0});
  scratch.SetArmJoints({-2.5, 1.1, -2.0, 3.0, 1.8, -3.0});
  ExpectSameState(world, scratch, "after the same move");
}

TEST_F(WorldTest, MovingAScratchCopyLeavesTheSourceUnchanged) {
  World world(Build("mono"));
  world.SetBasePose({0.5, 0.2, 15});
  World before = world.MakeScratch();
  World scratch = world.MakeScratch();
  scratch.SetBasePose({-2.0, 1.5, -120});
  scratch.SetArmConfiguration("scanning");
  EXPECT_NE(scratch.base_pose().x_m, world.base_pose().x_m);
  ExpectSameState(world, before, "source after moving the copy");
  // The copy outlives nothing it needs: destroying the source keeps the shared model alive.
  World survivor = world.MakeScratch();
  world = World(Build("mono"));
  survivor.SetArmConfiguration("home");
  EXPECT_GT(survivor.geom_count(), 0);
}

TEST_F(WorldTest, CopyStateFromResyncsAScratchCopy) {
  World world(Build("simple_poly"));
  World scratch = world.MakeScratch();
  scratch.SetBasePose({1.0, 1.0, 45});
  scratch.SetArmJoints({0.3, -0.8, 1.9, 0.2, -0.7, 1.1});
  world.SetBasePose({-1.0, 0.5, -30});
  scratch.CopyStateFrom(world);
  ExpectSameState(world, scratch, "after CopyStateFrom");
  world.SetArmConfiguration("scanning");
  scratch.SetArmConfiguration("scanning");
  ExpectSameState(world, scratch, "after CopyStateFrom and the same move");
  World other(Build("simple_poly"));
  EXPECT_DEATH(other.CopyStateFrom(world), "sharing this world's compiled model");
}

// The geom, body, site and ray queries return exactly what MuJoCo's arrays and functions give.
TEST_F(WorldTest, QueriesEqualTheRawMujocoValues) {
  World world(Build("complex_poly"));
  world.SetBasePose({0.4, -1.2, 37});
  const mjModel* m = internal::RawAccess::Model(world);
  const mjData* d = internal::RawAccess::Data(world);
  int meshes = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(world.GeomPosition(g)[k], d->geom_xpos[3 * g + k]);
      EXPECT_EQ(world.GeomSize(g)[k], m->geom_size[3 * g + k]);
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(world.GeomRotation(g)(k, j), d->geom_xmat[9 * g + 3 * k + j]);
        EXPECT_EQ(world.GeomPose(g).linear()(k, j), d->geom_xmat[9 * g + 3 * k + j]);
      }
      EXPECT_EQ(world.GeomPose(g).translation()[k], d->geom_xpos[3 * g + k]);
    }
    EXPECT_EQ(world.GeomBoundingRadius(g), m->geom_rbound[g]);
    EXPECT_EQ(world.GeomGroup(g), m->geom_group[g]);
    EXPECT_EQ(world.GeomAlpha(g), m->geom_rgba[4 * g + 3]);
    EXPECT_EQ(world.GeomBodyId(g), m->geom_bodyid[g]);
    EXPECT_EQ(world.GeomName(g), mj_id2name(m, mjOBJ_GEOM, g));
    const GeomShape shape = world.geom_shape(g);
    switch (m->geom_type[g]) {
      case mjGEOM_PLANE:
        EXPECT_EQ(shape, GeomShape::kPlane);
        break;
      case mjGEOM_SPHERE:
        EXPECT_EQ(shape, GeomShape::kSphere);
        break;
      case mjGEOM_ELLIPSOID:
        EXPECT_EQ(shape, GeomShape::kEllipsoid);
        break;
      case mjGEOM_CAPSULE:
        EXPECT_EQ(shape, GeomShape::kCapsule);
        break;
      case mjGEOM_CYLINDER:
        EXPECT_EQ(shape, GeomShape::kCylinder);
        break;
      case mjGEOM_BOX:
        EXPECT_EQ(shape, GeomShape::kBox);
        break;
      case mjGEOM_MESH:
        EXPECT_EQ(shape, GeomShape::kMesh);
        break;
      default:
        EXPECT_EQ(shape, GeomShape::kOther);
    }
    if (shape != GeomShape::kMesh) continue;
    ++meshes;
    const int mesh = m->geom_dataid[g];
    const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
    const MeshTriangles tri = world.GeomMesh(g);
    ASSERT_EQ(static_cast<int>(tri.vertices.size()), m->mesh_vertnum[mesh]);
    ASSERT_EQ(static_cast<int>(tri.faces.size()), m->mesh_facenum[mesh]);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
    for (int i = 0; i < m->mesh_vertnum[mesh]; ++i) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(tri.vertices[i][k], static_cast<double>(v[3 * i + k]));
        lo[k] = std::min(lo[k], static_cast<double>(v[3 * i + k]));
        hi[k] = std::max(hi[k], static_cast<double>(v[3 * i + k]));
      }
    }
    const int* f = m->mesh_face + 3 * m->mesh_faceadr[mesh];
    for (int i = 0; i < m->mesh_facenum[mesh]; ++i)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(tri.faces[i][k], f[3 * i + k]);
    EXPECT_EQ(world.GeomMeshBox(g).lo, lo);
    EXPECT_EQ(world.GeomMeshBox(g).hi, hi);
  }
  EXPECT_GT(meshes, 0);

  const int robot = world.BodyId("robot");
  ASSERT_GE(robot, 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(world.BodyPose(robot).translation()[k], d->xpos[3 * robot + k]);
    for (int j = 0; j < 3; ++j)
      EXPECT_EQ(world.BodyPose(robot).linear()(k, j), d->xmat[9 * robot + 3 * k + j]);
  }
  const int site = world.SiteId("tip_camera");
  ASSERT_GE(site, 0);
  EXPECT_EQ(world.SitePosition(site), SitePos(world, "tip_camera"));
  std::vector<mjtNum> jacp(3 * m->nv), jacr(3 * m->nv);
  mj_jacSite(m, d, jacp.data(), jacr.data(), site);
  const Eigen::Matrix<double, 6, 6> J = world.ArmSiteJacobian(site);
  const ArmJointLimits limits = world.arm_joint_limits();
  for (int i = 0; i < 6; ++i) {
    const int joint = mj_name2id(m, mjOBJ_JOINT, scenes::kArmJointNames[i]);
    const int dof = m->jnt_dofadr[joint];
    EXPECT_EQ(limits.lower[i], m->jnt_range[2 * joint]);
    EXPECT_EQ(limits.upper[i], m->jnt_range[2 * joint + 1]);
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(J(r, i), jacp[r * m->nv + dof]);
      EXPECT_EQ(J(3 + r, i), jacr[r * m->nv + dof]);
    }
  }

  // Rays from the front camera over a fan of directions: the scene cast and the per-geom distance.
  const Eigen::Vector3d from = world.CameraPose(world.CameraId("front")).translation();
  int hits = 0;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d dir(std::cos(0.157 * i), std::sin(0.157 * i), -0.2);
    const mjtNum pnt[3] = {from.x(), from.y(), from.z()};
    const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
    int geom = -1;
    const mjtNum dist = mj_ray(m, d, pnt, vec, nullptr, 1, -1, &geom);
    const std::optional<RayHit> hit = world.CastRay(from, dir);
    if (dist < 0 || geom < 0) {
      EXPECT_FALSE(hit.has_value());
      continue;
    }
    ++hits;
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->distance, dist);
    EXPECT_EQ(hit->geom_id, geom);
    const mjtNum to_geom = m->geom_type[geom] == mjGEOM_MESH
                               ? mj_rayMesh(m, d, geom, pnt, vec)
                               : mju_rayGeom(d->geom_xpos + 3 * geom, d->geom_xmat + 9 * geom,
                                             m->geom_size + 3 * geom, pnt, vec, m->geom_type[geom]);
    const std::optional<double> one = world.RayDistanceToGeom(geom, from, dir);
    ASSERT_EQ(one.has_value(), to_geom >= 0);
    if (one) {
      EXPECT_EQ(*one, to_geom);
    }
  }
  EXPECT_GT(hits, 0);
  // A mesh geom by itself, hit or missed.
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_type[g] != mjGEOM_MESH) continue;
    const Eigen::Vector3d p = world.GeomPosition(g), dir = p - from;
    const mjtNum pnt[3] = {from.x(), from.y(), from.z()};
    const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
    const mjtNum to_geom = mj_rayMesh(m, d, g, pnt, vec);
    const std::optional<double> one = world.RayDistanceToGeom(g, from, dir);
    ASSERT_EQ(one.has_value(), to_geom >= 0);
    if (one) {
      EXPECT_EQ(*one, to_geom);
    }
    break;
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
