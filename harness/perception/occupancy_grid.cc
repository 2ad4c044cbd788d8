#include "harness/perception/occupancy_grid.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace horti::perception {

std::pair<int, int> OccupancyGrid::CellOf(double x_m, double y_m) const {
  return {static_cast<int>(std::floor((x_m - origin_x_m) / resolution_m)),
          static_cast<int>(std::floor((y_m - origin_y_m) / resolution_m))};
}

Eigen::Vector2d OccupancyGrid::CenterOf(int ix, int iy) const {
  return {origin_x_m + (ix + 0.5) * resolution_m, origin_y_m + (iy + 0.5) * resolution_m};
}

Cell OccupancyGrid::AtWorld(double x_m, double y_m) const {
  const auto [ix, iy] = CellOf(x_m, y_m);
  return InBounds(ix, iy) ? At(ix, iy) : Cell::kUnknown;
}

int OccupancyGrid::Count(Cell c) const {
  return static_cast<int>(std::count(cells.begin(), cells.end(), c));
}

OccupancyGrid MakeGrid(double origin_x_m, double origin_y_m, int width, int height,
                       double resolution_m, Cell fill) {
  HORTI_CHECK(width > 0 && height > 0 && resolution_m > 0, "empty grid");
  OccupancyGrid g;
  g.resolution_m = resolution_m;
  g.origin_x_m = origin_x_m;
  g.origin_y_m = origin_y_m;
  g.width = width;
  g.height = height;
  g.cells.assign(static_cast<size_t>(width) * height, fill);
  return g;
}

OccupancyGrid Inflate(const OccupancyGrid& grid, double radius_m) {
  OccupancyGrid out = grid;
  const int r = static_cast<int>(std::ceil(radius_m / grid.resolution_m));
  std::vector<std::pair<int, int>> disc;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (std::hypot(dx, dy) * grid.resolution_m <= radius_m + 1e-9) disc.emplace_back(dx, dy);
  for (int iy = 0; iy < grid.height; ++iy) {
    for (int ix = 0; ix < grid.width; ++ix) {
      if (grid.At(ix, iy) != Cell::kOccupied) continue;
      for (const auto& [dx, dy] : disc) {
        const int x = ix + dx, y = iy + dy;
        if (out.InBounds(x, y) && out.At(x, y) == Cell::kFree) out.Set(x, y, Cell::kOccupied);
      }
    }
  }
  return out;
}

}  // namespace horti::perception
