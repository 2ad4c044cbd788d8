#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "scenes/geometry.h"

namespace horti::scenes {

// A generated plant in its own frame: origin at the base of the stem on the surface it stands on
// (floor or table top), z up, x the plant's reference heading. Geoms are in that frame.
struct PlantModel {
  std::string crop;
  std::string variety;
  std::vector<GeomSpec> geoms;
  double height_m = 0;            // top of the highest geom above the base
  double footprint_radius_m = 0;  // horizontal radius around the origin containing every geom
};

// Generates one plant of a crop (see kCrops) and variety (see VarietiesOf; empty = default). Same
// inputs, same geoms, on every platform. Crop and variety must be valid (checked by Validate()).
PlantModel GeneratePlant(const std::string& crop, const std::string& variety, uint64_t seed);

}  // namespace horti::scenes
