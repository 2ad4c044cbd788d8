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

// A compiled model owned by a shared_ptr (see World's members for why shared).
std::shared_ptr<const mjModel> Shared(mjModel* m) {
  return std::shared_ptr<const mjModel>(
      m, [](const mjModel* p) { mj_deleteModel(const_cast<mjModel*>(p)); });
}

struct CopyArgs {
  const mjModel* m;
  mjData* to;
  const mjData* from;
};

void CopyData(void* p) {
  auto* a = static_cast<CopyArgs*>(p);
  mj_copyData(a->to, a->m, a->from);
}

GeomShape ShapeOf(int type) {
  switch (type) {
    case mjGEOM_PLANE:
      return GeomShape::kPlane;
    case mjGEOM_SPHERE:
      return GeomShape::kSphere;
    case mjGEOM_ELLIPSOID:
      return GeomShape::kEllipsoid;
    case mjGEOM_CAPSULE:
      return GeomShape::kCapsule;
    case mjGEOM_CYLINDER:
      return GeomShape::kCylinder;
    case mjGEOM_BOX:
      return GeomShape::kBox;
    case mjGEOM_MESH:
      return GeomShape::kMesh;
    default:
      return GeomShape::kOther;
  }
}

Eigen::Matrix3d Rotation(const mjtNum* mat) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = mat[3 * i + j];
  return r;
}

Eigen::Isometry3d Pose(const mjtNum* pos, const mjtNum* mat) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Rotation(mat);
  X.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  return X;
}

}  // namespace

void World::DataDeleter::operator()(mjData_* d) const { mj_deleteData(d); }

void World::GuardedCall(void (*fn)(void*), void* arg, const char* what) {
  const size_t before = internal::ThreadWarningCount();
  internal::GuardedMujocoCall(fn, arg, what);
  for (std::string& w : internal::TakeThreadWarningsAfter(before))
    warnings_.push_back(std::move(w));
}

World::World(scenes::Scene scene)
    : scene_(std::make_shared<const scenes::Scene>(std::move(scene))) {
  internal::InstallMujocoHooks();
  CompileArgs args{&scene_->mjcf, nullptr, {0}};
  GuardedCall(CompileFromMemory, &args, "compiling scene");
  if (args.model == nullptr) {
    throw InternalError("scene '" + scene_->spec.name + "' does not compile: " + args.error);
  }
  model_ = Shared(args.model);
  data_.reset(mj_makeData(model_.get()));
  if (!data_)
    throw InternalError("MuJoCo could not allocate data for scene '" + scene_->spec.name + "'");

  std::unordered_map<std::string, int> by_name;
  const auto& geoms = scene_->metadata.geoms;
  for (size_t i = 0; i < geoms.size(); ++i) by_name.emplace(geoms[i].name, static_cast<int>(i));
  std::vector<int> semantics(model_->ngeom, -1);
  for (int g = 0; g < model_->ngeom; ++g) {
    const char* name = mj_id2name(model_.get(), mjOBJ_GEOM, g);
    auto it = name ? by_name.find(name) : by_name.end();
    HORTI_CHECK(it != by_name.end(),
                std::string("geom without metadata: ") + (name ? name : "(unnamed)"));
    semantics[g] = it->second;
  }
  geom_semantics_ = std::make_shared<const std::vector<int>>(std::move(semantics));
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
  const std::string xml = scenes::RobotOnlyMjcf(scene_->robot);
  CompileArgs args{&xml, nullptr, {0}};
  GuardedCall(CompileFromMemory, &args, "compiling the robot model");
  if (args.model == nullptr) {
    throw InternalError(std::string("the robot model does not compile: ") + args.error);
  }
  std::shared_ptr<const mjModel> robot = Shared(args.model);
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

World World::MakeScratch() const {
  World copy;
  copy.scene_ = scene_;
  copy.model_ = model_;
  copy.robot_model_ = robot_model_;
  copy.geom_semantics_ = geom_semantics_;
  copy.robot_offsets_ = robot_offsets_;
  copy.base_qpos_ = base_qpos_;
  copy.arm_qpos_ = arm_qpos_;
  copy.arm_joint_ids_ = arm_joint_ids_;
  copy.data_.reset(mj_makeData(model_.get()));
  if (!copy.data_) throw InternalError("MuJoCo could not allocate data for a scratch world");
  if (robot_model_ != nullptr) {
    copy.robot_data_.reset(mj_makeData(robot_model_.get()));
    if (!copy.robot_data_)
      throw InternalError("MuJoCo could not allocate data for a scratch world");
  }
  copy.CopyStateFrom(*this);
  return copy;
}

void World::CopyStateFrom(const World& other) {
  HORTI_CHECK(model_ != nullptr && model_ == other.model_ && robot_model_ == other.robot_model_,
              "CopyStateFrom needs a world sharing this world's compiled model");
  if (&other == this) return;
  CopyArgs args{model_.get(), data_.get(), other.data_.get()};
  GuardedCall(CopyData, &args, "copying world state");
  if (robot_model_ != nullptr) {
    CopyArgs robot{robot_model_.get(), robot_data_.get(), other.robot_data_.get()};
    GuardedCall(CopyData, &robot, "copying world state");
  }
  static_poses_done_ = other.static_poses_done_;
}

void World::Forward() {
  if (robot_model_ != nullptr && static_poses_done_) {
    RobotForwardArgs args{model_.get(),        data_.get(),         robot_model_.get(),
                          robot_data_.get(),   robot_offsets_.body, robot_offsets_.joint,
                          robot_offsets_.geom, robot_offsets_.site, robot_offsets_.dof};
    GuardedCall(RunRobotKinematics, &args, "kinematics");
    return;
  }
  ForwardArgs args{model_.get(), data_.get()};
  GuardedCall(RunKinematics, &args, "kinematics");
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

void World::SetArmConfiguration(const std::string& name) {
  SetArmJoints(scenes::FindArmConfiguration(name, "--arm").joints);
}

const scenes::GeomInfo& World::GeomSemantics(int geom_id) const {
  HORTI_CHECK(geom_id >= 0 && geom_id < model_->ngeom, "geom id out of range");
  return scene_->metadata.geoms[(*geom_semantics_)[geom_id]];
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
  std::vector<std::string> out;
  out.swap(warnings_);
  for (std::string& w : internal::TakeThreadWarnings()) out.push_back(std::move(w));
  return out;
}

namespace {

void CheckGeom(const mjModel* m, int g) {
  HORTI_CHECK(g >= 0 && g < m->ngeom, "geom id out of range");
}

}  // namespace

std::string World::GeomName(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  const char* name = mj_id2name(model_.get(), mjOBJ_GEOM, geom_id);
  return name ? name : "";
}

GeomShape World::geom_shape(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return ShapeOf(model_->geom_type[geom_id]);
}

Eigen::Vector3d World::GeomSize(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  const mjtNum* s = model_->geom_size + 3 * geom_id;
  return {s[0], s[1], s[2]};
}

double World::GeomBoundingRadius(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return model_->geom_rbound[geom_id];
}

int World::GeomGroup(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return model_->geom_group[geom_id];
}

float World::GeomAlpha(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return model_->geom_rgba[4 * geom_id + 3];
}

int World::GeomBodyId(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return model_->geom_bodyid[geom_id];
}

MeshBox World::GeomMeshBox(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  const mjModel* m = model_.get();
  HORTI_CHECK(m->geom_type[geom_id] == mjGEOM_MESH, "GeomMeshBox of a geom that is not a mesh");
  const int mesh = m->geom_dataid[geom_id];
  MeshBox box;
  box.lo = Eigen::Vector3d::Constant(1e9);
  box.hi = Eigen::Vector3d::Constant(-1e9);
  const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
  for (int i = 0; i < m->mesh_vertnum[mesh]; ++i) {
    for (int k = 0; k < 3; ++k) {
      box.lo[k] = std::min(box.lo[k], static_cast<double>(v[3 * i + k]));
      box.hi[k] = std::max(box.hi[k], static_cast<double>(v[3 * i + k]));
    }
  }
  return box;
}

MeshTriangles World::GeomMesh(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  const mjModel* m = model_.get();
  HORTI_CHECK(m->geom_type[geom_id] == mjGEOM_MESH, "GeomMesh of a geom that is not a mesh");
  const int mesh = m->geom_dataid[geom_id];
  MeshTriangles out;
  const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
  out.vertices.reserve(m->mesh_vertnum[mesh]);
  for (int i = 0; i < m->mesh_vertnum[mesh]; ++i)
    out.vertices.emplace_back(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  const int* f = m->mesh_face + 3 * m->mesh_faceadr[mesh];
  out.faces.reserve(m->mesh_facenum[mesh]);
  for (int i = 0; i < m->mesh_facenum[mesh]; ++i)
    out.faces.push_back({f[3 * i], f[3 * i + 1], f[3 * i + 2]});
  return out;
}

Eigen::Vector3d World::GeomPosition(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  const mjtNum* p = data_->geom_xpos + 3 * geom_id;
  return {p[0], p[1], p[2]};
}

Eigen::Matrix3d World::GeomRotation(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return Rotation(data_->geom_xmat + 9 * geom_id);
}

Eigen::Isometry3d World::GeomPose(int geom_id) const {
  CheckGeom(model_.get(), geom_id);
  return Pose(data_->geom_xpos + 3 * geom_id, data_->geom_xmat + 9 * geom_id);
}

std::optional<RayHit> World::CastRay(const Eigen::Vector3d& from,
                                     const Eigen::Vector3d& direction) const {
  const mjtNum pnt[3] = {from.x(), from.y(), from.z()};
  const mjtNum vec[3] = {direction.x(), direction.y(), direction.z()};
  int geom = -1;
  const mjtNum dist = mj_ray(model_.get(), data_.get(), pnt, vec, nullptr, 1, -1, &geom);
  if (dist < 0 || geom < 0) return std::nullopt;
  return RayHit{dist, geom};
}

std::optional<double> World::RayDistanceToGeom(int geom_id, const Eigen::Vector3d& from,
                                               const Eigen::Vector3d& direction) const {
  CheckGeom(model_.get(), geom_id);
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  const mjtNum pnt[3] = {from.x(), from.y(), from.z()};
  const mjtNum vec[3] = {direction.x(), direction.y(), direction.z()};
  const mjtNum dist =
      m->geom_type[geom_id] == mjGEOM_MESH
          ? mj_rayMesh(m, d, geom_id, pnt, vec)
          : mju_rayGeom(d->geom_xpos + 3 * geom_id, d->geom_xmat + 9 * geom_id,
                        m->geom_size + 3 * geom_id, pnt, vec, m->geom_type[geom_id]);
  if (dist < 0) return std::nullopt;
  return dist;
}

int World::BodyId(const std::string& name) const {
  return mj_name2id(model_.get(), mjOBJ_BODY, name.c_str());
}

int World::SiteId(const std::string& name) const {
  return mj_name2id(model_.get(), mjOBJ_SITE, name.c_str());
}

Eigen::Isometry3d World::BodyPose(int body_id) const {
  HORTI_CHECK(body_id >= 0 && body_id < model_->nbody, "body id out of range");
  return Pose(data_->xpos + 3 * body_id, data_->xmat + 9 * body_id);
}

Eigen::Vector3d World::SitePosition(int site_id) const {
  HORTI_CHECK(site_id >= 0 && site_id < model_->nsite, "site id out of range");
  const mjtNum* p = data_->site_xpos + 3 * site_id;
  return {p[0], p[1], p[2]};
}

Eigen::Matrix3d World::SiteRotation(int site_id) const {
  HORTI_CHECK(site_id >= 0 && site_id < model_->nsite, "site id out of range");
  return Rotation(data_->site_xmat + 9 * site_id);
}

ArmJointLimits World::arm_joint_limits() const {
  ArmJointLimits limits;
  for (int i = 0; i < 6; ++i) {
    limits.lower[i] = model_->jnt_range[2 * arm_joint_ids_[i]];
    limits.upper[i] = model_->jnt_range[2 * arm_joint_ids_[i] + 1];
  }
  return limits;
}

Eigen::Matrix<double, 6, 6> World::ArmSiteJacobian(int site_id) const {
  HORTI_CHECK(site_id >= 0 && site_id < model_->nsite, "site id out of range");
  const mjModel* m = model_.get();
  std::vector<mjtNum> jacp(3 * m->nv), jacr(3 * m->nv);
  mj_jacSite(m, data_.get(), jacp.data(), jacr.data(), site_id);
  Eigen::Matrix<double, 6, 6> J;
  for (int i = 0; i < 6; ++i) {
    const int dof = m->jnt_dofadr[arm_joint_ids_[i]];
    for (int r = 0; r < 3; ++r) {
      J(r, i) = jacp[r * m->nv + dof];
      J(3 + r, i) = jacr[r * m->nv + dof];
    }
  }
  return J;
}

}  // namespace horti::sim
