#include "agent/vlm/prompt_pack.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "agent/vlm/internal/trim.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/sha256.h"
#include "core/yaml_reader.h"

namespace horti::agent::internal {
const std::map<std::string, std::string>& EmbeddedPromptPacks();
}  // namespace horti::agent::internal

namespace horti::agent::vlm {
namespace {

const std::vector<std::string> kModes = {"polar", "robot_centric"};
const std::vector<std::string> kMaps = {"gt", "noisy"};

// The names of a list of `known` values under `node`, e.g. a demonstration's modes.
std::vector<std::string> ReadNames(const YamlNode& node, const std::vector<std::string>& known,
                                   const std::string& what) {
  std::vector<std::string> names;
  for (const YamlNode& item : node.Items()) {
    const std::string name = item.As<std::string>();
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      node.Fail("unknown " + what + " '" + name + "' (known: " + list + ")");
    }
    names.push_back(name);
  }
  return names;
}

bool Applies(const std::vector<std::string>& only, const std::string& value) {
  return only.empty() || std::find(only.begin(), only.end(), value) != only.end();
}

PromptPack ParseNode(const YamlNode& root, int depth);

PromptPack LoadBase(const std::string& base, const std::string& source, int depth) {
  if (depth > 8) throw InputError(source, "base", "too many nested bases (a cycle?)");
  const auto& builtin = internal::EmbeddedPromptPacks();
  auto it = builtin.find(base);
  if (it != builtin.end()) return ParseNode(ParseYaml(it->second, "builtin:" + base), depth + 1);
  std::filesystem::path path(base);
  if (path.is_relative() && source.rfind("builtin:", 0) != 0) {
    path = std::filesystem::path(source).parent_path() / path;
  }
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(source, "base",
                     "'" + base + "' is neither a built-in pack nor a readable file");
  }
  return ParseNode(LoadYamlFile(path, "prompt pack"), depth + 1);
}

Demonstration ReadDemonstration(const YamlNode& node) {
  node.ForbidUnknownKeys({"title", "modes", "maps", "text"});
  Demonstration demo;
  demo.title = node.Get<std::string>("title");
  demo.text = node.Get<std::string>("text");
  if (const auto modes = node.Find("modes")) demo.modes = ReadNames(*modes, kModes, "mode");
  if (const auto maps = node.Find("maps")) demo.maps = ReadNames(*maps, kMaps, "map");
  return demo;
}

PromptPack ParseNode(const YamlNode& root, int depth) {
  const std::string& source = root.source();
  if (!root.IsMap()) root.Fail("a prompt pack must be a YAML mapping");
  root.ForbidUnknownKeys({"name", "version", "base", "completion_marker", "system", "maps", "modes",
                          "task_template", "skip_message", "nudge_message", "demonstrations"});
  PromptPack pack;
  const bool has_base = root.Has("base");
  if (has_base) pack = LoadBase(root.Get<std::string>("base"), source, depth);
  // Without a base every key but task_template and demonstrations is required; with one, keys
  // given here replace the base's.
  auto take = [&](const char* key, std::string& out) {
    out = has_base ? root.Get<std::string>(key, out) : root.Get<std::string>(key);
  };
  pack.name = root.Get<std::string>("name");
  pack.version = root.Get<int>("version");
  take("completion_marker", pack.completion_marker);
  take("system", pack.system);
  take("skip_message", pack.skip_message);
  take("nudge_message", pack.nudge_message);
  pack.task_template = root.Get<std::string>("task_template", pack.task_template);
  // Optional even without a base (packs written before the map texts existed have none).
  if (const auto maps = root.Find("maps")) {
    maps->ForbidUnknownKeys(kMaps);
    for (const std::string& m : kMaps) pack.maps[m] = maps->Get<std::string>(m);
  }
  if (const auto modes = has_base ? root.Find("modes") : root.At("modes")) {
    modes->ForbidUnknownKeys(kModes);
    for (const std::string& m : kModes) pack.modes[m] = modes->Get<std::string>(m);
  }
  if (const auto demos = root.Find("demonstrations")) {
    pack.demonstrations.clear();
    for (const YamlNode& d : demos->Items()) pack.demonstrations.push_back(ReadDemonstration(d));
  }
  if (pack.name.empty()) throw InputError(source, "name", "must not be empty");
  if (pack.completion_marker.empty()) {
    throw InputError(source, "completion_marker", "must not be empty");
  }
  if (pack.system.find(pack.completion_marker) == std::string::npos) {
    throw InputError(source, "system",
                     "does not mention the completion marker '" + pack.completion_marker +
                         "', so the model would never learn how to finish");
  }
  if (pack.task_template.find("{task}") == std::string::npos) {
    throw InputError(source, "task_template",
                     "must contain {task}, got '" + pack.task_template + "'");
  }
  pack.source = source;
  return pack;
}

using internal::TrimEnd;

}  // namespace

std::string PromptPack::CanonicalJson() const {
  nlohmann::ordered_json j;
  j["name"] = name;
  j["version"] = version;
  j["completion_marker"] = completion_marker;
  j["system"] = system;
  nlohmann::ordered_json k = nlohmann::ordered_json::object();
  for (const auto& [map, text] : maps) k[map] = text;  // std::map: sorted
  j["maps"] = k;
  nlohmann::ordered_json m = nlohmann::ordered_json::object();
  for (const auto& [mode, text] : modes) m[mode] = text;
  j["modes"] = m;
  j["task_template"] = task_template;
  j["skip_message"] = skip_message;
  j["nudge_message"] = nudge_message;
  nlohmann::ordered_json demos = nlohmann::ordered_json::array();
  for (const Demonstration& d : demonstrations) {
    demos.push_back({{"title", d.title}, {"modes", d.modes}, {"maps", d.maps}, {"text", d.text}});
  }
  j["demonstrations"] = demos;
  return j.dump();
}

std::string PromptPack::Hash() const { return Sha256Hex(CanonicalJson()); }

std::string PromptPack::SystemMessage(const std::string& mode, const std::string& map) const {
  std::string out = TrimEnd(system);
  auto add = [&out](const std::map<std::string, std::string>& texts, const std::string& key) {
    const auto it = texts.find(key);
    if (it != texts.end() && !TrimEnd(it->second).empty()) out += "\n\n" + TrimEnd(it->second);
  };
  add(maps, map);
  add(modes, mode);
  std::string examples;
  int n = 0;
  for (const Demonstration& d : demonstrations) {
    if (!Applies(d.modes, mode) || !Applies(d.maps, map)) continue;
    examples += "\n\nExample " + std::to_string(++n) + ": " + d.title + "\n" + TrimEnd(d.text);
  }
  if (!examples.empty()) out += "\n\nExamples" + examples;
  return out;
}

std::string PromptPack::TaskMessage(const std::string& task_prompt) const {
  std::string out = task_template;
  const size_t at = out.find("{task}");
  out.replace(at, 6, task_prompt);
  return out;
}

PromptPack ParsePromptPack(const std::string& yaml_text, const std::string& source) {
  return ParseNode(ParseYaml(yaml_text, source), 0);
}

PromptPack LoadPromptPack(const std::string& name_or_path) {
  const auto& builtin = internal::EmbeddedPromptPacks();
  auto it = builtin.find(name_or_path);
  if (it != builtin.end()) return ParsePromptPack(it->second, "builtin:" + name_or_path);
  if (!std::filesystem::is_regular_file(name_or_path)) {
    std::string names;
    for (const std::string& n : BuiltinPromptPackNames()) names += (names.empty() ? "" : ", ") + n;
    throw InputError(
        "--prompt", "",
        "'" + name_or_path + "' is neither a built-in pack (" + names + ") nor a readable file");
  }
  return ParsePromptPack(ReadFileOrThrow(name_or_path, "prompt pack"), name_or_path);
}

std::vector<std::string> BuiltinPromptPackNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : internal::EmbeddedPromptPacks()) names.push_back(name);
  return names;
}

}  // namespace horti::agent::vlm
