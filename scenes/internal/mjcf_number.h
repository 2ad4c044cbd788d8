#pragma once

#include <cmath>
#include <string>

#include "core/text_format.h"

namespace horti::scenes::internal {

// Radians per degree.
inline constexpr double kDeg = M_PI / 180.0;

// A length, coordinate or angle as the MJCF we write prints it: five decimals, locale-independent,
// so a model's text is the same on every machine.
inline std::string N(double v) { return FormatNumber(v, 5); }

}  // namespace horti::scenes::internal
