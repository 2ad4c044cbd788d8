#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tasks/task.h"

namespace horti::tasks {

inline constexpr int kSuiteSchemaVersion = 1;

// How a generated suite was made, so that it can be regenerated.
struct GeneratorRecord {
  uint64_t seed = 0;
  std::array<int, 4> counts{};  // tasks per category 0..3
};

// A prompt of an imported suite that the parser could not annotate: listed, never run.
struct Unannotated {
  std::string id;
  int category = 0;
  std::string prompt;
  std::string reason;
};

// A set of tasks for one env: the unit `horti-bench run --suite` takes. Stored as JSON with a
// schema version and a content hash over everything else, so that results can name exactly what
// ran.
struct Suite {
  std::string name;  // "complex_poly", "authors_complex_poly"
  std::string env;
  std::string origin;  // "generated" or "authors"
  std::optional<GeneratorRecord> generator;
  std::vector<Task> tasks;
  std::vector<Unannotated> unannotated;
};

// The content hash (16 hex digits, FNV-1a over the canonical JSON without the hash).
std::string SuiteHash(const Suite& suite);

// Pretty JSON with stable key order, including schema_version and content_hash.
std::string SuiteToJson(const Suite& suite);

// Parses and checks a suite: schema version, strict keys, every task valid and of the suite's env,
// unique ids, and the content hash (a hand-edited file must be re-hashed with `tasks rehash`).
// Throws InputError naming `source` and the field.
Suite ParseSuite(const std::string& json_text, const std::string& source, bool check_hash = true);
Suite LoadSuite(const std::filesystem::path& path, bool check_hash = true);

}  // namespace horti::tasks
