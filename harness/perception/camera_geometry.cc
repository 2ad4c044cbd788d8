#include "harness/perception/camera_geometry.h"

#include "core/error.h"

namespace horti::perception {

Eigen::Vector3d PixelToWorld(const sim::CameraIntrinsics& k, const Eigen::Isometry3d& X_WC,
                             double u, double v, double depth_m) {
  const Eigen::Vector3d p_C((u - k.cx) / k.fx * depth_m, (v - k.cy) / k.fy * depth_m, depth_m);
  return X_WC * p_C;
}

std::optional<Eigen::Vector3d> WorldToPixel(const sim::CameraIntrinsics& k,
                                            const Eigen::Isometry3d& X_WC,
                                            const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_C = X_WC.inverse() * p_W;
  if (p_C.z() <= 1e-9) return std::nullopt;
  return Eigen::Vector3d(k.fx * p_C.x() / p_C.z() + k.cx, k.fy * p_C.y() / p_C.z() + k.cy, p_C.z());
}

Eigen::Vector3d FramePixelToWorld(const sim::Frame& frame, int u, int v) {
  const auto& k = frame.intrinsics;
  const std::string where = "(" + std::to_string(u) + ", " + std::to_string(v) + ")";
  if (u < 0 || v < 0 || u >= k.width || v >= k.height) {
    throw InputError("pixel", "",
                     where + " is outside the " + std::to_string(k.width) + "x" +
                         std::to_string(k.height) + " image of the " + frame.camera + " camera");
  }
  if (frame.depth_m.empty())
    throw InputError("pixel", "", "the " + frame.camera + " frame has no depth");
  const float d = frame.depth_m[static_cast<size_t>(v) * k.width + u];
  if (!(d > 0))
    throw InputError(
        "pixel", "",
        where + " of the " + frame.camera + " camera has no depth (nothing within range)");
  return PixelToWorld(k, frame.X_WC, u, v, d);
}

}  // namespace horti::perception
