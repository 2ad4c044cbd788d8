#include "tasks/plant_selection.h"

#include <algorithm>
#include <map>

namespace horti::tasks {

const scenes::PlantInfo* FindPlant(const scenes::SceneMetadata& scene, int plant_id) {
  for (const auto& p : scene.plants) {
    if (p.id == plant_id) return &p;
  }
  return nullptr;
}

bool AttributeMatches(const std::string& attribute, const std::string& color,
                      const std::string& ripeness) {
  if (attribute.empty()) return true;
  if (attribute == "ripe" || attribute == "unripe") return ripeness == attribute;
  return color == attribute;
}

std::vector<int> AcceptedPlants(const NavigationSubgoal& nav, const scenes::SceneMetadata& scene) {
  std::vector<const scenes::PlantInfo*> plants;
  for (const auto& p : scene.plants) {
    if (p.crop == nav.crop) plants.push_back(&p);
  }
  if (!nav.selector.row.empty()) {
    // Rows holding the crop, with their centres.
    std::map<int, Eigen::Vector2d> rows;
    for (const auto* p : plants) {
      for (const auto& r : scene.rows) {
        if (r.id == p->row_id) rows[r.id] = r.center_W;
      }
    }
    std::vector<int> keep;
    if (!rows.empty()) {
      double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
      for (const auto& [id, c] : rows) {
        min_x = std::min(min_x, c.x());
        max_x = std::max(max_x, c.x());
        min_y = std::min(min_y, c.y());
        max_y = std::max(max_y, c.y());
      }
      constexpr double kTie = 0.05;  // rows whose centres are this close count as level
      for (const auto& [id, c] : rows) {
        const std::string& s = nav.selector.row;
        const bool north = c.y() > max_y - kTie, south = c.y() < min_y + kTie;
        if ((s == "northernmost" && north) || (s == "southernmost" && south) ||
            (s == "middle" && !north && !south) || (s == "easternmost" && c.x() > max_x - kTie) ||
            (s == "westernmost" && c.x() < min_x + kTie)) {
          keep.push_back(id);
        }
      }
    }
    plants.erase(std::remove_if(plants.begin(), plants.end(),
                                [&](const scenes::PlantInfo* p) {
                                  return std::find(keep.begin(), keep.end(), p->row_id) ==
                                         keep.end();
                                }),
                 plants.end());
  }
  if (!nav.selector.plant.empty() && !plants.empty()) {
    auto key = [&](const scenes::PlantInfo* p) {
      const std::string& s = nav.selector.plant;
      if (s == "easternmost") return p->position_W.x();
      if (s == "westernmost") return -p->position_W.x();
      if (s == "northernmost") return p->position_W.y();
      return -p->position_W.y();
    };
    double best = -1e9;
    for (const auto* p : plants) best = std::max(best, key(p));
    // Plants level with the extreme one (the eastern ends of parallel rows) all qualify.
    plants.erase(std::remove_if(plants.begin(), plants.end(),
                                [&](const scenes::PlantInfo* p) { return key(p) < best - 0.05; }),
                 plants.end());
  }
  std::vector<int> ids;
  for (const auto* p : plants) ids.push_back(p->id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace horti::tasks
