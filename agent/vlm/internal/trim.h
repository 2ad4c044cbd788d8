#pragma once

#include <string>

namespace horti::agent::internal {

// `s` without its trailing newlines and spaces (prompt texts from YAML block scalars end in one).
inline std::string TrimEnd(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace horti::agent::internal
