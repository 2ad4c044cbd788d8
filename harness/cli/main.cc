// horti-bench: benchmark harness for VLM task planning on horticultural robots.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "core/error.h"
#include "harness/cli/commands.h"
#include "harness/cli/import_commands.h"
#include "harness/cli/mock_commands.h"
#include "harness/cli/report_commands.h"
#include "harness/cli/run_commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "horti-bench: a benchmark harness for vision-language-model task planning on "
      "horticultural robots in simulated greenhouses."};
  app.set_version_flag("--version", std::string("horti-bench ") + HORTI_VERSION);
  app.require_subcommand(1);
  horti::cli::RegisterSceneCommands(app);
  horti::cli::RegisterMapCommands(app);
  horti::cli::RegisterViewCommands(app);
  horti::cli::RegisterToolsCommands(app);
  horti::cli::RegisterNavCommands(app);
  horti::cli::RegisterTaskCommands(app);
  horti::cli::RegisterJudgeCommands(app);
  horti::cli::RegisterRunCommands(app);
  horti::cli::RegisterBenchCommands(app);
  horti::cli::RegisterImportCommands(app);
  horti::cli::RegisterReportCommands(app);
  horti::cli::RegisterCompareCommands(app);
  horti::cli::RegisterSweepCommands(app);
  horti::cli::RegisterMockCommands(app);
  horti::cli::RegisterPromptCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const horti::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
