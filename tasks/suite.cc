#include "tasks/suite.h"

#include <cstdio>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "core/json_reader.h"
#include "core/rng.h"
#include "tasks/internal/task_json.h"

namespace horti::tasks {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

ordered_json Body(const Suite& suite) {
  ordered_json j;
  j["format"] = "horti-bench task suite";
  j["schema_version"] = kSuiteSchemaVersion;
  j["name"] = suite.name;
  j["env"] = suite.env;
  j["origin"] = suite.origin;
  if (suite.generator) {
    j["generator"] = {{"seed", suite.generator->seed},
                      {"counts",
                       {suite.generator->counts[0], suite.generator->counts[1],
                        suite.generator->counts[2], suite.generator->counts[3]}}};
  }
  ordered_json tasks = ordered_json::array();
  for (const auto& t : suite.tasks) tasks.push_back(internal::TaskJson(t));
  j["tasks"] = tasks;
  if (!suite.unannotated.empty()) {
    ordered_json list = ordered_json::array();
    for (const auto& u : suite.unannotated) {
      list.push_back(
          {{"id", u.id}, {"category", u.category}, {"prompt", u.prompt}, {"reason", u.reason}});
    }
    j["unannotated"] = list;
  }
  return j;
}

}  // namespace

std::string SuiteHash(const Suite& suite) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx",
                static_cast<unsigned long long>(StableHash(Body(suite).dump())));
  return buf;
}

std::string SuiteToJson(const Suite& suite) {
  ordered_json j = Body(suite);
  ordered_json out;
  // The hash goes right after the version, where a reader sees it first.
  for (auto it = j.begin(); it != j.end(); ++it) {
    out[it.key()] = it.value();
    if (it.key() == "schema_version") out["content_hash"] = SuiteHash(suite);
  }
  return out.dump(2) + "\n";
}

Suite ParseSuite(const std::string& text, const std::string& source, bool check_hash) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(source, "", std::string("not valid JSON: ") + e.what());
  }
  JsonObjectReader r(root, source, "");
  if (r.String("format") != "horti-bench task suite") {
    r.Fail("format", "must be \"horti-bench task suite\"");
  }
  const int64_t version = r.Integer("schema_version");
  if (version != kSuiteSchemaVersion) {
    r.Fail("schema_version", "unsupported version " + std::to_string(version) +
                                 " (this build reads " + std::to_string(kSuiteSchemaVersion) + ")");
  }
  const std::string hash = r.String("content_hash");
  Suite s;
  s.name = r.String("name");
  s.env = r.String("env");
  s.origin = r.String("origin");
  if (s.origin != "generated" && s.origin != "authors") {
    r.Fail("origin", "must be \"generated\" or \"authors\", got \"" + s.origin + "\"");
  }
  if (r.Has("generator")) {
    JsonObjectReader g(r.Get("generator"), source, "generator");
    GeneratorRecord rec;
    const int64_t seed = g.Integer("seed");
    if (seed < 0) g.Fail("generator.seed", "must be >= 0");
    rec.seed = static_cast<uint64_t>(seed);
    const json& counts = g.Array("counts");
    if (counts.size() != 4) g.Fail("generator.counts", "must list 4 counts");
    for (int c = 0; c < 4; ++c) {
      if (!counts[c].is_number_integer() || counts[c].get<int>() < 0) {
        g.Fail("generator.counts[" + std::to_string(c) + "]", "must be an integer >= 0");
      }
      rec.counts[c] = counts[c].get<int>();
    }
    g.Finish();
    s.generator = rec;
  }
  const json& tasks = r.Array("tasks");
  std::set<std::string> ids;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const std::string path = "tasks[" + std::to_string(i) + "]";
    Task t = internal::TaskFromJson(tasks[i], source, path);
    if (t.env != s.env) {
      throw InputError(source, path + ".env",
                       "\"" + t.env + "\" differs from the suite's env \"" + s.env + "\"");
    }
    if (!ids.insert(t.id).second) {
      throw InputError(source, path + ".id", "duplicate task id \"" + t.id + "\"");
    }
    s.tasks.push_back(std::move(t));
  }
  if (r.Has("unannotated")) {
    const json& list = r.Array("unannotated");
    for (size_t i = 0; i < list.size(); ++i) {
      JsonObjectReader u(list[i], source, "unannotated[" + std::to_string(i) + "]");
      s.unannotated.push_back({u.String("id"), static_cast<int>(u.Integer("category")),
                               u.String("prompt"), u.String("reason")});
      u.Finish();
    }
  }
  r.Finish();
  if (check_hash && SuiteHash(s) != hash) {
    throw InputError(source, "content_hash",
                     "is " + hash + " but the content hashes to " + SuiteHash(s) +
                         " (edited by hand? run `horti-bench tasks rehash` to accept the edit)");
  }
  return s;
}

Suite LoadSuite(const std::filesystem::path& path, bool check_hash) {
  return ParseSuite(ReadFileOrThrow(path, "task suite"), path.string(), check_hash);
}

}  // namespace horti::tasks
