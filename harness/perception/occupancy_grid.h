#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

namespace horti::perception {

enum class Cell : uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

// A top-down 2D grid over the world's x-y plane. Cell (ix, iy) covers
// [origin_x + ix * res, origin_x + (ix + 1) * res) x [origin_y + iy * res, ...). Row-major by iy.
struct OccupancyGrid {
  double resolution_m = 0.05;
  double origin_x_m = 0, origin_y_m = 0;
  int width = 0, height = 0;
  std::vector<Cell> cells;

  bool InBounds(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width && iy < height; }
  Cell At(int ix, int iy) const { return cells[static_cast<size_t>(iy) * width + ix]; }
  void Set(int ix, int iy, Cell c) { cells[static_cast<size_t>(iy) * width + ix] = c; }
  // The cell containing a world point (may be out of bounds).
  std::pair<int, int> CellOf(double x_m, double y_m) const;
  Eigen::Vector2d CenterOf(int ix, int iy) const;
  // The cell at a world point; kUnknown outside the grid.
  Cell AtWorld(double x_m, double y_m) const;
  double max_x_m() const { return origin_x_m + width * resolution_m; }
  double max_y_m() const { return origin_y_m + height * resolution_m; }
  int Count(Cell c) const;
};

// A grid of `width` x `height` cells, all `fill`.
OccupancyGrid MakeGrid(double origin_x_m, double origin_y_m, int width, int height,
                       double resolution_m, Cell fill);

// Occupied cells dilated by a disc of `radius_m` (the robot's footprint radius), for planning: a
// free cell of the result is a position the robot's centre can take. Unknown cells stay unknown.
OccupancyGrid Inflate(const OccupancyGrid& grid, double radius_m);

}  // namespace horti::perception
