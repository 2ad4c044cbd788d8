#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "core/text_format.h"
#include "harness/tools/tool_schema.h"

// Geometry and robot constants the expert's plans share (the robot's arm and tools, measured).
namespace horti::expert::internal {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kTipStepM = tools::kTipStepM;  // move_tip_camera's fixed step

// The scanning configuration's tip camera, in the base frame: this far ahead of the base centre,
// looking along the heading (measured on the robot model; refreshed whenever the arm is seen in
// that configuration).
constexpr double kScanningForwardM = 0.265;
constexpr double kMaxLateralM = 0.42;
constexpr double kMinCameraHeightM = 0.18, kMaxCameraHeightM = 1.6;

inline std::string Num(double v, int digits = 2) { return FormatNumber(v, digits); }

// A floor point in whole millimetres, as navigate_to_map_point is sent it.
inline Eigen::Vector2d RoundMm(const Eigen::Vector2d& p) {
  return {std::round(p.x() * 1000) / 1000, std::round(p.y() * 1000) / 1000};
}

inline double BearingDeg(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(to.y() - from.y(), to.x() - from.x()) / kDeg;
}

// How far sideways from the base's axis the tip camera must go to come down to height `h_m` from
// the scanning pose in one move: lower poses straight ahead would swing the forearm into the
// base's front camera (measured on the arm, with margin).
inline double MinLateral(double h_m) {
  if (h_m >= 0.95) return 0.0;
  if (h_m >= 0.35) return 0.22;
  if (h_m >= 0.25) return 0.28;
  return 0.32;
}

// The optical frame of a tip camera looking horizontally along heading `yaw_deg`.
inline Eigen::Matrix3d HorizontalCamera(double yaw_deg) {
  const double c = std::cos(yaw_deg * kDeg), s = std::sin(yaw_deg * kDeg);
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(s, -c, 0);  // image right
  R.col(1) = Eigen::Vector3d(0, 0, -1);  // image down
  R.col(2) = Eigen::Vector3d(c, s, 0);   // forward
  return R;
}

}  // namespace horti::expert::internal
