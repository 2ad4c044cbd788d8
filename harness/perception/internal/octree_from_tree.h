#pragma once

#include <octomap/OcTree.h>

#include <string>

#include "harness/perception/occupancy_octree.h"

namespace horti::perception::internal {

// The maximum-likelihood binary stream of `tree` as an OccupancyOctree. Reduces `tree` itself to
// maximum likelihood and prunes it (OcTree::writeBinary does).
OccupancyOctree OccupancyOctreeFromTree(octomap::OcTree& tree, const std::string& source);

}  // namespace horti::perception::internal
