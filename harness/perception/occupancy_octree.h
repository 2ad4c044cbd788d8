#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace horti::perception {

// A 3D occupancy map: an OctoMap octree reduced to its maximum-likelihood form (every known voxel
// is free or occupied, the rest unknown), kept as OctoMap's binary stream (the content of a `.bt`
// file) and parsed for queries. The arm's collision checks use it (see control/arm_controller.h).
// Immutable; copies share the parsed tree. Thread-safe for concurrent reads.
class OccupancyOctree {
 public:
  enum class Voxel { kUnknown, kFree, kOccupied };

  // An empty octree (no voxel known).
  OccupancyOctree();

  // Parses OctoMap's binary stream (as OcTree::writeBinary writes it). Throws InputError naming
  // `source` when the bytes are not a well-formed OcTree binary stream.
  static OccupancyOctree FromBinary(std::string bytes, const std::string& source);

  // An octree of `resolution_m` in which exactly the voxels holding one of `points_W` are occupied
  // and every other voxel is unknown. Deterministic whatever the order of the points. Points
  // outside OctoMap's range (about ±1600 m at 5 cm) are ignored.
  static OccupancyOctree FromOccupiedPoints(const std::vector<Eigen::Vector3d>& points_W,
                                            double resolution_m);

  // The binary stream (byte for byte what FromBinary was given); empty for an empty octree.
  const std::string& binary() const;
  // The node data after the text header (what OcTree::readBinaryData reads); empty when no node
  // is known.
  std::string_view node_data() const;
  // A short stable hash of binary() (16 hex digits), which map files record.
  std::string Hash() const;
  // The same hash of any bytes.
  static std::string HashOf(std::string_view bytes);
  bool empty() const;
  double resolution_m() const;

  // The voxel containing the world point p_W.
  Voxel At(const Eigen::Vector3d& p_W) const;
  // Occupied voxels at the finest resolution (a pruned node of side 2^k voxels counts 8^k).
  size_t OccupiedVoxelCount() const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;  // shared: immutable, and a SemanticMap is copied freely
};

}  // namespace horti::perception
