#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "harness/sim/renderer.h"

namespace horti::perception {

// Back-projects pixel (u, v) (OpenCV convention, see sim::CameraIntrinsics) at `depth_m` metres
// along the optical axis into the world frame W, given the camera pose X_WC.
Eigen::Vector3d PixelToWorld(const sim::CameraIntrinsics& k, const Eigen::Isometry3d& X_WC,
                             double u, double v, double depth_m);

// Projects a world point into the image: (u, v, depth along the optical axis). nullopt when the
// point is not in front of the camera (depth <= 0). The pixel may lie outside the image.
std::optional<Eigen::Vector3d> WorldToPixel(const sim::CameraIntrinsics& k,
                                            const Eigen::Isometry3d& X_WC,
                                            const Eigen::Vector3d& p_W);

// The world point seen at integer pixel (u, v) of a frame with depth. Throws InputError naming the
// pixel when it lies outside the image or has no depth (nothing within range), or when the frame
// has no depth.
Eigen::Vector3d FramePixelToWorld(const sim::Frame& frame, int u, int v);

}  // namespace horti::perception
