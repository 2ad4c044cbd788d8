#pragma once

#include <CLI/CLI.hpp>

namespace horti::cli {

// `horti-bench import-seed`: loads the authors' released episode summaries into a results database.
void RegisterImportCommands(CLI::App& app);

}  // namespace horti::cli
