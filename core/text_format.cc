#include "core/text_format.h"

#include <charconv>
#include <cmath>

#include "core/error.h"

namespace horti {

std::string FormatNumber(double value, int decimals) {
  HORTI_CHECK(std::isfinite(value), "non-finite value in generated text");
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, decimals);
  HORTI_CHECK(ec == std::errc(), "number formatting failed");
  std::string out(buf, end);
  if (out.find('.') != std::string::npos) {
    while (out.back() == '0') out.pop_back();
    if (out.back() == '.') out.pop_back();
  }
  if (out == "-0") out = "0";
  return out;
}

}  // namespace horti
