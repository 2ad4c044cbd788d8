#pragma once

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/narrowphase/collision_object.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "harness/control/arm_controller.h"
#include "harness/sim/world.h"

namespace horti::control::internal {

// FCL collision checks of the robot's arm at the world's current joint angles: every arm link
// against the obstacles (the true scene's rigid primitives, or the map's octree) and against the
// links two or more steps away along the chain and the base. Not thread-safe.
class ArmCollisionChecker {
 public:
  // `coarse_filter` (octree obstacles only): skip FCL's octree traversal for a link whose box
  // touches no occupied cell of a coarse bitmap of the map. It never changes an answer (the
  // bitmap covers every occupied voxel); off only to test exactly that.
  ArmCollisionChecker(sim::World& world, const ArmObstacles& obstacles, bool coarse_filter = true);
  ~ArmCollisionChecker();

  // Why the arm at the world's current pose collides ("<link> would hit <what>"), or "".
  std::string Check();
  // Whether it collides: the same test as Check(), without describing the hit (what planning
  // asks thousands of times).
  bool Collides();

 private:
  struct Link {
    int geom;
    int chain;  // 0 = base (chassis, mast, cameras), 1.. = arm bodies from the shoulder out
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  enum class HitKind { kScene, kOctree, kSelf };
  struct Hit {
    Link* link;
    HitKind kind;
    int other;  // kScene: the scene geom; kSelf: the robot's own geom; kOctree: unused
  };

  // The first link (base outwards) that collides, and with what.
  std::optional<Hit> FirstHit();
  std::string Describe(const Hit& hit);
  void UpdateLinks();
  int SceneHit(Link& link);  // geom id, -1 for none
  bool OctreeHit(Link& link);
  const Link* SelfHit(Link& link);
  // The box the robot's body (arm at home) takes, in the base frame.
  void MeasureBodyBox();
  // Builds coarse_ from map_tree_.
  void BuildCoarseOccupancy();
  // Whether the world box [lo, hi] touches a coarse cell holding an occupied voxel.
  bool MayHitOctree(const fcl::AABBd& box) const;
  // Clears the voxels inside the robot's body box at the current base pose from map_tree_, after
  // giving back those cleared for the previous one.
  void UpdateOctreeForBase();

  sim::World& world_;
  ArmObstacles obstacles_;
  std::vector<Link> links_;

  // kTrueScene: static obstacles in a broadphase tree; user data = geom id + 1.
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> scene_objects_;
  fcl::DynamicAABBTreeCollisionManagerd scene_manager_;

  // kOctree. shared_ptr because fcl::OcTree holds its OctoMap tree that way.
  // The map's octree less the occupied voxels inside the robot's body box at the current base
  // pose (cleared in place; cleared_ holds their keys and former log-odds).
  std::shared_ptr<octomap::OcTree> map_tree_;
  std::vector<std::pair<octomap::OcTreeKey, float>> cleared_;
  std::unique_ptr<fcl::CollisionObjectd> octree_object_;
  Eigen::Vector3d body_min_B_ = Eigen::Vector3d::Zero(), body_max_B_ = Eigen::Vector3d::Zero();
  // Coarse occupancy of map_tree_: cells of 2^kCoarseShift voxels a side, in octree key space
  // from coarse_min_key_; a cell is set when any occupied voxel lies in it (a superset of what the
  // active tree holds).
  static constexpr int kCoarseShift = 2;
  bool coarse_filter_ = false;
  std::array<int, 3> coarse_min_key_{};
  std::array<int, 3> coarse_dims_{};
  std::vector<uint8_t> coarse_;
  bool have_base_pose_ = false;
  sim::BasePose octree_base_pose_;
};

}  // namespace horti::control::internal
