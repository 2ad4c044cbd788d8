#include "scenes/geometry.h"

#include "core/error.h"

namespace horti::scenes {

const char* PartName(Part part) {
  switch (part) {
    case Part::kFruit:
      return "fruit";
    case Part::kLeaf:
      return "leaf";
    case Part::kStem:
      return "stem";
    case Part::kFlower:
      return "flower";
    case Part::kLettuceHead:
      return "lettuce_head";
    case Part::kTable:
      return "table";
    case Part::kWall:
      return "wall";
    case Part::kFloor:
      return "floor";
    case Part::kRobot:
      return "robot";
  }
  HORTI_UNREACHABLE("unknown part");
}

const char* ShapeName(Shape shape) {
  switch (shape) {
    case Shape::kSphere:
      return "sphere";
    case Shape::kCapsule:
      return "capsule";
    case Shape::kEllipsoid:
      return "ellipsoid";
    case Shape::kCylinder:
      return "cylinder";
    case Shape::kBox:
      return "box";
    case Shape::kPlane:
      return "plane";
    case Shape::kLeaf:
    case Shape::kRod:
      return "mesh";
  }
  HORTI_UNREACHABLE("unknown shape");
}

GeomSpec SegmentGeom(Shape shape, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     double radius) {
  HORTI_CHECK(shape == Shape::kCapsule || shape == Shape::kCylinder || shape == Shape::kRod,
              "segments are capsules, cylinders or rods");
  const Eigen::Vector3d d = b - a;
  const double length = d.norm();
  HORTI_CHECK(length > 1e-9, "degenerate segment");
  GeomSpec g;
  g.shape = shape;
  g.size = {radius, length / 2, 0};
  g.pos = (a + b) / 2;
  g.quat = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / length);
  return g;
}

Eigen::Quaterniond FrameAlong(const Eigen::Vector3d& along, const Eigen::Vector3d& normal_hint) {
  const Eigen::Vector3d x = along.normalized();
  Eigen::Vector3d z = normal_hint - normal_hint.dot(x) * x;
  if (z.norm() < 1e-6) z = x.unitOrthogonal();
  z.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Eigen::Quaterniond(r).normalized();
}

double BoundingRadius(const GeomSpec& geom) {
  switch (geom.shape) {
    case Shape::kSphere:
      return geom.size.x();
    case Shape::kCapsule:
      return geom.size.x() + geom.size.y();
    case Shape::kCylinder:
    case Shape::kRod:
      return std::hypot(geom.size.x(), geom.size.y());
    case Shape::kEllipsoid:
    case Shape::kLeaf:
      return geom.size.maxCoeff();
    case Shape::kBox:
      return geom.size.norm();
    case Shape::kPlane:
      return std::hypot(geom.size.x(), geom.size.y());
  }
  HORTI_UNREACHABLE("unknown shape");
}

}  // namespace horti::scenes
