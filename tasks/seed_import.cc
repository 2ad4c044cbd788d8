#include "tasks/seed_import.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/authors_worlds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"
#include "core/yaml_reader.h"
#include "scenes/builtin_scenes.h"
#include "scenes/scene.h"
#include "tasks/generator.h"
#include "tasks/prompt_parser.h"

namespace horti::tasks {
namespace {

struct SeedTask {
  std::string id, world, prompt;
  int category = 0;
  bool from_summaries = false;
};

struct SeedPose {
  double x = 0, y = 0, yaw_deg = 0;
};

// "(-2.6351, 1.2862, 0.1299)" at `key` -> numbers.
std::vector<double> Tuple(const YamlNode& entry, const char* key, size_t n) {
  const YamlNode node = entry.At(key);
  const std::string text = node.As<std::string>();
  std::string s = text;
  s.erase(std::remove_if(s.begin(), s.end(), [](char c) { return c == '(' || c == ')'; }), s.end());
  std::vector<double> out;
  size_t pos = 0;
  while (pos <= s.size() && out.size() < n + 1) {
    const size_t comma = s.find(',', pos);
    const std::string item =
        s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
    } catch (const std::exception&) {
      node.Fail("expected " + std::to_string(n) + " numbers, got \"" + text + "\"");
    }
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (out.size() != n) {
    node.Fail("expected " + std::to_string(n) + " numbers, got \"" + text + "\"");
  }
  return out;
}

std::vector<SeedTask> ReadPrompts(const std::filesystem::path& path) {
  const std::string source = path.string();
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(ReadFileOrThrow(path, "prompts file"));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(source, "", std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) throw InputError(source, "", "must be an object of worlds");
  std::vector<SeedTask> out;
  for (auto w = root.begin(); w != root.end(); ++w) {
    if (!w.value().is_object())
      throw InputError(source, w.key(), "must be an object of categories");
    for (auto c = w.value().begin(); c != w.value().end(); ++c) {
      const std::string field = w.key() + "." + c.key();
      if (!c.value().is_array()) throw InputError(source, field, "must be a list of tasks");
      for (size_t i = 0; i < c.value().size(); ++i) {
        const auto& t = c.value()[i];
        const std::string f = field + "[" + std::to_string(i) + "]";
        if (!t.is_object() || !t.contains("task_id") || !t.contains("task_prompt") ||
            !t.contains("task_category") || !t["task_id"].is_string() ||
            !t["task_prompt"].is_string() || !t["task_category"].is_number_integer()) {
          throw InputError(source, f,
                           "needs task_id (text), task_category (integer) and task_prompt (text)");
        }
        out.push_back({t["task_id"].get<std::string>(), w.key(),
                       t["task_prompt"].get<std::string>(), t["task_category"].get<int>(), false});
      }
    }
  }
  return out;
}

}  // namespace

std::vector<Suite> ImportAuthorsSuites(const std::filesystem::path& prompts_json,
                                       const std::filesystem::path& summaries_yaml) {
  std::vector<SeedTask> seeds = ReadPrompts(prompts_json);
  std::set<std::string> known;
  for (const auto& s : seeds) known.insert(s.id);
  const YamlNode summaries = LoadYamlFile(summaries_yaml, "summaries file");
  if (!summaries.IsSequence()) summaries.Fail("must be a list of episodes");
  std::map<std::string, SeedPose> poses;
  for (const YamlNode& e : summaries.Items()) {
    const std::string id = e.Get<std::string>("task_id");
    if (!poses.count(id)) {
      const auto p = Tuple(e, "robot_position", 3);
      const auto q = Tuple(e, "robot_orientation", 4);
      // (x, y, z, w): heading = rotation about the vertical axis.
      const double yaw =
          std::atan2(2 * (q[3] * q[2] + q[0] * q[1]), 1 - 2 * (q[1] * q[1] + q[2] * q[2]));
      poses[id] = {p[0], p[1], yaw * 180.0 / M_PI};
    }
    if (!known.count(id)) {
      known.insert(id);
      // A prompt that is absent or not text reads as empty (the task stays unannotated).
      const std::optional<YamlNode> prompt = e.Find("task_prompt");
      seeds.push_back({id, e.Get<std::string>("environment_name"),
                       prompt && prompt->IsScalar() ? prompt->As<std::string>() : "",
                       e.Get<int>("task_category"), true});
    }
  }
  std::stable_sort(seeds.begin(), seeds.end(), [](const SeedTask& a, const SeedTask& b) {
    return a.world != b.world         ? a.world < b.world
           : a.category != b.category ? a.category < b.category
                                      : a.id < b.id;
  });
  std::vector<Suite> suites;
  std::map<std::string, scenes::Scene> scenes_by_env;
  for (const auto& seed : seeds) {
    const std::string env = EnvOfAuthorsWorld(seed.world);
    if (env.empty()) {
      throw InputError(prompts_json.string(), seed.world,
                       "unknown world (expected greenhouse10, 11 or 12)");
    }
    if (!scenes_by_env.count(env)) {
      scenes_by_env.emplace(env, scenes::BuildScene(scenes::LoadBuiltinScene(env)));
      Suite s;
      s.name = "authors_" + env;
      s.env = env;
      s.origin = "authors";
      suites.push_back(s);
    }
    const scenes::Scene& scene = scenes_by_env.at(env);
    Suite& suite =
        *std::find_if(suites.begin(), suites.end(), [&](const Suite& s) { return s.env == env; });
    const ParsedPrompt parsed = ParsePrompt(seed.prompt);
    if (!parsed.annotated || seed.category < 0 || seed.category > 3 || !poses.count(seed.id)) {
      std::string reason = parsed.annotated ? "" : parsed.problem;
      if (reason.empty() && !poses.count(seed.id))
        reason = "no episode summary gives its start pose";
      if (reason.empty()) reason = "category out of range";
      suite.unannotated.push_back({seed.id, seed.category, seed.prompt, reason});
      continue;
    }
    Task t;
    t.id = seed.id;
    t.env = env;
    t.category = static_cast<Category>(seed.category);
    t.prompt = seed.prompt;
    t.navigation = parsed.navigation;
    t.inspection = parsed.inspection;
    t.ordered = parsed.ordered;
    if (seed.from_summaries) t.notes.push_back("prompt from the episode summaries");
    if (parsed.category != t.category) {
      t.notes.push_back(std::string("the subgoals make it a '") + CategoryName(parsed.category) +
                        "' task; the authors' category is kept");
    }
    // Colours the authors named after their own models.
    for (auto& insp : t.inspection) {
      const std::string crop = t.navigation[insp.navigation].crop;
      if (crop != "bell_pepper" || insp.attribute != "yellow") continue;
      bool has_yellow = false, has_orange = false;
      for (const auto& g : scene.metadata.geoms) {
        if (g.plant_type != "bell_pepper" || g.part != scenes::Part::kFruit) continue;
        has_yellow |= g.color == "yellow";
        has_orange |= g.color == "orange";
      }
      if (!has_yellow && has_orange) {
        insp.attribute = "orange";
        t.notes.push_back("'yellow pepper' means this env's orange bell peppers");
      }
    }
    // Start pose: theirs, or the nearest pose our robot can stand at.
    const SeedPose& p = poses.at(seed.id);
    const double yaw = std::round(p.yaw_deg * 100) / 100;
    double bx = std::round(p.x * 1000) / 1000, by = std::round(p.y * 1000) / 1000;
    if (PoseConflict(scene, bx, by, yaw)) {
      bool found = false;
      for (double r = 0.05; r <= 1.0 + 1e-9 && !found; r += 0.05) {
        for (int k = 0; k < 16 && !found; ++k) {
          const double a = k * M_PI / 8;
          const double x = std::round((p.x + r * std::cos(a)) * 1000) / 1000;
          const double y = std::round((p.y + r * std::sin(a)) * 1000) / 1000;
          if (!PoseConflict(scene, x, y, yaw)) {
            bx = x;
            by = y;
            found = true;
          }
        }
      }
      t.notes.push_back(found ? "start moved " + FormatNumber(std::hypot(bx - p.x, by - p.y), 2) +
                                    " m to free floor"
                              : "start pose is not free floor here");
    }
    t.start = {bx, by, yaw};
    if (FeasibleAssignment(t, scene.metadata).empty()) {
      t.notes.push_back("infeasible here: no distinct plants carry every requested target");
    }
    Validate(t, prompts_json.string(), t.id);
    suite.tasks.push_back(std::move(t));
  }
  return suites;
}

}  // namespace horti::tasks
