#include "core/error.h"

#include <cstdio>
#include <cstdlib>

namespace horti {
namespace {

std::string Compose(std::string_view source, std::string_view field, std::string_view problem) {
  std::string out(source);
  if (!field.empty()) {
    out += ": ";
    out += field;
  }
  out += ": ";
  out += problem;
  return out;
}

}  // namespace

InputError::InputError(std::string_view source, std::string_view field, std::string_view problem)
    : std::runtime_error(Compose(source, field, problem)) {}

void CheckFailed(const char* file, int line, const char* condition, const std::string& msg) {
  std::fprintf(stderr, "%s:%d: check failed: %s%s%s\n", file, line, condition,
               msg.empty() ? "" : ": ", msg.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace horti
