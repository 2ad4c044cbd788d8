#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>

namespace horti::scenes {

// Semantic part of a geom; names in PartName() are the ones metadata files use.
enum class Part { kFruit, kLeaf, kStem, kFlower, kLettuceHead, kTable, kWall, kFloor, kRobot };
const char* PartName(Part part);

// kLeaf is a flat, lens-shaped blade (a shared mesh asset in the MJCF): far fewer triangles than an
// ellipsoid, which matters because a software renderer's frame cost grows with triangle count.
// kRod is a thin hexagonal prism (also a shared mesh): MuJoCo's own cylinders cost about four times
// as much to draw, and at a few millimetres' radius the facets cannot be seen.
enum class Shape { kSphere, kCapsule, kEllipsoid, kCylinder, kBox, kPlane, kLeaf, kRod };
const char* ShapeName(Shape shape);

// What a geom is, beyond its shape. `object` groups geoms of one object within a plant (a fruit and
// its calyx, the segments of one stem); -1 makes the geom an object of its own. `cluster` groups
// objects (a tomato truss, a lettuce head's leaves); -1 for none. Colour and ripeness are empty
// where they do not apply.
struct Semantics {
  Part part = Part::kStem;
  std::string color;
  std::string ripeness;
  int object = -1;
  int cluster = -1;
};

// One primitive in its parent's frame (metres). `size` follows MuJoCo: sphere {r}, capsule and
// cylinder {r, half-length}, ellipsoid and box {half-extents}, leaf {half-length, half-width,
// half-thickness} along local x, y, z; rod {r, half-length}. The axis of capsules, cylinders and
// rods is the local z axis.
struct GeomSpec {
  Shape shape = Shape::kSphere;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
  std::array<double, 4> rgba = {0.5, 0.5, 0.5, 1.0};
  std::string material;
  Semantics semantics;
};

// A capsule, cylinder or rod of radius `radius` from a to b.
GeomSpec SegmentGeom(Shape shape, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     double radius);

// Orientation whose local x axis is `along` and whose local z axis is as close to `normal_hint` as
// the constraint allows (used for flat leaves: x along the blade, z its normal).
Eigen::Quaterniond FrameAlong(const Eigen::Vector3d& along, const Eigen::Vector3d& normal_hint);

// Radius of a sphere around the geom's centre that contains it.
double BoundingRadius(const GeomSpec& geom);

}  // namespace horti::scenes
