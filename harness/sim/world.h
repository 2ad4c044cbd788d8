#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "scenes/scene.h"

struct mjModel_;
struct mjData_;

namespace horti::sim {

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

// The simulated greenhouse: a compiled MuJoCo model of a Scene plus its mutable state (robot base
// pose and arm joints). The robot moves kinematically: setters write joint positions and recompute
// kinematics; there is no dynamics stepping. Not thread-safe; one World per thread.
// The MuJoCo library version this build runs on ("2.2.2").
std::string MujocoVersion();

class World {
 public:
  // Compiles scene.mjcf. Throws InternalError with MuJoCo's message if it does not compile.
  explicit World(scenes::Scene scene);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const scenes::Scene& scene() const { return scene_; }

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

  // A scratch copy for planning and trial moves: its state equals this world's now, and nothing
  // done to it changes this world (its warnings are its own).
  World MakeScratch() const;
  // Sets this world's state to `other`'s (a world of the same scene, e.g. the source of a scratch
  // copy), so that every pose computed from it equals what `other` computes.
  void CopyStateFrom(const World& other);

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

  // Whether pose updates recompute only the robot (see Forward); true for every built scene.
  bool robot_only_kinematics() const { return robot_model_ != nullptr; }

  // Warnings MuJoCo raised since the last call (e.g. a buffer that overflowed), oldest first.
  std::vector<std::string> TakeWarnings();

  // Direct access for the sim adapter's own renderer and for control code that needs Jacobians.
  const mjModel_* model() const { return model_.get(); }
  mjData_* data() const { return data_.get(); }

 private:
  struct ModelDeleter {
    void operator()(mjModel_* m) const;
  };
  struct DataDeleter {
    void operator()(mjData_* d) const;
  };

  // Recomputes kinematics and camera poses. After the first full pass only the robot moves, so
  // its poses come from a robot-only model (the greenhouse's thousands of static geoms made
  // mj_kinematics the costliest part of every arm collision check).
  void Forward();
  void SetUpRobotKinematics();

  // Element id offsets from the robot-only model to the scene's (same order, names checked).
  struct RobotOffsets {
    int body = 0, joint = 0, geom = 0, site = 0, dof = 0;
  };

  scenes::Scene scene_;
  std::unique_ptr<mjModel_, ModelDeleter> model_;
  std::unique_ptr<mjData_, DataDeleter> data_;
  std::unique_ptr<mjModel_, ModelDeleter> robot_model_;  // null: full kinematics every time
  std::unique_ptr<mjData_, DataDeleter> robot_data_;
  RobotOffsets robot_offsets_;
  bool static_poses_done_ = false;
  std::vector<int> geom_semantics_;  // MuJoCo geom id -> index into scene_.metadata.geoms
  std::array<int, 3> base_qpos_{};
  std::array<int, 6> arm_qpos_{};
  std::array<int, 6> arm_joint_ids_{};
};

}  // namespace horti::sim
