#include "harness/perception/map_builder.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "harness/perception/camera_geometry.h"
#include "harness/perception/internal/octree_from_tree.h"
#include "harness/perception/tracker.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

namespace horti::perception {
namespace {

constexpr double kDeg = M_PI / 180.0;

// An empty grid (all `fill`) covering the scene's walls.
OccupancyGrid SceneGrid(const scenes::Scene& scene, double res, Cell fill) {
  const scenes::Bounds& b = scene.metadata.bounds;
  const double ox = std::floor(b.min_x / res) * res, oy = std::floor(b.min_y / res) * res;
  const int w = static_cast<int>(std::ceil((b.max_x - ox) / res - 1e-9));
  const int h = static_cast<int>(std::ceil((b.max_y - oy) / res - 1e-9));
  return MakeGrid(ox, oy, w, h, res, fill);
}

// Marks every cell whose centre lies in the oriented rectangle (centre c, half sizes, yaw).
void FillRect(OccupancyGrid& g, const Eigen::Vector2d& c, double hx, double hy, double yaw) {
  const double r = std::hypot(hx, hy);
  const auto [x0, y0] = g.CellOf(c.x() - r, c.y() - r);
  const auto [x1, y1] = g.CellOf(c.x() + r, c.y() + r);
  for (int iy = std::max(0, y0); iy <= std::min(g.height - 1, y1); ++iy) {
    for (int ix = std::max(0, x0); ix <= std::min(g.width - 1, x1); ++ix) {
      const Eigen::Vector2d d = g.CenterOf(ix, iy) - c;
      const double lx = std::cos(yaw) * d.x() + std::sin(yaw) * d.y();
      const double ly = -std::sin(yaw) * d.x() + std::cos(yaw) * d.y();
      if (std::abs(lx) <= hx + g.resolution_m / 2 && std::abs(ly) <= hy + g.resolution_m / 2)
        g.Set(ix, iy, Cell::kOccupied);
    }
  }
}

void FillDisc(OccupancyGrid& g, const Eigen::Vector2d& c, double radius) {
  const auto [x0, y0] = g.CellOf(c.x() - radius, c.y() - radius);
  const auto [x1, y1] = g.CellOf(c.x() + radius, c.y() + radius);
  for (int iy = std::max(0, y0); iy <= std::min(g.height - 1, y1); ++iy)
    for (int ix = std::max(0, x0); ix <= std::min(g.width - 1, x1); ++ix)
      if ((g.CenterOf(ix, iy) - c).norm() <= radius + g.resolution_m / 2)
        g.Set(ix, iy, Cell::kOccupied);
}

// Points of geom g, in its own frame, no farther than `step` from their neighbours: a lattice
// over solid primitives (endpoints included, so thin ones are covered), the surface of meshes.
std::vector<Eigen::Vector3d> GeomSamples(const sim::World& world, int g, double step) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Vector3d s = world.GeomSize(g);
  const sim::GeomShape type = world.geom_shape(g);
  if (type == sim::GeomShape::kMesh) {
    const sim::MeshTriangles mesh = world.GeomMesh(g);
    for (const std::array<int, 3>& face : mesh.faces) {
      const Eigen::Vector3d a = mesh.vertices[face[0]], b = mesh.vertices[face[1]],
                            c = mesh.vertices[face[2]];
      const double longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
      const int n = std::max(1, static_cast<int>(std::ceil(longest / step)));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) out.push_back(a + (b - a) * i / n + (c - a) * j / n);
    }
    return out;
  }
  // Half extents of the local bounding box and an inside test.
  Eigen::Vector3d half;
  std::function<bool(const Eigen::Vector3d&)> inside;
  switch (type) {
    case sim::GeomShape::kSphere:
    case sim::GeomShape::kEllipsoid: {
      const Eigen::Vector3d r = type == sim::GeomShape::kSphere ? Eigen::Vector3d(s[0], s[0], s[0])
                                                                : Eigen::Vector3d(s[0], s[1], s[2]);
      half = r;
      inside = [r](const Eigen::Vector3d& p) {
        return p.cwiseQuotient(r).squaredNorm() <= 1 + 1e-9;
      };
      break;
    }
    case sim::GeomShape::kCylinder:
      half = {s[0], s[0], s[1]};
      inside = [r = s[0]](const Eigen::Vector3d& p) { return p.head<2>().norm() <= r + 1e-9; };
      break;
    case sim::GeomShape::kCapsule:
      half = {s[0], s[0], s[1] + s[0]};
      inside = [r = s[0], h = s[1]](const Eigen::Vector3d& p) {
        return Eigen::Vector3d(p.x(), p.y(), std::max(0.0, std::abs(p.z()) - h)).norm() <= r + 1e-9;
      };
      break;
    default:
      return out;
  }
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, static_cast<int>(std::ceil(2 * half[a] / step)));
  for (int i = 0; i <= n[0]; ++i) {
    for (int j = 0; j <= n[1]; ++j) {
      for (int k = 0; k <= n[2]; ++k) {
        const Eigen::Vector3d p(half.x() * (2.0 * i / n[0] - 1), half.y() * (2.0 * j / n[1] - 1),
                                half.z() * (2.0 * k / n[2] - 1));
        if (inside(p)) out.push_back(p);
      }
    }
  }
  // The centre and the axis extremes, which a coarse lattice over a round shape can miss.
  out.push_back(Eigen::Vector3d::Zero());
  for (int a = 0; a < 3; ++a) {
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector3d p = sign * half[a] * Eigen::Vector3d::Unit(a);
      if (inside(p)) out.push_back(p);
    }
  }
  return out;
}

// Centres of the voxels (of side `res`, OctoMap's grid) that a box overlaps: centres within half a
// voxel of the box along each of its axes (exact for boxes aligned with the grid).
void BoxVoxelCentres(double res, const Eigen::Vector3d& p_WG, const Eigen::Matrix3d& R_WG,
                     const Eigen::Vector3d& half, std::vector<Eigen::Vector3d>& out) {
  const Eigen::Vector3d reach = half + Eigen::Vector3d::Constant(res / 2 - 1e-6);
  const Eigen::Vector3d extent_W = R_WG.cwiseAbs() * reach;
  const Eigen::Vector3d lo = p_WG - extent_W, hi = p_WG + extent_W;
  // OctoMap's voxel i along an axis spans [i * res, (i + 1) * res).
  auto first = [res](double v) { return (std::floor(v / res) + 0.5) * res; };
  for (double x = first(lo.x()); x <= hi.x() + res / 2; x += res) {
    for (double y = first(lo.y()); y <= hi.y() + res / 2; y += res) {
      for (double z = first(lo.z()); z <= hi.z() + res / 2; z += res) {
        const Eigen::Vector3d c(x, y, z);
        const Eigen::Vector3d local = R_WG.transpose() * (c - p_WG);
        if ((local.cwiseAbs().array() < reach.array()).all()) out.push_back(c);
      }
    }
  }
}

// Voxelises the scene: every voxel that a box geom overlaps, or that holds a sample of another
// non-robot geom (plants, table legs), is occupied, and so is the layer of voxels just below the
// floor over the walls' extent. Only occupied voxels are known: for the arm, unknown space is free.
OccupancyOctree GroundTruthOctree(const sim::World& world, const scenes::Scene& scene, double res) {
  std::vector<Eigen::Vector3d> points;
  for (int g = 0; g < world.geom_count(); ++g) {
    const scenes::Part part = world.GeomSemantics(g).part;
    if (part == scenes::Part::kFloor || part == scenes::Part::kRobot) continue;
    const Eigen::Matrix3d R_WG = world.GeomRotation(g);
    const Eigen::Vector3d p_WG = world.GeomPosition(g);
    if (world.geom_shape(g) == sim::GeomShape::kBox) {
      BoxVoxelCentres(res, p_WG, R_WG, world.GeomSize(g), points);
      continue;
    }
    for (const Eigen::Vector3d& p_G : GeomSamples(world, g, res / 2))
      points.push_back(p_WG + R_WG * p_G);
  }
  const scenes::Bounds& b = scene.metadata.bounds;
  for (double y = b.min_y + res / 2; y < b.max_y; y += res)
    for (double x = b.min_x + res / 2; x < b.max_x; x += res) points.emplace_back(x, y, -res / 2);
  return OccupancyOctree::FromOccupiedPoints(points, res);
}

std::vector<MapObject> GroundTruthObjects(const scenes::Scene& scene) {
  std::vector<MapObject> out;
  for (const scenes::PlantInfo& p : scene.metadata.plants) {
    MapObject o;
    o.id = p.id;
    o.label = LabelOfCrop(p.crop);
    o.position_W = {p.position_W.x(), p.position_W.y(), 0.5 * (p.position_W.z() + p.height_m)};
    o.radius_m = p.footprint_radius_m;
    o.confidence = 1.0;
    o.observations = 0;
    out.push_back(o);
  }
  return out;
}

}  // namespace

SemanticMap BuildGroundTruthMap(const scenes::Scene& scene, const MapBuildOptions& opt) {
  const sim::World world(scene);
  SemanticMap map;
  map.scene = scene.spec.name;
  map.scene_hash = SceneHash(scene);
  map.mode = "gt";
  map.inflation_radius_m = opt.inflation_radius_m;
  map.grid = SceneGrid(scene, opt.resolution_m, Cell::kFree);
  for (int g = 0; g < world.geom_count(); ++g) {
    const scenes::GeomInfo& info = world.GeomSemantics(g);
    if (info.part == scenes::Part::kFloor || info.part == scenes::Part::kRobot) continue;
    const Eigen::Vector3d pos = world.GeomPosition(g);
    const Eigen::Matrix3d mat = world.GeomRotation(g);
    if (world.geom_shape(g) == sim::GeomShape::kBox && std::abs(mat(2, 2)) > 0.999) {
      // Upright boxes (walls, table tops): their exact footprint.
      const Eigen::Vector3d s = world.GeomSize(g);
      if (pos[2] + s[2] < opt.band_min_z_m || pos[2] - s[2] > opt.band_max_z_m) continue;
      FillRect(map.grid, {pos[0], pos[1]}, s[0], s[1], std::atan2(mat(1, 0), mat(0, 0)));
      continue;
    }
    // Everything else by its bounding sphere (stems, leaves, fruit, table legs).
    const double r = world.GeomBoundingRadius(g);
    if (pos[2] + r < opt.band_min_z_m || pos[2] - r > opt.band_max_z_m) continue;
    FillDisc(map.grid, {pos[0], pos[1]}, r);
  }
  map.inflated = Inflate(map.grid, map.inflation_radius_m);
  map.objects = GroundTruthObjects(scene);
  map.octree = GroundTruthOctree(world, scene, opt.gt_octree_resolution_m);
  return map;
}

std::vector<MappingPose> MappingRoute(const scenes::Scene& scene, const MapBuildOptions& opt) {
  // Candidate waypoints on a fine lattice over the free (inflated) floor, visited lane by lane in a
  // serpentine, thinned so no two are closer than waypoint_step_m: every aisle and headland is
  // driven whatever the layout. At each waypoint the camera looks along all four axes.
  const SemanticMap gt = BuildGroundTruthMap(scene, opt);
  const scenes::Bounds& in = scene.metadata.interior;
  const double lattice = 0.25;
  std::vector<Eigen::Vector2d> kept;
  int lane = 0;
  for (double y = in.min_y + lattice; y <= in.max_y - lattice + 1e-9; y += lattice, ++lane) {
    std::vector<double> xs;
    for (double x = in.min_x + lattice; x <= in.max_x - lattice + 1e-9; x += lattice)
      xs.push_back(x);
    if (lane % 2) std::reverse(xs.begin(), xs.end());
    for (double x : xs) {
      if (gt.inflated.AtWorld(x, y) != Cell::kFree || scenes::PoseConflict(scene, x, y, 0))
        continue;
      const Eigen::Vector2d p(x, y);
      const bool crowded = std::any_of(kept.begin(), kept.end(), [&](const Eigen::Vector2d& q) {
        return (q - p).norm() < opt.waypoint_step_m - 1e-9;
      });
      if (!crowded) kept.push_back(p);
    }
  }
  std::vector<MappingPose> route;
  for (const Eigen::Vector2d& p : kept) {
    for (double yaw : {0.0, 90.0, 180.0, 270.0}) {
      if (!scenes::PoseConflict(scene, p.x(), p.y(), yaw)) route.push_back({p.x(), p.y(), yaw});
    }
  }
  return route;
}

SemanticMap BuildNoisyMap(const scenes::Scene& scene, uint64_t seed, const DetectorConfig& detector,
                          const MapBuildOptions& opt,
                          const std::function<void(int, int)>& progress) {
  const std::vector<MappingPose> route = MappingRoute(scene, opt);
  sim::World world(scene);
  world.SetArmConfiguration("home");
  sim::Renderer renderer(world);
  octomap::OcTree tree(opt.resolution_m);
  // Weaker misses than OctoMap's default (0.4): rays grazing a surface (a table top seen from the
  // camera's 0.5 m) would otherwise clear the voxels that other rays hit.
  tree.setProbMiss(0.45);
  Rng rng = Rng::Derive(seed, "noisy-map/" + scene.spec.name);
  const std::vector<PhantomSite> sites = SamplePhantomSites(world, detector, rng);
  Tracker tracker(detector.association_gate_m, detector.process_noise_m, detector.position_noise_m,
                  detector.radius_noise_m);
  const sim::RenderRequest request{"front", opt.frame_width, opt.frame_height, false, true, true};
  for (size_t f = 0; f < route.size(); ++f) {
    world.SetBasePose({route[f].x_m, route[f].y_m, route[f].yaw_deg});
    const sim::Frame frame = renderer.Render(world, request);
    const Eigen::Vector3d origin = frame.X_WC.translation();
    octomap::Pointcloud cloud;
    const auto& k = frame.intrinsics;
    for (int v = 0; v < k.height; v += opt.pixel_stride) {
      for (int u = 0; u < k.width; u += opt.pixel_stride) {
        const float depth = frame.depth_m[static_cast<size_t>(v) * k.width + u];
        if (!(depth > 0)) continue;
        const Eigen::Vector3d p = PixelToWorld(k, frame.X_WC, u, v, depth);
        cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                        static_cast<float>(p.z()));
      }
    }
    tree.insertPointCloud(cloud, octomap::point3d(origin.x(), origin.y(), origin.z()),
                          opt.max_range_m,
                          /*lazy_eval=*/false, /*discretize=*/true);
    tracker.Update(DetectPlants(world, frame, detector, sites, rng));
    tracker.CountMisses(frame, detector.max_range_m);
    if (progress) progress(static_cast<int>(f + 1), static_cast<int>(route.size()));
  }

  SemanticMap map;
  map.scene = scene.spec.name;
  map.scene_hash = SceneHash(scene);
  map.mode = "noisy";
  map.seed = seed;
  map.detector = detector.Canonical();
  map.inflation_radius_m = opt.inflation_radius_m;
  map.grid = SceneGrid(scene, opt.resolution_m, Cell::kUnknown);
  // Project the height band: occupied if any voxel in it is, free if all observed voxels are free.
  const double res = opt.resolution_m;
  for (int iy = 0; iy < map.grid.height; ++iy) {
    for (int ix = 0; ix < map.grid.width; ++ix) {
      const Eigen::Vector2d c = map.grid.CenterOf(ix, iy);
      bool seen = false, occupied = false;
      for (double z = opt.band_min_z_m + res / 2; z < opt.band_max_z_m && !occupied; z += res) {
        const octomap::OcTreeNode* node = tree.search(c.x(), c.y(), z);
        if (node == nullptr) continue;
        seen = true;
        occupied = tree.isNodeOccupied(node);
      }
      map.grid.Set(ix, iy, occupied ? Cell::kOccupied : seen ? Cell::kFree : Cell::kUnknown);
    }
  }
  map.inflated = Inflate(map.grid, map.inflation_radius_m);
  map.octree = internal::OccupancyOctreeFromTree(tree, scene.spec.name + " noisy octree");
  int id = 0;
  for (const Track& t : tracker.tracks()) {
    if (t.hits < detector.min_observations) continue;
    MapObject o;
    o.id = id++;
    o.label = LabelOfCrop(t.crop);
    o.position_W = t.state.head<3>();
    o.radius_m = std::max(0.05, t.state[3]);
    o.confidence = Tracker::Confidence(t);
    o.observations = t.hits;
    map.objects.push_back(o);
  }
  return map;
}

}  // namespace horti::perception
