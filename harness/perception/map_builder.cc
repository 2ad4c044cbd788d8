#include "harness/perception/map_builder.h"

#include <mujoco/mujoco.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "harness/perception/camera_geometry.h"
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
  const mjModel* m = world.model();
  const mjData* d = world.data();
  SemanticMap map;
  map.scene = scene.spec.name;
  map.scene_hash = SceneHash(scene);
  map.mode = "gt";
  map.inflation_radius_m = opt.inflation_radius_m;
  map.grid = SceneGrid(scene, opt.resolution_m, Cell::kFree);
  for (int g = 0; g < m->ngeom; ++g) {
    const scenes::GeomInfo& info = world.GeomSemantics(g);
    if (info.part == scenes::Part::kFloor || info.part == scenes::Part::kRobot) continue;
    const double* pos = d->geom_xpos + 3 * g;
    const double* mat = d->geom_xmat + 9 * g;
    if (m->geom_type[g] == mjGEOM_BOX && std::abs(mat[8]) > 0.999) {
      // Upright boxes (walls, table tops): their exact footprint.
      const double* s = m->geom_size + 3 * g;
      if (pos[2] + s[2] < opt.band_min_z_m || pos[2] - s[2] > opt.band_max_z_m) continue;
      FillRect(map.grid, {pos[0], pos[1]}, s[0], s[1], std::atan2(mat[3], mat[0]));
      continue;
    }
    // Everything else by its bounding sphere (stems, leaves, fruit, table legs).
    const double r = m->geom_rbound[g];
    if (pos[2] + r < opt.band_min_z_m || pos[2] - r > opt.band_max_z_m) continue;
    FillDisc(map.grid, {pos[0], pos[1]}, r);
  }
  map.inflated = Inflate(map.grid, map.inflation_radius_m);
  map.objects = GroundTruthObjects(scene);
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
