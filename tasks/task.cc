#include "tasks/task.h"

#include <algorithm>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/text_format.h"
#include "tasks/internal/task_json.h"

namespace horti::tasks {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

const std::vector<std::string>& Crops() {
  static const auto* crops =
      new std::vector<std::string>{"tomato", "bell_pepper", "eggplant", "strawberry", "lettuce"};
  return *crops;
}

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void CheckName(const std::vector<std::string>& names, const std::string& value, bool allow_empty,
               const std::string& source, const std::string& field) {
  if (allow_empty && value.empty()) return;
  if (!Contains(names, value)) {
    throw InputError(source, field,
                     "unknown value \"" + value + "\" (expected one of " + Joined(names) +
                         (allow_empty ? ", or empty" : "") + ")");
  }
}

std::string CropWords(const std::string& crop) {
  return crop == "bell_pepper" ? "bell pepper" : crop;
}

}  // namespace

const char* CategoryName(Category category) {
  switch (category) {
    case Category::kSinglePlantSingleTarget:
      return "single plant, single target";
    case Category::kSinglePlantMultipleTargets:
      return "single plant, multiple targets";
    case Category::kMultiplePlantsSingleTarget:
      return "multiple plants, single target";
    case Category::kMultiplePlantsMultipleTargets:
      return "multiple plants, multiple targets";
  }
  HORTI_UNREACHABLE("bad category");
}

const std::vector<std::string>& PartNames() {
  static const auto* parts =
      new std::vector<std::string>{"fruit", "fruit_cluster", "leaf", "stem", "lettuce_head"};
  return *parts;
}

const std::vector<std::string>& AttributeNames() {
  static const auto* attributes = new std::vector<std::string>{
      "ripe", "unripe", "red", "green", "yellow", "orange", "purple", "white"};
  return *attributes;
}

const std::vector<std::string>& RowSelectorNames() {
  static const auto* names = new std::vector<std::string>{"northernmost", "southernmost", "middle",
                                                          "easternmost", "westernmost"};
  return *names;
}

const std::vector<std::string>& PlantSelectorNames() {
  static const auto* names =
      new std::vector<std::string>{"easternmost", "westernmost", "northernmost", "southernmost"};
  return *names;
}

std::vector<SubgoalRef> SubgoalOrder(const Task& task) {
  std::vector<SubgoalRef> order;
  for (int n = 0; n < static_cast<int>(task.navigation.size()); ++n) {
    order.push_back({SubgoalRef::Kind::kNavigation, n});
    for (int i = 0; i < static_cast<int>(task.inspection.size()); ++i) {
      if (task.inspection[i].navigation == n) order.push_back({SubgoalRef::Kind::kInspection, i});
    }
  }
  return order;
}

std::string Describe(const Task& task, const SubgoalRef& ref) {
  if (ref.kind == SubgoalRef::Kind::kNavigation) {
    const NavigationSubgoal& nav = task.navigation.at(ref.index);
    const std::string crop = CropWords(nav.crop);
    std::string out =
        std::string("navigate to ") + (crop[0] == 'e' ? "an " : "a ") + crop + " plant";
    if (!nav.selector.plant.empty()) {
      out = "navigate to the " + nav.selector.plant + " " + CropWords(nav.crop) + " plant";
    }
    if (!nav.selector.row.empty()) out += " in the " + nav.selector.row + " row";
    if (nav.selector.different_row) out += " (in a row of its own)";
    return out + " (plant " + std::to_string(ref.index + 1) + ")";
  }
  const InspectionSubgoal& insp = task.inspection.at(ref.index);
  std::string part = insp.part;
  std::replace(part.begin(), part.end(), '_', ' ');
  const std::string what = insp.attribute.empty() ? part : insp.attribute + " " + part;
  const bool vowel = std::string("aeiou").find(what[0]) != std::string::npos;
  return std::string("photograph ") + (vowel ? "an " : "a ") + what + " on plant " +
         std::to_string(insp.navigation + 1);
}

Category CategoryOf(const Task& task) {
  std::vector<int> per_plant(task.navigation.size(), 0);
  for (const auto& insp : task.inspection) {
    if (insp.navigation >= 0 && insp.navigation < static_cast<int>(per_plant.size())) {
      ++per_plant[insp.navigation];
    }
  }
  const bool several_targets =
      std::any_of(per_plant.begin(), per_plant.end(), [](int n) { return n > 1; });
  if (task.navigation.size() <= 1) {
    return several_targets ? Category::kSinglePlantMultipleTargets
                           : Category::kSinglePlantSingleTarget;
  }
  return several_targets ? Category::kMultiplePlantsMultipleTargets
                         : Category::kMultiplePlantsSingleTarget;
}

void Validate(const Task& task, const std::string& source, const std::string& prefix) {
  auto field = [&](const std::string& f) { return prefix.empty() ? f : prefix + "." + f; };
  if (task.id.empty()) throw InputError(source, field("id"), "must not be empty");
  if (task.prompt.empty()) throw InputError(source, field("prompt"), "must not be empty");
  if (task.navigation.empty()) {
    throw InputError(source, field("navigation"), "needs at least one navigation subgoal");
  }
  for (size_t n = 0; n < task.navigation.size(); ++n) {
    const NavigationSubgoal& nav = task.navigation[n];
    const std::string f = field("navigation[" + std::to_string(n) + "]");
    CheckName(Crops(), nav.crop, false, source, f + ".crop");
    CheckName(RowSelectorNames(), nav.selector.row, true, source, f + ".selector.row");
    CheckName(PlantSelectorNames(), nav.selector.plant, true, source, f + ".selector.plant");
  }
  std::vector<int> per_plant(task.navigation.size(), 0);
  for (size_t i = 0; i < task.inspection.size(); ++i) {
    const InspectionSubgoal& insp = task.inspection[i];
    const std::string f = field("inspection[" + std::to_string(i) + "]");
    if (insp.navigation < 0 || insp.navigation >= static_cast<int>(task.navigation.size())) {
      throw InputError(source, f + ".navigation",
                       "must index a navigation subgoal (0.." +
                           std::to_string(task.navigation.size() - 1) + "), got " +
                           std::to_string(insp.navigation));
    }
    CheckName(PartNames(), insp.part, false, source, f + ".part");
    CheckName(AttributeNames(), insp.attribute, true, source, f + ".attribute");
    ++per_plant[insp.navigation];
  }
  for (size_t n = 0; n < per_plant.size(); ++n) {
    if (per_plant[n] == 0) {
      throw InputError(source, field("navigation[" + std::to_string(n) + "]"),
                       "has no inspection subgoal");
    }
  }
}

std::string TaskToJson(const Task& task, int indent) {
  return internal::TaskJson(task).dump(indent);
}

namespace internal {

ordered_json TaskJson(const Task& task) {
  ordered_json j;
  j["id"] = task.id;
  j["env"] = task.env;
  j["category"] = static_cast<int>(task.category);
  j["prompt"] = task.prompt;
  j["start"] = {{"x_m", std::stod(FormatNumber(task.start.x_m, 3))},
                {"y_m", std::stod(FormatNumber(task.start.y_m, 3))},
                {"yaw_deg", std::stod(FormatNumber(task.start.yaw_deg, 2))}};
  ordered_json navs = ordered_json::array();
  for (const auto& nav : task.navigation) {
    ordered_json n;
    n["crop"] = nav.crop;
    if (!nav.selector.empty()) {
      ordered_json s = ordered_json::object();
      if (!nav.selector.row.empty()) s["row"] = nav.selector.row;
      if (!nav.selector.plant.empty()) s["plant"] = nav.selector.plant;
      if (nav.selector.different_row) s["different_row"] = true;
      n["selector"] = s;
    }
    navs.push_back(n);
  }
  j["navigation"] = navs;
  ordered_json insps = ordered_json::array();
  for (const auto& insp : task.inspection) {
    ordered_json i;
    i["navigation"] = insp.navigation;
    i["part"] = insp.part;
    if (!insp.attribute.empty()) i["attribute"] = insp.attribute;
    insps.push_back(i);
  }
  j["inspection"] = insps;
  // Written only when set, so that the files of unordered tasks keep their bytes and hashes.
  if (task.ordered) j["ordered"] = true;
  if (!task.notes.empty()) j["notes"] = task.notes;
  return j;
}

Task TaskFromJson(const json& j, const std::string& source, const std::string& path) {
  JsonObjectReader r(j, source, path);
  Task t;
  t.id = r.String("id");
  t.env = r.String("env");
  const int64_t category = r.Integer("category");
  if (category < 0 || category > 3) {
    r.Fail(r.Field("category"), "must be 0..3, got " + std::to_string(category));
  }
  t.category = static_cast<Category>(category);
  t.prompt = r.String("prompt");
  {
    JsonObjectReader s(r.Get("start"), source, r.Field("start"));
    t.start = {s.Number("x_m"), s.Number("y_m"), s.Number("yaw_deg")};
    s.Finish();
  }
  const json& navs = r.Array("navigation");
  for (size_t n = 0; n < navs.size(); ++n) {
    JsonObjectReader nr(navs[n], source, r.Field("navigation[" + std::to_string(n) + "]"));
    NavigationSubgoal nav;
    nav.crop = nr.String("crop");
    if (nr.Has("selector")) {
      JsonObjectReader sr(nr.Get("selector"), source, nr.Field("selector"));
      if (sr.Has("row")) nav.selector.row = sr.String("row");
      if (sr.Has("plant")) nav.selector.plant = sr.String("plant");
      if (sr.Has("different_row")) nav.selector.different_row = sr.Bool("different_row");
      sr.Finish();
    }
    nr.Finish();
    t.navigation.push_back(nav);
  }
  const json& insps = r.Array("inspection");
  for (size_t i = 0; i < insps.size(); ++i) {
    JsonObjectReader ir(insps[i], source, r.Field("inspection[" + std::to_string(i) + "]"));
    InspectionSubgoal insp;
    insp.navigation = static_cast<int>(ir.Integer("navigation"));
    insp.part = ir.String("part");
    if (ir.Has("attribute")) insp.attribute = ir.String("attribute");
    ir.Finish();
    t.inspection.push_back(insp);
  }
  if (r.Has("ordered")) t.ordered = r.Bool("ordered");
  if (r.Has("notes")) t.notes = r.Strings("notes");
  r.Finish();
  Validate(t, source, path);
  return t;
}

}  // namespace internal
}  // namespace horti::tasks
