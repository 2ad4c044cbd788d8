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
  double min_pixels = 150;         // a plant must cover this many pixels of a frame to be seen
  double max_range_m = 3.5;        // plants farther than this are not detected
  double miss_probability = 0.10;  // a visible plant is not reported
  // How much of the depth-based estimate's own error is kept (0..1). The detector measures a plant
  // from its mask's 3D points, which only cover the surface facing the camera; 1 keeps that
  // viewpoint-dependent error (a real detector's), 0 reports the plant's true centre and radius.
  double surface_bias = 1.0;
  double position_noise_m = 0.08;  // standard deviation of the centroid noise, per axis
  double radius_noise_m = 0.05;    // standard deviation of the size noise
  // confusion[true crop][reported crop] = probability of that mislabel (the rest is correct).
  std::map<std::string, std::map<std::string, double>> confusion;
  // Spurious detections per frame (Poisson mean), placed on foliage, structures or floor points
  // seen in the frame, each with a label drawn uniformly from the crops. Rarely seen twice at one
  // place.
  double false_positives_per_frame = 0.02;
  // Persistent false positives: places where the detector keeps seeing a plant that is not there
  // (on foliage, on structures, or a plant of another row's crop next to a real one), each reported
  // with `site_detection_probability` whenever it is in view.
  int false_positive_sites = 4;
  double site_detection_probability = 0.5;
  // Tracking: a detection joins the nearest track with the same label within this distance.
  double association_gate_m = 0.35;
  double process_noise_m = 0.01;  // Kalman random-walk noise per update
  // Tracks seen fewer times than this are dropped from the map (a filter, not noise: it applies to
  // the noiseless detector too, whose glimpses of a plant's edge would otherwise become objects).
  int min_observations = 3;

  // The defaults follow the paper's failure analysis: bell pepper <-> eggplant, red pepper or
  // tomato -> strawberry (and back), and yellow <-> green tomato (a within-class error that does
  // not change plant labels).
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

// A persistent false positive (see DetectorConfig::false_positive_sites).
struct PhantomSite {
  std::string crop;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  double radius_m = 0.2;
  std::string kind;  // "foliage", "structure" or "wrong_row"
};
// Draws the persistent false positives of one map from the scene.
std::vector<PhantomSite> SamplePhantomSites(const sim::World& world, const DetectorConfig& config,
                                            Rng& rng);

// Detects plants in one frame (RGB not needed; depth and segmentation required).
std::vector<Detection> DetectPlants(const sim::World& world, const sim::Frame& frame,
                                    const DetectorConfig& config,
                                    const std::vector<PhantomSite>& sites, Rng& rng);

}  // namespace horti::perception
