#pragma once

#include <optional>
#include <string>
#include <vector>

namespace horti::tasks {

// The paper's four task categories, numbered as in the authors' data.
enum class Category {
  kSinglePlantSingleTarget = 0,
  kSinglePlantMultipleTargets = 1,
  kMultiplePlantsSingleTarget = 2,
  kMultiplePlantsMultipleTargets = 3,
};
const char* CategoryName(Category category);  // "single plant, single target", ...

// Which plant a navigation subgoal accepts beyond its crop. Rows are compared by their centres and
// plants by their stem positions; north is +y and east is +x (the map's orientation).
struct PlantSelector {
  // "" (any row), "northernmost", "southernmost", "middle" (a row that is neither the northernmost
  // nor the southernmost of the rows holding the crop), "easternmost", "westernmost".
  std::string row;
  // "" (any plant of the row), "easternmost", "westernmost", "northernmost", "southernmost": the
  // extreme plant of the crop within the selected rows.
  std::string plant;
  // The plant must stand in a row that no other navigation subgoal with this flag is bound in.
  bool different_row = false;
  bool empty() const { return row.empty() && plant.empty() && !different_row; }
};

// "Go to a tomato plant": reached when the base stands within reach of a plant of `crop` that the
// selector accepts and no other subgoal has bound.
struct NavigationSubgoal {
  std::string crop;  // a scenes::kCrops name
  PlantSelector selector;
};

// "Photograph a ripe tomato" on the plant of navigation subgoal `navigation`.
struct InspectionSubgoal {
  int navigation = 0;  // index into Task::navigation
  // "fruit", "fruit_cluster" (a tomato truss, a strawberry cluster), "leaf", "stem",
  // "lettuce_head".
  std::string part;
  // "" (any), "ripe", "unripe", or a colour: "red", "green", "yellow", "orange", "purple", "white".
  std::string attribute;
};

struct StartPose {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

// One benchmark task. Subgoals are listed as the judge counts them: each navigation subgoal
// followed by its inspections (see SubgoalOrder).
struct Task {
  std::string id;
  std::string env;
  Category category = Category::kSinglePlantSingleTarget;
  std::string prompt;
  StartPose start;
  std::vector<NavigationSubgoal> navigation;
  std::vector<InspectionSubgoal> inspection;
  // The prompt orders the plants ("... in turn", "first ..., then ..."): the judge achieves the
  // subgoals of navigation subgoal k (its own and its inspections') only once every subgoal of
  // the navigation subgoals before it is resolved; the inspections of one plant stay unordered.
  // false: any order (suite files without the field).
  bool ordered = false;
  std::vector<std::string>
      notes;  // provenance and adjustments (e.g. an attribute mapped to the env)
};

// A subgoal in judging order: navigation i, then the inspections linked to it (in their order),
// then navigation i + 1, ...
struct SubgoalRef {
  enum class Kind { kNavigation, kInspection };
  Kind kind = Kind::kNavigation;
  int index = 0;  // into Task::navigation or Task::inspection
};
std::vector<SubgoalRef> SubgoalOrder(const Task& task);

// A one-line description: "navigate to a tomato plant in the northernmost row",
// "photograph a ripe fruit on plant 1".
std::string Describe(const Task& task, const SubgoalRef& ref);

// The category the subgoals imply: one plant or several, one inspection per plant or more.
Category CategoryOf(const Task& task);

// Vocabulary shared by the parser, generator and judge.
const std::vector<std::string>& PartNames();
const std::vector<std::string>& AttributeNames();  // without ""
const std::vector<std::string>& RowSelectorNames();
const std::vector<std::string>& PlantSelectorNames();

// Checks the task's own consistency (known crop, part, attribute and selector names, inspection
// links in range, every navigation subgoal with at least one inspection). Throws InputError naming
// `source` and the field ("tasks[3].inspection[1].part").
void Validate(const Task& task, const std::string& source, const std::string& field_prefix);

// Task JSON (the format of suite files): stable key order.
std::string TaskToJson(const Task& task, int indent = 2);

}  // namespace horti::tasks
