#include "scenes/builtin_scenes.h"

#include <map>

#include "core/error.h"

namespace horti::scenes {
namespace internal {
const std::map<std::string, std::string>& EmbeddedScenes();
}  // namespace internal

std::vector<std::string> BuiltinSceneNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : internal::EmbeddedScenes()) names.push_back(name);
  return names;
}

const std::string& BuiltinSceneYaml(const std::string& name) {
  const auto& scenes = internal::EmbeddedScenes();
  auto it = scenes.find(name);
  if (it == scenes.end()) {
    std::string known;
    for (const auto& [n, text] : scenes) known += (known.empty() ? "" : ", ") + n;
    throw InputError("--env", "", "unknown environment '" + name + "' (known: " + known + ")");
  }
  return it->second;
}

SceneSpec LoadBuiltinScene(const std::string& name) {
  return ParseSceneSpec(BuiltinSceneYaml(name), "scenes/" + name + ".yaml");
}

}  // namespace horti::scenes
