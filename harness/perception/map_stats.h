#pragma once

#include <string>

#include "harness/perception/semantic_map.h"
#include "scenes/scene.h"

namespace horti::perception {

// How a map's objects compare with the scene's plants. A map object matches the nearest plant
// within `match_distance_m` (horizontal). Matched with the plant's label: a true positive; matched
// with another label: a confusion; unmatched: a false positive.
struct MapStats {
  int objects = 0;
  int plants = 0;
  int true_positives = 0;
  int confusions = 0;
  int false_positives = 0;
  int plants_found = 0;        // plants with at least one correctly labelled object
  double precision = 0;        // true positives / objects
  double recall = 0;           // plants found / plants
  double label_accuracy = 0;   // true positives / (true positives + confusions)
  double position_rmse_m = 0;  // over true positives, horizontal
};

MapStats ComputeMapStats(const SemanticMap& map, const scenes::Scene& scene,
                         double match_distance_m = 0.35);

// A human-readable multi-line summary.
std::string FormatMapStats(const MapStats& stats);

}  // namespace horti::perception
