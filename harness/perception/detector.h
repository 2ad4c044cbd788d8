#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/rng.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

namespace horti::perception {

// Settings of the simulated open-vocabulary detector (every one readable from a YAML file; see
// maps/detector.yaml). Probabilities are per detection; distances in metres.
struct DetectorConfig {
  double min_pixels = 150;             // a plant must cover this many pixels of a frame to be seen
  double max_range_m = 3.5;            // plants farther than this are not detected
  double miss_probability = 0.10;      // a visible plant is not reported
  double position_noise_m = 0.08;      // standard deviation of the centroid noise, per axis
  double radius_noise_m = 0.05;        // standard deviation of the size noise
  // confusion[true crop][reported crop] = probability of that mislabel (the rest is correct).
  std::map<std::string, std::map<std::string, double>> confusion;
  // Spurious detections per frame (Poisson mean), placed on foliage, structures or floor points seen
  // in the frame, each with a label drawn uniformly from the crops.
  double false_positives_per_frame = 0.02;
  // Tracking: a detection joins the nearest track with the same label within this distance.
  double association_gate_m = 0.45;
  double process_noise_m = 0.01;  // Kalman random-walk noise per update
  // Tracks seen fewer times than this are dropped from the map.
  int min_observations = 2;

  // The defaults follow the paper's failure analysis: bell pepper <-> eggplant, red pepper or
  // tomato -> strawberry (and back), and yellow <-> green tomato (a within-class error that does not
  // change plant labels).
  static DetectorConfig Defaults();
  // All noise terms zero: detections are exact, nothing is missed or invented.
  static DetectorConfig Noiseless();
  // Canonical single-line text of the settings (stable key order), recorded in maps.
  std::string Canonical() const;
};

// Reads a detector YAML file over the defaults. Unknown keys, unknown crops, probabilities outside
// [0, 1] or rows summing above 1 are InputErrors naming the file, key and value.
DetectorConfig LoadDetectorConfig(const std::filesystem::path& path);
DetectorConfig ParseDetectorConfig(const std::string& yaml_text, const std::string& source);

// One detection in the world frame.
struct Detection {
  std::string crop;  // reported crop (may be wrong)
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  double radius_m = 0;
  int true_plant_id = -1;  // -1 for a false positive
};

// Detects plants in one frame (RGB not needed; depth and segmentation required).
std::vector<Detection> DetectPlants(const sim::World& world, const sim::Frame& frame, const DetectorConfig& config,
                                    Rng& rng);

}  // namespace horti::perception
