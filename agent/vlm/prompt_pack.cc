#include "agent/vlm/prompt_pack.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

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
  node.ForbidUnknownKeys({"title", "modes", "text"});
  Demonstration demo;
  demo.title = node.Get<std::string>("title");
  demo.text = node.Get<std::string>("text");
  if (const auto modes = node.Find("modes")) {
    for (const YamlNode& m : modes->Items()) {
      const std::string mode = m.As<std::string>();
      if (std::find(kModes.begin(), kModes.end(), mode) == kModes.end()) {
        modes->Fail("unknown mode '" + mode + "' (known: polar, robot_centric)");
      }
      demo.modes.push_back(mode);
    }
  }
  return demo;
}

PromptPack ParseNode(const YamlNode& root, int depth) {
  const std::string& source = root.source();
  if (!root.IsMap()) root.Fail("a prompt pack must be a YAML mapping");
  root.ForbidUnknownKeys({"name", "version", "base", "completion_marker", "system", "modes",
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

std::string TrimEnd(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

std::string PromptPack::CanonicalJson() const {
  nlohmann::ordered_json j;
  j["name"] = name;
  j["version"] = version;
  j["completion_marker"] = completion_marker;
  j["system"] = system;
  nlohmann::ordered_json m = nlohmann::ordered_json::object();
  for (const auto& [mode, text] : modes) m[mode] = text;  // std::map: sorted
  j["modes"] = m;
  j["task_template"] = task_template;
  j["skip_message"] = skip_message;
  j["nudge_message"] = nudge_message;
  nlohmann::ordered_json demos = nlohmann::ordered_json::array();
  for (const Demonstration& d : demonstrations) {
    demos.push_back({{"title", d.title}, {"modes", d.modes}, {"text", d.text}});
  }
  j["demonstrations"] = demos;
  return j.dump();
}

std::string PromptPack::Hash() const { return Sha256Hex(CanonicalJson()); }

std::string PromptPack::SystemMessage(const std::string& mode) const {
  std::string out = TrimEnd(system);
  auto it = modes.find(mode);
  if (it != modes.end() && !TrimEnd(it->second).empty()) out += "\n\n" + TrimEnd(it->second);
  std::string examples;
  int n = 0;
  for (const Demonstration& d : demonstrations) {
    if (!d.modes.empty() && std::find(d.modes.begin(), d.modes.end(), mode) == d.modes.end()) {
      continue;
    }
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
