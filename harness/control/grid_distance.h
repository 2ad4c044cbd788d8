#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "harness/perception/occupancy_grid.h"

namespace horti::control {

// Shortest collision-free path lengths for the robot's centre over a planning grid (only kFree
// cells are free, as for PlanPath): the yardstick that planned paths and SPL are measured
// against, not a planner.
//
// Dijkstra over a lattice `subdivision` times finer than the grid (nodes at the centres of the
// sub-cells of every free cell), each node joined to the nodes at the 32 offsets (a, b) with
// |a|, |b| <= 3 and gcd(a, b) = 1 whenever the straight segment between them crosses only free
// cells (SegmentIsFree, exact). On this lattice a straight line in open space is overestimated by
// at most 1 / cos(9.2 deg) - 1 = 1.3%, and a path around an obstacle passes within
// resolution / (2 subdivision) of its corners. Distances are exact on that graph; points off the
// lattice join it through the nodes near them that they see.
//
// Immutable after construction; copies the grid. Deterministic.
class GridDistance {
 public:
  // A lattice node with a distance from the seeds (m).
  struct Seed {
    int node = -1;
    double distance_m = 0;
  };

  // Builds the lattice and its edges (a few SegmentIsFree walks per node). HORTI_CHECKs
  // subdivision >= 1.
  explicit GridDistance(const perception::OccupancyGrid& grid, int subdivision = 2);

  const perception::OccupancyGrid& grid() const { return grid_; }
  int subdivision() const { return subdivision_; }
  int node_count() const { return width_ * height_; }
  // The node's point (world x-y, m) and whether its cell is free.
  Eigen::Vector2d NodePoint(int node) const;
  bool NodeFree(int node) const { return free_[static_cast<size_t>(node)] != 0; }

  // Distances from the seeds to every node (m; +infinity where unreachable). Nodes that are not
  // free are ignored as seeds. Stops early once every remaining node is farther than `limit_m`:
  // those keep +infinity, and `*truncated` (when given) says whether any node was left so.
  std::vector<double> FieldFrom(const std::vector<Seed>& seeds,
                                double limit_m = std::numeric_limits<double>::infinity(),
                                bool* truncated = nullptr) const;
  // Seeds joining point p to the lattice: the free nodes within 3 lattice steps that p sees, at
  // their straight-line distance. Empty when p is not in a free cell.
  std::vector<Seed> SeedsAt(const Eigen::Vector2d& p) const;
  // The distance from the field's seeds to point p: min over the nodes p sees (SeedsAt) of their
  // field value plus the straight line; +infinity when none.
  double DistanceTo(const std::vector<double>& field, const Eigen::Vector2d& p) const;

  // The free nodes whose points lie within radius_m of c, by increasing index.
  std::vector<int> NodesWithin(const Eigen::Vector2d& c, double radius_m) const;

  // The shortest path length from a to b (the straight segment when it is free); +infinity when
  // b is unreachable from a.
  double Between(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

 private:
  perception::OccupancyGrid grid_;
  int subdivision_ = 1;
  int width_ = 0, height_ = 0;   // lattice size (nodes)
  std::vector<uint8_t> free_;    // per node
  std::vector<uint32_t> edges_;  // per node: bit k set when the edge along kOffsets[k] is free
};

}  // namespace horti::control
