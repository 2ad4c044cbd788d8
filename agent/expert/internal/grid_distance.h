#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "harness/perception/occupancy_grid.h"

// Shortest-path distances over the planning grid, for ordering the expert's stops.
namespace horti::expert::internal {

// Whether cell (x, y) is inside the grid and free.
bool IsFree(const perception::OccupancyGrid& g, int x, int y);

// Seeds for a distance field from a world point: its cell when free, else (as the base planner's
// start escape does) the free cells within 0.3 m, at their distance. (cell index, metres).
std::vector<std::pair<int, float>> SeedsAt(const perception::OccupancyGrid& g,
                                           const Eigen::Vector2d& p);

// Dijkstra over the free cells (metres), with 8-connected moves plus knight moves that cut no
// occupied corner; cells farther than `bound_m` stay infinite.
std::vector<float> DistanceField(const perception::OccupancyGrid& g,
                                 const std::vector<std::pair<int, float>>& seeds, float bound_m);

}  // namespace horti::expert::internal
