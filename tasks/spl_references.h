#pragma once

// The reference path lengths SPL weighs successful episodes by, shipped beside each default suite
// (tasks/suites/<env>.references.json): the distance the scripted expert drove in its successful
// run of each task, on the ground-truth map, so that a results database holding only VLM runs still
// gets real SPL values. `horti-bench tasks references --env ENV` regenerates a file; it is a pure
// function of the suite and the code, so regenerating it gives the same bytes.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tasks/suite.h"

namespace horti::tasks {

struct SplReferences {
  std::string env;
  std::string suite;       // the suite's name
  std::string suite_hash;  // SHA-256 hex of the suite's JSON, as the results database stores it
  std::string agent = "expert";
  std::string map = "gt";
  std::string mode = "robot_centric";
  // Task id -> metres the reference drove in its successful episode.
  std::map<std::string, double> lengths;
  // The suite's tasks the reference did not complete: they have no reference path.
  std::vector<std::string> unreferenced;
  std::string source;  // the file it was read from ("" when built in memory)

  std::optional<double> Find(const std::string& task_id) const;
};

// The SHA-256 hex a results database stores for `suite` (episodes.suite_hash).
std::string StoredSuiteHash(const Suite& suite);

// The references of `suite` from per-task outcomes: `traveled_m` of each task the reference
// completed (`completed[task id]`); every other task of the suite is unreferenced.
SplReferences MakeSplReferences(const Suite& suite, const std::map<std::string, double>& completed);

// Pretty JSON with stable order; lengths in metres with 4 decimals (0.1 mm).
std::string SplReferencesToJson(const SplReferences& references);
// Throws InputError naming `source` and the field.
SplReferences ParseSplReferences(const std::string& json_text, const std::string& source);
SplReferences LoadSplReferences(const std::filesystem::path& path);

// The shipped file of an env's default suite under `data_dir` (the source tree, or
// HORTI_DATA_DIR): <data_dir>/tasks/suites/<env>.references.json.
std::filesystem::path ShippedSplReferencesPath(const std::filesystem::path& data_dir,
                                               const std::string& env);

}  // namespace horti::tasks
