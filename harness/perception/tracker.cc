#include "harness/perception/tracker.h"

#include <algorithm>
#include <cmath>

#include "harness/perception/camera_geometry.h"

namespace horti::perception {

Tracker::Tracker(double gate_m, double process_noise_m, double measurement_noise_m,
                 double radius_noise_m)
    : gate_m_(gate_m),
      q_(process_noise_m * process_noise_m),
      // A floor on the measurement noise keeps the filter averaging when the simulated noise is
      // zero (the depth-based centroid still varies with the viewpoint).
      r_position_(std::max(measurement_noise_m * measurement_noise_m, 0.05 * 0.05)),
      r_radius_(std::max(radius_noise_m * radius_noise_m, 0.05 * 0.05)) {}

void Tracker::Update(const std::vector<Detection>& detections) {
  updated_.assign(tracks_.size(), false);
  // Global nearest neighbour, greedily: closest (detection, track) pairs first, each side used
  // once, so two plants seen in one frame never feed the same track.
  struct Pair {
    double distance;
    size_t detection, track;
  };
  std::vector<Pair> pairs;
  for (size_t d = 0; d < detections.size(); ++d) {
    for (size_t t = 0; t < tracks_.size(); ++t) {
      if (tracks_[t].crop != detections[d].crop) continue;
      const double dist = std::hypot(tracks_[t].state.x() - detections[d].position_W.x(),
                                     tracks_[t].state.y() - detections[d].position_W.y());
      // Large plants are measured less consistently from different sides: widen their gate.
      if (dist < gate_m_ + 0.5 * tracks_[t].state[3]) pairs.push_back({dist, d, t});
    }
  }
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const Pair& a, const Pair& b) { return a.distance < b.distance; });
  std::vector<int> assigned(detections.size(), -1);
  for (const Pair& p : pairs) {
    if (assigned[p.detection] >= 0 || updated_[p.track]) continue;
    assigned[p.detection] = static_cast<int>(p.track);
    updated_[p.track] = true;
  }
  const Eigen::Vector4d r(r_position_, r_position_, r_position_, r_radius_);
  for (size_t d = 0; d < detections.size(); ++d) {
    const Detection& det = detections[d];
    const Eigen::Vector4d z(det.position_W.x(), det.position_W.y(), det.position_W.z(),
                            det.radius_m);
    if (assigned[d] < 0) {
      Track t;
      t.crop = det.crop;
      t.state = z;
      t.variance = r;
      t.hits = 1;
      tracks_.push_back(t);
      updated_.push_back(true);
      continue;
    }
    Track& t = tracks_[assigned[d]];
    // Predict (random walk), then update each independent component.
    t.variance.array() += q_;
    const Eigen::Vector4d gain = t.variance.array() / (t.variance.array() + r.array());
    t.state += gain.cwiseProduct(z - t.state);
    t.variance = (Eigen::Vector4d::Ones() - gain).cwiseProduct(t.variance);
    ++t.hits;
  }
}

void Tracker::CountMisses(const sim::Frame& frame, double max_range_m) {
  const auto& k = frame.intrinsics;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (i < updated_.size() && updated_[i]) continue;
    Track& t = tracks_[i];
    const auto px = WorldToPixel(k, frame.X_WC, t.state.head<3>());
    if (!px || px->z() > max_range_m) continue;
    const int u = static_cast<int>(std::lround(px->x())),
              v = static_cast<int>(std::lround(px->y()));
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) continue;
    const float depth = frame.depth_m[static_cast<size_t>(v) * k.width + u];
    // Occluded when something is clearly nearer than the object's front.
    if (depth > 0 && depth < px->z() - t.state[3] - 0.1) continue;
    ++t.misses;
  }
}

double Tracker::Confidence(const Track& t) {
  const double seen = static_cast<double>(t.hits) / std::max(1, t.hits + t.misses);
  return std::clamp(seen * (1.0 - std::pow(0.5, t.hits)), 0.0, 1.0);
}

}  // namespace horti::perception
