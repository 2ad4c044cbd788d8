#include "core/file_io.h"

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace horti {

std::string ReadFileOrThrow(const std::filesystem::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path))
    throw InputError(path.string(), "", "cannot read " + what);
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), "", "cannot read " + what);
  return buffer.str();
}

}  // namespace horti
