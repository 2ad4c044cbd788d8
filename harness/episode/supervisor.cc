#include "harness/episode/supervisor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <regex>

#include "core/error.h"

namespace horti::episode {
namespace {

using tasks::SubgoalRef;

std::string Article(const std::string& word) {
  return std::string("aeiou").find(word.front()) != std::string::npos ? "an" : "a";
}

std::string Words(std::string name) {
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

// The plant a navigation subgoal asks for, as the prompt says it: "a tomato plant", "the
// easternmost tomato plant in the middle row".
std::string PlantKind(const tasks::NavigationSubgoal& nav) {
  const std::string label = perception::LabelOfCrop(nav.crop);
  std::string out = nav.selector.plant.empty() ? Article(label) + " " + label
                                               : "the " + nav.selector.plant + " " + label;
  if (!nav.selector.row.empty()) out += " in the " + nav.selector.row + " row";
  if (nav.selector.different_row) out += " in a row of its own";
  return out;
}

// What an inspection asks for: "a ripe fruit", "an unripe fruit cluster", "a leaf".
std::string TargetKind(const tasks::InspectionSubgoal& insp) {
  const std::string what =
      insp.attribute.empty() ? Words(insp.part) : insp.attribute + " " + Words(insp.part);
  return Article(what) + " " + what;
}

std::string Join(const std::vector<std::string>& parts, const std::string& separator) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : separator) + p;
  return out;
}

// The plant of `plant_ids` with the most pixels in the photo, -1 when none is in view.
int MostSeen(const tasks::CaptureTruth& photo, const std::vector<int>& plant_ids) {
  std::map<int, int> pixels;
  for (const tasks::CaptureObject& o : photo.objects) {
    if (std::find(plant_ids.begin(), plant_ids.end(), o.plant_id) != plant_ids.end()) {
      pixels[o.plant_id] += o.pixels;
    }
  }
  int best = -1, best_pixels = 0;
  for (const auto& [plant, px] : pixels) {  // ordered by id: ties go to the lower id
    if (px > best_pixels) best = plant, best_pixels = px;
  }
  return best;
}

// The judge's reason in the agent's terms: a scene plant id becomes the map's name of the plant,
// and an object or cluster id (which the agent never sees) becomes "a target".
std::string InAgentTerms(const std::string& reason, const MapPlantNames& names) {
  static const std::regex kPlant(R"(\bplant (\d+)\b)");
  static const std::regex kTarget(R"(\b(object|cluster) \d+\b)");
  std::string out;
  auto last = reason.cbegin();
  for (std::sregex_iterator it(reason.begin(), reason.end(), kPlant), end; it != end; ++it) {
    const int id = std::stoi((*it)[1].str());
    out.append(last, (*it)[0].first);
    out += names.Knows(id) ? names.Name(id) : "another plant";
    last = (*it)[0].second;
  }
  out.append(last, reason.cend());
  return std::regex_replace(out, kTarget, "a target");
}

// Why `photo` does not achieve inspection subgoal `order_index`, in plain words.
std::string PhotoFault(const tasks::Judge& judge, const MapPlantNames& names,
                       const tasks::CaptureTruth& photo, int order_index) {
  const tasks::InspectionSubgoal& insp =
      judge.task().inspection.at(judge.order()[order_index].index);
  const std::string part = Words(insp.part);
  int plant = judge.bound_plants().at(insp.navigation);
  if (plant < 0) {
    // Its navigation subgoal was skipped before binding a plant: any plant it accepts will do.
    plant = MostSeen(photo, judge.AcceptedPlants(insp.navigation));
    if (plant < 0) {
      return "it shows no " + part + " of " + PlantKind(judge.task().navigation[insp.navigation]);
    }
  }
  const std::string reason = judge.Assess(photo, judge.order()[order_index].index, plant);
  if (reason.empty()) {
    // Assess ignores whether the target was used: this one was, by another inspection.
    return "the " + part + " it shows already counted for an earlier part; another one is needed";
  }
  return InAgentTerms(reason, names);
}

bool IsInspection(const tasks::Judge& judge, int order_index) {
  return judge.order()[order_index].kind == SubgoalRef::Kind::kInspection;
}

}  // namespace

MapPlantNames::MapPlantNames(const scenes::SceneMetadata& scene, const perception::SemanticMap& map,
                             double match_distance_m) {
  for (const scenes::PlantInfo& plant : scene.plants) {
    Entry e;
    e.plant_id = plant.id;
    e.label = perception::LabelOfCrop(plant.crop);
    double best_m = std::numeric_limits<double>::infinity();
    for (const perception::MapObject& o : map.objects) {
      const double d_m = std::hypot(o.position_W.x() - plant.position_W.x(),
                                    o.position_W.y() - plant.position_W.y());
      if (d_m < best_m) {  // ties: the first object in the map's order
        best_m = d_m;
        e.object_id = o.id;
        e.map_label = o.label;
      }
    }
    if (best_m > match_distance_m) e.object_id = -1, e.map_label.clear();
    entries_.push_back(std::move(e));
  }
}

const MapPlantNames::Entry* MapPlantNames::Find(int plant_id) const {
  const auto it = std::find_if(entries_.begin(), entries_.end(),
                               [&](const Entry& e) { return e.plant_id == plant_id; });
  return it == entries_.end() ? nullptr : &*it;
}

std::string MapPlantNames::Name(int plant_id) const {
  const Entry* it = Find(plant_id);
  HORTI_CHECK(it != nullptr, "no plant with id " + std::to_string(plant_id));
  if (it->object_id < 0) return Article(it->label) + " " + it->label + " the map does not show";
  std::string name = "the " + it->label + " with map id " + std::to_string(it->object_id);
  if (it->map_label != it->label) name += ", which the map labels " + it->map_label;
  return name;
}

std::string SubgoalWords(const tasks::Judge& judge, int order_index, const MapPlantNames& names) {
  const SubgoalRef& ref = judge.order().at(order_index);
  const tasks::Task& task = judge.task();
  if (ref.kind == SubgoalRef::Kind::kNavigation) {
    const int plant = judge.bound_plants().at(ref.index);
    std::string out = "go to " + PlantKind(task.navigation[ref.index]);
    return plant < 0 ? out : out + ": " + names.Name(plant);
  }
  const tasks::InspectionSubgoal& insp = task.inspection.at(ref.index);
  const int plant = judge.bound_plants().at(insp.navigation);
  return "photograph " + TargetKind(insp) + " on " +
         (plant < 0 ? PlantKind(task.navigation[insp.navigation]) : names.Name(plant));
}

std::string SkipMessage(int calls, const tasks::Judge& judge, int order_index,
                        const MapPlantNames& names) {
  const std::string count =
      std::to_string(calls) + (calls == 1 ? " tool call has" : " tool calls have");
  return count + " passed without completing the current part of the task (" +
         SubgoalWords(judge, order_index, names) +
         "). Skip it and continue with the next part of the task; do not come back to it.";
}

std::string JudgeReply(const tasks::Judge& judge, const MapPlantNames& names,
                       const std::optional<JudgedPhoto>& last_photo) {
  const int total = static_cast<int>(judge.order().size());
  std::vector<std::string> done, skipped;
  for (int i = 0; i < total; ++i) {
    const SubgoalStatus status = judge.states()[i].status;
    if (status == SubgoalStatus::kAchieved) done.push_back(SubgoalWords(judge, i, names));
    if (status == SubgoalStatus::kSkipped) skipped.push_back(SubgoalWords(judge, i, names));
  }
  std::string out = "Done: " + std::to_string(done.size()) + " of " + std::to_string(total) +
                    " parts of the task" + (done.empty() ? "" : " (" + Join(done, "; ") + ")") +
                    ".";
  if (!skipped.empty()) out += " Skipped: " + Join(skipped, "; ") + ".";
  if (last_photo && !last_photo->achieved.empty()) {
    out += " Your last photo counted: " + SubgoalWords(judge, last_photo->achieved.front(), names) +
           ".";
  }
  const std::optional<int> current = judge.Current();
  if (!current) {
    return out + (judge.AllAchieved() ? " Every part of the task is done; you can finish."
                                      : " Nothing is left to do.");
  }
  out += " Now: " + SubgoalWords(judge, *current, names) + ".";
  if (!IsInspection(judge, *current)) {
    return out + " Not reached yet: the robot has to stand close to such a plant, facing it.";
  }
  if (!last_photo) return out + " No photo has been taken yet.";
  if (last_photo->achieved.empty()) {
    out += " Your last photo does not do it: " +
           PhotoFault(judge, names, last_photo->truth, *current) + ".";
  }
  return out;
}

std::string JudgeSupervisor::Reply(const std::string&) {
  return JudgeReply(judge_, names_, last_photo_);
}

}  // namespace horti::episode
