#include "harness/episode/expert_agent.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <queue>
#include <set>
#include <type_traits>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/control/arm_controller.h"
#include "harness/control/motion.h"
#include "harness/control/planning_grid.h"
#include "harness/perception/camera_geometry.h"
#include "tasks/generator.h"
#include "tasks/plant_selection.h"

namespace horti::episode {
namespace {

using perception::Cell;
using perception::OccupancyGrid;
using Status = tasks::SubgoalState::Status;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kTipStepM = 0.05;  // move_tip_camera's fixed step
// Route stops dry-run before the expert drives to the first one.
constexpr int kStopVerifications = 12;
// Failed stops of one plant after which the expert rules the plant out for the subgoal.
constexpr int kStopsPerPlant = 3;

double WrapDeg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

std::string Num(double v, int digits = 2) { return FormatNumber(v, digits); }

Eigen::Vector2d RoundMm(const Eigen::Vector2d& p) {
  return {std::round(p.x() * 1000) / 1000, std::round(p.y() * 1000) / 1000};
}

double BearingDeg(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(to.y() - from.y(), to.x() - from.x()) / kDeg;
}

// --- grid distances -------------------------------------------------------------------------

bool IsFree(const OccupancyGrid& g, int x, int y) {
  return g.InBounds(x, y) && g.At(x, y) == Cell::kFree;
}

struct GridMove {
  int dx, dy;
  float cost;
};

// 8-connected moves plus knight moves: grid paths then stay within 3% of straight-line lengths,
// which is what the base planner's shortcut and smoothed paths approach.
const std::vector<GridMove>& GridMoves() {
  static const auto* moves = [] {
    auto* m = new std::vector<GridMove>;
    for (int dx = -2; dx <= 2; ++dx) {
      for (int dy = -2; dy <= 2; ++dy) {
        const int a = std::abs(dx), b = std::abs(dy);
        if ((a == 0 && b == 0) || (a == 2 && b != 1) || (b == 2 && a != 1)) continue;
        m->push_back({dx, dy, static_cast<float>(std::hypot(dx, dy))});
      }
    }
    return m;
  }();
  return *moves;
}

int Sign(int v) { return (v > 0) - (v < 0); }

// A move may not cut an occupied corner: the cells the straight segment passes through must be
// free.
bool MoveAllowed(const OccupancyGrid& g, int x, int y, const GridMove& m) {
  if (!IsFree(g, x + m.dx, y + m.dy)) return false;
  const int a = std::abs(m.dx), b = std::abs(m.dy);
  if (a == 1 && b == 1) return IsFree(g, x + m.dx, y) && IsFree(g, x, y + m.dy);
  if (a == 2) return IsFree(g, x + Sign(m.dx), y) && IsFree(g, x + Sign(m.dx), y + m.dy);
  if (b == 2) return IsFree(g, x, y + Sign(m.dy)) && IsFree(g, x + m.dx, y + Sign(m.dy));
  return true;
}

// Seeds for a distance field from a world point: its cell when free, else (as the base planner's
// start escape does) the free cells within 0.3 m, at their distance.
std::vector<std::pair<int, float>> SeedsAt(const OccupancyGrid& g, const Eigen::Vector2d& p) {
  const auto [ix, iy] = g.CellOf(p.x(), p.y());
  if (IsFree(g, ix, iy)) return {{iy * g.width + ix, 0.0f}};
  std::vector<std::pair<int, float>> seeds;
  const int r = static_cast<int>(std::ceil(0.3 / g.resolution_m));
  for (int y = iy - r; y <= iy + r; ++y) {
    for (int x = ix - r; x <= ix + r; ++x) {
      if (!IsFree(g, x, y)) continue;
      const double d = (g.CenterOf(x, y) - p).norm();
      if (d <= 0.3) seeds.push_back({y * g.width + x, static_cast<float>(d)});
    }
  }
  return seeds;
}

// Dijkstra over the free cells (metres); cells farther than `bound_m` stay infinite.
std::vector<float> DistanceField(const OccupancyGrid& g,
                                 const std::vector<std::pair<int, float>>& seeds, float bound_m) {
  std::vector<float> dist(g.cells.size(), kInf);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (const auto& [cell, d] : seeds) {
    if (d < dist[cell]) {
      dist[cell] = d;
      queue.push({d, cell});
    }
  }
  const float res = static_cast<float>(g.resolution_m);
  while (!queue.empty()) {
    const auto [d, cell] = queue.top();
    queue.pop();
    if (d > dist[cell]) continue;
    const int x = cell % g.width, y = cell / g.width;
    for (const GridMove& m : GridMoves()) {
      const float nd = d + m.cost * res;
      if (nd > bound_m) continue;
      const int n = (y + m.dy) * g.width + (x + m.dx);
      if (!MoveAllowed(g, x, y, m) || nd >= dist[n]) continue;
      dist[n] = nd;
      queue.push({nd, n});
    }
  }
  return dist;
}

// --- demands ----------------------------------------------------------------------------------

// What the pending inspections of one navigation subgoal ask of its plant: key -> count.
using Demands = std::map<std::string, int>;

std::string DemandKey(const tasks::InspectionSubgoal& insp) {
  return insp.attribute.empty() ? insp.part : insp.part + "/" + insp.attribute;
}

bool Satisfies(const tasks::PlantTargets* inventory, const Demands& demands) {
  for (const auto& [key, count] : demands) {
    const size_t slash = key.find('/');
    const std::string part = key.substr(0, slash);
    const std::string attribute = slash == std::string::npos ? "" : key.substr(slash + 1);
    if (inventory == nullptr || inventory->Count(part, attribute) < count) return false;
  }
  return true;
}

// --- targets ----------------------------------------------------------------------------------

// A photograph target as the judge counts it: one object, or the union of a cluster's members.
struct Target {
  std::string key;                                // the judge's key: "object 12", "cluster 3"
  std::vector<int> geoms;                         // MuJoCo geom ids whose pixels count for it
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // aim point
  double radius_m = 0;                            // of the main geom's bounding sphere
  std::vector<int> shape_geoms;  // the geoms whose silhouettes count (fruit or core, no calyx)
};

// Sorted half-extents of a mesh's vertices (in the mesh's own frame).
std::array<double, 3> MeshExtents(const mjModel* m, int mesh) {
  std::array<double, 3> lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
  for (int i = 0; i < m->mesh_vertnum[mesh]; ++i) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], static_cast<double>(v[3 * i + k]));
      hi[k] = std::max(hi[k], static_cast<double>(v[3 * i + k]));
    }
  }
  std::array<double, 3> e{};
  for (int k = 0; k < 3; ++k) e[k] = 0.5 * (hi[k] - lo[k]);
  std::sort(e.begin(), e.end());
  return e;
}

// Expected pixels of one geom seen from `z_m` by a camera with focal length `f_px` and an image
// `height_px` tall, from its shape: spheres and ellipsoids as discs, rods (capsules, cylinders, rod
// meshes) as strips cut off by the image, leaf blades at an average tilt.
double GeomPixels(const mjModel* m, int g, double z_m, double f_px, double height_px) {
  const double* s = m->geom_size + 3 * g;
  const double k = f_px / z_m;
  auto rod = [&](double r, double half_length) {
    return 2 * r * k * std::min(2 * half_length * k, height_px) + kPi * r * r * k * k;
  };
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      return kPi * s[0] * s[0] * k * k;
    case mjGEOM_ELLIPSOID: {
      double a[3] = {s[0], s[1], s[2]};
      std::sort(a, a + 3);
      return 0.7 * kPi * a[1] * a[2] * k * k;
    }
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER:
      return rod(s[0], s[1]);
    case mjGEOM_MESH: {
      const std::array<double, 3> e = MeshExtents(m, m->geom_dataid[g]);
      if (e[0] > 0.5 * e[1]) return rod(e[1], e[2]);  // round section: a rod
      return 0.5 * kPi * e[1] * e[2] * k * k;         // a flat blade
    }
    default:
      return kPi * m->geom_rbound[g] * m->geom_rbound[g] * k * k;
  }
}

// The targets of plant `plant_id` for an inspection (part and attribute), as the judge forms them.
std::vector<Target> TargetsOf(const sim::World& world, int plant_id, const std::string& part,
                              const std::string& attribute) {
  const mjModel* m = world.model();
  const mjData* d = world.data();
  struct Object {
    std::vector<int> geoms;
    int main = -1;
    int cluster = -1;
    scenes::Part part = scenes::Part::kStem;
    std::string color, ripeness;
  };
  std::map<int, Object> objects;
  for (int g = 0; g < world.geom_count(); ++g) {
    const scenes::GeomInfo& info = world.GeomSemantics(g);
    if (info.plant_id != plant_id) continue;
    Object& o = objects[info.object_id];
    o.geoms.push_back(g);
    if (o.main < 0 || info.part == scenes::Part::kFruit) {
      o.main = g;
      o.part = info.part;
      o.cluster = info.cluster_id;
      o.color = info.color;
      o.ripeness = info.ripeness;
    }
  }
  auto pos = [d](int g) {
    return Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  };
  std::vector<Target> out;
  if (part == "fruit_cluster" || part == "lettuce_head") {
    struct Union {
      std::vector<int> geoms;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double weight = 0;
      std::vector<int> shape;
      bool has_core = false, all_match = true;
    };
    std::map<int, Union> unions;
    for (const auto& [id, o] : objects) {
      if (o.cluster < 0) continue;
      const bool member = part == "fruit_cluster" ? o.part == scenes::Part::kFruit
                                                  : (o.part == scenes::Part::kLettuceHead ||
                                                     o.part == scenes::Part::kLeaf);
      if (!member) continue;
      Union& u = unions[o.cluster];
      u.geoms.insert(u.geoms.end(), o.geoms.begin(), o.geoms.end());
      u.shape.push_back(o.main);
      if (o.part == scenes::Part::kLettuceHead) {
        u.has_core = true;
        u.sum += 10 * pos(o.main);  // aim at the head's core
        u.weight += 10;
      } else {
        u.sum += pos(o.main);
        u.weight += 1;
      }
      if (o.part == scenes::Part::kFruit &&
          !tasks::AttributeMatches(attribute, o.color, o.ripeness)) {
        u.all_match = false;
      }
    }
    for (const auto& [id, u] : unions) {
      if (part == "lettuce_head" && !u.has_core) continue;
      if (!u.all_match) continue;
      out.push_back({"cluster " + std::to_string(id), u.geoms, u.sum / u.weight, 0.03, u.shape});
    }
    return out;
  }
  for (const auto& [id, o] : objects) {
    if (scenes::PartName(o.part) != part) continue;
    if (!tasks::AttributeMatches(attribute, o.color, o.ripeness)) continue;
    out.push_back({"object " + std::to_string(id),
                   o.geoms,
                   pos(o.main),
                   std::min(0.05, m->geom_rbound[o.main]),
                   {o.main}});
  }
  return out;
}

// The scanning configuration's tip camera, in the base frame: this far ahead of the base centre,
// looking along the heading (measured on the robot model; refreshed whenever the arm is seen in
// that configuration).
constexpr double kScanningForwardM = 0.265;

// How far sideways from the base's axis the tip camera must go to come down to height `h_m` from
// the scanning pose in one move: lower poses straight ahead would swing the forearm into the
// base's front camera (measured on the arm, with margin).
double MinLateral(double h_m) {
  if (h_m >= 0.95) return 0.0;
  if (h_m >= 0.35) return 0.22;
  if (h_m >= 0.25) return 0.28;
  return 0.32;
}
constexpr double kMaxLateralM = 0.42;
constexpr double kMinCameraHeightM = 0.18, kMaxCameraHeightM = 1.6;

// The optical frame of a tip camera looking horizontally along heading `yaw_deg`.
Eigen::Matrix3d HorizontalCamera(double yaw_deg) {
  const double c = std::cos(yaw_deg * kDeg), s = std::sin(yaw_deg * kDeg);
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(s, -c, 0);  // image right
  R.col(1) = Eigen::Vector3d(0, 0, -1);  // image down
  R.col(2) = Eigen::Vector3d(c, s, 0);   // forward
  return R;
}

// A base pose from which one target can be photographed with one centring move: the tip camera,
// taken from the scanning pose sideways by `lateral_m` and down or up to the target, lands
// `standoff_m` in front of it.
struct ShotPose {
  int plant_id = -1;
  Target target;
  double standoff_m = 0;
  Eigen::Vector2d p_W = Eigen::Vector2d::Zero();  // base position
  double yaw_deg = 0;
  double lateral_m = 0;  // positive: the camera to the left of the base's axis
  int cell = -1;
  int side = 0;  // 0..3: viewed towards the east, north, west or south
  double score = 0;
};

// What the planner and the agent share: the scene's plants, their shot poses and inventory.
class Site {
 public:
  Site(const EpisodeView& view, const OccupancyGrid& grid, const ExpertOptions& options)
      : view_(view),
        grid_(grid),
        options_(options),
        inventory_(tasks::TargetInventory(view.tools.world.scene().metadata)) {
    for (size_t n = 0; n < view.task.navigation.size(); ++n) {
      accepted_.push_back(view.judge.AcceptedPlants(static_cast<int>(n)));
    }
  }

  const EpisodeView& view() const { return view_; }
  const OccupancyGrid& grid() const { return grid_; }
  const ExpertOptions& options() const { return options_; }
  const std::vector<int>& accepted(int nav) const { return accepted_[nav]; }

  const tasks::PlantTargets* InventoryOf(int plant_id) const {
    for (const auto& t : inventory_) {
      if (t.plant_id == plant_id) return &t;
    }
    return nullptr;
  }

  // Pending inspections of navigation subgoal `nav`, as indices into the judge's order.
  std::vector<int> PendingInspections(int nav) const {
    std::vector<int> out;
    const auto& order = view_.judge.order();
    for (size_t i = 0; i < order.size(); ++i) {
      if (order[i].kind == tasks::SubgoalRef::Kind::kInspection &&
          view_.task.inspection[order[i].index].navigation == nav &&
          view_.judge.states()[i].status == Status::kPending) {
        out.push_back(static_cast<int>(i));
      }
    }
    return out;
  }

  const tasks::InspectionSubgoal& InspectionAt(int order_index) const {
    return view_.task.inspection[view_.judge.order()[order_index].index];
  }

  // Pending inspections of navigation subgoal `nav`, as demands.
  Demands PendingDemands(int nav) const {
    Demands d;
    for (int i : PendingInspections(nav)) ++d[DemandKey(InspectionAt(i))];
    return d;
  }

  // The farthest close-up distance (in whole centimetres) at which the target should cover
  // `standoff_margin` times the judge's minimum share of the image.
  double StandoffFor(const Target& t) const {
    const sim::World& world = view_.tools.world;
    const double f = 0.5 * 480 / std::tan(0.5 * world.CameraFovyDeg(world.CameraId("tip")) * kDeg);
    const double need = options_.standoff_margin * options_.judge.min_area_fraction * 640 * 480;
    for (double z = options_.max_standoff_m; z > options_.min_standoff_m; z -= 0.01) {
      double px = 0;
      for (int g : t.shape_geoms) px += GeomPixels(world.model(), g, z, f, 480);
      if (px >= need) return z;
    }
    return options_.min_standoff_m;
  }

  // Fraction of rays from `from` to points spread over the target that reach one of its geoms
  // first (the robot's own geoms are not in the way: the arm will have moved).
  double Visibility(const Target& t, const Eigen::Vector3d& from, const Eigen::Matrix3d& R) const {
    const sim::World& world = view_.tools.world;
    const mjModel* m = world.model();
    const mjData* d = world.data();
    int hits = 0, rays = 0;
    const double r = 0.5 * t.radius_m;
    const double offsets[5][2] = {{0, 0}, {r, 0}, {-r, 0}, {0, r}, {0, -r}};
    for (const auto& o : offsets) {
      const Eigen::Vector3d to = t.p_W + o[0] * R.col(0) + o[1] * R.col(1);
      const Eigen::Vector3d dir = to - from;
      mjtNum pnt[3] = {from.x(), from.y(), from.z()};
      mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
      int geom = -1;
      const mjtNum dist = mj_ray(m, d, pnt, vec, nullptr, 1, -1, &geom);
      ++rays;
      if (dist < 0 || geom < 0) continue;
      if (world.GeomSemantics(geom).part == scenes::Part::kRobot ||
          std::find(t.geoms.begin(), t.geoms.end(), geom) != t.geoms.end()) {
        ++hits;
      }
    }
    return static_cast<double>(hits) / rays;
  }

  // Every shot pose for the plant's targets of (part, attribute), best first. `bind`: the pose
  // must also put the stem within the judge's reach and front cone (with 5 degrees of margin).
  // `visibility`: score (and require) an unoccluded view, which costs ray tests.
  std::vector<ShotPose> ShotPoses(int plant_id, const std::string& part,
                                  const std::string& attribute,
                                  const std::set<std::string>& exclude, bool bind,
                                  bool visibility) const {
    const sim::World& world = view_.tools.world;
    const scenes::PlantInfo* plant = tasks::FindPlant(world.scene().metadata, plant_id);
    HORTI_CHECK(plant != nullptr, "no plant " + std::to_string(plant_id));
    const Eigen::Vector2d stem = plant->position_W.head<2>();
    const tasks::JudgeOptions& judge = options_.judge;
    std::vector<ShotPose> out;
    for (const Target& t : TargetsOf(world, plant_id, part, attribute)) {
      if (exclude.count(t.key)) continue;
      const double h = t.p_W.z();
      if (h < kMinCameraHeightM || h > kMaxCameraHeightM) continue;
      const double s = StandoffFor(t);
      const double min_lateral = MinLateral(h);
      std::vector<double> laterals;
      if (min_lateral == 0) laterals = {0.0};
      laterals.push_back(min_lateral > 0 ? min_lateral : 0.22);
      laterals.push_back(-laterals.back());
      for (int k = 0; k < 24; ++k) {
        const double yaw = k * 15.0;
        const Eigen::Vector2d v(std::cos(yaw * kDeg), std::sin(yaw * kDeg));
        const Eigen::Vector2d n(-v.y(), v.x());
        // Prefer targets on the near side of the stem.
        const double behind = (t.p_W.head<2>() - stem).dot(v);
        const Eigen::Matrix3d R = HorizontalCamera(yaw);
        std::optional<double> vis;
        for (int steps = 0; steps <= 3; ++steps) {
          for (double lateral : laterals) {
            // In whole millimetres, as navigate_to_map_point is sent it: the dry runs then see
            // the base exactly where it will stand.
            const Eigen::Vector2d p = RoundMm(
                t.p_W.head<2>() - (kScanningForwardM + steps * kTipStepM + s) * v - lateral * n);
            const auto [ix, iy] = grid_.CellOf(p.x(), p.y());
            if (!IsFree(grid_, ix, iy)) continue;
            const double facing = std::abs(WrapDeg(BearingDeg(p, stem) - yaw));
            if (bind && (facing > judge.front_half_angle_deg - 5 ||
                         (stem - p).norm() > judge.reach_radius_m - 0.05)) {
              continue;
            }
            if (scenes::PoseConflict(world.scene(), p.x(), p.y(), yaw) || !TurnFree(p)) continue;
            double score =
                3 * std::abs(lateral) + facing / 45 + 4 * std::max(0.0, behind + 0.05) + steps;
            if (visibility) {
              if (!vis) vis = Visibility(t, t.p_W - s * R.col(2), R);
              if (*vis < 0.6) continue;
              score += 10 * (1 - *vis);
            }
            const int side = static_cast<int>(std::lround(yaw / 90.0)) % 4;
            out.push_back({plant_id, t, s, p, yaw, lateral, iy * grid_.width + ix, side, score});
          }
        }
      }
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const ShotPose& a, const ShotPose& b) { return a.score < b.score; });
    return out;
  }

  // Whether the base can turn a full circle at p without touching a wall, a table or a stem
  // zone (every whole degree; the rotate tool checks every 3 degrees from wherever it starts): a
  // stop where it can is one it can also leave whatever its heading on arrival.
  bool TurnFree(const Eigen::Vector2d& p) const {
    const std::pair<long, long> key{std::lround(p.x() * 1000), std::lround(p.y() * 1000)};
    auto it = turn_free_.find(key);
    if (it != turn_free_.end()) return it->second;
    bool free = true;
    for (int k = 0; k < 360 && free; ++k) {
      free = !scenes::PoseConflict(view_.tools.world.scene(), p.x(), p.y(), k);
    }
    turn_free_.emplace(key, free);
    return free;
  }

  // The route's stops at a plant for a navigation subgoal: on each side (at most four), the best
  // shot pose of its first pending inspection that has not been rejected, cached per plant and
  // demand.
  std::vector<ShotPose> StopsOf(int plant_id, int nav) {
    if (rejected_plants_.count({plant_id, nav})) return {};
    const std::vector<int> pending = PendingInspections(nav);
    const std::string demand = pending.empty() ? "" : DemandKey(InspectionAt(pending.front()));
    const std::string key = std::to_string(plant_id) + "|" + demand;
    auto it = stops_.find(key);
    if (it == stops_.end()) {
      std::vector<ShotPose> all;
      if (!pending.empty()) {
        const auto& insp = InspectionAt(pending.front());
        all = ShotPoses(plant_id, insp.part, insp.attribute, {}, true, false);
      }
      it = stops_.emplace(key, std::move(all)).first;
    }
    std::vector<ShotPose> out;
    std::array<bool, 4> taken{};
    for (const ShotPose& p : it->second) {
      if (taken[p.side] || rejected_.count(StopKey(p))) continue;
      taken[p.side] = true;
      out.push_back(p);
    }
    return out;
  }

  // Takes a stop out of StopsOf (a dry run found no photo from it); the side's next best pose
  // takes its place.
  void Reject(const ShotPose& p) { rejected_.insert(StopKey(p)); }
  // Takes every stop of a plant for a navigation subgoal out (its inspections cannot all be
  // photographed).
  void RejectPlant(int plant_id, int nav) { rejected_plants_.insert({plant_id, nav}); }

 private:
  EpisodeView view_;
  const OccupancyGrid& grid_;
  ExpertOptions options_;
  std::vector<tasks::PlantTargets> inventory_;
  std::vector<std::vector<int>> accepted_;
  std::map<std::string, std::vector<ShotPose>> stops_;  // every binding shot pose, best first
  std::set<std::string> rejected_;
  std::set<std::pair<int, int>> rejected_plants_;  // (plant, navigation subgoal)
  mutable std::map<std::pair<long, long>, bool> turn_free_;

  static std::string StopKey(const ShotPose& p) {
    return std::to_string(p.plant_id) + "|" + std::to_string(p.cell) + "|" + Num(p.yaw_deg, 1) +
           "|" + p.target.key;
  }
};

// --- the judge's binding rule, simulated ------------------------------------------------------

struct BindingState {
  std::vector<int> nav_plant;  // per navigation subgoal: bound plant, -1 none
  std::vector<char> pending;   // per navigation subgoal: still pending in the judge
  std::vector<char> to_serve;  // per navigation subgoal: a stop must still serve it
};

BindingState CurrentBindings(const EpisodeView& view) {
  const size_t n = view.task.navigation.size();
  BindingState s{std::vector<int>(n, -1), std::vector<char>(n, 0), std::vector<char>(n, 0)};
  const auto& order = view.judge.order();
  const auto& states = view.judge.states();
  for (size_t i = 0; i < order.size(); ++i) {
    const int nav = order[i].kind == tasks::SubgoalRef::Kind::kNavigation
                        ? order[i].index
                        : view.task.inspection[order[i].index].navigation;
    if (order[i].kind == tasks::SubgoalRef::Kind::kNavigation) {
      s.pending[nav] = states[i].status == Status::kPending;
      if (states[i].status == Status::kAchieved) s.nav_plant[nav] = states[i].plant_id;
      if (states[i].status == Status::kPending) s.to_serve[nav] = 1;
    } else if (states[i].status == Status::kAchieved) {
      // An inspection of a skipped navigation subgoal binds its plant too.
      s.nav_plant[nav] = states[i].plant_id;
    }
  }
  // A skipped navigation subgoal still needs a stop while inspections of it are pending on no
  // bound plant.
  for (size_t i = 0; i < order.size(); ++i) {
    if (order[i].kind != tasks::SubgoalRef::Kind::kInspection) continue;
    const int nav = view.task.inspection[order[i].index].navigation;
    if (states[i].status == Status::kPending && !s.pending[nav] && s.nav_plant[nav] < 0) {
      s.to_serve[nav] = 1;
    }
  }
  return s;
}

bool PlantFree(const BindingState& s, int plant_id, int except_nav) {
  for (size_t n = 0; n < s.nav_plant.size(); ++n) {
    if (static_cast<int>(n) != except_nav && s.nav_plant[n] == plant_id) return false;
  }
  return true;
}

bool RowFree(const EpisodeView& view, const BindingState& s, int plant_id, int nav) {
  if (!view.task.navigation[nav].selector.different_row) return true;
  const auto& meta = view.tools.world.scene().metadata;
  const int row = tasks::FindPlant(meta, plant_id)->row_id;
  for (size_t n = 0; n < s.nav_plant.size(); ++n) {
    if (static_cast<int>(n) == nav || s.nav_plant[n] < 0 ||
        !view.task.navigation[n].selector.different_row) {
      continue;
    }
    if (tasks::FindPlant(meta, s.nav_plant[n])->row_id == row) return false;
  }
  return true;
}

// The judge's TryBindNavigation at a base pose: (navigation subgoal, plant) or (-1, -1).
std::pair<int, int> SimulateBinding(const Site& site, const BindingState& s, double x, double y,
                                    double yaw_deg, const tasks::JudgeOptions& judge) {
  const auto& meta = site.view().tools.world.scene().metadata;
  for (size_t n = 0; n < s.pending.size(); ++n) {
    if (!s.pending[n]) continue;
    int best = -1;
    double best_d = 1e9;
    for (int plant_id : site.accepted(static_cast<int>(n))) {
      if (!PlantFree(s, plant_id, static_cast<int>(n)) ||
          !RowFree(site.view(), s, plant_id, static_cast<int>(n))) {
        continue;
      }
      const scenes::PlantInfo* p = tasks::FindPlant(meta, plant_id);
      const double dx = p->position_W.x() - x, dy = p->position_W.y() - y;
      const double d = std::hypot(dx, dy);
      if (d > judge.reach_radius_m) continue;
      if (std::abs(WrapDeg(std::atan2(dy, dx) / kDeg - yaw_deg)) > judge.front_half_angle_deg) {
        continue;
      }
      if (d < best_d) {
        best_d = d;
        best = plant_id;
      }
    }
    if (best >= 0) return {static_cast<int>(n), best};
  }
  return {-1, -1};
}

// Which subgoal a stop at `a` serves, given the bindings so far: the subgoal the judge binds there
// (which must bind a's own plant), else a skipped subgoal that accepts the plant; -1 when the stop
// would serve none, or would bind a plant that lacks the subgoal's targets.
int ServedAt(const Site& site, const BindingState& s, const ShotPose& a,
             const tasks::JudgeOptions& judge) {
  const auto [nav, plant] = SimulateBinding(site, s, a.p_W.x(), a.p_W.y(), a.yaw_deg, judge);
  if (nav >= 0) {
    if (plant != a.plant_id) return -1;
    return Satisfies(site.InventoryOf(plant), site.PendingDemands(nav)) ? nav : -1;
  }
  for (size_t n = 0; n < s.to_serve.size(); ++n) {
    if (!s.to_serve[n] || s.pending[n]) continue;
    const auto& acc = site.accepted(static_cast<int>(n));
    if (std::find(acc.begin(), acc.end(), a.plant_id) == acc.end()) continue;
    if (!PlantFree(s, a.plant_id, static_cast<int>(n)) ||
        !RowFree(site.view(), s, a.plant_id, static_cast<int>(n))) {
      continue;
    }
    if (Satisfies(site.InventoryOf(a.plant_id), site.PendingDemands(static_cast<int>(n)))) {
      return static_cast<int>(n);
    }
  }
  return -1;
}

// --- the route search -------------------------------------------------------------------------

class RouteSearch {
 public:
  RouteSearch(Site& site, const tasks::JudgeOptions& judge, const std::set<int>& banned_cells,
              bool exhaustive)
      : site_(site), judge_(judge), exhaustive_(exhaustive) {
    const BindingState s = CurrentBindings(site.view());
    std::set<int> plants;
    for (size_t n = 0; n < s.to_serve.size(); ++n) {
      if (!s.to_serve[n]) continue;
      const Demands d = site.PendingDemands(static_cast<int>(n));
      for (int p : site.accepted(static_cast<int>(n))) {
        if (Satisfies(site.InventoryOf(p), d)) plants.insert(p);
      }
    }
    for (int p : plants) {
      for (size_t n = 0; n < s.to_serve.size(); ++n) {
        const auto& acc = site.accepted(static_cast<int>(n));
        if (!s.to_serve[n] || std::find(acc.begin(), acc.end(), p) == acc.end()) continue;
        for (const ShotPose& a : site.StopsOf(p, static_cast<int>(n))) {
          if (banned_cells.count(a.cell)) continue;
          const bool dup = std::any_of(nodes_.begin(), nodes_.end(), [&](const ShotPose& b) {
            return b.plant_id == a.plant_id && b.cell == a.cell && b.yaw_deg == a.yaw_deg;
          });
          if (!dup) nodes_.push_back(a);
        }
      }
    }
    fields_.resize(nodes_.size());
    bounds_.assign(nodes_.size(), -1);
  }

  ExpertRoute Run(const Eigen::Vector2d& start) {
    BindingState s = CurrentBindings(site_.view());
    total_ = static_cast<int>(std::count(s.to_serve.begin(), s.to_serve.end(), 1));
    start_field_ = DistanceField(site_.grid(), SeedsAt(site_.grid(), start), kInf);
    std::vector<std::pair<int, int>> seq;  // (node, nav)
    std::vector<double> legs;
    Search(s, -1, 0.0, seq, legs);
    ExpertRoute route;
    route.unserved = total_ - static_cast<int>(best_seq_.size());
    for (size_t i = 0; i < best_seq_.size(); ++i) {
      const ShotPose& a = nodes_[best_seq_[i].first];
      route.stops.push_back(
          {best_seq_[i].second, a.plant_id, a.p_W.x(), a.p_W.y(), a.yaw_deg, best_legs_[i]});
      route.grid_path_m += best_legs_[i];
    }
    return route;
  }

  // The first stop of the last Run's route, or nullptr.
  const ShotPose* first_stop() const {
    return best_seq_.empty() ? nullptr : &nodes_[best_seq_.front().first];
  }

 private:
  const std::vector<float>& FieldOf(int node, float bound) {
    if (bounds_[node] < bound) {
      fields_[node] = DistanceField(site_.grid(), {{nodes_[node].cell, 0.0f}}, bound);
      bounds_[node] = bound;
    }
    return fields_[node];
  }

  bool Better(int served, double cost) const {
    return served > best_served_ || (served == best_served_ && cost < best_cost_ - 1e-9);
  }

  void Search(BindingState& s, int last, double cost, std::vector<std::pair<int, int>>& seq,
              std::vector<double>& legs) {
    const int served = static_cast<int>(seq.size());
    if (Better(served, cost)) {
      best_served_ = served;
      best_cost_ = cost;
      best_seq_ = seq;
      best_legs_ = legs;
    }
    if (served == total_) return;
    const bool complete = best_served_ == total_;
    const float bound =
        exhaustive_ || !complete ? kInf : static_cast<float>(best_cost_ - cost + 1e-6);
    const std::vector<float>& field = last < 0 ? start_field_ : FieldOf(last, bound);
    std::vector<std::pair<float, int>> next;
    for (size_t i = 0; i < nodes_.size(); ++i) {
      const float d = field[nodes_[i].cell];
      if (!std::isfinite(d)) continue;
      bool used = false;
      for (const auto& [node, nav] : seq)
        used = used || nodes_[node].plant_id == nodes_[i].plant_id;
      if (!used) next.push_back({d, static_cast<int>(i)});
    }
    std::sort(next.begin(), next.end());
    for (const auto& [d, i] : next) {
      if (!exhaustive_ && best_served_ == total_ && cost + d >= best_cost_ - 1e-9) break;
      const int nav = ServedAt(site_, s, nodes_[i], judge_);
      if (nav < 0) continue;
      const BindingState saved = s;
      s.nav_plant[nav] = nodes_[i].plant_id;
      s.pending[nav] = 0;
      s.to_serve[nav] = 0;
      seq.push_back({i, nav});
      legs.push_back(d);
      Search(s, i, cost + d, seq, legs);
      seq.pop_back();
      legs.pop_back();
      s = saved;
    }
  }

  Site& site_;
  const tasks::JudgeOptions& judge_;
  bool exhaustive_;
  std::vector<ShotPose> nodes_;
  std::vector<std::vector<float>> fields_;
  std::vector<float> bounds_;
  std::vector<float> start_field_;
  int total_ = 0;
  int best_served_ = -1;
  double best_cost_ = std::numeric_limits<double>::infinity();
  std::vector<std::pair<int, int>> best_seq_;
  std::vector<double> best_legs_;
};

// --- the agent --------------------------------------------------------------------------------

class ExpertAgent : public agent::Agent {
 public:
  ExpertAgent(const EpisodeView& view, ExpertOptions options)
      : view_(view),
        world_(view.tools.world),
        options_((options.Validate(), options)),
        grid_(control::PlanningGrid(view.tools.map.inflated, view.tools.world.scene())),
        site_(view_, grid_, options_),
        tip_camera_(view.tools.world.CameraId("tip")),
        scanning_(scenes::FindArmConfiguration("scanning", "expert").joints) {}

  void Begin(const agent::EpisodeStart& start) override {
    for (const auto& t : start.tools) {
      if (t.name == "rotate_robot") rotate_tool_ = t.name;
      if (t.name == "rotate_robot_and_move_forward" && rotate_tool_.empty()) rotate_tool_ = t.name;
    }
  }

  agent::Turn Next() override {
    if (view_.judge.AllAchieved()) return Done("every subgoal is achieved");
    if (view_.judge.AllResolved()) return Done("nothing is left to do");
    for (int guard = 0; guard < 12; ++guard) {
      if (auto turn = Step()) return *turn;
    }
    return Done("no plan reaches the remaining subgoals");
  }

  void Observe(const agent::ToolCall& call, const agent::Observation& observation) override {
    const bool ok = observation.status == StepStatus::kOk;
    frame_fresh_ = call.name == "capture_tip_camera_image" && ok;
    if (drive_ && call.name == "navigate_to_map_point") {
      ++drive_->nav_calls;
      // A drive that could not even start (blocked turning in place) would fail the same way
      // again: give up on the stop.
      if (!ok && (BaseXY() - drive_->from).norm() < 0.01) drive_->failed = true;
    }
    if (drive_ && call.name == rotate_tool_) ++drive_->turns;
    if (plan_ && plan_->sent) AfterPlannedAction(call);
    if (!shot_) return;
    if (call.name == "move_tip_camera") {
      ++shot_->depth_moves;
      if (!ok) shot_->depth_blocked = true;
    }
    if (call.name == "center_tip_camera_on_target_point") {
      ++shot_->centers;
      // An unpredicted centring the arm refused: this target is out of its reach from here.
      if (!ok) {
        banned_targets_.insert(shot_->pose.target.key);
        shot_.reset();
        return;
      }
    }
    if (call.name == "capture_tip_camera_image" && shot_->final_capture) {
      shot_->final_capture = false;
      ++shot_->captures;
      AfterCapture();
    }
  }

  void Notify(const std::string&) override {
    // The judge's state already says what was skipped; the next turn moves on from it.
    shot_.reset();
    plan_.reset();
  }

 private:
  struct Visit {
    int nav = -1;
    int plant_id = -1;
    std::optional<ShotPose> first;  // where to bind the plant, while the subgoal is pending
  };
  struct Drive {
    ShotPose goal;
    bool planned = false;
    std::optional<Eigen::Vector2d> pre;  // a point behind the goal, to arrive facing the target
    bool pre_done = false;
    int nav_calls = 0, turns = 0;
    bool failed = false;
    Eigen::Vector2d from = Eigen::Vector2d::Zero();  // where the last navigate call started
  };
  struct Shot {
    int order_index = -1;  // the inspection, as an index into the judge's order
    ShotPose pose;
    bool needs_base = false;  // the base must first drive to pose.p_W
    bool arm_ready = false;
    int centers = 0, depth_moves = 0, captures = 0;
    bool depth_blocked = false, final_capture = false, retry = false;
  };

  // A sequence of arm tool calls for one inspection whose outcome was predicted on the arm
  // controller and renderer of the episode: the last call is the capture the judge should accept.
  enum class ArmAction { kScanning, kLook, kCenter, kForward, kBackward, kCapture };
  struct ArmPlan {
    int order_index = -1;  // the inspection, as an index into the judge's order
    Target target;
    Eigen::Vector3d aim_W = Eigen::Vector3d::Zero();  // the point to centre on
    std::vector<ArmAction> actions;                   // still to send, first first
    std::vector<Eigen::Vector3d> p_WC;  // predicted camera position before each action
    double share = 0;                   // predicted share of the image the target covers
    bool sent = false;                  // actions.front() was sent and awaits its observation
    bool validated = false;             // PlanStillWorks checked the centring on the real frame
  };

  // The move_tip_camera direction of a depth step.
  static control::TipDirection TipDirectionOf(ArmAction a) {
    HORTI_CHECK(a == ArmAction::kForward || a == ArmAction::kBackward, "not a depth step");
    return a == ArmAction::kForward ? control::TipDirection::kForward
                                    : control::TipDirection::kBackward;
  }

  static agent::Turn Done(const std::string& message) {
    agent::Turn t;
    t.kind = agent::Turn::Kind::kDone;
    t.message = message;
    return t;
  }

  static agent::Turn Call(const std::string& name, nlohmann::json args,
                          const std::string& reasoning) {
    args["reasoning"] = reasoning;
    agent::Turn t;
    t.kind = agent::Turn::Kind::kToolCall;
    t.call.name = name;
    t.call.arguments_json = args.dump();
    t.call.reasoning = reasoning;
    return t;
  }

  const scenes::PlantInfo& PlantOf(int id) const {
    return *tasks::FindPlant(world_.scene().metadata, id);
  }

  std::string PlantName(int id) const {
    return perception::LabelOfCrop(PlantOf(id).crop) + " " + std::to_string(id);
  }

  Eigen::Vector2d BaseXY() const {
    const sim::BasePose b = world_.base_pose();
    return {b.x_m, b.y_m};
  }

  bool ArmAtScanning() const {
    const auto q = world_.arm_joints();
    for (int i = 0; i < 6; ++i) {
      if (std::abs(q[i] - scanning_[i]) > 1e-6) return false;
    }
    return true;
  }

  Status NavStatus(int nav) const {
    const auto& order = view_.judge.order();
    for (size_t i = 0; i < order.size(); ++i) {
      if (order[i].kind == tasks::SubgoalRef::Kind::kNavigation && order[i].index == nav) {
        return view_.judge.states()[i].status;
      }
    }
    HORTI_UNREACHABLE("navigation subgoal not in the judge's order");
  }

  // Pending inspections of a navigation subgoal that the expert has not given up on.
  std::vector<int> OpenInspections(int nav) const {
    std::vector<int> out;
    for (int i : site_.PendingInspections(nav)) {
      if (!given_up_.count(i)) out.push_back(i);
    }
    return out;
  }

  std::set<std::string> ExcludedTargets() const {
    std::set<std::string> out = banned_targets_;
    out.insert(dry_excluded_.begin(), dry_excluded_.end());
    for (const auto& s : view_.judge.states()) {
      if (!s.target.empty()) out.insert(s.target);
    }
    return out;
  }

  // Chooses what to do next: a bound plant with photos left, else the next stop of the route.
  bool ChooseVisit() {
    const BindingState s = CurrentBindings(view_);
    for (size_t n = 0; n < s.nav_plant.size(); ++n) {
      if (s.nav_plant[n] >= 0 && !OpenInspections(static_cast<int>(n)).empty()) {
        visit_ = Visit{static_cast<int>(n), s.nav_plant[n], std::nullopt};
        return true;
      }
    }
    // The route's first stop must be one from which a dry run photographs its plant's first
    // pending inspection: a stop that fails is rejected and the route searched again, with the
    // next best pose on that side of the plant in its place.
    std::optional<Visit> unverified;
    for (int attempt = 0; attempt < kStopVerifications; ++attempt) {
      RouteSearch search(site_, options_.judge, banned_cells_, false);
      const ExpertRoute route = search.Run(BaseXY());
      if (route.stops.empty() || search.first_stop() == nullptr) break;
      const Visit visit{route.stops.front().navigation, route.stops.front().plant_id,
                        *search.first_stop()};
      if (!unverified) unverified = visit;
      if (StopWorks(visit)) {
        visit_ = visit;
        return true;
      }
      site_.Reject(*visit.first);
      // A plant whose best poses on several sides all fail is one whose targets the arm cannot
      // reach: another plant is a better bet than its remaining poses.
      if (++failed_stops_[{visit.plant_id, visit.nav}] >= kStopsPerPlant) {
        site_.RejectPlant(visit.plant_id, visit.nav);
      }
    }
    // No stop verified: the first route's stop is still the best guess.
    visit_ = unverified;
    return visit_.has_value();
  }

  // Whether a dry run at the visit's stop (the base there, the arm from home) finds a photo for
  // the first open inspection of its navigation subgoal.
  bool StopWorks(const Visit& visit) {
    const std::vector<int> open = OpenInspections(visit.nav);
    if (open.empty()) return true;
    const bool fresh = frame_fresh_;
    frame_fresh_ = false;  // no tip frame exists at the stop yet
    const bool works = AtPose(*visit.first, [&] {
      const std::optional<ArmPlan> plan = PlanArm(visit.plant_id, {open.front()});
      if (!plan) return false;
      if (open.size() > 1 && !RestFeasible(visit, open, plan->target.key)) {
        site_.RejectPlant(visit.plant_id, visit.nav);
        return false;
      }
      return true;
    });
    frame_fresh_ = fresh;
    return works;
  }

  // Runs `dry_run` with the base at `pose` and the arm home, then puts the world back exactly as
  // it was (restored bit for bit: degrees and back would not be).
  template <class DryRun>
  std::invoke_result_t<DryRun&> AtPose(const ShotPose& pose, DryRun&& dry_run) {
    const std::vector<mjtNum> qpos0(world_.data()->qpos, world_.data()->qpos + world_.model()->nq);
    const std::array<double, 6> q0 = world_.arm_joints();
    world_.SetBasePose({pose.p_W.x(), pose.p_W.y(), pose.yaw_deg});
    world_.SetArmJoints(scenes::FindArmConfiguration("home", "expert").joints);
    auto result = dry_run();
    std::copy(qpos0.begin(), qpos0.end(), world_.data()->qpos);
    world_.SetArmJoints(q0);  // and the forward kinematics of the restored state
    return result;
  }

  // With the base at the visit's stop: whether every open inspection after the first has a
  // target of its own (other than `first_key`) with a predicted photo, from this stop (the arm
  // from scanning) or from another shot pose around the plant.
  bool RestFeasible(const Visit& visit, const std::vector<int>& open,
                    const std::string& first_key) {
    dry_excluded_ = {first_key};
    bool feasible = true;
    for (size_t i = 1; i < open.size() && feasible; ++i) {
      if (const std::optional<ArmPlan> plan = PlanArm(visit.plant_id, {open[i]})) {
        dry_excluded_.insert(plan->target.key);
      } else if (const std::optional<Shot> shot = VerifiedDrive(visit.plant_id, {open[i]})) {
        dry_excluded_.insert(shot->pose.target.key);
      } else {
        feasible = false;
      }
    }
    dry_excluded_.clear();
    return feasible;
  }

  bool VisitDone() const {
    if (!visit_) return true;
    if (NavStatus(visit_->nav) == Status::kPending) return false;
    return OpenInspections(visit_->nav).empty();
  }

  // The first move that folds the arm from where it is, dry-run: straight home, back to scanning
  // (from where home works), or a tip step backward or up (from where home works). Leaves the arm
  // where it was; nullopt when none works.
  enum class Fold { kHome, kScanning, kBackward, kUp };
  std::optional<Fold> FoldingMove() {
    const std::array<double, 6> q0 = world_.arm_joints();
    auto works = [&](const std::function<bool()>& moves) {
      const bool ok = moves();
      world_.SetArmJoints(q0);
      return ok;
    };
    auto home = [&] { return Arm().GoToConfiguration("home").ok(); };
    if (works(home)) return Fold::kHome;
    if (!ArmAtScanning() &&
        works([&] { return Arm().GoToConfiguration("scanning").ok() && home(); })) {
      return Fold::kScanning;
    }
    for (const auto& [direction, fold] :
         {std::pair{control::TipDirection::kBackward, Fold::kBackward},
          std::pair{control::TipDirection::kUp, Fold::kUp}}) {
      if (works([&, direction = direction] {
            return Arm().MoveTip(direction).status == control::ArmResult::Status::kOk && home();
          })) {
        return fold;
      }
    }
    return std::nullopt;
  }

  // Sends the arm home, or first where a dry run shows the way home is open from (FoldingMove);
  // home when nothing does.
  agent::Turn ArmHome(const std::string& why) {
    const Fold fold = FoldingMove().value_or(Fold::kHome);
    switch (fold) {
      case Fold::kHome:
        return Call("set_joint_configuration", {{"configuration_mode", "home_position"}}, why);
      case Fold::kScanning:
        return Call("set_joint_configuration", {{"configuration_mode", "scanning_position"}},
                    "The arm cannot fold straight from here; going back to scanning first, from "
                    "where it can.");
      case Fold::kBackward:
      case Fold::kUp: {
        const std::string name = fold == Fold::kUp ? "up" : "backward";
        return Call("move_tip_camera", {{"direction", name}},
                    "The arm cannot fold from here; moving the tip camera " + name +
                        " first, from where it can.");
      }
    }
    return Call("set_joint_configuration", {{"configuration_mode", "home_position"}}, why);
  }

  // One decision; nullopt when the state changed and the decision is to be made again.
  std::optional<agent::Turn> Step() {
    if (visit_ && VisitDone()) {
      visit_.reset();
      shot_.reset();
      drive_.reset();
    }
    if (!visit_ && !ChooseVisit()) return Done("no reachable plant serves the remaining subgoals");
    if (NavStatus(visit_->nav) == Status::kPending) {
      if (!visit_->first) {
        visit_.reset();
        return std::nullopt;
      }
      if (auto turn = DriveTo(*visit_->first)) return turn;
      // Arrived (or gave up) without binding the plant: the plan was wrong here; try another.
      banned_cells_.insert(visit_->first->cell);
      visit_.reset();
      drive_.reset();
      return std::nullopt;
    }
    const int bound = CurrentBindings(view_).nav_plant[visit_->nav];
    return Photograph(bound >= 0 ? bound : visit_->plant_id);
  }

  double PathHeading(const std::vector<Eigen::Vector2d>& waypoints) const {
    for (size_t i = waypoints.size(); i >= 2; --i) {
      const Eigen::Vector2d d = waypoints[i - 1] - waypoints[i - 2];
      if (d.norm() > 1e-3) return std::atan2(d.y(), d.x()) / kDeg;
    }
    return world_.base_pose().yaw_deg;
  }

  // Whether arriving at (p, yaw) would let the judge bind anything but `plant_id`.
  bool BindsWrongPlant(const Eigen::Vector2d& p, double yaw_deg, int plant_id) const {
    const auto [nav, plant] =
        SimulateBinding(site_, CurrentBindings(view_), p.x(), p.y(), yaw_deg, options_.judge);
    return nav >= 0 && plant != plant_id;
  }

  // Decides whether to come in through a point behind the goal, so that the last leg is straight
  // along the goal's heading: when the planned path would end facing elsewhere by less than the
  // smallest turn the tools allow, or would end in a pose that binds the wrong plant.
  std::optional<Eigen::Vector2d> PrePoint(const ShotPose& goal) const {
    const control::PlanResult plan = control::PlanPath(grid_, BaseXY(), goal.p_W);
    if (!plan.ok() || plan.status == control::PlanStatus::kGoalSnapped) return std::nullopt;
    const double arrive = PathHeading(plan.waypoints);
    const double delta = std::abs(WrapDeg(goal.yaw_deg - arrive));
    const bool polar = rotate_tool_ == "rotate_robot";
    const bool wrong = BindsWrongPlant(goal.p_W, arrive, goal.plant_id);
    if (!wrong && (delta <= 3 || !polar || delta >= 20)) return std::nullopt;
    const Eigen::Vector2d v(std::cos(goal.yaw_deg * kDeg), std::sin(goal.yaw_deg * kDeg));
    for (double back : {0.35, 0.5, 0.25, 0.7}) {
      const Eigen::Vector2d pre = RoundMm(goal.p_W - back * v);
      const auto [ix, iy] = grid_.CellOf(pre.x(), pre.y());
      if (!IsFree(grid_, ix, iy) || !control::SegmentIsFree(grid_, pre, goal.p_W) ||
          !site_.TurnFree(pre)) {
        continue;
      }
      const control::PlanResult to_pre = control::PlanPath(grid_, BaseXY(), pre);
      if (!to_pre.ok() || to_pre.status == control::PlanStatus::kGoalSnapped) continue;
      if (BindsWrongPlant(pre, PathHeading(to_pre.waypoints), goal.plant_id)) continue;
      return pre;
    }
    return std::nullopt;
  }

  agent::Turn Navigate(const Eigen::Vector2d& p, int plant_id, const std::string& why) {
    if (drive_) drive_->from = BaseXY();
    return Call(
        "navigate_to_map_point",
        {{"x", RoundMm(p).x()}, {"y", RoundMm(p).y()}, {"object_name", PlantName(plant_id)}}, why);
  }

  // Drives to a shot pose; nullopt once there (or when it cannot get there: drive_->failed).
  std::optional<agent::Turn> DriveTo(const ShotPose& goal) {
    if (!drive_ || drive_->goal.cell != goal.cell || drive_->goal.yaw_deg != goal.yaw_deg) {
      drive_ = Drive{goal};
    }
    Drive& d = *drive_;
    if (d.failed) return std::nullopt;
    const std::string plant = PlantName(goal.plant_id);
    if ((BaseXY() - goal.p_W).norm() > 0.05) {
      if (d.nav_calls >= 4) {
        d.failed = true;
        return std::nullopt;
      }
      if (!control::ArmIsHome(world_)) {
        return ArmHome("The base only drives with the arm folded; folding it before driving.");
      }
      if (!d.planned) {
        d.pre = PrePoint(goal);
        d.planned = true;
      }
      if (d.pre && !d.pre_done) {
        if ((BaseXY() - *d.pre).norm() > 0.05) {
          return Navigate(*d.pre, goal.plant_id,
                          "Driving to the aisle point " + Num((goal.p_W - *d.pre).norm()) +
                              " m short of my stop at " + plant + ", to come in facing it.");
        }
        d.pre_done = true;
      }
      return Navigate(goal.p_W, goal.plant_id,
                      "Driving to the free floor " +
                          Num((PlantOf(goal.plant_id).position_W.head<2>() - goal.p_W).norm()) +
                          " m from " + plant + ", where the tip camera reaches its " +
                          goal.target.key + ".");
    }
    const double delta = WrapDeg(goal.yaw_deg - world_.base_pose().yaw_deg);
    const bool polar = rotate_tool_ == "rotate_robot";
    if (std::abs(delta) > 3 && !rotate_tool_.empty() && (!polar || std::abs(delta) >= 20) &&
        d.turns < 2) {
      if (!control::ArmIsHome(world_)) {
        return ArmHome("The base only turns with the arm folded; folding it first.");
      }
      // To a thousandth of a degree: the dry runs at the stop assumed its exact heading.
      const double angle = std::min(180.0, std::round(std::abs(delta) * 1000) / 1000);
      const std::string why = "Turning " + Num(angle, 1) + " degrees to face " + plant + ".";
      if (polar) {
        return Call("rotate_robot", {{"angle", angle}, {"direction", delta > 0 ? "left" : "right"}},
                    why);
      }
      return Call("rotate_robot_and_move_forward",
                  {{"angle", angle},
                   {"direction", delta > 0 ? "counterclockwise" : "clockwise"},
                   {"distance", 0}},
                  why);
    }
    return std::nullopt;
  }

  Eigen::Isometry3d Camera() const { return world_.CameraPose(tip_camera_); }

  // The next target of an inspection and where to photograph it from: from where the base stands
  // when one centring move reaches it, else from the best shot pose, whichever needs fewer calls.
  std::optional<Shot> PlanShot(int order_index, int plant_id) {
    const auto& insp = site_.InspectionAt(order_index);
    const std::set<std::string> excluded = ExcludedTargets();
    const sim::BasePose b = world_.base_pose();
    const Eigen::Vector2d v(std::cos(b.yaw_deg * kDeg), std::sin(b.yaw_deg * kDeg));
    const Eigen::Vector2d n(-v.y(), v.x());
    const Eigen::Matrix3d R = HorizontalCamera(b.yaw_deg);
    const double arm_calls = ArmAtScanning() ? 0 : 1;
    std::optional<Shot> best;
    double best_cost = 1e9;
    for (const Target& t : TargetsOf(world_, plant_id, insp.part, insp.attribute)) {
      if (excluded.count(t.key)) continue;
      const Eigen::Vector2d rel = t.p_W.head<2>() - BaseXY();
      const double fwd = rel.dot(v), lateral = rel.dot(n), h = t.p_W.z();
      if (h < kMinCameraHeightM || h > kMaxCameraHeightM) continue;
      if (std::abs(lateral) < MinLateral(h) - 0.02 || std::abs(lateral) > kMaxLateralM) continue;
      const double s = site_.StandoffFor(t);
      const double steps = std::round((fwd - kScanningForwardM - s) / kTipStepM);
      if (steps < -2 || steps > 4) continue;
      const double vis = site_.Visibility(t, t.p_W - s * R.col(2), R);
      if (vis < 0.6) continue;
      const double cost = arm_calls + 3 + std::abs(steps) + 10 * (1 - vis);
      if (cost < best_cost - 1e-9) {
        best_cost = cost;
        Shot shot;
        shot.order_index = order_index;
        shot.pose = {plant_id, t, s, BaseXY(), b.yaw_deg, lateral, -1, 0, 0};
        best = shot;
      }
    }
    const double drive_calls = (control::ArmIsHome(world_) ? 0 : 1) + 2 + 1 + 3;
    if (best_cost > drive_calls) {
      std::vector<ShotPose> poses =
          site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, true);
      // When no view is clear, the least occluded one is still worth a photo.
      if (poses.empty()) {
        poses = site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, false);
      }
      for (const ShotPose& p : poses) {
        if (banned_cells_.count(p.cell) || BindsWrongPlant(p.p_W, p.yaw_deg, plant_id)) continue;
        if (drive_calls + 0.5 * p.score < best_cost - 1e-9) {
          Shot shot;
          shot.order_index = order_index;
          shot.pose = p;
          shot.needs_base = true;
          best = shot;
        }
        break;
      }
    }
    return best;
  }

  // The pixel of the last tip frame to centre on so that p_W comes to the image centre: the one
  // whose depth point lies nearest to the optical axis through p_W, or on a retry the target's
  // visible pixel nearest to its mask centroid (the judge scores the visible part).
  std::optional<std::pair<int, int>> CentringPixel(const Shot& s) const {
    const auto& frame = view_.tools.last_tip_frame;
    if (!frame || frame->depth_m.empty()) return std::nullopt;
    const auto& k = frame->intrinsics;
    if (s.retry && !frame->geom_ids.empty()) {
      const auto& geoms = s.pose.target.geoms;
      double su = 0, sv = 0;
      int count = 0;
      for (int v = 0; v < k.height; ++v) {
        for (int u = 0; u < k.width; ++u) {
          const int g = frame->geom_ids[static_cast<size_t>(v) * k.width + u];
          if (g >= 0 && std::find(geoms.begin(), geoms.end(), g) != geoms.end()) {
            su += u;
            sv += v;
            ++count;
          }
        }
      }
      if (count > 0) {
        const double cu = su / count, cv = sv / count;
        double best = 1e18;
        std::optional<std::pair<int, int>> out;
        for (int v = 0; v < k.height; ++v) {
          for (int u = 0; u < k.width; ++u) {
            const size_t i = static_cast<size_t>(v) * k.width + u;
            const int g = frame->geom_ids[i];
            if (g < 0 || frame->depth_m[i] <= 0 ||
                std::find(geoms.begin(), geoms.end(), g) == geoms.end()) {
              continue;
            }
            const double e = (u - cu) * (u - cu) + (v - cv) * (v - cv);
            if (e < best) {
              best = e;
              out = {{u, v}};
            }
          }
        }
        if (out) return out;
      }
    }
    return PixelFor(s.pose.target.p_W);
  }

  // The pixel of the last tip frame whose depth point lies nearest to the optical axis through
  // `aim_W` once the camera is centred on it (same offset from the axis).
  std::optional<std::pair<int, int>> PixelFor(const Eigen::Vector3d& aim_W) const {
    const auto& frame = view_.tools.last_tip_frame;
    if (!frame || frame->depth_m.empty()) return std::nullopt;
    const auto& k = frame->intrinsics;
    const Eigen::Matrix3d R = frame->X_WC.linear();
    const Eigen::Vector3d rel = aim_W - frame->X_WC.translation();
    const double want_x = rel.dot(R.col(0)), want_y = rel.dot(R.col(1));
    double best = 1e18;
    std::optional<std::pair<int, int>> out;
    for (int v = 0; v < k.height; v += 2) {
      for (int u = 0; u < k.width; u += 2) {
        const float z = frame->depth_m[static_cast<size_t>(v) * k.width + u];
        if (z <= 0) continue;
        const double x = (u - k.cx) / k.fx * z, y = (v - k.cy) / k.fy * z;
        const double e = (x - want_x) * (x - want_x) + (y - want_y) * (y - want_y);
        if (e < best) {
          best = e;
          out = {{u, v}};
        }
      }
    }
    return out;
  }

  // After a close-up the judge rejected: come closer when the target was small and centre on what
  // is visible of it, or give up on it after captures_per_target photos.
  void AfterCapture() {
    if (!shot_) return;
    if (view_.judge.states()[shot_->order_index].status != Status::kPending) {
      shot_.reset();
      return;
    }
    const auto& capture = view_.tools.captures.back();
    int pixels = 0;
    const bool cluster = shot_->pose.target.key.rfind("cluster", 0) == 0;
    for (const auto& o : capture.objects) {
      const std::string key = cluster ? "cluster " + std::to_string(o.cluster_id)
                                      : "object " + std::to_string(o.object_id);
      if (key == shot_->pose.target.key) pixels += o.pixels;
    }
    if (shot_->captures >= options_.captures_per_target || pixels == 0) {
      banned_targets_.insert(shot_->pose.target.key);
      shot_.reset();
      return;
    }
    const double share = static_cast<double>(pixels) / (capture.width * capture.height);
    if (share < options_.judge.min_area_fraction * 1.3) {
      shot_->pose.standoff_m =
          std::max(options_.min_standoff_m, shot_->pose.standoff_m - kTipStepM);
    }
    shot_->retry = true;
    shot_->centers = 0;
  }

  std::optional<agent::Turn> Photograph(int plant) {
    const std::vector<int> open = OpenInspections(visit_->nav);
    if (open.empty()) {
      visit_.reset();
      return std::nullopt;
    }
    if (shot_ && std::find(open.begin(), open.end(), shot_->order_index) == open.end()) {
      shot_.reset();
    }
    if (PlanHolds() && PlanStillWorks()) return RunPlan();
    plan_.reset();
    if (!shot_) {
      plan_ = PlanArm(plant, open);
      if (plan_) return RunPlan();
      shot_ = VerifiedDrive(plant, open);
      // Before an unpredicted attempt, a wider search: a photo missed here is a skipped subgoal.
      if (!shot_) shot_ = VerifiedDrive(plant, open, 48, 8);
      if (!shot_) shot_ = PlanShot(open.front(), plant);
      if (!shot_) {
        given_up_.insert(open.front());
        return std::nullopt;
      }
    }
    Shot& s = *shot_;
    const std::string what = s.pose.target.key + " of " + PlantName(plant);
    if (s.needs_base) {
      if (auto turn = DriveTo(s.pose)) return turn;
      if (drive_ && drive_->failed) {
        banned_cells_.insert(s.pose.cell);
        shot_.reset();
        drive_.reset();
        return std::nullopt;
      }
      s.needs_base = false;
      drive_.reset();
      // The target the dry run verified from this pose first, then any other.
      plan_ = PlanTarget(s.order_index, s.pose.target, !ArmAtScanning(), frame_fresh_);
      if (!plan_) plan_ = PlanArm(plant, open);
      if (plan_) {
        shot_.reset();
        return RunPlan();
      }
    }
    if (!s.arm_ready) {
      if (!ArmAtScanning()) {
        return Call("set_joint_configuration", {{"configuration_mode", "scanning_position"}},
                    "Raising the tip camera to look for " + what + ".");
      }
      s.arm_ready = true;
    }
    const Eigen::Isometry3d X_WC = Camera();
    const Eigen::Vector3d rel = s.pose.target.p_W - X_WC.translation();
    const double x = rel.dot(X_WC.linear().col(0)), y = rel.dot(X_WC.linear().col(1));
    const double z = rel.dot(X_WC.linear().col(2));
    const bool off_axis = s.retry || std::hypot(x, y) > 0.02;
    if (off_axis && s.centers < (s.retry ? 1 : 2)) {
      if (!frame_fresh_) {
        return Call("capture_tip_camera_image", nlohmann::json::object(),
                    "Looking with the tip camera before moving it to " + what + ".");
      }
      if (auto px = CentringPixel(s)) {
        return Call("center_tip_camera_on_target_point", {{"x", px->first}, {"y", px->second}},
                    "Centring the tip camera on " + what + ", seen at pixel (" +
                        std::to_string(px->first) + ", " + std::to_string(px->second) + ").");
      }
    }
    const int steps = static_cast<int>(std::lround((z - s.pose.standoff_m) / kTipStepM));
    if (steps != 0 && !s.depth_blocked && s.depth_moves < 6) {
      return Call("move_tip_camera", {{"direction", steps > 0 ? "forward" : "backward"}},
                  "Bringing the tip camera to " + Num(s.pose.standoff_m) + " m from " + what + ".");
    }
    s.final_capture = true;
    return Call("capture_tip_camera_image", nlohmann::json::object(),
                "Taking the close-up photo of " + what + ".");
  }

  // --- predicted arm plans ----------------------------------------------------------------------

  // The controller for trying arm moves before asking for them: the episode's own (the tool's
  // octree checks and planning budget, so that a move it predicts is the move the tool makes; with
  // a smaller joint-space budget the two can take different paths), else one configured the same.
  control::ArmController& Arm() {
    if (view_.tools.arm != nullptr) return *view_.tools.arm;
    if (!own_arm_) {
      own_arm_ = std::make_unique<control::ArmController>(
          world_, control::ArmObstacles::Octree(view_.tools.map.octree), control::ArmOptions{});
    }
    return *own_arm_;
  }

  // Whether the tip camera looks horizontally along the base's heading, as from scanning: the
  // orientation every move_tip_camera and centring keeps.
  bool CameraHorizontal() const {
    const Eigen::Matrix3d R = Camera().linear();
    return (R.col(2) - HorizontalCamera(world_.base_pose().yaw_deg).col(2)).norm() < 0.02;
  }

  // The target's share of a low-resolution tip image at the arm's current pose, and whether the
  // judge (with margins for the lower resolution) would accept it there.
  struct Prediction {
    double share = 0;
    bool passes = false;
  };
  Prediction Predict(const Target& t) {
    // A coarse grid of pixels, each a ray against the geoms near the camera's view: the tip
    // camera's segmentation without rendering it (a software render costs ~50 ms).
    constexpr int kW = 64, kH = 48;
    const mjModel* m = world_.model();
    const mjData* d = world_.data();
    const Eigen::Isometry3d X_WC = Camera();
    const Eigen::Matrix3d R = X_WC.linear();
    const Eigen::Vector3d c = X_WC.translation();
    const sim::CameraIntrinsics& k = TipIntrinsics();
    std::vector<char>& mask = target_mask_;
    mask.assign(world_.geom_count(), 0);
    double far = 0;
    for (int g : t.geoms) {
      mask[g] = 1;
      const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                              d->geom_xpos[3 * g + 2]);
      far = std::max(far, (p - c).dot(R.col(2)) + m->geom_rbound[g]);
    }
    // Half-angles of the view, widened by each geom's bounding sphere below.
    const double tan_x = (0.5 * k.width + 1) / k.fx, tan_y = (0.5 * k.height + 1) / k.fy;
    std::vector<int>& near = near_geoms_;
    near.clear();
    for (int g = 0; g < m->ngeom; ++g) {
      if (m->geom_type[g] == mjGEOM_PLANE || m->geom_group[g] > 2 || m->geom_rgba[4 * g + 3] == 0) {
        continue;
      }
      const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                              d->geom_xpos[3 * g + 2]);
      const Eigen::Vector3d q = R.transpose() * (p - c);
      const double r = m->geom_rbound[g];
      if (q.z() + r <= 0 || q.z() - r > far) continue;
      const double zc = std::max(q.z(), 0.0);
      if (std::abs(q.x()) - r > tan_x * zc + r || std::abs(q.y()) - r > tan_y * zc + r) continue;
      near.push_back(g);
    }
    double su = 0, sv = 0;
    int n = 0;
    const mjtNum pnt[3] = {c.x(), c.y(), c.z()};
    for (int j = 0; j < kH; ++j) {
      for (int i = 0; i < kW; ++i) {
        const double u = (i + 0.5) * k.width / kW - 0.5, v = (j + 0.5) * k.height / kH - 0.5;
        const Eigen::Vector3d dir = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1);
        const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
        const double len2 = dir.squaredNorm();
        double best = 1e18;
        int hit = -1;
        for (int g : near) {
          const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                                  d->geom_xpos[3 * g + 2]);
          // Bounding-sphere test first: the ray's closest approach to the geom's centre.
          const Eigen::Vector3d w = p - c;
          const double along = w.dot(dir) / len2;
          const double r = m->geom_rbound[g];
          if ((w - along * dir).squaredNorm() > r * r) continue;
          if (along - r / std::sqrt(len2) > best) continue;
          const double dist = m->geom_type[g] == mjGEOM_MESH
                                  ? mj_rayMesh(m, d, g, pnt, vec)
                                  : mju_rayGeom(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g,
                                                m->geom_size + 3 * g, pnt, vec, m->geom_type[g]);
          if (dist >= 0 && dist < best) {
            best = dist;
            hit = g;
          }
        }
        if (hit >= 0 && mask[hit]) {
          su += u;
          sv += v;
          ++n;
        }
      }
    }
    Prediction p;
    p.share = static_cast<double>(n) / (kW * kH);
    if (n == 0) return p;
    const tasks::JudgeOptions& judge = view_.judge.options();
    const double dx = su / n - k.cx, dy = sv / n - k.cy;
    p.passes = p.share >= 1.3 * judge.min_area_fraction &&
               std::abs(dx) <= 0.42 * judge.central_fraction * k.width &&
               std::abs(dy) <= 0.42 * judge.central_fraction * k.height;
    return p;
  }

  const sim::CameraIntrinsics& TipIntrinsics() {
    if (!tip_intrinsics_) {
      tip_intrinsics_ = view_.tools.renderer.Intrinsics(
          world_, "tip", view_.tools.options.camera_width, view_.tools.options.camera_height);
    }
    return *tip_intrinsics_;
  }

  // A tip frame at the current (simulated) camera pose in which one pixel sees `aim_W`, for a dry
  // run of center_tip_camera_on_target_point; the pixel is returned in `u`, `v`.
  sim::Frame SyntheticFrame(const Eigen::Vector3d& aim_W, int& u, int& v) {
    TipIntrinsics();
    sim::Frame f;
    f.camera = "tip";
    f.intrinsics = tip_intrinsics_.value();
    f.X_WC = Camera();
    const auto& k = f.intrinsics;
    const Eigen::Vector3d rel = f.X_WC.linear().transpose() * (aim_W - f.X_WC.translation());
    // Any depth works as long as the pixel stays in the image: CenterOn only uses the point's
    // offset from the optical axis.
    double z = std::max({rel.z(), 0.05, 1.05 * std::abs(rel.x()) * k.fx / (k.cx - 1),
                         1.05 * std::abs(rel.y()) * k.fy / (k.cy - 1)});
    u = static_cast<int>(std::lround(k.fx * rel.x() / z + k.cx));
    v = static_cast<int>(std::lround(k.fy * rel.y() / z + k.cy));
    f.depth_m.assign(static_cast<size_t>(k.width) * k.height, 0.0f);
    f.depth_m[static_cast<size_t>(v) * k.width + u] = static_cast<float>(z);
    return f;
  }

  // The cheapest predicted plan for target `t` of inspection `order_index` starting with the arm
  // where it is (`reset` false; the camera must look as from scanning) or from scanning. The arm is
  // left where it was. nullopt when no centring and at most five depth steps give a photo the
  // judge accepts.
  std::optional<ArmPlan> PlanTarget(int order_index, const Target& t, bool reset, bool fresh) {
    // From scanning the plan depends only on where the base stands, where the arm starts and the
    // target (the scene is static): dry runs repeated from the same state are looked up.
    if (!reset) return PlanTargetUncached(order_index, t, reset, fresh);
    const sim::BasePose b = world_.base_pose();
    std::string key = t.key;
    for (double v : {b.x_m, b.y_m, b.yaw_deg})
      key += "|" + std::to_string(std::bit_cast<uint64_t>(v));
    for (double v : world_.arm_joints()) key += "|" + std::to_string(std::bit_cast<uint64_t>(v));
    auto it = plan_cache_.find(key);
    if (it == plan_cache_.end()) {
      it = plan_cache_.emplace(key, PlanTargetUncached(order_index, t, reset, fresh)).first;
    }
    std::optional<ArmPlan> plan = it->second;
    if (plan) plan->order_index = order_index;
    return plan;
  }

  std::optional<ArmPlan> PlanTargetUncached(int order_index, const Target& t, bool reset,
                                            bool fresh) {
    const std::array<double, 6> q0 = world_.arm_joints();
    ArmPlan plan;
    plan.order_index = order_index;
    plan.target = t;
    plan.aim_W = t.p_W;
    auto restore = [&] { world_.SetArmJoints(q0); };
    auto push = [&](ArmAction a) {
      plan.actions.push_back(a);
      plan.p_WC.push_back(Camera().translation());
    };
    if (reset) {
      push(ArmAction::kScanning);
      if (!Arm().GoToConfiguration("scanning").ok()) {
        restore();
        return std::nullopt;
      }
    }
    Prediction here = Predict(t);
    if (here.passes) {
      push(ArmAction::kCapture);
      plan.share = here.share;
      restore();
      return plan;
    }
    if (reset || !fresh) push(ArmAction::kLook);
    push(ArmAction::kCenter);
    const std::array<double, 6> q_start = world_.arm_joints();
    const std::vector<ArmAction> prefix = plan.actions;
    const std::vector<Eigen::Vector3d> prefix_p = plan.p_WC;
    // Off-centre aim points when the direct one cannot be reached: the judge only needs the
    // target's centroid in the middle of the image.
    const Eigen::Matrix3d R = Camera().linear();
    const double o = std::clamp(
        0.6 * site_.StandoffFor(t) * 0.2 * TipIntrinsics().width / TipIntrinsics().fx, 0.01, 0.05);
    const Eigen::Vector3d offsets[] = {Eigen::Vector3d::Zero(), -o * R.col(1), o * R.col(1),
                                       -o * R.col(0), o * R.col(0)};
    for (const Eigen::Vector3d& offset : offsets) {
      world_.SetArmJoints(q_start);
      plan.aim_W = t.p_W + offset;
      plan.actions = prefix;
      plan.p_WC = prefix_p;
      if (!reset && fresh) {
        const auto px = PixelFor(plan.aim_W);
        if (!px) continue;
        Arm().CenterOn(*view_.tools.last_tip_frame, px->first, px->second);
      } else {
        int u = 0, v = 0;
        const sim::Frame f = SyntheticFrame(plan.aim_W, u, v);
        Arm().CenterOn(f, u, v);
      }
      if (StepsToPass(plan, t)) {
        restore();
        return plan;
      }
    }
    restore();
    return std::nullopt;
  }

  // From the centred pose, the fewest forward or backward steps (at most five towards the
  // standoff, two the other way) after which `t` passes; appends them and the capture to `plan`.
  bool StepsToPass(ArmPlan& plan, const Target& t) {
    auto push = [&](ArmAction a) {
      plan.actions.push_back(a);
      plan.p_WC.push_back(Camera().translation());
    };
    const std::array<double, 6> q_centred = world_.arm_joints();
    const std::vector<ArmAction> prefix = plan.actions;
    const std::vector<Eigen::Vector3d> prefix_p = plan.p_WC;
    const double z = (plan.aim_W - Camera().translation()).dot(Camera().linear().col(2));
    const ArmAction first = z > site_.StandoffFor(t) ? ArmAction::kForward : ArmAction::kBackward;
    const ArmAction second =
        first == ArmAction::kForward ? ArmAction::kBackward : ArmAction::kForward;
    for (const auto& [dir, max_steps] : {std::pair{first, 5}, std::pair{second, 2}}) {
      world_.SetArmJoints(q_centred);
      plan.actions = prefix;
      plan.p_WC = prefix_p;
      for (int k = 0; k <= max_steps; ++k) {
        if (k > 0) {
          push(dir);
          const control::ArmResult r = Arm().MoveTip(TipDirectionOf(dir));
          if (r.status == control::ArmResult::Status::kFailed) break;
        }
        const Prediction p = Predict(t);
        // A photo pose the arm could not fold from would strand the robot there.
        if (p.passes && !FoldingMove()) break;
        if (p.passes) {
          push(ArmAction::kCapture);
          plan.share = p.share;
          return true;
        }
      }
    }
    return false;
  }

  // The cheapest predicted plan over the open inspections of `plant_id` and their unused targets,
  // from the arm's current pose and from scanning.
  std::optional<ArmPlan> PlanArm(int plant_id, const std::vector<int>& open) {
    const std::set<std::string> excluded = ExcludedTargets();
    const bool from_here = !control::ArmIsHome(world_) && !ArmAtScanning() && CameraHorizontal();
    const Eigen::Isometry3d X_WC = Camera();
    const Eigen::Matrix3d R = HorizontalCamera(world_.base_pose().yaw_deg);
    const sim::BasePose b = world_.base_pose();
    const Eigen::Vector2d heading(std::cos(b.yaw_deg * kDeg), std::sin(b.yaw_deg * kDeg));
    std::optional<ArmPlan> best;
    for (int order_index : open) {
      const auto& insp = site_.InspectionAt(order_index);
      struct Candidate {
        double cost;
        Target t;
      };
      std::vector<Candidate> candidates;
      for (Target& t : TargetsOf(world_, plant_id, insp.part, insp.attribute)) {
        if (excluded.count(t.key)) continue;
        const double s = site_.StandoffFor(t);
        const Eigen::Vector2d rel = t.p_W.head<2>() - BaseXY();
        const double ahead = rel.dot(heading);
        if (ahead < kScanningForwardM - 0.1) continue;  // behind the camera's reach
        const double vis = site_.Visibility(t, t.p_W - s * R.col(2), R);
        const double depth = ahead - kScanningForwardM;
        const double steps = std::abs(depth - s) / kTipStepM;
        const double offset =
            std::hypot(rel.dot(Eigen::Vector2d(-heading.y(), heading.x())), t.p_W.z() - 1.26);
        const double cost = steps + 2 * offset + 6 * (1 - vis);
        candidates.push_back({cost, std::move(t)});
      }
      std::stable_sort(candidates.begin(), candidates.end(),
                       [](const Candidate& a, const Candidate& b) { return a.cost < b.cost; });
      if (candidates.size() > 4) candidates.resize(4);
      for (const Candidate& c : candidates) {
        for (bool reset : {false, true}) {
          if (!reset && !from_here) continue;
          if (reset && ArmAtScanning() && from_here) continue;
          // From scanning itself, planning "from here" is the same as without a reset.
          const bool do_reset = reset && !ArmAtScanning();
          std::optional<ArmPlan> p = PlanTarget(order_index, c.t, do_reset, frame_fresh_);
          if (!p) continue;
          const int penalty = failed_captures_.count(c.t.key) ? 3 : 0;
          p->share -= penalty;  // a target the judge refused once comes last among equals
          if (!best || p->actions.size() + penalty < best->actions.size() ||
              (p->actions.size() + penalty == best->actions.size() && p->share > best->share)) {
            best = std::move(p);
          }
          if (!do_reset) break;
        }
      }
    }
    (void)X_WC;
    return best;
  }

  // The best shot pose (by ShotPoses' score, among the first few of each open inspection) from
  // which a predicted plan photographs its target: the base and arm are put there for the dry run
  // (arm from home to scanning) and put back.
  std::optional<Shot> VerifiedDrive(int plant_id, const std::vector<int>& open, int max_tries = 16,
                                    int tries_per_target = 3) {
    const std::set<std::string> excluded = ExcludedTargets();
    const sim::BasePose b0 = world_.base_pose();
    std::optional<Shot> best;
    double best_cost = 1e9;
    for (int order_index : open) {
      const auto& insp = site_.InspectionAt(order_index);
      std::vector<ShotPose> poses =
          site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, true);
      if (poses.empty()) {
        poses = site_.ShotPoses(plant_id, insp.part, insp.attribute, excluded, false, false);
      }
      int tried = 0;
      std::map<std::string, int> targets_tried;
      for (const ShotPose& p : poses) {
        if (tried >= max_tries) break;
        if (banned_cells_.count(p.cell) || BindsWrongPlant(p.p_W, p.yaw_deg, plant_id)) continue;
        if ((p.p_W - BaseXY()).norm() < 0.05 && std::abs(WrapDeg(p.yaw_deg - b0.yaw_deg)) < 3) {
          continue;  // planned from here already
        }
        // A few poses per target: another target is likelier to work than yet another pose.
        if (targets_tried[p.target.key]++ >= tries_per_target) continue;
        ++tried;
        const std::optional<ArmPlan> plan =
            AtPose(p, [&] { return PlanTarget(order_index, p.target, true, false); });
        if (!plan) continue;
        const double cost = plan->actions.size() + 0.5 * p.score;
        if (cost < best_cost) {
          best_cost = cost;
          Shot shot;
          shot.order_index = order_index;
          shot.pose = p;
          shot.needs_base = true;
          best = shot;
        }
        break;
      }
    }
    return best;
  }

  // Before the centring of plan_, which was predicted on a synthetic frame: whether the rest of
  // the plan still gives an accepted photo when centred on the pixel of the real frame it will
  // send (depth points and pixel rounding differ a little, and near an obstacle that matters).
  bool PlanStillWorks() {
    ArmPlan& p = *plan_;
    if (p.validated || p.actions.front() != ArmAction::kCenter) return true;
    p.validated = true;
    const auto px = PixelFor(p.aim_W);
    if (!px) return false;
    const std::array<double, 6> q0 = world_.arm_joints();
    Arm().CenterOn(*view_.tools.last_tip_frame, px->first, px->second);
    // The plan holds only where the camera lands where the plan expects it.
    bool works = p.p_WC.size() < 2 || (Camera().translation() - p.p_WC[1]).norm() <= 0.015;
    for (size_t i = 1; works && i < p.actions.size(); ++i) {
      const ArmAction a = p.actions[i];
      if (a == ArmAction::kForward || a == ArmAction::kBackward) {
        works = Arm().MoveTip(TipDirectionOf(a)).status != control::ArmResult::Status::kFailed;
      } else if (a == ArmAction::kCapture) {
        works = Predict(p.target).passes;
      }
    }
    world_.SetArmJoints(q0);
    if (!works) ++failed_captures_[p.target.key];  // it comes last among equals from now on
    return works;
  }

  // Sends the next action of plan_.
  agent::Turn RunPlan() {
    ArmPlan& p = *plan_;
    const std::string what = p.target.key + " of " + PlantName(PlantOfPlan());
    p.sent = true;
    switch (p.actions.front()) {
      case ArmAction::kScanning:
        return Call("set_joint_configuration", {{"configuration_mode", "scanning_position"}},
                    "Raising the tip camera to photograph " + what + ".");
      case ArmAction::kLook:
        return Call("capture_tip_camera_image", nlohmann::json::object(),
                    "Looking with the tip camera before moving it to " + what + ".");
      case ArmAction::kCenter: {
        const auto px = PixelFor(p.aim_W);
        HORTI_CHECK(px.has_value(), "centring without a tip frame");
        return Call("center_tip_camera_on_target_point", {{"x", px->first}, {"y", px->second}},
                    "Centring the tip camera on " + what + ", seen at pixel (" +
                        std::to_string(px->first) + ", " + std::to_string(px->second) + ").");
      }
      case ArmAction::kForward:
      case ArmAction::kBackward:
        return Call(
            "move_tip_camera",
            {{"direction", p.actions.front() == ArmAction::kForward ? "forward" : "backward"}},
            "Stepping the tip camera " +
                std::string(p.actions.front() == ArmAction::kForward ? "closer to "
                                                                     : "back from ") +
                what + " so that it fills the photo.");
      case ArmAction::kCapture:
        return Call("capture_tip_camera_image", nlohmann::json::object(),
                    "Taking the close-up photo of " + what + ".");
    }
    HORTI_UNREACHABLE("unknown arm action");
  }

  int PlantOfPlan() const {
    return view_.judge.states()[plan_->order_index].status == Status::kAchieved
               ? view_.judge.states()[plan_->order_index].plant_id
               : (visit_ ? visit_->plant_id : -1);
  }

  void AfterPlannedAction(const agent::ToolCall& call) {
    ArmPlan& p = *plan_;
    p.sent = false;
    const ArmAction a = p.actions.front();
    p.actions.erase(p.actions.begin());
    p.p_WC.erase(p.p_WC.begin());
    if (view_.judge.states()[p.order_index].status != Status::kPending) {
      plan_.reset();
      return;
    }
    if (a == ArmAction::kCapture && call.name == "capture_tip_camera_image") {
      if (++failed_captures_[p.target.key] >= options_.captures_per_target) {
        banned_targets_.insert(p.target.key);
      }
      plan_.reset();
    }
  }

  // Whether plan_ still holds: the camera is where the plan expected it before its next action.
  bool PlanHolds() const {
    if (!plan_ || plan_->actions.empty()) return false;
    const std::vector<int> open = OpenInspections(visit_->nav);
    if (std::find(open.begin(), open.end(), plan_->order_index) == open.end()) return false;
    if ((Camera().translation() - plan_->p_WC.front()).norm() > 0.015) return false;
    if (plan_->actions.front() == ArmAction::kCenter && !frame_fresh_) return false;
    return true;
  }

  EpisodeView view_;
  sim::World& world_;
  ExpertOptions options_;
  OccupancyGrid grid_;
  Site site_;
  int tip_camera_ = -1;
  std::array<double, 6> scanning_{};
  std::string rotate_tool_;
  std::optional<Visit> visit_;
  std::optional<Drive> drive_;
  std::optional<Shot> shot_;
  std::optional<ArmPlan> plan_;
  std::map<std::string, int> failed_captures_;  // per target key: planned photos the judge refused
  std::unique_ptr<control::ArmController> own_arm_;  // when the view lends none
  std::set<int> banned_cells_;
  std::set<std::string> banned_targets_;
  std::map<std::string, std::optional<ArmPlan>> plan_cache_;  // PlanTarget from scanning
  std::map<std::pair<int, int>, int> failed_stops_;  // (plant, navigation subgoal) -> stops
  std::set<std::string> dry_excluded_;  // targets a feasibility dry run has already assigned
  std::set<int> given_up_;
  bool frame_fresh_ = false;
  std::vector<char> target_mask_;  // scratch of Predict, per geom
  std::vector<int> near_geoms_;    // scratch of Predict
  std::optional<sim::CameraIntrinsics> tip_intrinsics_;
};

}  // namespace

void ExpertOptions::Validate() const {
  auto check = [](bool ok, const char* field, double value, const char* range) {
    if (!ok) {
      throw InputError("expert", field, std::string("must be ") + range + ", got " + Num(value, 3));
    }
  };
  check(min_stem_distance_m > 0 && min_stem_distance_m <= max_stem_distance_m,
        "min_stem_distance_m", min_stem_distance_m, "in (0, max_stem_distance_m]");
  check(max_stem_distance_m < 1.0, "max_stem_distance_m", max_stem_distance_m,
        "below the judge's default reach of 1 m");
  check(preferred_stem_distance_m >= min_stem_distance_m &&
            preferred_stem_distance_m <= max_stem_distance_m,
        "preferred_stem_distance_m", preferred_stem_distance_m, "between the limits");
  check(standoff_margin >= 1, "standoff_margin", standoff_margin, ">= 1");
  check(min_standoff_m > 0 && min_standoff_m <= max_standoff_m, "min_standoff_m", min_standoff_m,
        "in (0, max_standoff_m]");
  check(captures_per_target >= 1, "captures_per_target", captures_per_target, ">= 1");
}

ExpertRoute PlanExpertRoute(const EpisodeView& view, const OccupancyGrid& planning_grid,
                            const ExpertOptions& options, bool exhaustive) {
  options.Validate();
  Site site(view, planning_grid, options);
  RouteSearch search(site, options.judge, {}, exhaustive);
  const sim::BasePose b = view.tools.world.base_pose();
  return search.Run({b.x_m, b.y_m});
}

std::unique_ptr<agent::Agent> MakeExpertAgent(const EpisodeView& view, ExpertOptions options) {
  return std::make_unique<ExpertAgent>(view, options);
}

}  // namespace horti::episode
