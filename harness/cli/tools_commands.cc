#include <cstdio>
#include <memory>

#include "harness/cli/commands.h"
#include "harness/tools/tool_schema.h"

namespace horti::cli {

void RegisterToolsCommands(CLI::App& app) {
  auto mode = std::make_shared<std::string>("polar");
  CLI::App* tools = app.add_subcommand("tools", "print the tool schemas of an agent mode (OpenAI function format)");
  tools->add_option("--mode", *mode, "polar (front camera with potential actions) | robot_centric (robot-centric map)")
      ->capture_default_str();
  tools->final_callback([mode] { std::fputs(tools::ModeToolsJson(*mode).c_str(), stdout); });
}

}  // namespace horti::cli
