#include "harness/control/planning_grid.h"

#include <algorithm>
#include <cmath>

namespace horti::control {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

// Distance (m) from p to a rectangle centred at c with half extents (hx, hy), rotated by yaw_deg;
// 0 inside.
double DistanceToRect(const Eigen::Vector2d& p, double cx, double cy, double hx, double hy,
                      double yaw_deg) {
  const double c = std::cos(yaw_deg * kDeg), s = std::sin(yaw_deg * kDeg);
  const double dx = p.x() - cx, dy = p.y() - cy;
  const double lx = c * dx + s * dy, ly = -s * dx + c * dy;
  return std::hypot(std::max(std::abs(lx) - hx, 0.0), std::max(std::abs(ly) - hy, 0.0));
}

bool NearStructure(const scenes::Scene& scene, const Eigen::Vector2d& p, double reach) {
  const scenes::Bounds& in = scene.metadata.interior;
  if (p.x() - reach < in.min_x || p.x() + reach > in.max_x || p.y() - reach < in.min_y ||
      p.y() + reach > in.max_y) {
    return true;
  }
  for (const scenes::WallSpec& w : scene.spec.walls) {
    if (DistanceToRect(p, w.x_m, w.y_m, w.length_m / 2, w.thickness_m / 2, w.yaw_deg) < reach) {
      return true;
    }
  }
  for (const scenes::TableSpec& t : scene.spec.tables) {
    if (DistanceToRect(p, t.x_m, t.y_m, t.length_m / 2, t.width_m / 2, t.yaw_deg) < reach) {
      return true;
    }
  }
  return false;
}

}  // namespace

perception::OccupancyGrid PlanningGrid(const perception::OccupancyGrid& inflated,
                                       const scenes::Scene& scene) {
  perception::OccupancyGrid grid = inflated;
  const double reach =
      std::hypot(scene.robot.chassis_length_m / 2, scene.robot.chassis_width_m / 2) +
      inflated.resolution_m * std::sqrt(0.5);
  for (int iy = 0; iy < grid.height; ++iy) {
    for (int ix = 0; ix < grid.width; ++ix) {
      if (grid.At(ix, iy) == perception::Cell::kFree &&
          NearStructure(scene, grid.CenterOf(ix, iy), reach)) {
        grid.Set(ix, iy, perception::Cell::kOccupied);
      }
    }
  }
  return grid;
}

}  // namespace horti::control
