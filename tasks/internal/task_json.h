#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "tasks/task.h"

namespace horti::tasks::internal {

// A task as a JSON object with a fixed key order (the suite file format).
nlohmann::ordered_json TaskJson(const Task& task);

// Reads a task object strictly (unknown keys rejected) and runs Validate(). `path` is the field
// path of the object in `source` ("tasks[3]").
Task TaskFromJson(const nlohmann::json& j, const std::string& source, const std::string& path);

}  // namespace horti::tasks::internal
