#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "scenes/scene.h"

namespace horti::cli {

// Where a command's scene comes from: a built-in env or a user's YAML file (exactly one).
struct SceneSource {
  std::string env;
  std::string scene_file;
  std::string default_env;  // used when neither is given; empty makes one of them required
};

// Adds --env and --scene to a command.
void AddSceneSourceOptions(CLI::App& cmd, SceneSource& source, const std::string& default_env);

// Parses and validates the scene (InputError on bad input).
scenes::SceneSpec LoadSceneSpec(const SceneSource& source);

void RegisterSceneCommands(CLI::App& app);
void RegisterViewCommands(CLI::App& app);
void RegisterBenchCommands(CLI::App& app);
void RegisterMapCommands(CLI::App& app);
void RegisterToolsCommands(CLI::App& app);
void RegisterNavCommands(CLI::App& app);
void RegisterTaskCommands(CLI::App& app);
void RegisterJudgeCommands(CLI::App& app);
void RegisterCompareCommands(CLI::App& app);
// `bench compare`: times `compare` over a synthetic database of `episodes` episodes.
void BenchCompare(int episodes, int resamples);
// `sweep`: an experiment matrix as interleaved, resumable runs, then their comparison.
void RegisterSweepCommands(CLI::App& app);

}  // namespace horti::cli
