#include "tasks/spl_references.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/json_reader.h"
#include "core/sha256.h"

namespace horti::tasks {
namespace {

constexpr const char* kFormat = "horti-bench spl references";
constexpr int kVersion = 1;

// Metres rounded to 0.1 mm, as the file holds them.
double Rounded(double metres) { return std::round(metres * 1e4) / 1e4; }

}  // namespace

std::optional<double> SplReferences::Find(const std::string& task_id) const {
  const auto it = lengths.find(task_id);
  if (it == lengths.end()) return std::nullopt;
  return it->second;
}

std::string StoredSuiteHash(const Suite& suite) { return Sha256Hex(SuiteToJson(suite)); }

SplReferences MakeSplReferences(const Suite& suite,
                                const std::map<std::string, double>& completed) {
  SplReferences r;
  r.env = suite.env;
  r.suite = suite.name;
  r.suite_hash = StoredSuiteHash(suite);
  for (const Task& task : suite.tasks) {
    const auto it = completed.find(task.id);
    if (it == completed.end()) {
      r.unreferenced.push_back(task.id);
    } else {
      r.lengths[task.id] = Rounded(it->second);
    }
  }
  return r;
}

std::string SplReferencesToJson(const SplReferences& r) {
  // Written by hand so that every length prints with exactly four decimals.
  nlohmann::ordered_json head;
  head["format"] = kFormat;
  head["version"] = kVersion;
  head["env"] = r.env;
  head["suite"] = r.suite;
  head["suite_hash"] = r.suite_hash;
  head["agent"] = r.agent;
  head["map"] = r.map;
  head["mode"] = r.mode;
  head["unreferenced"] = r.unreferenced;
  std::string text = head.dump(2);
  text.pop_back();  // the closing brace
  while (!text.empty() && text.back() == '\n') text.pop_back();
  text += ",\n  \"lengths_m\": {";
  bool first = true;
  for (const auto& [task, metres] : r.lengths) {
    char number[64];
    std::snprintf(number, sizeof(number), "%.4f", metres);
    text +=
        std::string(first ? "\n" : ",\n") + "    " + nlohmann::json(task).dump() + ": " + number;
    first = false;
  }
  text += r.lengths.empty() ? "}\n}\n" : "\n  }\n}\n";
  return text;
}

SplReferences ParseSplReferences(const std::string& json_text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, "", std::string("not valid JSON: ") + e.what());
  }
  JsonObjectReader in(j, source, "");
  if (in.String("format") != kFormat) {
    in.Fail("format", std::string("must be \"") + kFormat + "\"");
  }
  const int64_t version = in.Integer("version");
  if (version != kVersion) {
    in.Fail("version", "must be " + std::to_string(kVersion) + ", got " + std::to_string(version));
  }
  SplReferences r;
  r.env = in.String("env");
  r.suite = in.String("suite");
  r.suite_hash = in.String("suite_hash");
  r.agent = in.String("agent");
  r.map = in.String("map");
  r.mode = in.String("mode");
  r.unreferenced = in.Strings("unreferenced");
  const nlohmann::json& lengths = in.Get("lengths_m");
  if (!lengths.is_object()) in.Fail("lengths_m", "must be an object of task id: metres");
  for (auto it = lengths.begin(); it != lengths.end(); ++it) {
    if (!it.value().is_number() || it.value().get<double>() < 0) {
      in.Fail("lengths_m." + it.key(), "must be a number of metres >= 0, got " + it.value().dump());
    }
    r.lengths[it.key()] = it.value().get<double>();
  }
  in.Finish();
  r.source = source;
  return r;
}

SplReferences LoadSplReferences(const std::filesystem::path& path) {
  return ParseSplReferences(ReadFileOrThrow(path, "SPL reference file"), path.string());
}

std::filesystem::path ShippedSplReferencesPath(const std::filesystem::path& data_dir,
                                               const std::string& env) {
  return data_dir / "tasks" / "suites" / (env + ".references.json");
}

}  // namespace horti::tasks
