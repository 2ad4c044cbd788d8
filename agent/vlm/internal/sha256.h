#pragma once

#include <string>
#include <string_view>

namespace horti::agent::internal {

// The SHA-256 digest of `data` as 64 lowercase hex digits.
std::string Sha256Hex(std::string_view data);

}  // namespace horti::agent::internal
