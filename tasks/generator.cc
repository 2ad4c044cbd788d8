#include "tasks/generator.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "core/error.h"
#include "core/rng.h"
#include "core/text_format.h"
#include "tasks/judge.h"
#include "tasks/plant_selection.h"
#include "tasks/prompt_parser.h"

namespace horti::tasks {
namespace {

// --- targets ------------------------------------------------------------------------------------

struct Demand {
  std::string part, attribute;
};

// The (part, attribute) pairs a crop's tasks may ask for, in a fixed order.
std::vector<Demand> MenuOf(const std::string& crop) {
  if (crop == "tomato") {
    return {{"fruit", "ripe"}, {"fruit", "green"},    {"fruit", "yellow"}, {"fruit", "unripe"},
            {"fruit", ""},     {"fruit_cluster", ""}, {"leaf", ""},        {"stem", ""}};
  }
  if (crop == "bell_pepper") {
    return {{"fruit", "red"}, {"fruit", "orange"}, {"fruit", "yellow"}, {"fruit", "green"},
            {"fruit", ""},    {"leaf", ""},        {"stem", ""}};
  }
  if (crop == "eggplant") return {{"fruit", ""}, {"leaf", ""}, {"stem", ""}};
  if (crop == "strawberry") {
    return {{"fruit", ""}, {"fruit", "ripe"}, {"fruit_cluster", ""}, {"leaf", ""}};
  }
  if (crop == "lettuce") return {{"lettuce_head", ""}, {"leaf", ""}};
  return {};
}

// Two different demands that a reader could take for the same thing ("a tomato" next to "a ripe
// tomato", "a green tomato" next to "an unripe tomato").
bool Overlap(const Demand& a, const Demand& b) {
  if (a.part != b.part || a.attribute == b.attribute) return false;
  if (a.attribute.empty() || b.attribute.empty()) return true;
  auto unripe = [](const std::string& x) { return x == "green" || x == "unripe"; };
  return unripe(a.attribute) && unripe(b.attribute);
}

// --- words --------------------------------------------------------------------------------------

template <typename T>
const T& Pick(Rng& rng, const std::vector<T>& items) {
  return items[rng.UniformInt(0, static_cast<int>(items.size()) - 1)];
}

std::string Capitalized(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

std::string Article(const std::string& word) {
  return std::string("aeiou").find(word.empty() ? 'x' : word[0]) != std::string::npos ? "an" : "a";
}

std::string NumberWord(int n, const std::string& next_word, Rng& rng) {
  if (n == 1) return rng.Bernoulli(0.8) ? Article(next_word) : "one";
  return n == 2 ? "two" : "three";
}

std::string OrdinalWord(int k) {
  static const char* words[] = {"first", "second", "third"};
  return words[k];
}

std::string CropWord(const std::string& crop, Rng& rng) {
  if (crop == "bell_pepper") return rng.Bernoulli(0.5) ? "bell pepper" : "bell-pepper";
  return crop;
}

std::string List(const std::vector<std::string>& items, const std::string& sep = ",") {
  if (items.size() == 1) return items[0];
  if (items.size() == 2) return items[0] + " and " + items[1];
  std::string out;
  for (size_t i = 0; i + 1 < items.size(); ++i) out += items[i] + sep + " ";
  return out + "and " + items.back();
}

std::string FruitNoun(const std::string& crop, bool plural, Rng& rng) {
  if (crop == "tomato") return plural ? "tomatoes" : "tomato";
  if (crop == "bell_pepper") {
    const std::string base = rng.Bernoulli(0.5) ? "pepper" : "bell pepper";
    return plural ? base + "s" : base;
  }
  if (crop == "strawberry") return plural ? "strawberries" : "strawberry";
  return plural ? crop + "s" : crop;  // eggplant
}

// "two ripe tomatoes", "a tomato cluster", "three leaves".
std::string TargetPhrase(const std::string& crop, const Demand& d, int count, Rng& rng) {
  const bool plural = count > 1;
  std::string noun;
  if (d.part == "fruit") {
    noun = FruitNoun(crop, plural, rng);
  } else if (d.part == "fruit_cluster") {
    const std::string fruit = FruitNoun(crop, true, rng);
    if (rng.Bernoulli(0.5)) {
      noun = (plural ? "clusters of " : "cluster of ") + fruit;
    } else {
      noun = crop + (plural ? " clusters" : " cluster");
    }
  } else if (d.part == "leaf") {
    noun = plural ? "leaves" : "leaf";
    if (rng.Bernoulli(0.25)) noun = CropWord(crop, rng) + " " + noun;
  } else if (d.part == "stem") {
    noun = plural ? "stems" : "stem";
    if (rng.Bernoulli(0.2)) noun = "main " + noun;
  } else {
    noun = plural ? "lettuce heads" : "lettuce head";
  }
  const std::string body = d.attribute.empty() ? noun : d.attribute + " " + noun;
  return NumberWord(count, body, rng) + " " + body;
}

// A plant's targets as a phrase list, identical demands merged ("two ripe tomatoes and a leaf").
std::vector<std::string> TargetList(const std::string& crop, const std::vector<Demand>& demands,
                                    Rng& rng) {
  std::vector<std::pair<Demand, int>> merged;
  for (const auto& d : demands) {
    auto it = std::find_if(merged.begin(), merged.end(), [&](const auto& m) {
      return m.first.part == d.part && m.first.attribute == d.attribute;
    });
    if (it == merged.end()) {
      merged.push_back({d, 1});
    } else {
      ++it->second;
    }
  }
  std::vector<std::string> out;
  for (const auto& [d, n] : merged) out.push_back(TargetPhrase(crop, d, n, rng));
  return out;
}

const std::vector<std::string>& NavVerbs() {
  static const auto* v = new std::vector<std::string>{
      "go to",     "move to",         "navigate to", "approach",    "drive up to",
      "head to",   "get close to",    "go near",     "move toward", "position yourself by",
      "travel to", "make your way to"};
  return *v;
}

const std::vector<std::string>& PhotoVerbs() {
  static const auto* v =
      new std::vector<std::string>{"take a photo of",          "photograph",
                                   "capture an image of",      "take a picture of",
                                   "get a close-up photo of",  "snap a picture of",
                                   "take a detailed photo of", "capture a close-up of"};
  return *v;
}

const std::vector<std::string>& PhotosVerbs() {
  static const auto* v = new std::vector<std::string>{
      "take photos of",   "capture images of",      "photograph",
      "take pictures of", "get close-up photos of", "take detailed photos of"};
  return *v;
}

std::string Cam(Rng& rng) {
  static const std::vector<std::string> v{"", "", " with the tip camera", " using the tip camera"};
  return Pick(rng, v);
}

std::string PlantPhrase(const NavigationSubgoal& nav, int count, Rng& rng) {
  const std::string crop = CropWord(nav.crop, rng);
  std::string out;
  if (!nav.selector.plant.empty()) {
    out = "the " + nav.selector.plant + " " + crop + " plant";
  } else if (count == 1) {
    out = Article(crop) + " " + crop + " plant";
  } else {
    out = NumberWord(count, crop, rng) + " " + crop + " plants";
  }
  if (!nav.selector.row.empty()) out += " in the " + nav.selector.row + " row";
  if (nav.selector.different_row)
    out += rng.Bernoulli(0.5) ? " in different rows" : " on different rows";
  return out;
}

// The plants of a multi-plant task: runs of one crop ("two tomato plants and an eggplant plant");
// a crop that comes back later is "another tomato plant".
std::string PlantsPhrase(const std::vector<NavigationSubgoal>& navs, Rng& rng) {
  std::vector<std::string> parts;
  std::set<std::string> seen;
  for (size_t i = 0; i < navs.size();) {
    size_t j = i;
    while (j < navs.size() && navs[j].crop == navs[i].crop) ++j;
    const int run = static_cast<int>(j - i);
    if (seen.count(navs[i].crop) && run == 1) {
      parts.push_back("another " + CropWord(navs[i].crop, rng) + " plant");
    } else {
      parts.push_back(PlantPhrase(navs[i], run, rng));
    }
    seen.insert(navs[i].crop);
    i = j;
  }
  return List(parts);
}

// "the first tomato plant" / "the eggplant plant" for slot k.
std::string PlantReference(const std::vector<NavigationSubgoal>& navs, int k, Rng& rng) {
  int same = 0, rank = 0;
  for (int i = 0; i < static_cast<int>(navs.size()); ++i) {
    if (navs[i].crop != navs[k].crop) continue;
    if (i < k) ++rank;
    ++same;
  }
  const std::string crop = CropWord(navs[k].crop, rng);
  return same == 1 ? "the " + crop + " plant" : "the " + OrdinalWord(rank) + " " + crop + " plant";
}

// --- feasibility --------------------------------------------------------------------------------

bool Fits(const Task& task, int nav, const PlantTargets& inv) {
  std::vector<const InspectionSubgoal*> inspections;
  for (const auto& insp : task.inspection) {
    if (insp.navigation == nav) inspections.push_back(&insp);
  }
  return Offers(&inv, DemandOf(inspections));
}

bool Assign(const Task& task, const scenes::SceneMetadata& scene,
            const std::vector<PlantTargets>& inventory, size_t nav, std::vector<int>& chosen) {
  if (nav == task.navigation.size()) return true;
  for (int plant_id : AcceptedPlants(task.navigation[nav], scene)) {
    // `chosen` holds the plants of the subgoals before `nav`, as the judge's bindings would.
    if (!PlantFree(chosen, plant_id, static_cast<int>(nav)) ||
        !RowFree(task, scene, chosen, plant_id, static_cast<int>(nav))) {
      continue;
    }
    auto inv = std::find_if(inventory.begin(), inventory.end(),
                            [&](const PlantTargets& p) { return p.plant_id == plant_id; });
    if (inv == inventory.end() || !Fits(task, static_cast<int>(nav), *inv)) continue;
    chosen.push_back(plant_id);
    if (Assign(task, scene, inventory, nav + 1, chosen)) return true;
    chosen.pop_back();
  }
  return false;
}

// --- prompts ------------------------------------------------------------------------------------

struct PromptParts {
  std::vector<std::vector<Demand>> demands;  // per navigation subgoal
};

bool SameSubgoals(const ParsedPrompt& p, const Task& t) {
  if (!p.annotated || p.ordered != t.ordered || p.navigation.size() != t.navigation.size() ||
      p.inspection.size() != t.inspection.size()) {
    return false;
  }
  for (size_t i = 0; i < t.navigation.size(); ++i) {
    const auto &a = p.navigation[i], &b = t.navigation[i];
    if (a.crop != b.crop || a.selector.row != b.selector.row ||
        a.selector.plant != b.selector.plant ||
        a.selector.different_row != b.selector.different_row) {
      return false;
    }
  }
  for (size_t i = 0; i < t.inspection.size(); ++i) {
    const auto &a = p.inspection[i], &b = t.inspection[i];
    if (a.navigation != b.navigation || a.part != b.part || a.attribute != b.attribute)
      return false;
  }
  return true;
}

int TotalTargets(const std::vector<Demand>& d) { return static_cast<int>(d.size()); }

std::string SinglePlantPrompt(const Task& t, const std::vector<Demand>& demands, bool several,
                              Rng& rng) {
  const std::string plant = PlantPhrase(t.navigation[0], 1, rng);
  const std::vector<std::string> list = TargetList(t.navigation[0].crop, demands, rng);
  const std::string targets = List(list);
  const std::string nav = Pick(rng, NavVerbs());
  const std::string photo = several ? Pick(rng, PhotosVerbs()) : Pick(rng, PhotoVerbs());
  const std::string cam = Cam(rng);
  const std::string n = std::to_string(TotalTargets(demands));
  const std::string n_word = TotalTargets(demands) == 2 ? "two" : "three";
  std::vector<std::function<std::string()>> frames = {
      [&] { return Capitalized(nav) + " " + plant + " and " + photo + " " + targets + cam + "."; },
      [&] {
        return Capitalized(nav) + " " + plant + ", then " + photo + " " + targets + cam + ".";
      },
      [&] { return Capitalized(photo) + " " + targets + " on " + plant + cam + "."; },
      [&] { return "Use the tip camera to photograph " + targets + " on " + plant + "."; },
      [&] {
        return Capitalized(nav) + " " + plant + ". " + Capitalized(photo) + " " + targets + cam +
               ".";
      },
      [&] { return "Find " + plant + " and " + photo + " " + targets + cam + "."; },
      [&] {
        return std::string(several ? "I need close-up photos of " : "I need a close-up photo of ") +
               targets + " from " + plant + ".";
      },
      [&] {
        return "Please " + nav + " " + plant + " and get " +
               (several ? "close-up views of " : "a close-up view of ") + targets + ".";
      },
      [&] { return "Inspect " + plant + ": " + photo + " " + targets + "."; },
      [&] {
        return "Your task is to " + nav + " " + plant + " and " + photo + " " + targets + cam + ".";
      },
      [&] { return "Head over to " + plant + " and " + photo + " " + targets + cam + "."; },
      [&] { return "Take the robot to " + plant + " and " + photo + " " + targets + "."; },
      [&] { return "Go and check " + plant + ": " + photo + " " + targets + "."; },
  };
  if (several) {
    frames.push_back([&] {
      return Capitalized(nav) + " " + plant + " and capture " + n_word + " pictures: " + targets +
             ".";
    });
    frames.push_back([&] {
      return "Find " + plant + " and take " + n_word + " close-up photos: " + targets + cam + ".";
    });
  }
  return Pick(rng, frames)();
}

// A sentence frame of a multi-plant prompt, and whether its words order the plants ("in turn").
struct Frame {
  bool ordered = false;
  std::function<std::string()> text;
};

// Sets `ordered` when the frame it picks orders the plants (Task::ordered).
std::string MultiPlantPrompt(const Task& t, const std::vector<std::vector<Demand>>& per_plant,
                             bool several, Rng& rng, bool& ordered) {
  const std::string plants = PlantsPhrase(t.navigation, rng);
  const std::string nav = Pick(rng, NavVerbs());
  const int n = static_cast<int>(t.navigation.size());
  std::vector<std::string> groups;
  for (int k = 0; k < n; ++k)
    groups.push_back(List(TargetList(t.navigation[k].crop, per_plant[k], rng)));
  const bool same_everywhere =
      std::all_of(per_plant.begin(), per_plant.end(),
                  [&](const std::vector<Demand>& d) {
                    if (d.size() != per_plant[0].size()) return false;
                    for (size_t i = 0; i < d.size(); ++i) {
                      if (d[i].part != per_plant[0][i].part ||
                          d[i].attribute != per_plant[0][i].attribute) {
                        return false;
                      }
                    }
                    return true;
                  }) &&
      std::all_of(t.navigation.begin(), t.navigation.end(),
                  [&](const NavigationSubgoal& g) { return g.crop == t.navigation[0].crop; });
  const bool equal_counts =
      std::all_of(per_plant.begin(), per_plant.end(),
                  [&](const std::vector<Demand>& d) { return d.size() == per_plant[0].size(); });
  const std::string per = per_plant[0].size() == 1   ? "one"
                          : per_plant[0].size() == 2 ? "two"
                                                     : "three";
  const std::string photo_noun = Pick(rng, std::vector<std::string>{"photo", "image", "picture"});
  std::vector<std::function<std::string()>> dist;
  // "... on the first plant, ... on the second plant, and ... on the third plant"
  dist.push_back([&] {
    std::vector<std::string> items;
    const std::string sep = several ? ";" : ",";
    for (int k = 0; k < n; ++k) items.push_back(groups[k] + " on the " + OrdinalWord(k) + " plant");
    return Pick(rng, several ? PhotosVerbs() : PhotoVerbs()) + " " + List(items, sep);
  });
  dist.push_back([&] {
    std::vector<std::string> items;
    const std::string sep = several ? ";" : ",";
    for (int k = 0; k < n; ++k) items.push_back(groups[k] + " from the " + OrdinalWord(k));
    if (!equal_counts) return "take " + photo_noun + "s from each plant: " + List(items, sep);
    return "take " + per + " " + photo_noun + (per == "one" ? "" : "s") +
           " from each plant: " + List(items, sep);
  });
  if (equal_counts) {
    dist.push_back([&] {
      return "take " + per + " " + photo_noun + (per == "one" ? "" : "s") +
             " from each: " + List(groups, several ? ";" : ",");
    });
  }
  if (!several) {
    dist.push_back([&] { return Pick(rng, PhotosVerbs()) + " " + List(groups); });
  }
  if (same_everywhere) {
    dist.push_back([&] {
      return Pick(rng, several ? PhotosVerbs() : PhotoVerbs()) + " " + groups[0] +
             " on each of them";
    });
    if (several) {
      dist.push_back(
          [&] { return "take " + per + " " + photo_noun + "s from each: " + groups[0]; });
    }
  }
  const std::string d = Pick(rng, dist)();
  // Per-plant sentences: "At the first tomato plant, capture ...".
  std::string at_sentences;
  for (int k = 0; k < n; ++k) {
    at_sentences += " " + Capitalized("at " + PlantReference(t.navigation, k, rng)) + ", " +
                    Pick(rng, std::vector<std::string>{"capture", "photograph", "take photos of"}) +
                    " " + groups[k] + ".";
  }
  const std::vector<Frame> frames = {
      {false, [&] { return Capitalized(nav) + " " + plants + " and " + d + "."; }},
      {false, [&] { return Capitalized(nav) + " " + plants + ", then " + d + "."; }},
      {false, [&] { return "Visit " + plants + " and " + d + "."; }},
      {false, [&] { return "Your task is to " + nav + " " + plants + " and " + d + "."; }},
      {false, [&] { return "Please " + nav + " " + plants + " and " + d + "."; }},
      {false, [&] { return "Go around to " + plants + " and " + d + "."; }},
      {true, [&] { return "One after another, " + nav + " " + plants + " and " + d + "."; }},
      {true, [&] { return "Drive to " + plants + " in turn and " + d + "."; }},
      {false, [&] { return "Make a tour of " + plants + " and " + d + "."; }},
      {false, [&] { return "Take the robot to " + plants + " and " + d + "."; }},
      {false, [&] { return "Check " + plants + " and " + d + "."; }},
      {false,
       [&] {
         return Capitalized(nav) + " " + plants + " and take " +
                (several ? "photos per plant." : "one photo per plant.") + at_sentences;
       }},
      {false, [&] { return Capitalized(nav) + " " + plants + "." + at_sentences; }},
  };
  const Frame& frame = Pick(rng, frames);
  ordered = frame.ordered;
  return frame.text();
}

}  // namespace

void GeneratorOptions::Validate() const {
  int total = 0;
  for (int c = 0; c < 4; ++c) {
    if (counts[c] < 0) {
      throw InputError("--counts", "", "category " + std::to_string(c) + " count must be >= 0");
    }
    total += counts[c];
  }
  if (total == 0 || total > 500) {
    throw InputError("--counts", "",
                     "must ask for 1..500 tasks in all, got " + std::to_string(total));
  }
  if (selector_probability < 0 || selector_probability > 1) {
    throw InputError("selector_probability", "", "must be in [0, 1]");
  }
}

std::vector<int> FeasibleAssignment(const Task& task, const scenes::SceneMetadata& scene) {
  const std::vector<PlantTargets> inventory = TargetInventory(scene);
  std::vector<int> chosen;
  if (!Assign(task, scene, inventory, 0, chosen)) return {};
  return chosen;
}

Suite GenerateSuite(const scenes::Scene& scene, const GeneratorOptions& options) {
  options.Validate();
  const scenes::SceneMetadata& meta = scene.metadata;
  const std::vector<PlantTargets> inventory = TargetInventory(meta);
  std::vector<std::string> crops;
  for (const auto& p : meta.plants) {
    if (std::find(crops.begin(), crops.end(), p.crop) == crops.end()) crops.push_back(p.crop);
  }
  HORTI_CHECK(!crops.empty(), "scene without plants");
  Suite suite;
  suite.name = meta.scene;
  suite.env = meta.scene;
  suite.origin = "generated";
  suite.generator = GeneratorRecord{options.seed, options.counts};
  for (int category = 0; category < 4; ++category) {
    Rng rng = Rng::Derive(options.seed, meta.scene + "/category/" + std::to_string(category));
    const bool multi_plant = category >= 2, multi_target = category == 1 || category == 3;
    for (int index = 0; index < options.counts[category]; ++index) {
      Task task;
      bool done = false;
      for (int attempt = 0; attempt < 500 && !done; ++attempt) {
        task = Task{};
        char id[64];
        std::snprintf(id, sizeof(id), "%s-c%d-%02d", meta.scene.c_str(), category, index + 1);
        task.id = id;
        task.env = meta.scene;
        task.category = static_cast<Category>(category);
        const int n_plants = multi_plant ? (rng.Bernoulli(0.7) ? 3 : 2) : 1;
        const bool one_crop = !multi_plant || rng.Bernoulli(0.5);
        std::vector<std::string> slot_crops;
        for (int k = 0; k < n_plants; ++k) {
          slot_crops.push_back(one_crop && k > 0 ? slot_crops[0] : Pick(rng, crops));
        }
        // Group equal crops so the plant list reads naturally; keep the first crop first.
        std::stable_sort(slot_crops.begin() + (slot_crops.empty() ? 0 : 1), slot_crops.end(),
                         [&](const std::string& a, const std::string& b) {
                           return (a == slot_crops[0]) > (b == slot_crops[0]);
                         });
        for (const auto& c : slot_crops) task.navigation.push_back({c, {}});
        if (rng.Uniform() < options.selector_probability) {
          if (n_plants == 1) {
            PlantSelector& s = task.navigation[0].selector;
            s.row = Pick(rng, std::vector<std::string>{"northernmost", "southernmost", "middle"});
            if (rng.Bernoulli(0.35))
              s.plant = Pick(rng, std::vector<std::string>{"easternmost", "westernmost"});
          } else if (one_crop) {
            for (auto& nav : task.navigation) nav.selector.different_row = true;
          }
        }
        std::vector<std::vector<Demand>> per_plant(n_plants);
        for (int k = 0; k < n_plants; ++k) {
          const std::vector<Demand> menu = MenuOf(task.navigation[k].crop);
          const int n_targets = multi_target ? rng.UniformInt(2, 3) : 1;
          for (int m = 0; m < n_targets; ++m) {
            // Mostly distinct targets on a plant; now and then two of the same kind; never two
            // that read alike.
            Demand d = Pick(rng, menu);
            for (int retry = 0; retry < 8; ++retry) {
              const bool repeated = std::any_of(
                  per_plant[k].begin(), per_plant[k].end(),
                  [&](const Demand& e) { return e.part == d.part && e.attribute == d.attribute; });
              const bool confusing = std::any_of(per_plant[k].begin(), per_plant[k].end(),
                                                 [&](const Demand& e) { return Overlap(e, d); });
              if (!confusing && (!repeated || rng.Bernoulli(0.2))) break;
              d = Pick(rng, menu);
            }
            if (std::any_of(per_plant[k].begin(), per_plant[k].end(),
                            [&](const Demand& e) { return Overlap(e, d); })) {
              d = {"leaf", ""};
            }
            per_plant[k].push_back(d);
          }
          // Equal demands next to each other, so that "two ripe tomatoes" reads as one phrase.
          std::stable_sort(
              per_plant[k].begin(), per_plant[k].end(), [&](const Demand& a, const Demand& b) {
                auto first = [&](const Demand& x) {
                  for (size_t i = 0; i < per_plant[k].size(); ++i) {
                    if (per_plant[k][i].part == x.part && per_plant[k][i].attribute == x.attribute)
                      return i;
                  }
                  return per_plant[k].size();
                };
                return first(a) < first(b);
              });
          for (const auto& d : per_plant[k]) task.inspection.push_back({k, d.part, d.attribute});
        }
        if (CategoryOf(task) != task.category) continue;
        std::vector<int> chosen;
        if (!Assign(task, meta, inventory, 0, chosen)) continue;
        // A start pose on free floor, clear of plants and structures, with a random heading.
        bool placed = false;
        for (int p = 0; p < 200 && !placed; ++p) {
          const double x =
              std::round(rng.Uniform(meta.interior.min_x + 0.5, meta.interior.max_x - 0.5) * 100) /
              100;
          const double y =
              std::round(rng.Uniform(meta.interior.min_y + 0.5, meta.interior.max_y - 0.5) * 100) /
              100;
          const double yaw = rng.UniformInt(-179, 180);
          bool clear = !PoseConflict(scene, x, y, yaw);
          for (int c = 0; c < 4 && clear; ++c) {
            clear = !PoseConflict(scene, x + (c % 2 ? 0.3 : -0.3), y + (c / 2 ? 0.3 : -0.3), yaw);
          }
          for (const auto& plant : meta.plants) {
            clear = clear && std::hypot(plant.position_W.x() - x, plant.position_W.y() - y) >= 0.8;
          }
          // Not already at a plant the task asks for: the judge would count a navigation subgoal
          // as reached before the agent did anything, and bind that plant for it.
          clear = clear && Judge(task, meta).Observe(0, {x, y, yaw}, nullptr).achieved.empty();
          if (clear) {
            task.start = {x, y, yaw};
            placed = true;
          }
        }
        if (!placed) continue;
        for (int frame_try = 0; frame_try < 40 && !done; ++frame_try) {
          bool ordered = false;
          task.prompt = multi_plant ? MultiPlantPrompt(task, per_plant, multi_target, rng, ordered)
                                    : SinglePlantPrompt(task, per_plant[0], multi_target, rng);
          task.ordered = ordered;
          done = SameSubgoals(ParsePrompt(task.prompt), task);
        }
      }
      HORTI_CHECK(done, "could not generate a feasible task for " + meta.scene + " category " +
                            std::to_string(category));
      suite.tasks.push_back(task);
    }
  }
  return suite;
}

}  // namespace horti::tasks
