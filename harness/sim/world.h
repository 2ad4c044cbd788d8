#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scenes/scene.h"

struct mjModel_;
struct mjData_;

namespace horti::sim {

namespace internal {
struct RawAccess;
}  // namespace internal

// Planar pose of the robot base in the world: position (m) and heading (degrees, 0 = +x/east,
// counter-clockwise positive).
struct BasePose {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

// The robot's exact joint positions (base x, y in m and yaw in rad; the arm's six in rad), to put
// a robot back bit for bit (a pose in degrees and back would not be).
struct RobotState {
  std::array<double, 3> base{};
  std::array<double, 6> arm{};
};

// The shape of a geom (MuJoCo's geom types, named here so that no other module sees mjtGeom).
enum class GeomShape { kPlane, kSphere, kEllipsoid, kCapsule, kCylinder, kBox, kMesh, kOther };

// The first geom a ray meets. `distance` is in units of the ray's direction vector (the hit point
// is from + distance * direction), as MuJoCo reports it.
struct RayHit {
  double distance = 0;
  int geom_id = -1;
};

// The axis-aligned box around a mesh's vertices, in the mesh's own (the geom's) frame.
struct MeshBox {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
};

// A mesh geom's triangles in the geom's frame (vertices as MuJoCo stores them, widened to double).
struct MeshTriangles {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> faces;  // indices into vertices
};

// Joint limits (rad) of arm_j1..arm_j6.
struct ArmJointLimits {
  std::array<double, 6> lower{}, upper{};
};

// The MuJoCo library version this build runs on ("2.2.2").
std::string MujocoVersion();

// The simulated greenhouse: a compiled MuJoCo model of a Scene plus its mutable state (robot base
// pose and arm joints). The robot moves kinematically: setters write joint positions and recompute
// kinematics; there is no dynamics stepping. Not thread-safe; one World per thread.
//
// The Scene and the compiled models are immutable once built and are shared by a world and its
// scratch copies (MakeScratch); each copy owns only its mutable state (MuJoCo data: joints,
// kinematics, camera poses, warning counters). Every query below reads that state, so a scratch
// copy answers exactly what its source would in the same state.

class World {
 public:
  // Compiles scene.mjcf. Throws InternalError with MuJoCo's message if it does not compile.
  explicit World(scenes::Scene scene);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // A scratch copy: shares this world's Scene and compiled models, owns a copy of its current
  // state (bit for bit: joints, kinematics, camera and geom poses). Moving it leaves this world
  // unchanged. Cheap next to building a World (no compilation; one MuJoCo data copy).
  World MakeScratch() const;
  // Makes this world's state equal `other`'s, bit for bit (the cheap resync of a scratch copy).
  // Precondition (checked): both share one compiled model (one is a scratch copy of the other, or
  // both of a third). This world's pending warnings stay its own.
  void CopyStateFrom(const World& other);
  // Whether `other` shares this world's compiled model.
  bool SharesModelWith(const World& other) const { return model_ == other.model_; }

  const scenes::Scene& scene() const { return *scene_; }

  void SetBasePose(const BasePose& pose);
  BasePose base_pose() const;

  // Joint angles (rad) for arm_j1..arm_j6, clamped to the joint limits.
  void SetArmJoints(const std::array<double, 6>& q);
  std::array<double, 6> arm_joints() const;
  // Sets a named configuration ("home", "scanning"); throws InputError for an unknown name.
  void SetArmConfiguration(const std::string& name);

  RobotState robot_state() const;
  // Sets the robot's joints exactly (no clamping) and recomputes kinematics.
  void SetRobotState(const RobotState& state);

  // Semantics of a MuJoCo geom id (every geom has some). Precondition: 0 <= geom_id < geom_count().
  const scenes::GeomInfo& GeomSemantics(int geom_id) const;
  int geom_count() const;
  // MuJoCo id of a named geom or camera, -1 when absent.
  int GeomId(const std::string& name) const;
  int CameraId(const std::string& name) const;

  // World pose of a MuJoCo camera in its OpenCV optical frame C (x right, y down, z forward).
  Eigen::Isometry3d CameraPose(int camera_id) const;
  // Vertical field of view of a camera (degrees).
  double CameraFovyDeg(int camera_id) const;

  // Geoms (precondition for each, checked: 0 <= geom_id < geom_count()). Model properties:
  std::string GeomName(int geom_id) const;  // "" for an unnamed geom
  GeomShape geom_shape(int geom_id) const;
  Eigen::Vector3d GeomSize(int geom_id) const;   // MuJoCo's size[3] (half extents, radius, ...)
  double GeomBoundingRadius(int geom_id) const;  // of the sphere around the geom (geom_rbound)
  int GeomGroup(int geom_id) const;              // MuJoCo's visual group
  float GeomAlpha(int geom_id) const;            // rgba[3]
  int GeomBodyId(int geom_id) const;
  // The vertex box and the triangles of a mesh geom (precondition: geom_shape() == kMesh).
  MeshBox GeomMeshBox(int geom_id) const;
  MeshTriangles GeomMesh(int geom_id) const;
  // State: world position and rotation of the geom's frame now.
  Eigen::Vector3d GeomPosition(int geom_id) const;
  Eigen::Matrix3d GeomRotation(int geom_id) const;
  Eigen::Isometry3d GeomPose(int geom_id) const;

  // Ray queries against the scene in its current state. CastRay: the first geom of a visible group
  // (0-5) hit by the ray from `from` along `direction`, static and moving geoms alike (MuJoCo's
  // mj_ray with no group filter, flg_static = 1, no body excluded); nullopt when it hits nothing.
  std::optional<RayHit> CastRay(const Eigen::Vector3d& from,
                                const Eigen::Vector3d& direction) const;
  // The distance along the ray to one geom (mj_rayMesh for a mesh, mju_rayGeom otherwise), in
  // units of `direction`; nullopt when the ray misses it.
  std::optional<double> RayDistanceToGeom(int geom_id, const Eigen::Vector3d& from,
                                          const Eigen::Vector3d& direction) const;

  // Bodies and sites by MuJoCo id (-1 when absent), and their world poses now.
  int BodyId(const std::string& name) const;
  int SiteId(const std::string& name) const;
  Eigen::Isometry3d BodyPose(int body_id) const;
  Eigen::Vector3d SitePosition(int site_id) const;
  Eigen::Matrix3d SiteRotation(int site_id) const;

  ArmJointLimits arm_joint_limits() const;
  // The Jacobian of a site's frame with respect to arm_j1..arm_j6 at the current state: rows 0-2
  // map joint velocities to the site's linear velocity, rows 3-5 to its angular velocity (world
  // frame), as mj_jacSite computes them.
  Eigen::Matrix<double, 6, 6> ArmSiteJacobian(int site_id) const;

  // Whether pose updates recompute only the robot (see Forward); true for every built scene.
  bool robot_only_kinematics() const { return robot_model_ != nullptr; }

  // Warnings MuJoCo raised since the last call (e.g. a buffer that overflowed), oldest first:
  // those raised by this world's own MuJoCo calls (so a scratch copy's warnings are not its
  // source's), then those raised on this thread outside any world's calls (the renderer's).
  std::vector<std::string> TakeWarnings();

 private:
  friend struct internal::RawAccess;

  struct DataDeleter {
    void operator()(mjData_* d) const;
  };

  World() = default;  // for MakeScratch

  // Recomputes kinematics and camera poses. After the first full pass only the robot moves, so
  // its poses come from a robot-only model (the greenhouse's thousands of static geoms made
  // mj_kinematics the costliest part of every arm collision check).
  void Forward();
  void SetUpRobotKinematics();

  // Element id offsets from the robot-only model to the scene's (same order, names checked).
  struct RobotOffsets {
    int body = 0, joint = 0, geom = 0, site = 0, dof = 0;
  };

  // Runs fn(arg) under the MuJoCo guard and keeps the warnings it raised as this world's own.
  void GuardedCall(void (*fn)(void*), void* arg, const char* what);

  // Immutable after construction, so shared (std::shared_ptr<const ...>) by a world and its scratch
  // copies: a copy costs no compilation, and the model outlives whichever world goes first.
  // Nothing mutates a compiled mjModel after World's constructor (kinematics, ray casts and the
  // renderer take it const; segmentation colours live in the renderer's mjvScene, not the model).
  std::shared_ptr<const scenes::Scene> scene_;
  std::shared_ptr<const mjModel_> model_;
  std::shared_ptr<const mjModel_> robot_model_;             // null: full kinematics every time
  std::shared_ptr<const std::vector<int>> geom_semantics_;  // geom id -> scene metadata index
  // Mutable state, owned by each world.
  std::unique_ptr<mjData_, DataDeleter> data_;
  std::unique_ptr<mjData_, DataDeleter> robot_data_;
  bool static_poses_done_ = false;
  std::vector<std::string> warnings_;  // raised by this world's calls, not yet taken
  // Ids, fixed by the model.
  RobotOffsets robot_offsets_;
  std::array<int, 3> base_qpos_{};
  std::array<int, 6> arm_qpos_{};
  std::array<int, 6> arm_joint_ids_{};
};

}  // namespace horti::sim
