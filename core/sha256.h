#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace horti {

// SHA-256 of `data` as 64 lowercase hexadecimal digits, e.g. Sha256Hex("abc") =
// "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad". Thread-safe.
std::string Sha256Hex(std::string_view data);
std::string Sha256Hex(const void* data, size_t size);

}  // namespace horti
