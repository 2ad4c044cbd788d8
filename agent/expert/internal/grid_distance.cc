#include "agent/expert/internal/grid_distance.h"

#include <cmath>
#include <functional>
#include <queue>

#include "agent/expert/internal/geometry.h"

namespace horti::expert::internal {
namespace {

using perception::Cell;
using perception::OccupancyGrid;

struct GridMove {
  int dx, dy;
  float cost;
};

// 8-connected moves plus knight moves: grid paths then stay within 3% of straight-line lengths,
// which is what the base planner's shortcut and smoothed paths approach.
const std::vector<GridMove>& GridMoves() {
  static const auto* moves = [] {
    auto* m = new std::vector<GridMove>;
    for (int dx = -2; dx <= 2; ++dx) {
      for (int dy = -2; dy <= 2; ++dy) {
        const int a = std::abs(dx), b = std::abs(dy);
        if ((a == 0 && b == 0) || (a == 2 && b != 1) || (b == 2 && a != 1)) continue;
        m->push_back({dx, dy, static_cast<float>(std::hypot(dx, dy))});
      }
    }
    return m;
  }();
  return *moves;
}

int Sign(int v) { return (v > 0) - (v < 0); }

// A move may not cut an occupied corner: the cells the straight segment passes through must be
// free.
bool MoveAllowed(const OccupancyGrid& g, int x, int y, const GridMove& m) {
  if (!IsFree(g, x + m.dx, y + m.dy)) return false;
  const int a = std::abs(m.dx), b = std::abs(m.dy);
  if (a == 1 && b == 1) return IsFree(g, x + m.dx, y) && IsFree(g, x, y + m.dy);
  if (a == 2) return IsFree(g, x + Sign(m.dx), y) && IsFree(g, x + Sign(m.dx), y + m.dy);
  if (b == 2) return IsFree(g, x, y + Sign(m.dy)) && IsFree(g, x + m.dx, y + Sign(m.dy));
  return true;
}

}  // namespace

bool IsFree(const OccupancyGrid& g, int x, int y) {
  return g.InBounds(x, y) && g.At(x, y) == Cell::kFree;
}

std::vector<std::pair<int, float>> SeedsAt(const OccupancyGrid& g, const Eigen::Vector2d& p) {
  const auto [ix, iy] = g.CellOf(p.x(), p.y());
  if (IsFree(g, ix, iy)) return {{iy * g.width + ix, 0.0f}};
  std::vector<std::pair<int, float>> seeds;
  const int r = static_cast<int>(std::ceil(0.3 / g.resolution_m));
  for (int y = iy - r; y <= iy + r; ++y) {
    for (int x = ix - r; x <= ix + r; ++x) {
      if (!IsFree(g, x, y)) continue;
      const double d = (g.CenterOf(x, y) - p).norm();
      if (d <= 0.3) seeds.push_back({y * g.width + x, static_cast<float>(d)});
    }
  }
  return seeds;
}

std::vector<float> DistanceField(const OccupancyGrid& g,
                                 const std::vector<std::pair<int, float>>& seeds, float bound_m) {
  std::vector<float> dist(g.cells.size(), kInf);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (const auto& [cell, d] : seeds) {
    if (d < dist[cell]) {
      dist[cell] = d;
      queue.push({d, cell});
    }
  }
  const float res = static_cast<float>(g.resolution_m);
  while (!queue.empty()) {
    const auto [d, cell] = queue.top();
    queue.pop();
    if (d > dist[cell]) continue;
    const int x = cell % g.width, y = cell / g.width;
    for (const GridMove& m : GridMoves()) {
      const float nd = d + m.cost * res;
      if (nd > bound_m) continue;
      const int n = (y + m.dy) * g.width + (x + m.dx);
      if (!MoveAllowed(g, x, y, m) || nd >= dist[n]) continue;
      dist[n] = nd;
      queue.push({nd, n});
    }
  }
  return dist;
}

}  // namespace horti::expert::internal
