#pragma once

#include <CLI/CLI.hpp>

namespace horti::cli {

// `mock-vlm`: the loopback OpenAI-compatible mock server, serving a script.
void RegisterMockCommands(CLI::App& app);
// `prompt`: shows a prompt pack as the model receives it, with its name and hash.
void RegisterPromptCommands(CLI::App& app);

}  // namespace horti::cli
