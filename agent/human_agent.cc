#include "agent/human_agent.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <istream>
#include <nlohmann/json.hpp>
#include <ostream>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/tools/argument_validation.h"

namespace horti::agent {
namespace {

using tools::ParamSpec;

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

const char* TypeName(const ParamSpec& p) {
  if (!p.enum_values.empty()) return "one of";
  switch (p.type) {
    case ParamSpec::Type::kString:
      return "text";
    case ParamSpec::Type::kInteger:
      return "integer";
    case ParamSpec::Type::kNumber:
      return p.integral ? "whole number" : "number";
  }
  HORTI_UNREACHABLE("bad type");
}

// Splits `key=value key2="a b"` into pairs; "" when well formed, else what is wrong.
std::string SplitPairs(const std::string& text,
                       std::vector<std::pair<std::string, std::string>>& pairs) {
  size_t i = 0;
  while (true) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= text.size()) return "";
    const size_t eq = text.find('=', i);
    if (eq == std::string::npos) return "expected key=value at '" + text.substr(i) + "'";
    const std::string key = text.substr(i, eq - i);
    if (key.empty() || key.find(' ') != std::string::npos) return "bad key '" + key + "'";
    i = eq + 1;
    std::string value;
    if (i < text.size() && text[i] == '"') {
      const size_t close = text.find('"', i + 1);
      if (close == std::string::npos) return "unterminated quote after " + key + "=";
      value = text.substr(i + 1, close - i - 1);
      i = close + 1;
    } else {
      const size_t end = text.find_first_of(" \t", i);
      value = text.substr(i, end == std::string::npos ? std::string::npos : end - i);
      i = end == std::string::npos ? text.size() : end;
    }
    pairs.push_back({key, value});
  }
}

// Builds the arguments object of `key=value` input, typed by the schema.
std::string PairsToJson(const tools::ToolSchema& tool, const std::string& text,
                        std::string& problem) {
  std::vector<std::pair<std::string, std::string>> pairs;
  problem = SplitPairs(text, pairs);
  if (!problem.empty()) return "";
  nlohmann::ordered_json args = nlohmann::ordered_json::object();
  for (const auto& [key, value] : pairs) {
    const ParamSpec* spec = nullptr;
    for (const ParamSpec& p : tool.params) {
      if (p.name == key) spec = &p;
    }
    if (!spec || spec->type == ParamSpec::Type::kString) {
      args[key] = value;  // an unknown key is reported by validation
      continue;
    }
    const auto number = nlohmann::ordered_json::parse(value, nullptr, false);
    if (number.is_discarded() || !number.is_number()) {
      problem = key + ": expected a number, got '" + value + "'";
      return "";
    }
    args[key] = number;
  }
  bool wants_reasoning = false;
  for (const ParamSpec& p : tool.params) wants_reasoning |= p.name == "reasoning";
  if (wants_reasoning && !args.contains("reasoning")) args["reasoning"] = "human operator";
  return args.dump();
}

}  // namespace

HumanAgent::HumanAgent(std::istream& in, std::ostream& out, HumanAgentOptions options)
    : in_(in), out_(out), options_(std::move(options)) {}

void HumanAgent::Begin(const EpisodeStart& start) {
  tools_ = start.tools;
  calls_ = 0;
  std::error_code ec;
  std::filesystem::create_directories(options_.image_dir, ec);
  if (ec) {
    throw InputError("--image-dir", "",
                     "cannot create '" + options_.image_dir + "': " + ec.message());
  }
  out_ << "Task " << start.task_id << " (" << start.env << ", " << ToString(start.mode)
       << " mode):\n  " << start.task_prompt << "\n"
       << "Tools:";
  for (const tools::ToolSchema& t : tools_) out_ << " " << t.name;
  out_ << "\nType 'help' for the tools' arguments, 'done [message]' when the task is finished.\n";
}

void HumanAgent::PrintHelp(const std::string& tool_name) const {
  bool found = false;
  for (const tools::ToolSchema& t : tools_) {
    if (!tool_name.empty() && t.name != tool_name) continue;
    found = true;
    out_ << t.name << "\n";
    if (!tool_name.empty()) out_ << "  " << t.description << "\n";
    for (const ParamSpec& p : t.params) {
      out_ << "    " << p.name << " (" << TypeName(p);
      for (size_t i = 0; i < p.enum_values.size(); ++i) {
        out_ << (i ? ", " : " ") << p.enum_values[i];
      }
      if (p.minimum) out_ << ", >= " << FormatNumber(*p.minimum);
      if (p.maximum) out_ << ", <= " << FormatNumber(*p.maximum);
      out_ << "): " << p.description << "\n";
    }
  }
  if (!found) out_ << "no tool named '" << tool_name << "' in this episode\n";
  if (tool_name.empty()) {
    out_ << "Call: NAME {json} or NAME key=value ... ; done [message] finishes.\n";
  }
}

Turn HumanAgent::Next() {
  Turn turn;
  std::string line;
  while (true) {
    out_ << "[" << calls_ << " calls] > " << std::flush;
    if (!std::getline(in_, line)) {
      out_ << "\n(end of input: the task is declared finished)\n";
      turn.kind = Turn::Kind::kDone;
      turn.message = "end of input";
      return turn;
    }
    line = Trim(line);
    if (line.empty()) continue;
    const size_t space = line.find_first_of(" \t");
    const std::string word = line.substr(0, space);
    const std::string rest = space == std::string::npos ? "" : Trim(line.substr(space));
    if (word == "help") {
      PrintHelp(rest);
      continue;
    }
    if (word == "done") {
      turn.kind = Turn::Kind::kDone;
      turn.message = rest.empty() ? "done" : rest;
      return turn;
    }
    const tools::ToolSchema* tool = nullptr;
    for (const tools::ToolSchema& t : tools_) {
      if (t.name == word) tool = &t;
    }
    if (!tool) {
      out_ << "unknown command or tool '" << word << "' (type help)\n";
      continue;
    }
    std::string arguments, problem;
    if (!rest.empty() && rest.front() == '{') {
      arguments = rest;
    } else {
      arguments = PairsToJson(*tool, rest, problem);
    }
    if (problem.empty()) {
      const tools::Validation v = tools::ValidateArguments(*tool, arguments);
      if (!v.ok) problem = v.field + ": " + v.message;
    }
    if (!problem.empty()) {
      out_ << "not sent: " << problem << " (help " << tool->name << " shows the arguments)\n";
      continue;
    }
    ++calls_;
    turn.kind = Turn::Kind::kToolCall;
    turn.call.id = "human_" + std::to_string(calls_);
    turn.call.name = tool->name;
    turn.call.arguments_json = arguments;
    const auto args = nlohmann::json::parse(arguments, nullptr, false);
    if (args.is_object() && args.contains("reasoning") && args["reasoning"].is_string()) {
      turn.call.reasoning = args["reasoning"].get<std::string>();
    }
    return turn;
  }
}

void HumanAgent::Observe(const ToolCall& call, const Observation& observation) {
  out_ << call.name << ": " << ToString(observation.status) << "\n" << observation.text << "\n";
  if (!observation.image) return;
  const Image& image = *observation.image;
  char name[64];
  std::snprintf(name, sizeof name, "step_%03d_", calls_);
  const std::string ext = image.mime == "image/png" ? ".png" : ".jpg";
  const std::filesystem::path path =
      std::filesystem::path(options_.image_dir) / (name + call.name + ext);
  std::ofstream file(path, std::ios::binary);
  file.write(reinterpret_cast<const char*>(image.bytes.data()),
             static_cast<std::streamsize>(image.bytes.size()));
  if (!file) {
    out_ << "(could not write the image to " << path.string() << ")\n";
    return;
  }
  out_ << "image: " << path.string() << " (" << image.width << "x" << image.height << ")\n";
}

void HumanAgent::Notify(const std::string& message) { out_ << "[supervisor] " << message << "\n"; }

}  // namespace horti::agent
