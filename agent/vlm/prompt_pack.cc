#include "agent/vlm/prompt_pack.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "core/sha256.h"

namespace horti::agent::internal {
const std::map<std::string, std::string>& EmbeddedPromptPacks();
}  // namespace horti::agent::internal

namespace horti::agent::vlm {
namespace {

const std::vector<std::string> kModes = {"polar", "robot_centric"};

std::string Where(const YAML::Node& node) {
  return node.Mark().line >= 0 ? " (line " + std::to_string(node.Mark().line + 1) + ")" : "";
}

void RejectUnknownKeys(const YAML::Node& map, const std::set<std::string>& known,
                       const std::string& source, const std::string& prefix) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(source, prefix + key,
                       "unknown key" + Where(kv.first) + " (known: " + list + ")");
    }
  }
}

std::string String(const YAML::Node& node, const std::string& source, const std::string& field) {
  if (!node.IsScalar()) throw InputError(source, field, "must be a string" + Where(node));
  return node.as<std::string>();
}

PromptPack ParseNode(const YAML::Node& root, const std::string& source, int depth);

PromptPack LoadBase(const std::string& base, const std::string& source, int depth) {
  if (depth > 8) throw InputError(source, "base", "too many nested bases (a cycle?)");
  const auto& builtin = internal::EmbeddedPromptPacks();
  auto it = builtin.find(base);
  if (it != builtin.end()) {
    return ParseNode(YAML::Load(it->second), "builtin:" + base, depth + 1);
  }
  std::filesystem::path path(base);
  if (path.is_relative() && source.rfind("builtin:", 0) != 0) {
    path = std::filesystem::path(source).parent_path() / path;
  }
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(source, "base",
                     "'" + base + "' is neither a built-in pack nor a readable file");
  }
  const std::string text = ReadFileOrThrow(path, "prompt pack");
  try {
    return ParseNode(YAML::Load(text), path.string(), depth + 1);
  } catch (const YAML::Exception& e) {
    throw InputError(path.string(), "", std::string("invalid YAML: ") + e.what());
  }
}

PromptPack ParseNode(const YAML::Node& root, const std::string& source, int depth) {
  if (!root.IsMap()) throw InputError(source, "", "a prompt pack must be a YAML mapping");
  RejectUnknownKeys(root,
                    {"name", "version", "base", "completion_marker", "system", "modes",
                     "task_template", "skip_message", "nudge_message", "demonstrations"},
                    source, "");
  PromptPack pack;
  const bool has_base = static_cast<bool>(root["base"]);
  if (has_base) pack = LoadBase(String(root["base"], source, "base"), source, depth);
  // Without a base every key but task_template and demonstrations is required; with one, keys
  // given here replace the base's.
  auto take = [&](const char* key, std::string& out) {
    if (root[key]) {
      out = String(root[key], source, key);
    } else if (!has_base) {
      throw InputError(source, key, "missing");
    }
  };
  if (!root["name"]) throw InputError(source, "name", "missing");
  pack.name = String(root["name"], source, "name");
  if (!root["version"]) throw InputError(source, "version", "missing");
  try {
    pack.version = root["version"].as<int>();
  } catch (const YAML::Exception&) {
    throw InputError(source, "version",
                     "must be an integer, got '" + root["version"].as<std::string>("?") + "'");
  }
  take("completion_marker", pack.completion_marker);
  take("system", pack.system);
  take("skip_message", pack.skip_message);
  take("nudge_message", pack.nudge_message);
  if (root["task_template"])
    pack.task_template = String(root["task_template"], source, "task_template");
  if (root["modes"]) {
    const YAML::Node modes = root["modes"];
    if (!modes.IsMap()) throw InputError(source, "modes", "must be a mapping" + Where(modes));
    RejectUnknownKeys(modes, {kModes.begin(), kModes.end()}, source, "modes.");
    for (const std::string& m : kModes) {
      if (!modes[m]) throw InputError(source, "modes." + m, "missing");
      pack.modes[m] = String(modes[m], source, "modes." + m);
    }
  } else if (!has_base) {
    throw InputError(source, "modes", "missing");
  }
  if (root["demonstrations"]) {
    const YAML::Node demos = root["demonstrations"];
    if (!demos.IsSequence()) {
      throw InputError(source, "demonstrations", "must be a list" + Where(demos));
    }
    pack.demonstrations.clear();
    for (size_t i = 0; i < demos.size(); ++i) {
      const std::string field = "demonstrations[" + std::to_string(i) + "]";
      const YAML::Node d = demos[i];
      if (!d.IsMap()) throw InputError(source, field, "must be a mapping" + Where(d));
      RejectUnknownKeys(d, {"title", "modes", "text"}, source, field + ".");
      Demonstration demo;
      if (!d["title"]) throw InputError(source, field + ".title", "missing");
      if (!d["text"]) throw InputError(source, field + ".text", "missing");
      demo.title = String(d["title"], source, field + ".title");
      demo.text = String(d["text"], source, field + ".text");
      if (d["modes"]) {
        if (!d["modes"].IsSequence()) {
          throw InputError(source, field + ".modes", "must be a list of modes");
        }
        for (const auto& m : d["modes"]) {
          const std::string mode = String(m, source, field + ".modes");
          if (std::find(kModes.begin(), kModes.end(), mode) == kModes.end()) {
            throw InputError(source, field + ".modes",
                             "unknown mode '" + mode + "' (known: polar, robot_centric)");
          }
          demo.modes.push_back(mode);
        }
      }
      pack.demonstrations.push_back(std::move(demo));
    }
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
  try {
    return ParseNode(YAML::Load(yaml_text), source, 0);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "", std::string("invalid YAML: ") + e.what());
  }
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
