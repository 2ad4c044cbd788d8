#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace horti::agent::internal {

// Standard base64 (RFC 4648, with padding), as data URLs need.
std::string Base64Encode(const std::vector<uint8_t>& bytes);

}  // namespace horti::agent::internal
