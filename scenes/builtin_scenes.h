#pragma once

#include <string>
#include <vector>

#include "scenes/scene_spec.h"

namespace horti::scenes {

// Names of the scenes shipped in scenes/*.yaml (embedded in the binary at build time).
std::vector<std::string> BuiltinSceneNames();

// The YAML text of a built-in scene; throws InputError (source "--env") for an unknown name.
const std::string& BuiltinSceneYaml(const std::string& name);

// Parses a built-in scene (source "scenes/<name>.yaml").
SceneSpec LoadBuiltinScene(const std::string& name);

}  // namespace horti::scenes
