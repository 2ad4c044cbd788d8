#pragma once

#include <vector>

#include "scenes/scene.h"
#include "tasks/task.h"

namespace horti::tasks {

// Ids of the plants of `nav.crop` that its selector accepts (ignoring `different_row`, which
// depends on the other subgoals), in increasing id order. Rows are those holding the crop; "middle"
// rows are those that are neither the northernmost nor the southernmost; the plant selector keeps
// the extreme plants of the selected rows (all those within 5 cm of the extreme, so that "the
// easternmost tomato plant" accepts the eastern end of every tomato row).
std::vector<int> AcceptedPlants(const NavigationSubgoal& nav, const scenes::SceneMetadata& scene);

// Plant by id, or nullptr.
const scenes::PlantInfo* FindPlant(const scenes::SceneMetadata& scene, int plant_id);

// Does an object with this colour and ripeness satisfy the attribute ("" accepts everything;
// "ripe"/"unripe" compare ripeness; the rest compare colour)?
bool AttributeMatches(const std::string& attribute, const std::string& color,
                      const std::string& ripeness);

}  // namespace horti::tasks
