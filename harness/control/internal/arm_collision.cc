#include "harness/control/internal/arm_collision.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/ellipsoid.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <octomap/OcTree.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/text_format.h"
#include "scenes/robot_model.h"

namespace horti::control::internal {
namespace {

std::shared_ptr<fcl::CollisionGeometryd> ShapeOf(const sim::World& world, int g) {
  const Eigen::Vector3d s = world.GeomSize(g);
  switch (world.geom_shape(g)) {
    case sim::GeomShape::kSphere:
      return std::make_shared<fcl::Sphered>(s[0]);
    case sim::GeomShape::kCapsule:
      return std::make_shared<fcl::Capsuled>(s[0], 2 * s[1]);
    case sim::GeomShape::kCylinder:
      return std::make_shared<fcl::Cylinderd>(s[0], 2 * s[1]);
    case sim::GeomShape::kBox:
      return std::make_shared<fcl::Boxd>(2 * s[0], 2 * s[1], 2 * s[2]);
    case sim::GeomShape::kEllipsoid:
      return std::make_shared<fcl::Ellipsoidd>(s[0], s[1], s[2]);
    default:
      return nullptr;
  }
}

// fcl::Transform3d is Eigen::Isometry3d.
fcl::Transform3d PoseOf(const sim::World& world, int g) { return world.GeomPose(g); }

struct BroadphaseQuery {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  int hit = -1;  // geom id of the obstacle hit
};

bool OnBroadphaseCollision(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* q = static_cast<BroadphaseQuery*>(data);
  q->result.clear();
  fcl::collide(a, b, q->request, q->result);
  if (!q->result.isCollision()) return false;
  const void* user = a->getUserData() ? a->getUserData() : b->getUserData();
  q->hit = static_cast<int>(reinterpret_cast<intptr_t>(user)) - 1;
  return true;  // stop at the first contact
}

// Half extents of the axis-aligned box around a MuJoCo primitive of the given size rotated by R
// (FCL's own boxes for rotated shapes bound the whole bounding sphere).
Eigen::Vector3d HalfExtents(sim::GeomShape type, const Eigen::Vector3d& s,
                            const Eigen::Matrix3d& R) {
  const Eigen::Vector3d axis = R.col(2);
  auto round_part = [&](double r) {
    Eigen::Vector3d e;
    for (int i = 0; i < 3; ++i) e[i] = r * std::sqrt(std::max(0.0, 1 - axis[i] * axis[i]));
    return e;
  };
  switch (type) {
    case sim::GeomShape::kSphere:
      return Eigen::Vector3d::Constant(s[0]);
    case sim::GeomShape::kCapsule:
      return s[1] * axis.cwiseAbs() + Eigen::Vector3d::Constant(s[0]);
    case sim::GeomShape::kCylinder:
      return s[1] * axis.cwiseAbs() + round_part(s[0]);
    case sim::GeomShape::kEllipsoid:
      return (R * Eigen::Vector3d(s[0], s[1], s[2]).asDiagonal()).rowwise().norm();
    default:  // boxes, and the bounding box of anything else
      return R.cwiseAbs() * Eigen::Vector3d(s[0], s[1], s[2]);
  }
}

std::string Point3(const Eigen::Vector3d& p) {
  return "(" + FormatNumber(p.x(), 2) + ", " + FormatNumber(p.y(), 2) + ", " +
         FormatNumber(p.z(), 2) + ")";
}

}  // namespace

ArmCollisionChecker::ArmCollisionChecker(sim::World& world, const ArmObstacles& obstacles,
                                         bool coarse_filter)
    : world_(world), obstacles_(obstacles) {
  const bool octree = obstacles.kind == ArmObstacles::Kind::kOctree;
  HORTI_CHECK(!octree || obstacles.octree != nullptr, "octree obstacles without an octree");
  std::map<int, int> chain_of_body;
  const char* arm_bodies[] = {"arm_base",   "arm_upper",  "arm_fore",
                              "arm_wrist1", "arm_wrist2", "arm_tip"};
  for (int i = 0; i < 6; ++i) chain_of_body[world.BodyId(arm_bodies[i])] = i + 1;
  const int robot_body = world.BodyId("robot");
  for (int g = 0; g < world.geom_count(); ++g) {
    const scenes::GeomInfo& info = world.GeomSemantics(g);
    if (info.part == scenes::Part::kRobot) {
      const int body = world.GeomBodyId(g);
      const int chain = body == robot_body          ? 0
                        : chain_of_body.count(body) ? chain_of_body[body]
                                                    : -1;
      auto shape = ShapeOf(world, g);
      if (chain < 0 || !shape) continue;
      links_.push_back({g, chain, std::make_unique<fcl::CollisionObjectd>(shape)});
      continue;
    }
    if (octree) continue;
    // Rigid scene parts only: leaves, flowers and thin (mesh) stems give way to the arm.
    const bool rigid =
        info.part == scenes::Part::kFruit || info.part == scenes::Part::kWall ||
        info.part == scenes::Part::kTable ||
        (info.part == scenes::Part::kStem && world.geom_shape(g) == sim::GeomShape::kCapsule);
    auto shape = rigid ? ShapeOf(world, g) : nullptr;
    if (!shape) continue;
    auto object = std::make_unique<fcl::CollisionObjectd>(shape, PoseOf(world, g));
    object->setUserData(reinterpret_cast<void*>(static_cast<intptr_t>(g + 1)));
    object->computeAABB();
    scene_objects_.push_back(std::move(object));
  }
  if (!octree) {
    for (auto& o : scene_objects_) scene_manager_.registerObject(o.get());
    scene_manager_.setup();
    return;
  }
  // FCL's octree holds its OctoMap tree through a shared_ptr; the tree is parsed from the map's
  // binary stream once, here.
  auto tree = std::make_shared<octomap::OcTree>(
      obstacles.octree->empty() ? 0.05 : obstacles.octree->resolution_m());
  if (!obstacles.octree->node_data().empty()) {
    std::istringstream in{std::string(obstacles.octree->node_data())};
    tree->readBinaryData(in);
  }
  map_tree_ = std::move(tree);
  MeasureBodyBox();
  if (coarse_filter) BuildCoarseOccupancy();
  octree_object_ =
      std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::OcTreed>(map_tree_));
  octree_object_->computeAABB();
}

void ArmCollisionChecker::BuildCoarseOccupancy() {
  // Leaves FCL would test as occupied (its threshold, less a margin for the probability/log-odds
  // round trip), each covering 2^(16 - depth) keys a side.
  const double threshold = map_tree_->getOccupancyThres() - 1e-6;
  struct Span {
    std::array<int, 3> lo, hi;  // inclusive key range
  };
  std::vector<Span> spans;
  std::array<int, 3> lo{INT32_MAX, INT32_MAX, INT32_MAX}, hi{INT32_MIN, INT32_MIN, INT32_MIN};
  const unsigned max_depth = map_tree_->getTreeDepth();
  for (auto it = map_tree_->begin_leafs(), end = map_tree_->end_leafs(); it != end; ++it) {
    if (it->getOccupancy() < threshold) continue;
    const int size = 1 << (max_depth - it.getDepth());
    const octomap::OcTreeKey key = it.getKey();
    Span span;
    for (int a = 0; a < 3; ++a) {
      span.lo[a] = key[a] & ~(size - 1);
      span.hi[a] = span.lo[a] + size - 1;
      lo[a] = std::min(lo[a], span.lo[a]);
      hi[a] = std::max(hi[a], span.hi[a]);
    }
    spans.push_back(span);
  }
  coarse_filter_ = true;
  if (spans.empty()) {
    coarse_dims_ = {0, 0, 0};
    return;
  }
  for (int a = 0; a < 3; ++a) {
    coarse_min_key_[a] = lo[a] >> kCoarseShift << kCoarseShift;
    coarse_dims_[a] = ((hi[a] - coarse_min_key_[a]) >> kCoarseShift) + 1;
  }
  coarse_.assign(static_cast<size_t>(coarse_dims_[0]) * coarse_dims_[1] * coarse_dims_[2], 0);
  for (const Span& s : spans) {
    std::array<int, 3> c0, c1;
    for (int a = 0; a < 3; ++a) {
      c0[a] = (s.lo[a] - coarse_min_key_[a]) >> kCoarseShift;
      c1[a] = (s.hi[a] - coarse_min_key_[a]) >> kCoarseShift;
    }
    for (int x = c0[0]; x <= c1[0]; ++x)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int z = c0[2]; z <= c1[2]; ++z)
          coarse_[(static_cast<size_t>(x) * coarse_dims_[1] + y) * coarse_dims_[2] + z] = 1;
  }
}

bool ArmCollisionChecker::MayHitOctree(const fcl::AABBd& box) const {
  if (!coarse_filter_) return true;
  // Voxel keys the box touches (a margin for boxes that just touch a voxel's face), as cells;
  // an arm link is always well inside the octree's key range.
  constexpr double kMargin = 1e-6;
  std::array<int, 3> c0, c1;
  for (int a = 0; a < 3; ++a) {
    const int k0 = map_tree_->coordToKey(box.min_[a] - kMargin);
    const int k1 = map_tree_->coordToKey(box.max_[a] + kMargin);
    c0[a] = std::max(0, (k0 - coarse_min_key_[a]) >> kCoarseShift);
    c1[a] = std::min(coarse_dims_[a] - 1, (k1 - coarse_min_key_[a]) >> kCoarseShift);
    if (c0[a] > c1[a]) return false;
  }
  for (int x = c0[0]; x <= c1[0]; ++x)
    for (int y = c0[1]; y <= c1[1]; ++y)
      for (int z = c0[2]; z <= c1[2]; ++z)
        if (coarse_[(static_cast<size_t>(x) * coarse_dims_[1] + y) * coarse_dims_[2] + z])
          return true;
  return false;
}

ArmCollisionChecker::~ArmCollisionChecker() = default;

void ArmCollisionChecker::MeasureBodyBox() {
  const std::array<double, 6> joints = world_.arm_joints();
  world_.SetArmConfiguration("home");
  const fcl::Transform3d X_WB = world_.BodyPose(world_.BodyId("robot"));
  bool first = true;
  for (int g = 0; g < world_.geom_count(); ++g) {
    if (world_.GeomSemantics(g).part != scenes::Part::kRobot) continue;
    const fcl::Transform3d X_BG = X_WB.inverse() * PoseOf(world_, g);
    const Eigen::Vector3d half =
        HalfExtents(world_.geom_shape(g), world_.GeomSize(g), X_BG.linear());
    const Eigen::Vector3d lo = X_BG.translation() - half, hi = X_BG.translation() + half;
    body_min_B_ = first ? lo : body_min_B_.cwiseMin(lo);
    body_max_B_ = first ? hi : body_max_B_.cwiseMax(hi);
    first = false;
  }
  world_.SetArmJoints(joints);
}

void ArmCollisionChecker::UpdateOctreeForBase() {
  const sim::BasePose pose = world_.base_pose();
  if (have_base_pose_ && pose.x_m == octree_base_pose_.x_m && pose.y_m == octree_base_pose_.y_m &&
      pose.yaw_deg == octree_base_pose_.yaw_deg) {
    return;
  }
  have_base_pose_ = true;
  octree_base_pose_ = pose;
  // Give back the voxels cleared for the previous pose; a node split to clear one is pruned
  // again once all its children hold their old value.
  for (auto it = cleared_.rbegin(); it != cleared_.rend(); ++it)
    map_tree_->setNodeValue(it->first, it->second, /*lazy_eval=*/false);
  cleared_.clear();
  const double yaw = pose.yaw_deg * M_PI / 180;
  const Eigen::Rotation2Dd R_WB(yaw);
  const Eigen::Vector2d p_WB(pose.x_m, pose.y_m);
  const double res = map_tree_->getResolution();
  // A voxel belongs to the body when it overlaps the box: its centre is within half a voxel.
  const Eigen::Vector3d lo = body_min_B_ - Eigen::Vector3d::Constant(res / 2 - 1e-9);
  const Eigen::Vector3d hi = body_max_B_ + Eigen::Vector3d::Constant(res / 2 - 1e-9);
  Eigen::Vector2d min_W = Eigen::Vector2d::Constant(1e9), max_W = -min_W;
  for (double x : {lo.x(), hi.x()}) {
    for (double y : {lo.y(), hi.y()}) {
      const Eigen::Vector2d c = p_WB + R_WB * Eigen::Vector2d(x, y);
      min_W = min_W.cwiseMin(c);
      max_W = max_W.cwiseMax(c);
    }
  }
  octomap::OcTreeKey k0, k1;
  std::vector<octomap::OcTreeKey> inside;
  if (map_tree_->coordToKeyChecked(min_W.x(), min_W.y(), lo.z(), k0) &&
      map_tree_->coordToKeyChecked(max_W.x(), max_W.y(), hi.z(), k1)) {
    for (unsigned kx = k0[0]; kx <= k1[0]; ++kx) {
      for (unsigned ky = k0[1]; ky <= k1[1]; ++ky) {
        for (unsigned kz = k0[2]; kz <= k1[2]; ++kz) {
          const octomap::OcTreeKey key(kx, ky, kz);
          const octomap::point3d c = map_tree_->keyToCoord(key);
          const Eigen::Vector2d c_B = R_WB.inverse() * (Eigen::Vector2d(c.x(), c.y()) - p_WB);
          if (c_B.x() < lo.x() || c_B.x() > hi.x() || c_B.y() < lo.y() || c_B.y() > hi.y() ||
              c.z() < lo.z() || c.z() > hi.z()) {
            continue;
          }
          const octomap::OcTreeNode* node = map_tree_->search(key);
          if (node != nullptr && map_tree_->isNodeOccupied(node)) inside.push_back(key);
        }
      }
    }
  }
  for (const octomap::OcTreeKey& key : inside) {
    cleared_.push_back({key, map_tree_->search(key)->getLogOdds()});
    // Not lazy: the inner nodes on the way keep the maximum of their children, as FCL expects.
    map_tree_->setNodeValue(key, map_tree_->getClampingThresMinLog(), /*lazy_eval=*/false);
  }
}

void ArmCollisionChecker::UpdateLinks() {
  for (Link& l : links_) {
    l.object->setTransform(PoseOf(world_, l.geom));
    l.object->computeAABB();
  }
}

int ArmCollisionChecker::SceneHit(Link& link) {
  BroadphaseQuery q;
  scene_manager_.collide(link.object.get(), &q, OnBroadphaseCollision);
  return q.hit;
}

bool ArmCollisionChecker::OctreeHit(Link& link) {
  if (!MayHitOctree(link.object->getAABB())) return false;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(link.object.get(), octree_object_.get(), request, result);
  return result.isCollision();
}

const ArmCollisionChecker::Link* ArmCollisionChecker::SelfHit(Link& link) {
  // Links two or more steps away along the chain (the base counts as 0).
  const fcl::AABBd& box = link.object->getAABB();
  for (Link& other : links_) {
    if (other.chain >= link.chain - 1 || &other == &link) continue;
    if (link.chain <= 2 && other.chain == 0)
      continue;  // the shoulder and upper arm sit on the mast
    // Shapes whose (enclosing) boxes are apart cannot touch; most pairs end here.
    if (!box.overlap(other.object->getAABB())) continue;
    fcl::CollisionRequestd request;
    fcl::CollisionResultd r;
    fcl::collide(link.object.get(), other.object.get(), request, r);
    if (r.isCollision()) return &other;
  }
  return nullptr;
}

std::optional<ArmCollisionChecker::Hit> ArmCollisionChecker::FirstHit() {
  const bool octree = obstacles_.kind == ArmObstacles::Kind::kOctree;
  if (octree) UpdateOctreeForBase();
  UpdateLinks();
  for (Link& l : links_) {
    if (l.chain == 0) continue;
    if (octree) {
      if (OctreeHit(l)) return Hit{&l, HitKind::kOctree, -1};
    } else if (const int g = SceneHit(l); g >= 0) {
      return Hit{&l, HitKind::kScene, g};
    }
    if (const Link* other = SelfHit(l)) return Hit{&l, HitKind::kSelf, other->geom};
  }
  return std::nullopt;
}

std::string ArmCollisionChecker::Describe(const Hit& hit) {
  const std::string link = world_.GeomName(hit.link->geom);
  switch (hit.kind) {
    case HitKind::kScene:
      return link + " would hit " + world_.GeomSemantics(hit.other).name;
    case HitKind::kSelf:
      return link + " would hit the robot's own " + world_.GeomName(hit.other);
    case HitKind::kOctree:
      break;
  }
  // Ask again for a contact point, to say where.
  fcl::CollisionRequestd request;
  request.enable_contact = true;
  fcl::CollisionResultd result;
  fcl::collide(hit.link->object.get(), octree_object_.get(), request, result);
  const Eigen::Vector3d at =
      result.numContacts() > 0 ? result.getContact(0).pos : hit.link->object->getTranslation();
  return link + " would hit occupied space of the map at " + Point3(at);
}

std::string ArmCollisionChecker::Check() {
  const std::optional<Hit> hit = FirstHit();
  return hit ? Describe(*hit) : "";
}

bool ArmCollisionChecker::Collides() { return FirstHit().has_value(); }

}  // namespace horti::control::internal
