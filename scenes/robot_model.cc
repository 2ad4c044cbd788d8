#include "scenes/robot_model.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "scenes/internal/mjcf_number.h"

namespace horti::scenes {
namespace {

using internal::kDeg;
using internal::N;

}  // namespace

std::vector<ArmConfiguration> NamedArmConfigurations() {
  return {
      {"home", {0, -50 * kDeg, 140 * kDeg, 90 * kDeg, 0, 0}},
      {"scanning", {0, -40 * kDeg, 130 * kDeg, 0, 0, 0}},
  };
}

ArmConfiguration FindArmConfiguration(const std::string& name, const std::string& source) {
  for (const ArmConfiguration& c : NamedArmConfigurations()) {
    if (c.name == name) return c;
  }
  throw InputError(source, "arm",
                   "unknown arm configuration '" + name + "' (known: home, scanning)");
}

std::vector<std::string> RobotGeomNames() {
  return {"robot/chassis",           "robot/deck",     "robot/wheel_fl",  "robot/wheel_fr",
          "robot/wheel_rl",          "robot/wheel_rr", "robot/mast",      "robot/front_camera",
          "robot/front_camera_post", "robot/shoulder", "robot/upper_arm", "robot/elbow",
          "robot/forearm",           "robot/wrist1",   "robot/wrist2",    "robot/tip_camera"};
}

std::string RobotMjcf(const RobotSpec& s, int indent) {
  std::ostringstream o;
  auto pad = [&](int level) { return std::string(indent + 2 * level, ' '); };
  const double half_l = s.chassis_length_m / 2, half_w = s.chassis_width_m / 2;
  const double wheel_r = 0.10;
  const double chassis_half_h = (s.chassis_top_m - 0.08) / 2;
  o << pad(0) << "<body name=\"robot\">\n";
  o << pad(1) << "<joint name=\"base_x\" type=\"slide\" axis=\"1 0 0\"/>\n";
  o << pad(1) << "<joint name=\"base_y\" type=\"slide\" axis=\"0 1 0\"/>\n";
  o << pad(1) << "<joint name=\"base_yaw\" type=\"hinge\" axis=\"0 0 1\"/>\n";
  o << pad(1) << "<geom name=\"robot/chassis\" type=\"box\" size=\"" << N(half_l) << " "
    << N(half_w - 0.05) << " " << N(chassis_half_h) << "\" pos=\"0 0 " << N(0.08 + chassis_half_h)
    << "\" material=\"robot\"/>\n";
  o << pad(1) << "<geom name=\"robot/deck\" type=\"box\" size=\"" << N(half_l - 0.02) << " "
    << N(half_w - 0.07) << " 0.01\" pos=\"0 0 " << N(s.chassis_top_m)
    << "\" material=\"robot_dark\"/>\n";
  const char* wheels[4] = {"robot/wheel_fl", "robot/wheel_fr", "robot/wheel_rl", "robot/wheel_rr"};
  for (int i = 0; i < 4; ++i) {
    const double x = (i < 2 ? 1 : -1) * (half_l - 0.1);
    const double y = (i % 2 == 0 ? 1 : -1) * (half_w - 0.02);
    o << pad(1) << "<geom name=\"" << wheels[i] << "\" type=\"cylinder\" size=\"" << N(wheel_r)
      << " 0.03\" pos=\"" << N(x) << " " << N(y) << " " << N(wheel_r)
      << "\" euler=\"1.5708 0 0\" material=\"tyre\"/>\n";
  }
  const double mast_bottom = s.chassis_top_m, mast_top = s.shoulder_height_m - 0.04;
  o << pad(1) << "<geom name=\"robot/mast\" type=\"box\" size=\"0.05 0.05 "
    << N((mast_top - mast_bottom) / 2) << "\" pos=\"" << N(s.mast_x_m) << " 0 "
    << N((mast_top + mast_bottom) / 2) << "\" material=\"robot_dark\"/>\n";
  // Front RGB-D camera: MuJoCo cameras look along their -z axis with +y up; here they look along
  // +x.
  const double cam_x = half_l + 0.02;
  // Image up (the camera's y axis) tilted forward by the pitch: the view tilts down by as much.
  const double pitch = s.front_camera_pitch_deg * kDeg;
  o << pad(1) << "<geom name=\"robot/front_camera\" type=\"box\" size=\"0.02 0.06 0.015\" pos=\""
    << N(cam_x - 0.02) << " 0 " << N(s.front_camera_height_m) << "\" material=\"robot_dark\"/>\n";
  o << pad(1) << "<geom name=\"robot/front_camera_post\" type=\"cylinder\" size=\"0.012 "
    << N((s.front_camera_height_m - s.chassis_top_m) / 2) << "\" pos=\"" << N(cam_x - 0.04) << " 0 "
    << N((s.front_camera_height_m + s.chassis_top_m) / 2) << "\" material=\"robot_dark\"/>\n";
  o << pad(1) << "<camera name=\"front\" pos=\"" << N(cam_x + 0.001) << " 0 "
    << N(s.front_camera_height_m) << "\" xyaxes=\"0 -1 0 " << N(std::sin(pitch)) << " 0 "
    << N(std::cos(pitch)) << "\" fovy=\"" << N(s.front_camera_fovy_deg) << "\"/>\n";
  auto joint = [&](int level, int j, const char* axis) {
    o << pad(level) << "<joint name=\"" << kArmJointNames[j] << "\" type=\"hinge\" axis=\"" << axis
      << "\" range=\"" << N(s.lower[j]) << " " << N(s.upper[j]) << "\"/>\n";
  };
  o << pad(1) << "<body name=\"arm_base\" pos=\"" << N(s.mast_x_m) << " 0 "
    << N(s.shoulder_height_m) << "\">\n";
  joint(2, 0, "0 0 1");
  o << pad(2)
    << "<geom name=\"robot/shoulder\" type=\"cylinder\" size=\"0.06 0.05\" euler=\"1.5708 0 0\" "
       "material=\"arm_joint\"/>\n";
  o << pad(2) << "<body name=\"arm_upper\">\n";
  joint(3, 1, "0 1 0");
  o << pad(3)
    << "<geom name=\"robot/upper_arm\" type=\"capsule\" size=\"0.04\" fromto=\"0 0 0.02 0 0 "
    << N(s.upper_arm_m - 0.02) << "\" material=\"arm\"/>\n";
  o << pad(3) << "<body name=\"arm_fore\" pos=\"0 0 " << N(s.upper_arm_m) << "\">\n";
  joint(4, 2, "0 1 0");
  o << pad(4)
    << "<geom name=\"robot/elbow\" type=\"cylinder\" size=\"0.05 0.045\" euler=\"1.5708 0 0\" "
       "material=\"arm_joint\"/>\n";
  o << pad(4)
    << "<geom name=\"robot/forearm\" type=\"capsule\" size=\"0.032\" fromto=\"0 0 0.02 0 0 "
    << N(s.forearm_m - 0.02) << "\" material=\"arm\"/>\n";
  o << pad(4) << "<body name=\"arm_wrist1\" pos=\"0 0 " << N(s.forearm_m) << "\">\n";
  joint(5, 3, "0 1 0");
  o << pad(5) << "<geom name=\"robot/wrist1\" type=\"cylinder\" size=\"0.035 "
    << N(s.wrist_link_m / 2) << "\" pos=\"0 0 " << N(s.wrist_link_m / 2)
    << "\" material=\"arm_joint\"/>\n";
  o << pad(5) << "<body name=\"arm_wrist2\" pos=\"0 0 " << N(s.wrist_link_m) << "\">\n";
  joint(6, 4, "1 0 0");
  o << pad(6) << "<geom name=\"robot/wrist2\" type=\"cylinder\" size=\"0.03 "
    << N(s.wrist_link_m / 2) << "\" pos=\"0 0 " << N(s.wrist_link_m / 2)
    << "\" material=\"arm\"/>\n";
  o << pad(6) << "<body name=\"arm_tip\" pos=\"0 0 " << N(s.wrist_link_m) << "\">\n";
  joint(7, 5, "0 0 1");
  o << pad(7) << "<geom name=\"robot/tip_camera\" type=\"box\" size=\"0.045 0.025 "
    << N(s.camera_offset_m / 2) << "\" pos=\"0 0 " << N(s.camera_offset_m / 2)
    << "\" material=\"robot_dark\"/>\n";
  // Looks along the tip body's +z; image up is the body's -x (world up when the arm points
  // forward).
  o << pad(7) << "<camera name=\"tip\" pos=\"0 0 " << N(s.camera_offset_m + 0.001)
    << "\" xyaxes=\"0 -1 0 -1 0 0\" fovy=\"" << N(s.tip_camera_fovy_deg) << "\"/>\n";
  o << pad(7) << "<site name=\"tip_camera\" pos=\"0 0 " << N(s.camera_offset_m)
    << "\" size=\"0.005\"/>\n";
  for (int level = 6; level >= 1; --level) o << pad(level) << "</body>\n";
  o << pad(0) << "</body>\n";
  return o.str();
}

}  // namespace horti::scenes
