#include "reports/internal/text.h"

#include <cmath>
#include <cstdio>

#include "core/text_format.h"

namespace horti::reports::internal {

std::string Fixed(double value, int decimals) {
  if (std::isnan(value)) return "NA";
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

std::string Number(double value) {
  if (std::isnan(value)) return "";
  // An interval the data cannot bound (a comparison of 3 tasks or fewer) reaches infinity.
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return FormatNumber(value, 6);
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string EscapeLatex(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '_' || c == '%' || c == '&' || c == '#' || c == '$' || c == '{' || c == '}') {
      out += '\\';
      out += c;
    } else if (text.compare(i, 2, "\xC2\xB1") == 0) {  // U+00B1, the plus-minus sign in UTF-8
      out += "$\\pm$";
      ++i;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace horti::reports::internal
