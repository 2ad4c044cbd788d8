#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "harness/perception/detector.h"
#include "harness/perception/semantic_map.h"
#include "scenes/scene.h"

namespace horti::perception {

// How maps are built. Heights are above the floor (m).
struct MapBuildOptions {
  double resolution_m = 0.05;  // the occupancy grid, and the noisy map's OctoMap
  // The ground-truth map's octree (the arm's obstacles). Finer than the grid: at 5 cm a leaf a few
  // millimetres thick fills a 5 cm cube, which walls off fruit that a real arm reaches between the
  // leaves; at 2.5 cm the voxelised foliage stays within about a centimetre of the true surfaces.
  double gt_octree_resolution_m = 0.025;
  // Obstacles count when they occupy this band: from just above the floor to the robot's top.
  double band_min_z_m = 0.10;
  double band_max_z_m = 1.40;
  // Planning inflation: the chassis' half-width (0.19 m) plus 3 cm. Rows are 1.5 m apart and
  // foliage reaches about 0.45 m into each aisle, so inflating by the half-diagonal (0.31 m) would
  // close them; the planner checks the full footprint where it matters (turning in place).
  double inflation_radius_m = 0.22;
  // Noisy mode: mapping frames (front camera) and the OctoMap.
  int frame_width = 320, frame_height = 240;
  int pixel_stride = 4;          // use every Nth pixel of a frame in each direction for the OctoMap
  double max_range_m = 4.0;      // rays longer than this are clipped (free space only up to here)
  double waypoint_step_m = 0.5;  // minimum spacing of mapping poses
};

// The ground-truth map: occupancy rasterised directly from scene geometry (every geom whose extent
// reaches into the height band marks the cells under it), one object per plant from the metadata
// with confidence 1, and an octree of the voxelised scene (walls, tables, plants and the layer of
// voxels below the floor occupied, the rest unknown) at `gt_octree_resolution_m`. Deterministic.
SemanticMap BuildGroundTruthMap(const scenes::Scene& scene, const MapBuildOptions& options = {});

// A mapping pose of the robot base: where it stops and which way the front camera looks.
struct MappingPose {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};
// The mapping route: every aisle between rows and the headlands around them, driven in both
// directions, with the camera turned toward each side at every waypoint. Only free poses.
std::vector<MappingPose> MappingRoute(const scenes::Scene& scene,
                                      const MapBuildOptions& options = {});

// The noisy map: an OctoMap fused from the front camera's depth along the mapping route, projected
// over the height band (and kept as the map's octree), and objects from the simulated detector
// (see detector.h) fused by Kalman tracks. Deterministic for a given scene, seed and detector
// settings. `progress` (optional) is called with (frames done, frames total).
SemanticMap BuildNoisyMap(const scenes::Scene& scene, uint64_t seed, const DetectorConfig& detector,
                          const MapBuildOptions& options = {},
                          const std::function<void(int, int)>& progress = nullptr);

}  // namespace horti::perception
