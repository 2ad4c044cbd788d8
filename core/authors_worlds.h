#pragma once

#include <string>

namespace horti {

// The env horti-bench lays out after one of the authors' released greenhouse worlds:
// greenhouse10 -> complex_poly, greenhouse11 -> mono, greenhouse12 -> simple_poly; empty for any
// other name.
std::string EnvOfAuthorsWorld(const std::string& world);

}  // namespace horti
