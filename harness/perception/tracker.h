#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "harness/perception/detector.h"

namespace horti::perception {

// A tracked object: a Kalman filter over position (x, y, z) and radius with a random-walk model and
// independent axes, plus its detection history.
struct Track {
  std::string crop;
  Eigen::Vector4d state = Eigen::Vector4d::Zero();     // x, y, z, radius
  Eigen::Vector4d variance = Eigen::Vector4d::Zero();  // per component
  int hits = 0;
  int misses = 0;  // frames where the track was in view and unoccluded but not detected
};

// Fuses detections frame by frame. Association: global nearest neighbour within a frame (each
// detection and each track used once), among tracks with the same crop whose horizontal distance is
// below `gate_m` plus half the track's radius; an unassociated detection starts a new track.
class Tracker {
 public:
  Tracker(double gate_m, double process_noise_m, double measurement_noise_m, double radius_noise_m);

  void Update(const std::vector<Detection>& detections);
  // Counts a miss for every track whose centre the frame sees, unoccluded and within `max_range_m`,
  // that received no detection in the last Update().
  void CountMisses(const sim::Frame& frame, double max_range_m);

  const std::vector<Track>& tracks() const { return tracks_; }
  // 0..1: the fraction of in-view frames in which the track was detected, discounted for few
  // observations (times 1 - 0.5^hits).
  static double Confidence(const Track& t);

 private:
  double gate_m_;
  double q_;           // process variance per update
  double r_position_;  // measurement variance (position)
  double r_radius_;    // measurement variance (radius)
  std::vector<Track> tracks_;
  std::vector<bool> updated_;
};

}  // namespace horti::perception
