#pragma once

#include <map>
#include <string>
#include <vector>

namespace horti::agent::vlm {

// A text-only worked example appended to the system message.
struct Demonstration {
  std::string title;
  std::vector<std::string> modes;  // empty = every mode
  std::vector<std::string> maps;   // "gt", "noisy"; empty = every map
  std::string text;
};

// The wording of the VLM agent (format: agent/prompts/README.md).
struct PromptPack {
  std::string name;
  int version = 0;
  std::string completion_marker;
  std::string system;
  std::map<std::string, std::string> maps;   // "gt", "noisy" -> addition (may be empty)
  std::map<std::string, std::string> modes;  // "polar", "robot_centric" -> addition
  std::string task_template = "{task}";
  std::string skip_message;
  std::string nudge_message;
  std::vector<Demonstration> demonstrations;
  std::string source;  // "builtin:<name>" or the file path it was read from

  // The pack's resolved content as JSON with a fixed key order (no source, no YAML layout).
  std::string CanonicalJson() const;
  // SHA-256 (hex) of CanonicalJson.
  std::string Hash() const;
  // The system message for `mode` on map kind `map` ("gt", "noisy"): system, the map's addition,
  // the mode's addition, then the demonstrations of that mode and map.
  std::string SystemMessage(const std::string& mode, const std::string& map) const;
  // The first user message: task_template with `task_prompt` in place of {task}.
  std::string TaskMessage(const std::string& task_prompt) const;
};

// Parses a pack from YAML text; `source` names it in errors and resolves a relative `base`.
// Throws InputError "<source>: <field>: <problem> (line N)" for a missing or unknown key or a wrong
// type, and "<source>: <field>: <problem>" for a system text without the completion marker or a
// task_template without {task}.
PromptPack ParsePromptPack(const std::string& yaml_text, const std::string& source);

// A built-in pack by name ("zero_shot", "few_shot") or a pack file by path. InputError naming
// --prompt when neither exists.
PromptPack LoadPromptPack(const std::string& name_or_path);

std::vector<std::string> BuiltinPromptPackNames();

}  // namespace horti::agent::vlm
