#pragma once

#include "harness/perception/occupancy_grid.h"
#include "scenes/scene.h"

namespace horti::control {

// The grid the base planner uses: `inflated` (a map's occupancy dilated by the chassis' half-width)
// with every free cell also blocked where the robot could not turn in place because of the
// greenhouse's fixed structure: cells whose centre is closer than the chassis' half-diagonal (plus
// half a cell diagonal, so the whole cell is safe) to the inside of the outer walls, to a wall or
// to a table. Walls and tables are the building, known without perception; plants are only what the
// map says. Needed because maps inflate by the half-width only (so that aisles stay open), while
// scenes::PoseConflict checks the full chassis rectangle.
perception::OccupancyGrid PlanningGrid(const perception::OccupancyGrid& inflated,
                                       const scenes::Scene& scene);

}  // namespace horti::control
