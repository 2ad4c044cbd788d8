#pragma once

// Number and text formatting shared by the report and comparison renderers.

#include <string>

namespace horti::reports::internal {

// `value` with `decimals` decimals; "NA" for NaN.
std::string Fixed(double value, int decimals);
// Up to six decimals, trailing zeros dropped (core/text_format.h); "" for NaN, "inf" and "-inf"
// for infinities (CSV).
std::string Number(double value);
// A CSV field, quoted when it holds a comma, quote or newline.
std::string CsvField(const std::string& text);
// LaTeX's special characters escaped; the plus-minus sign becomes $\pm$.
std::string EscapeLatex(const std::string& text);

}  // namespace horti::reports::internal
