#pragma once

#include <array>
#include <string>
#include <vector>

namespace horti::scenes {

// The mobile manipulator: a small field-robot base (about 0.5 m long) that moves kinematically in
// (x, y, yaw), a mast, and a 6-DoF arm (shoulder pan, shoulder lift, elbow, wrist pitch, wrist yaw,
// wrist roll) carrying an RGB-D camera at its tip. A second RGB-D camera looks forward from the
// base. Frames: base frame B at floor level under the chassis centre, x forward, z up.
struct RobotSpec {
  double chassis_length_m = 0.50;
  double chassis_width_m = 0.38;
  double chassis_top_m = 0.29;
  double front_camera_height_m = 0.50;
  double front_camera_fovy_deg = 55;
  // Downward tilt of the front camera: with 15 deg the floor is in view from 0.55 m ahead (where
  // short polar moves end) while a plant 2 m away is seen up to about 0.95 m.
  double front_camera_pitch_deg = 15;
  double tip_camera_fovy_deg = 60;
  double shoulder_height_m = 0.80;
  double mast_x_m = -0.12;
  double upper_arm_m = 0.60;
  double forearm_m = 0.55;
  double wrist_link_m = 0.08;
  double camera_offset_m = 0.06;
  // Joint limits (radians), in the order arm_j1..arm_j6.
  std::array<double, 6> lower = {-3.14159, -2.2, -2.8, -3.14159, -1.9, -3.14159};
  std::array<double, 6> upper = {3.14159, 2.2, 2.8, 3.14159, 1.9, 3.14159};
};

inline constexpr const char* kArmJointNames[6] = {"arm_j1", "arm_j2", "arm_j3",
                                                  "arm_j4", "arm_j5", "arm_j6"};

// A named arm configuration (joint angles in radians, arm_j1..arm_j6).
struct ArmConfiguration {
  std::string name;
  std::array<double, 6> joints{};
};

// `home`: folded over the base with the tip camera pointing down (required for driving).
// `scanning`: tip camera pointing forward at about 1.26 m, 0.33 m ahead of the chassis centre.
std::vector<ArmConfiguration> NamedArmConfigurations();

// Looks up a named configuration; throws InputError naming `source` and the value when unknown.
ArmConfiguration FindArmConfiguration(const std::string& name, const std::string& source);

// The robot's MJCF <body> element (indented by `indent` spaces). Geom names start with "robot/";
// cameras are "front" and "tip"; joints base_x, base_y, base_yaw, arm_j1..arm_j6.
std::string RobotMjcf(const RobotSpec& spec, int indent);

// Names of the robot's geoms in the order RobotMjcf() writes them.
std::vector<std::string> RobotGeomNames();

}  // namespace horti::scenes
