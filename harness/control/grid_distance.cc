#include "harness/control/grid_distance.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

#include "core/error.h"
#include "harness/control/navigation.h"

namespace horti::control {
namespace {

using perception::Cell;

struct Offset {
  int dx, dy;
};

// The 32 primitive offsets with |dx|, |dy| <= 3, in a fixed order: every offset's reverse is 16
// entries after it.
constexpr Offset kOffsets[32] = {
    {1, 0},   {0, 1},   {1, 1},   {-1, 1}, {2, 1},   {1, 2},   {-1, 2}, {-2, 1},
    {3, 1},   {1, 3},   {-1, 3},  {-3, 1}, {3, 2},   {2, 3},   {-2, 3}, {-3, 2},
    {-1, 0},  {0, -1},  {-1, -1}, {1, -1}, {-2, -1}, {-1, -2}, {1, -2}, {2, -1},
    {-3, -1}, {-1, -3}, {1, -3},  {3, -1}, {-3, -2}, {-2, -3}, {2, -3}, {3, -2},
};
constexpr int kReach = 3;  // the largest |dx| or |dy|

}  // namespace

GridDistance::GridDistance(const perception::OccupancyGrid& grid, int subdivision)
    : grid_(grid), subdivision_(subdivision) {
  HORTI_CHECK(subdivision >= 1, "GridDistance: subdivision must be >= 1");
  width_ = grid.width * subdivision;
  height_ = grid.height * subdivision;
  free_.assign(static_cast<size_t>(width_) * height_, 0);
  for (int j = 0; j < height_; ++j) {
    for (int i = 0; i < width_; ++i) {
      free_[static_cast<size_t>(j) * width_ + i] =
          grid.At(i / subdivision, j / subdivision) == Cell::kFree;
    }
  }
  edges_.assign(free_.size(), 0);
  // Each edge is walked once, from the node whose offset is among the first 16, and both of its
  // ends get the bit.
  for (int j = 0; j < height_; ++j) {
    for (int i = 0; i < width_; ++i) {
      const int node = j * width_ + i;
      if (!free_[static_cast<size_t>(node)]) continue;
      for (int k = 0; k < 16; ++k) {
        const int ni = i + kOffsets[k].dx, nj = j + kOffsets[k].dy;
        if (ni < 0 || nj < 0 || ni >= width_ || nj >= height_) continue;
        const int other = nj * width_ + ni;
        if (!free_[static_cast<size_t>(other)]) continue;
        if (!SegmentIsFree(grid_, NodePoint(node), NodePoint(other))) continue;
        edges_[static_cast<size_t>(node)] |= 1u << k;
        edges_[static_cast<size_t>(other)] |= 1u << (k + 16);
      }
    }
  }
}

Eigen::Vector2d GridDistance::NodePoint(int node) const {
  const double h = grid_.resolution_m / subdivision_;
  return {grid_.origin_x_m + (node % width_ + 0.5) * h,
          grid_.origin_y_m + (node / width_ + 0.5) * h};
}

std::vector<double> GridDistance::FieldFrom(const std::vector<Seed>& seeds, double limit_m,
                                            bool* truncated) const {
  if (truncated != nullptr) *truncated = false;
  const double inf = std::numeric_limits<double>::infinity();
  const double h = grid_.resolution_m / subdivision_;
  double step_m[32];
  int step_node[32];
  for (int k = 0; k < 32; ++k) {
    step_m[k] = std::hypot(kOffsets[k].dx, kOffsets[k].dy) * h;
    step_node[k] = kOffsets[k].dy * width_ + kOffsets[k].dx;
  }
  std::vector<double> dist(free_.size(), inf);
  // (distance, node): ties pop by node index, so the order of work never depends on the heap.
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  for (const Seed& s : seeds) {
    if (s.node < 0 || s.node >= node_count() || !NodeFree(s.node)) continue;
    if (s.distance_m < dist[static_cast<size_t>(s.node)]) {
      dist[static_cast<size_t>(s.node)] = s.distance_m;
      open.emplace(s.distance_m, s.node);
    }
  }
  std::vector<uint8_t> done(free_.size(), 0);
  while (!open.empty()) {
    const auto [d, node] = open.top();
    open.pop();
    if (done[static_cast<size_t>(node)]) continue;
    if (d > limit_m) {
      if (truncated != nullptr) *truncated = true;
      break;
    }
    done[static_cast<size_t>(node)] = 1;
    for (uint32_t bits = edges_[static_cast<size_t>(node)]; bits != 0; bits &= bits - 1) {
      const int k = __builtin_ctz(bits);
      const int other = node + step_node[k];
      const double nd = d + step_m[k];
      if (nd < dist[static_cast<size_t>(other)]) {
        dist[static_cast<size_t>(other)] = nd;
        open.emplace(nd, other);
      }
    }
  }
  // Past the limit: what was queued but not settled is not a shortest distance.
  for (size_t n = 0; n < dist.size(); ++n) {
    if (!done[n]) dist[n] = inf;
  }
  return dist;
}

std::vector<GridDistance::Seed> GridDistance::SeedsAt(const Eigen::Vector2d& p) const {
  std::vector<Seed> seeds;
  if (grid_.AtWorld(p.x(), p.y()) != Cell::kFree) return seeds;
  const double h = grid_.resolution_m / subdivision_;
  const int ci = static_cast<int>(std::floor((p.x() - grid_.origin_x_m) / h));
  const int cj = static_cast<int>(std::floor((p.y() - grid_.origin_y_m) / h));
  for (int j = cj - kReach; j <= cj + kReach; ++j) {
    for (int i = ci - kReach; i <= ci + kReach; ++i) {
      if (i < 0 || j < 0 || i >= width_ || j >= height_) continue;
      const int node = j * width_ + i;
      if (!NodeFree(node)) continue;
      const Eigen::Vector2d q = NodePoint(node);
      if (!SegmentIsFree(grid_, p, q)) continue;
      seeds.push_back({node, (q - p).norm()});
    }
  }
  return seeds;
}

double GridDistance::DistanceTo(const std::vector<double>& field, const Eigen::Vector2d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Seed& s : SeedsAt(p)) {
    best = std::min(best, field[static_cast<size_t>(s.node)] + s.distance_m);
  }
  return best;
}

std::vector<int> GridDistance::NodesWithin(const Eigen::Vector2d& c, double radius_m) const {
  std::vector<int> nodes;
  const double h = grid_.resolution_m / subdivision_;
  const int i0 =
      std::max(0, static_cast<int>(std::floor((c.x() - radius_m - grid_.origin_x_m) / h)));
  const int j0 =
      std::max(0, static_cast<int>(std::floor((c.y() - radius_m - grid_.origin_y_m) / h)));
  const int i1 =
      std::min(width_ - 1, static_cast<int>(std::floor((c.x() + radius_m - grid_.origin_x_m) / h)));
  const int j1 = std::min(height_ - 1,
                          static_cast<int>(std::floor((c.y() + radius_m - grid_.origin_y_m) / h)));
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const int node = j * width_ + i;
      if (NodeFree(node) && (NodePoint(node) - c).norm() <= radius_m) nodes.push_back(node);
    }
  }
  return nodes;
}

double GridDistance::Between(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  if (grid_.AtWorld(a.x(), a.y()) != Cell::kFree || grid_.AtWorld(b.x(), b.y()) != Cell::kFree) {
    return std::numeric_limits<double>::infinity();
  }
  if (SegmentIsFree(grid_, a, b)) return (b - a).norm();
  return DistanceTo(FieldFrom(SeedsAt(a)), b);
}

}  // namespace horti::control
