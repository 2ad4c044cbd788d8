#pragma once

#include <string>

#include "harness/tools/tool_schema.h"

namespace horti::tools {

// The outcome of checking a model's arguments. On failure `field` names the offending argument
// ("arguments" for the object itself) and `message` says what is wrong with which value.
struct Validation {
  bool ok = false;
  std::string field;
  std::string message;
};

// Checks the arguments text of a tool call (a JSON object, as models send it) strictly against the
// schema: valid JSON, an object, no unknown keys, every required key, types (an integer-valued
// number is accepted where a number is expected; a number given as a string is not), enums and
// ranges. Never throws.
Validation ValidateArguments(const ToolSchema& schema, const std::string& arguments_json);

}  // namespace horti::tools
