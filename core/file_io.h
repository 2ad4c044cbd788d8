#pragma once

#include <filesystem>
#include <string>

namespace horti {

// The whole content of a file. Throws InputError "<path>: cannot read <what>" when it cannot be
// opened or read (e.g. what = "scene file").
std::string ReadFileOrThrow(const std::filesystem::path& path, const std::string& what);

}  // namespace horti
