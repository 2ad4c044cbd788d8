#include "harness/perception/map_stats.h"

#include <cmath>
#include <cstdio>
#include <set>

namespace horti::perception {

MapStats ComputeMapStats(const SemanticMap& map, const scenes::Scene& scene,
                         double match_distance_m) {
  MapStats s;
  s.objects = static_cast<int>(map.objects.size());
  s.plants = static_cast<int>(scene.metadata.plants.size());
  std::set<int> found;
  double sq = 0;
  for (const MapObject& o : map.objects) {
    const scenes::PlantInfo* best = nullptr;
    double best_d = match_distance_m;
    for (const scenes::PlantInfo& p : scene.metadata.plants) {
      const double d =
          std::hypot(p.position_W.x() - o.position_W.x(), p.position_W.y() - o.position_W.y());
      if (d <= best_d) {
        best_d = d;
        best = &p;
      }
    }
    if (best == nullptr) {
      ++s.false_positives;
    } else if (LabelOfCrop(best->crop) == o.label) {
      ++s.true_positives;
      found.insert(best->id);
      sq += best_d * best_d;
    } else {
      ++s.confusions;
    }
  }
  s.plants_found = static_cast<int>(found.size());
  s.precision = s.objects ? static_cast<double>(s.true_positives) / s.objects : 0;
  s.recall = s.plants ? static_cast<double>(s.plants_found) / s.plants : 0;
  const int matched = s.true_positives + s.confusions;
  s.label_accuracy = matched ? static_cast<double>(s.true_positives) / matched : 0;
  s.position_rmse_m = s.true_positives ? std::sqrt(sq / s.true_positives) : 0;
  return s;
}

std::string FormatMapStats(const MapStats& s) {
  char buf[640];
  std::snprintf(buf, sizeof(buf),
                "objects          %d (plants in the scene: %d)\n"
                "precision        %.3f  (%d correctly labelled objects)\n"
                "recall           %.3f  (%d of %d plants found)\n"
                "label accuracy   %.3f  (%d confusions among %d matched objects)\n"
                "position RMSE    %.3f m\n"
                "false positives  %d  (no plant within the match distance)\n",
                s.objects, s.plants, s.precision, s.true_positives, s.recall, s.plants_found,
                s.plants, s.label_accuracy, s.confusions, s.true_positives + s.confusions,
                s.position_rmse_m, s.false_positives);
  return buf;
}

}  // namespace horti::perception
