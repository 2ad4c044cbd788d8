#pragma once

#include <CLI/CLI.hpp>

namespace horti::cli {

// `horti-bench report`: result tables from a results database.
void RegisterReportCommands(CLI::App& app);

}  // namespace horti::cli
