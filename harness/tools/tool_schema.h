#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/vocabulary.h"

namespace horti::tools {

// One parameter of a tool, as the model sees it in the function schema. `minimum` / `maximum` are
// enforced by argument validation; they are stated in the description rather than in the schema, so
// the served schema keeps exactly the authors' keys.
struct ParamSpec {
  enum class Type { kNumber, kInteger, kString };
  std::string name;
  Type type = Type::kString;
  std::string description;
  std::vector<std::string> enum_values;  // strings only
  std::optional<double> minimum, maximum;
  bool integral = false;  // a number that must be a whole number (an id)
};

// A tool's function schema: name, description, parameters (all required unless listed otherwise),
// no additional properties.
struct ToolSchema {
  std::string name;
  std::string description;
  std::vector<ParamSpec> params;
  std::vector<std::string> required;
};

// move_tip_camera's fixed step, m: the authors' tool moves the tip camera "a fixed distance
// (~0.1m)".
constexpr double kTipStepM = 0.10;

// Every tool horti-bench offers, with the paper's names, parameters, types, enums and required
// lists.
const std::vector<ToolSchema>& AllToolSchemas();
const ToolSchema* FindToolSchema(const std::string& name);

// The tools a mode serves (see Mode), by name, in the order served.
std::vector<std::string> ModeToolNames(Mode mode);

// The schema as an OpenAI chat-completions tool: {"type": "function", "function": {"name", ...,
// "parameters": {"type": "object", "properties", "required", "additionalProperties": false}}},
// serialised with stable key order.
std::string ToOpenAiToolJson(const ToolSchema& schema);
// All of a mode's tools as a JSON array (pretty-printed).
std::string ModeToolsJson(Mode mode);

}  // namespace horti::tools
