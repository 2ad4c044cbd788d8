#include "harness/sim/world.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_map>

#include "core/error.h"
#include "harness/sim/internal/mujoco_guard.h"

namespace horti::sim {

std::string MujocoVersion() { return mj_versionString(); }

namespace {

constexpr double kDeg = M_PI / 180.0;

struct CompileArgs {
  const std::string* xml;
  mjModel* model;
  char error[1024];
};

void CompileFromMemory(void* p) {
  auto* args = static_cast<CompileArgs*>(p);
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const int size = static_cast<int>(args->xml->size());
  if (mj_makeEmptyFileVFS(&vfs, "scene.xml", size) == 0) {
    std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, "scene.xml")], args->xml->data(), size);
    args->model = mj_loadXML("scene.xml", &vfs, args->error, sizeof(args->error));
  }
  mj_deleteVFS(&vfs);
}

struct ForwardArgs {
  const mjModel* m;
  mjData* d;
};

void RunKinematics(void* p) {
  auto* args = static_cast<ForwardArgs*>(p);
  // Kinematics and camera/light poses are all that rendering and the tools need; there is no
  // dynamics in this world.
  mj_kinematics(args->m, args->d);
  mj_comPos(args->m, args->d);
  mj_camlight(args->m, args->d);
}

struct RobotForwardArgs {
  const mjModel* m;
  mjData* d;
  const mjModel* rm;
  mjData* rd;
  int body, joint, geom, site, dof;  // offsets from the robot model's ids to the scene's
};

template <int N>
void CopyRows(const mjtNum* from, mjtNum* to, int count, int to_offset) {
  std::memcpy(to + N * to_offset, from, sizeof(mjtNum) * N * count);
}

// The scene's own kinematics when only the robot's joints changed since the last full pass: the
// robot-only model's forward kinematics (the same compiled bodies, so the same numbers), copied
// into the scene's data, then the centre-of-mass quantities and camera/light poses as usual.
void RunRobotKinematics(void* p) {
  auto* a = static_cast<RobotForwardArgs*>(p);
  const mjModel* rm = a->rm;
  for (int j = 0; j < rm->njnt; ++j) {
    const int width = rm->jnt_type[j] == mjJNT_FREE ? 7 : rm->jnt_type[j] == mjJNT_BALL ? 4 : 1;
    std::memcpy(a->rd->qpos + rm->jnt_qposadr[j], a->d->qpos + a->m->jnt_qposadr[j + a->joint],
                sizeof(mjtNum) * width);
  }
  mj_kinematics(rm, a->rd);
  const int nb = rm->nbody - 1;  // the robot model's world body is the scene's
  CopyRows<3>(a->rd->xpos + 3, a->d->xpos, nb, 1 + a->body);
  CopyRows<4>(a->rd->xquat + 4, a->d->xquat, nb, 1 + a->body);
  CopyRows<9>(a->rd->xmat + 9, a->d->xmat, nb, 1 + a->body);
  CopyRows<3>(a->rd->xipos + 3, a->d->xipos, nb, 1 + a->body);
  CopyRows<9>(a->rd->ximat + 9, a->d->ximat, nb, 1 + a->body);
  CopyRows<3>(a->rd->xanchor, a->d->xanchor, rm->njnt, a->joint);
  CopyRows<3>(a->rd->xaxis, a->d->xaxis, rm->njnt, a->joint);
  CopyRows<3>(a->rd->geom_xpos, a->d->geom_xpos, rm->ngeom, a->geom);
  CopyRows<9>(a->rd->geom_xmat, a->d->geom_xmat, rm->ngeom, a->geom);
  CopyRows<3>(a->rd->site_xpos, a->d->site_xpos, rm->nsite, a->site);
  CopyRows<9>(a->rd->site_xmat, a->d->site_xmat, rm->nsite, a->site);
  // The robot's centre-of-mass quantities are relative to its own root body, so the robot model's
  // are the scene's (only the world body's subtree centre, which nothing reads, is not updated).
  mj_comPos(rm, a->rd);
  CopyRows<3>(a->rd->subtree_com + 3, a->d->subtree_com, nb, 1 + a->body);
  CopyRows<10>(a->rd->cinert + 10, a->d->cinert, nb, 1 + a->body);
  CopyRows<6>(a->rd->cdof, a->d->cdof, rm->nv, a->dof);
  mj_camlight(a->m, a->d);
}

// Offset from `small`'s ids of one element type to `big`'s, when the elements [first, n) of
// `small` appear in `big` in the same order under the same names; nullopt otherwise.
std::optional<int> IdOffset(const mjModel* small, const mjModel* big, mjtObj type, int first,
                            int n_small, int n_big) {
  if (first >= n_small) return 0;
  const char* name = mj_id2name(small, type, first);
  if (name == nullptr) return std::nullopt;
  const int offset = mj_name2id(big, type, name) - first;
  if (offset + first < 0) return std::nullopt;
  for (int i = first; i < n_small; ++i) {
    const char* a = mj_id2name(small, type, i);
    const char* b = i + offset < n_big ? mj_id2name(big, type, i + offset) : nullptr;
    if (a == nullptr || b == nullptr || std::strcmp(a, b) != 0) return std::nullopt;
  }
  return offset;
}

}  // namespace

void World::ModelDeleter::operator()(mjModel_* m) const { mj_deleteModel(m); }
void World::DataDeleter::operator()(mjData_* d) const { mj_deleteData(d); }

World::World(scenes::Scene scene) : scene_(std::move(scene)) {
  internal::InstallMujocoHooks();
  CompileArgs args{&scene_.mjcf, nullptr, {0}};
  internal::GuardedMujocoCall(CompileFromMemory, &args, "compiling scene");
  if (args.model == nullptr) {
    throw InternalError("scene '" + scene_.spec.name + "' does not compile: " + args.error);
  }
  model_.reset(args.model);
  data_.reset(mj_makeData(model_.get()));
  if (!data_)
    throw InternalError("MuJoCo could not allocate data for scene '" + scene_.spec.name + "'");

  std::unordered_map<std::string, int> by_name;
  const auto& geoms = scene_.metadata.geoms;
  for (size_t i = 0; i < geoms.size(); ++i) by_name.emplace(geoms[i].name, static_cast<int>(i));
  geom_semantics_.assign(model_->ngeom, -1);
  for (int g = 0; g < model_->ngeom; ++g) {
    const char* name = mj_id2name(model_.get(), mjOBJ_GEOM, g);
    auto it = name ? by_name.find(name) : by_name.end();
    HORTI_CHECK(it != by_name.end(),
                std::string("geom without metadata: ") + (name ? name : "(unnamed)"));
    geom_semantics_[g] = it->second;
  }
  const char* base_joints[3] = {"base_x", "base_y", "base_yaw"};
  for (int i = 0; i < 3; ++i) {
    const int j = mj_name2id(model_.get(), mjOBJ_JOINT, base_joints[i]);
    HORTI_CHECK(j >= 0, std::string("robot joint missing: ") + base_joints[i]);
    base_qpos_[i] = model_->jnt_qposadr[j];
  }
  for (int i = 0; i < 6; ++i) {
    const int j = mj_name2id(model_.get(), mjOBJ_JOINT, scenes::kArmJointNames[i]);
    HORTI_CHECK(j >= 0, std::string("robot joint missing: ") + scenes::kArmJointNames[i]);
    arm_joint_ids_[i] = j;
    arm_qpos_[i] = model_->jnt_qposadr[j];
  }
  SetUpRobotKinematics();
  SetArmConfiguration("home");
}

void World::SetUpRobotKinematics() {
  const std::string xml = scenes::RobotOnlyMjcf(scene_.robot);
  CompileArgs args{&xml, nullptr, {0}};
  internal::GuardedMujocoCall(CompileFromMemory, &args, "compiling the robot model");
  if (args.model == nullptr) {
    throw InternalError(std::string("the robot model does not compile: ") + args.error);
  }
  std::unique_ptr<mjModel_, ModelDeleter> robot(args.model);
  const mjModel* m = model_.get();
  const mjModel* r = robot.get();
  // Only when the scene's robot is this robot and nothing else in the scene moves; a scene that
  // differs keeps full kinematics.
  const auto body = IdOffset(r, m, mjOBJ_BODY, 1, r->nbody, m->nbody);
  const auto joint = IdOffset(r, m, mjOBJ_JOINT, 0, r->njnt, m->njnt);
  const auto geom = IdOffset(r, m, mjOBJ_GEOM, 0, r->ngeom, m->ngeom);
  const auto site = IdOffset(r, m, mjOBJ_SITE, 0, r->nsite, m->nsite);
  if (!body || !joint || !geom || !site || m->njnt != r->njnt || m->nmocap != 0) return;
  const int dof = m->jnt_dofadr[*joint] - r->jnt_dofadr[0];
  if (r->nv != m->nv || dof != 0) return;
  robot_offsets_ = {*body, *joint, *geom, *site, dof};
  robot_data_.reset(mj_makeData(r));
  if (!robot_data_) throw InternalError("MuJoCo could not allocate data for the robot model");
  robot_model_ = std::move(robot);
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::Forward() {
  if (robot_model_ != nullptr && static_poses_done_) {
    RobotForwardArgs args{model_.get(),        data_.get(),         robot_model_.get(),
                          robot_data_.get(),   robot_offsets_.body, robot_offsets_.joint,
                          robot_offsets_.geom, robot_offsets_.site, robot_offsets_.dof};
    internal::GuardedMujocoCall(RunRobotKinematics, &args, "kinematics");
    return;
  }
  ForwardArgs args{model_.get(), data_.get()};
  internal::GuardedMujocoCall(RunKinematics, &args, "kinematics");
  static_poses_done_ = true;
}

void World::SetBasePose(const BasePose& pose) {
  data_->qpos[base_qpos_[0]] = pose.x_m;
  data_->qpos[base_qpos_[1]] = pose.y_m;
  data_->qpos[base_qpos_[2]] = pose.yaw_deg * kDeg;
  Forward();
}

BasePose World::base_pose() const {
  return {data_->qpos[base_qpos_[0]], data_->qpos[base_qpos_[1]],
          data_->qpos[base_qpos_[2]] / kDeg};
}

void World::SetArmJoints(const std::array<double, 6>& q) {
  for (int i = 0; i < 6; ++i) {
    const double* range = model_->jnt_range + 2 * arm_joint_ids_[i];
    data_->qpos[arm_qpos_[i]] = std::clamp(q[i], range[0], range[1]);
  }
  Forward();
}

std::array<double, 6> World::arm_joints() const {
  std::array<double, 6> q{};
  for (int i = 0; i < 6; ++i) q[i] = data_->qpos[arm_qpos_[i]];
  return q;
}

RobotState World::robot_state() const {
  RobotState s;
  for (int i = 0; i < 3; ++i) s.base[i] = data_->qpos[base_qpos_[i]];
  for (int i = 0; i < 6; ++i) s.arm[i] = data_->qpos[arm_qpos_[i]];
  return s;
}

void World::SetRobotState(const RobotState& state) {
  for (int i = 0; i < 3; ++i) data_->qpos[base_qpos_[i]] = state.base[i];
  for (int i = 0; i < 6; ++i) data_->qpos[arm_qpos_[i]] = state.arm[i];
  Forward();
}

World World::MakeScratch() const {
  World scratch(scene_);
  scratch.CopyStateFrom(*this);
  return scratch;
}

void World::CopyStateFrom(const World& other) {
  HORTI_CHECK(
      other.scene_.metadata.scene == scene_.metadata.scene && other.geom_count() == geom_count(),
      "CopyStateFrom: a world of another scene");
  SetRobotState(other.robot_state());
}

void World::SetArmConfiguration(const std::string& name) {
  SetArmJoints(scenes::FindArmConfiguration(name, "--arm").joints);
}

const scenes::GeomInfo& World::GeomSemantics(int geom_id) const {
  HORTI_CHECK(geom_id >= 0 && geom_id < model_->ngeom, "geom id out of range");
  return scene_.metadata.geoms[geom_semantics_[geom_id]];
}

int World::geom_count() const { return model_->ngeom; }

int World::GeomId(const std::string& name) const {
  return mj_name2id(model_.get(), mjOBJ_GEOM, name.c_str());
}

int World::CameraId(const std::string& name) const {
  return mj_name2id(model_.get(), mjOBJ_CAMERA, name.c_str());
}

Eigen::Isometry3d World::CameraPose(int camera_id) const {
  HORTI_CHECK(camera_id >= 0 && camera_id < model_->ncam, "camera id out of range");
  Eigen::Matrix3d R_WM;  // MuJoCo camera frame: x right, y up, z backward
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_WM(r, c) = data_->cam_xmat[9 * camera_id + 3 * r + c];
  Eigen::Matrix3d R_MC;  // optical frame C: x right, y down, z forward
  R_MC << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = R_WM * R_MC;
  X_WC.translation() =
      Eigen::Vector3d(data_->cam_xpos[3 * camera_id], data_->cam_xpos[3 * camera_id + 1],
                      data_->cam_xpos[3 * camera_id + 2]);
  return X_WC;
}

double World::CameraFovyDeg(int camera_id) const {
  HORTI_CHECK(camera_id >= 0 && camera_id < model_->ncam, "camera id out of range");
  return model_->cam_fovy[camera_id];
}

std::vector<std::string> World::TakeWarnings() {
  // The hook receives each warning's text on its first occurrence; reset the counters so a repeat
  // is reported again.
  for (int i = 0; i < mjNWARNING; ++i) data_->warning[i].number = 0;
  return internal::TakeThreadWarnings();
}

}  // namespace horti::sim
