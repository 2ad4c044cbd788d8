#include "harness/tools/argument_validation.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/text_format.h"

namespace horti::tools {
namespace {

Validation Fail(const std::string& field, const std::string& message) {
  return {false, field, message};
}

// A short rendering of a model's value for error messages.
std::string Shown(const nlohmann::json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string Known(const std::vector<std::string>& values) {
  std::string out;
  for (const auto& v : values) out += (out.empty() ? "" : ", ") + v;
  return out;
}

}  // namespace

Validation ValidateArguments(const ToolSchema& schema, const std::string& arguments_json) {
  nlohmann::json args;
  try {
    // Some models send nothing for a call without parameters; that is an empty object.
    args =
        arguments_json.empty() ? nlohmann::json::object() : nlohmann::json::parse(arguments_json);
  } catch (const nlohmann::json::exception& e) {
    return Fail("arguments", "not valid JSON (" + std::string(e.what()).substr(0, 120) + ")");
  }
  if (!args.is_object()) return Fail("arguments", "must be a JSON object, got " + Shown(args));
  for (auto it = args.begin(); it != args.end(); ++it) {
    bool known = false;
    for (const ParamSpec& p : schema.params) known |= p.name == it.key();
    if (!known) {
      std::vector<std::string> names;
      for (const ParamSpec& p : schema.params) names.push_back(p.name);
      return Fail(it.key(),
                  "unknown argument for " + schema.name + " (its arguments: " + Known(names) + ")");
    }
  }
  for (const std::string& name : schema.required) {
    if (!args.contains(name)) return Fail(name, "missing required argument");
  }
  for (const ParamSpec& p : schema.params) {
    auto it = args.find(p.name);
    if (it == args.end()) continue;
    const nlohmann::json& v = *it;
    if (p.type == ParamSpec::Type::kString) {
      if (!v.is_string()) return Fail(p.name, "must be a string, got " + Shown(v));
      const std::string s = v.get<std::string>();
      if (!p.enum_values.empty()) {
        bool allowed = false;
        for (const auto& e : p.enum_values) allowed |= e == s;
        if (!allowed)
          return Fail(p.name, "must be one of " + Known(p.enum_values) + ", got " + Shown(v));
      }
      continue;
    }
    if (!v.is_number()) return Fail(p.name, "must be a number, got " + Shown(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) return Fail(p.name, "must be a finite number, got " + Shown(v));
    if ((p.integral || p.type == ParamSpec::Type::kInteger) && x != std::floor(x)) {
      return Fail(p.name, "must be a whole number, got " + Shown(v));
    }
    if (p.minimum && x < *p.minimum) {
      return Fail(p.name, "must be >= " + FormatNumber(*p.minimum) + ", got " + Shown(v));
    }
    if (p.maximum && x > *p.maximum) {
      return Fail(p.name, "must be <= " + FormatNumber(*p.maximum) + ", got " + Shown(v));
    }
  }
  return {true, "", ""};
}

}  // namespace horti::tools
