#include "agent/expert/internal/site.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "agent/expert/internal/geometry.h"
#include "agent/expert/internal/grid_distance.h"
#include "core/error.h"
#include "scenes/scene.h"
#include "tasks/plant_selection.h"

namespace horti::expert::internal {

Site::Site(const ExpertView& view, const sim::World& world, const perception::OccupancyGrid& grid,
           const ExpertOptions& options)
    : view_(view),
      world_(world),
      grid_(grid),
      options_(options),
      inventory_(tasks::TargetInventory(world_.scene().metadata)) {
  for (size_t n = 0; n < view.task.navigation.size(); ++n) {
    accepted_.push_back(view.judge.AcceptedPlants(static_cast<int>(n)));
  }
}

tasks::TargetDemand Site::PendingDemands(int nav) const {
  std::vector<const tasks::InspectionSubgoal*> pending;
  for (int i : PendingInspections(nav)) pending.push_back(&InspectionAt(i));
  return tasks::DemandOf(pending);
}

const tasks::PlantTargets* Site::InventoryOf(int plant_id) const {
  for (const auto& t : inventory_) {
    if (t.plant_id == plant_id) return &t;
  }
  return nullptr;
}

std::vector<int> Site::PendingInspections(int nav) const {
  std::vector<int> out;
  const auto& order = view_.judge.order();
  for (size_t i = 0; i < order.size(); ++i) {
    if (order[i].kind == tasks::SubgoalRef::Kind::kInspection &&
        view_.task.inspection[order[i].index].navigation == nav &&
        view_.judge.states()[i].status == tasks::SubgoalState::Status::kPending) {
      out.push_back(static_cast<int>(i));
    }
  }
  return out;
}

const tasks::InspectionSubgoal& Site::InspectionAt(int order_index) const {
  return view_.task.inspection[view_.judge.order()[order_index].index];
}

double Site::StandoffFor(const Target& t) const {
  const double f = 0.5 * 480 / std::tan(0.5 * world_.CameraFovyDeg(world_.CameraId("tip")) * kDeg);
  const tasks::FramingRule& rule = options_.judge.FramingFor(t.part);
  // The target's size: the sphere around its shape geoms.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int g : t.shape_geoms) centre += world_.GeomPosition(g);
  centre /= std::max<size_t>(1, t.shape_geoms.size());
  double radius = 0;
  for (int g : t.shape_geoms) {
    radius =
        std::max(radius, (world_.GeomPosition(g) - centre).norm() + world_.GeomBoundingRadius(g));
  }
  // As far as keeps it a close-up (its span of the image's height, with the margin), and not so
  // near that it fills the frame.
  for (double z = options_.max_standoff_m; z > options_.min_standoff_m; z -= 0.01) {
    double px = 0;
    for (int g : t.shape_geoms) px += GeomPixels(world_, g, z, f, 480);
    const double extent = std::min(1.0, 2 * radius * f / z / 480);
    // What the image shows of it must not be a sliver either (FramingRule::min_visible).
    if (extent >= std::min(0.9, options_.standoff_margin * rule.min_extent) &&
        px >= std::max(options_.standoff_margin * rule.min_visible, options_.closeup_share) * 640 *
                  480 &&
        px <= rule.max_area * 640 * 480 / options_.standoff_margin) {
      return z;
    }
  }
  return options_.min_standoff_m;
}

double Site::Visibility(const Target& t, const Eigen::Vector3d& from,
                        const Eigen::Matrix3d& R) const {
  int hits = 0, rays = 0;
  const double r = 0.5 * t.radius_m;
  const double offsets[5][2] = {{0, 0}, {r, 0}, {-r, 0}, {0, r}, {0, -r}};
  for (const auto& o : offsets) {
    const Eigen::Vector3d to = t.p_W + o[0] * R.col(0) + o[1] * R.col(1);
    const Eigen::Vector3d dir = to - from;
    const std::optional<sim::RayHit> hit = world_.CastRay(from, dir);
    ++rays;
    if (!hit) continue;
    if (world_.GeomSemantics(hit->geom_id).part == scenes::Part::kRobot ||
        std::find(t.geoms.begin(), t.geoms.end(), hit->geom_id) != t.geoms.end()) {
      ++hits;
    }
  }
  return static_cast<double>(hits) / rays;
}

bool Site::FacesWithMargin(const scenes::PlantInfo& plant, const Eigen::Vector2d& p,
                           double yaw_deg) const {
  // The base ends a drive within a few centimetres and degrees of its goal: no other plant may
  // come near to being the nearest in front there.
  tasks::JudgeOptions wide = options_.judge;
  wide.reach_radius_m += kBindingMarginM;
  wide.front_half_angle_deg += kBindingMarginDeg;
  const tasks::BasePose pose{p.x(), p.y(), yaw_deg};
  const std::optional<double> own = tasks::BindingDistance(plant, pose, wide);
  if (!own) return false;
  for (const scenes::PlantInfo& other : world_.scene().metadata.plants) {
    if (other.id == plant.id) continue;
    const std::optional<double> d = tasks::BindingDistance(other, pose, wide);
    if (d && *d < *own + kNearerMarginM) return false;
  }
  return true;
}

std::vector<ShotPose> Site::ShotPoses(int plant_id, const std::string& part,
                                      const std::string& attribute,
                                      const std::set<std::string>& exclude, bool bind,
                                      bool visibility) const {
  const scenes::PlantInfo* plant = tasks::FindPlant(world_.scene().metadata, plant_id);
  HORTI_CHECK(plant != nullptr, "no plant " + std::to_string(plant_id));
  const Eigen::Vector2d stem = plant->position_W.head<2>();
  // A binding stop keeps margins inside the judge's reach and front cone.
  tasks::JudgeOptions binding = options_.judge;
  binding.reach_radius_m -= kBindingMarginM;
  binding.front_half_angle_deg -= kBindingMarginDeg;
  std::vector<ShotPose> out;
  for (const Target& t : TargetsOf(world_, plant_id, part, attribute)) {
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
          if (bind && (!tasks::BindingDistance(*plant, {p.x(), p.y(), yaw}, binding) ||
                       !FacesWithMargin(*plant, p, yaw))) {
            continue;
          }
          const double facing = std::abs(tasks::WrapDeg(BearingDeg(p, stem) - yaw));
          if (scenes::PoseConflict(world_.scene(), p.x(), p.y(), yaw) || !TurnFree(p)) continue;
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

bool Site::TurnFree(const Eigen::Vector2d& p) const {
  const std::pair<long, long> key{std::lround(p.x() * 1000), std::lround(p.y() * 1000)};
  auto it = turn_free_.find(key);
  if (it != turn_free_.end()) return it->second;
  bool free = true;
  for (int k = 0; k < 360 && free; ++k) {
    free = !scenes::PoseConflict(world_.scene(), p.x(), p.y(), k);
  }
  turn_free_.emplace(key, free);
  return free;
}

std::vector<ShotPose> Site::StopsOf(int plant_id, int nav) {
  if (rejected_plants_.count({plant_id, nav})) return {};
  const std::vector<int> pending = PendingInspections(nav);
  const std::string demand = pending.empty()
                                 ? ""
                                 : tasks::TargetKindKey(InspectionAt(pending.front()).part,
                                                        InspectionAt(pending.front()).attribute);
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

std::string Site::StopKey(const ShotPose& p) {
  return std::to_string(p.plant_id) + "|" + std::to_string(p.cell) + "|" + Num(p.yaw_deg, 1) + "|" +
         p.target.key;
}

}  // namespace horti::expert::internal
