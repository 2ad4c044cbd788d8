#pragma once

#include <optional>
#include <string>
#include <vector>

#include "harness/perception/semantic_map.h"
#include "harness/tools/tool_registry.h"
#include "scenes/scene.h"
#include "tasks/judge.h"

namespace horti::episode {

// How the agent's map names the scene's plants. The agent knows plants only as the map's objects
// ("id 3: tomato plant"), so the supervisor and the skip message name a plant by the map object
// standing on it: the nearest object within `match_distance_m` of its stem (floor plane),
// whatever its label. On the ground-truth map that is the plant's own id; on a noisy map a plant
// may have an object with another id or label, or none.
class MapPlantNames {
 public:
  // `scene` and `map` are read once; neither needs to outlive this object.
  MapPlantNames(const scenes::SceneMetadata& scene, const perception::SemanticMap& map,
                double match_distance_m = 0.35);

  // "the tomato plant with map id 3"; "the tomato plant with map id 5 (the map labels it bell
  // pepper plant)" when the object's label is another crop's; "a tomato plant the map does not
  // show" when no object stands on it. Programmer error for an id that is not a plant's.
  std::string Name(int plant_id) const;
  // Whether `plant_id` is one of the scene's plants.
  bool Knows(int plant_id) const { return Find(plant_id) != nullptr; }

 private:
  struct Entry {
    int plant_id = -1;
    std::string label;      // the plant's true label ("tomato plant")
    int object_id = -1;     // the map object standing on it, -1: none
    std::string map_label;  // that object's label
  };
  const Entry* Find(int plant_id) const;
  std::vector<Entry> entries_;
};

// A plain description of subgoal `order_index` (an index into judge.order()) for the agent:
// "go to a tomato plant", "go to the easternmost tomato plant in the middle row", "photograph a
// ripe fruit on the tomato plant with map id 3" (the plant bound to its navigation subgoal, named
// as the map names it), "photograph a leaf on a tomato plant" (none bound yet). Never the task's
// own numbering of its plants, never a position.
std::string SubgoalWords(const tasks::Judge& judge, int order_index, const MapPlantNames& names);

// The message an agent receives when the early stop skips subgoal `order_index` after
// `calls` tool calls without progress.
std::string SkipMessage(int calls, const tasks::Judge& judge, int order_index,
                        const MapPlantNames& names);

// A tip photograph as the judge scored it: the capture's ground truth and the subgoals (indices
// into the judge's order) it achieved.
struct JudgedPhoto {
  tasks::CaptureTruth truth;
  std::vector<int> achieved;
};

// The supervisor's answer from the judge's state, briefly and truthfully: which parts of the task
// are done (and skipped), whether the last photo counted and, if it did not, the main reason in
// plain words (the judge's own, Judge::Assess), and what the current part is. Plants are named
// as the map names them; no position, no plant or object id of the scene appears.
// Deterministic: a function of its arguments.
std::string JudgeReply(const tasks::Judge& judge, const MapPlantNames& names,
                       const std::optional<JudgedPhoto>& last_photo);

// The simulated supervisor closest to the paper's human ones: it answers every
// ask_or_notify_human message with JudgeReply for the judge's state at that moment. The episode
// runner tells it of every photo the judge scores. `judge` must outlive it.
class JudgeSupervisor : public tools::Supervisor {
 public:
  JudgeSupervisor(const tasks::Judge& judge, MapPlantNames names)
      : judge_(judge), names_(std::move(names)) {}
  std::string Reply(const std::string& message) override;
  // The photo the judge has just scored (the last one replaces the one before).
  void OnPhoto(JudgedPhoto photo) { last_photo_ = std::move(photo); }
  const MapPlantNames& names() const { return names_; }

 private:
  const tasks::Judge& judge_;
  MapPlantNames names_;
  std::optional<JudgedPhoto> last_photo_;
};

}  // namespace horti::episode
