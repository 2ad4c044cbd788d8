#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "harness/sim/world.h"

// The expert's prediction of photograph targets from the world's ground truth, formed by the
// judge's own rules (tasks/judge_rules.h).
namespace horti::expert::internal {

// A photograph target as the judge counts it: one object, or the union of a cluster's members.
struct Target {
  std::string key;                                // the judge's key: "object 12", "cluster 3"
  std::vector<int> geoms;                         // geom ids whose pixels count for it
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // aim point
  double radius_m = 0;                            // of the main geom's bounding sphere
  std::vector<int> shape_geoms;  // the geoms whose silhouettes count (fruit or core, no calyx)
  std::string part;              // the inspected part (the judge's framing rule is by part)
};

// The targets of plant `plant_id` for an inspection (part and attribute), as the judge forms
// them; a cluster only when every one of its fruits has the attribute. By key order.
std::vector<Target> TargetsOf(const sim::World& world, int plant_id, const std::string& part,
                              const std::string& attribute);

// Expected pixels of one geom seen from `z_m` by a camera with focal length `f_px` and an image
// `height_px` tall, from its shape: spheres and ellipsoids as discs, rods (capsules, cylinders, rod
// meshes) as strips cut off by the image, leaf blades at an average tilt.
double GeomPixels(const sim::World& world, int geom, double z_m, double f_px, double height_px);

}  // namespace horti::expert::internal
