#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace horti::control::internal {

using Joints = std::array<double, 6>;

struct JointPlanRequest {
  Joints start{}, goal{};
  Joints lower{}, upper{};  // joint limits (rad)
  // Whether the arm may rest at q, and move along the straight joint-space line from a to b.
  std::function<bool(const Joints& q)> state_valid;
  std::function<bool(const Joints& a, const Joints& b)> motion_valid;
  int iterations = 1000;  // RRT-Connect iterations before giving up
  int shortcut_attempts = 50;
  uint32_t seed = 1;
};

// Plans a path from start to goal (both valid) with OMPL's RRT-Connect in the six-dimensional
// joint space, then removes redundant waypoints and shortcuts it. Returns the waypoints from
// start to goal inclusive, each consecutive pair a valid motion; nullopt when none was found
// within the iteration budget. Deterministic: reseeds OMPL's process-wide seed generator first.
std::optional<std::vector<Joints>> PlanJointPath(const JointPlanRequest& request);

}  // namespace horti::control::internal
