#pragma once

#include <mujoco/mujoco.h>

#include "harness/sim/world.h"

namespace horti::sim::internal {

// The sim module's own access to a World's MuJoCo model and data (the renderer, the tests); no
// other module includes this header.
struct RawAccess {
  static const mjModel* Model(const World& world) { return world.model_.get(); }
  static mjData* Data(const World& world) { return world.data_.get(); }
};

}  // namespace horti::sim::internal
