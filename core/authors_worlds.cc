#include "core/authors_worlds.h"

namespace horti {

std::string EnvOfAuthorsWorld(const std::string& world) {
  if (world == "greenhouse10") return "complex_poly";
  if (world == "greenhouse11") return "mono";
  if (world == "greenhouse12") return "simple_poly";
  return "";
}

}  // namespace horti
