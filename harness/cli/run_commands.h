#pragma once

#include <CLI/CLI.hpp>

namespace horti::cli {

// `horti-bench run`: an agent on a task suite into the results database, then the report.
void RegisterRunCommands(CLI::App& app);

}  // namespace horti::cli
