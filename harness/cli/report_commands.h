#pragma once

#include <CLI/CLI.hpp>
#include <vector>

#include "metrics/spl.h"

namespace horti::cli {

// `horti-bench report`: result tables from a results database.
void RegisterReportCommands(CLI::App& app);

// The expert's SPL references shipped beside the default suites (tasks/suites/<env>.references.json
// under the data directory), for every env that has a file.
std::vector<metrics::ShippedReferences> LoadShippedReferences();

}  // namespace horti::cli
