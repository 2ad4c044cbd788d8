#pragma once

#include <string>

namespace horti {

// Formats a double with a fixed number of decimals and no trailing zeros ("1.5", "-0.25", "3").
// Locale-independent, so generated files are byte-identical everywhere. -0 prints as "0".
std::string FormatNumber(double value, int decimals = 6);

}  // namespace horti
