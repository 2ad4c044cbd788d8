#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace horti {

// Bad user input: a config, scene, file or command-line value that cannot be used. The message
// names the source (file or flag), the field and the offending value, e.g.
//   scenes/complex_poly.yaml: rows[3].spacing_m: must be > 0, got -1.5
// main() turns it into exit code 2. Never thrown for programmer errors (see HORTI_CHECK).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  // Builds "<source>: <field>: <problem>" (field omitted when empty).
  InputError(std::string_view source, std::string_view field, std::string_view problem);
};

// Internal failure that is not the user's fault (a renderer that cannot start, a simulator error).
// main() turns it into exit code 1.
class InternalError : public std::runtime_error {
 public:
  explicit InternalError(const std::string& message) : std::runtime_error(message) {}
};

// Aborts the process with file:line and the message when `condition` is false. For programmer
// errors only: violated preconditions, impossible states.
[[noreturn]] void CheckFailed(const char* file, int line, const char* condition,
                              const std::string& msg);

}  // namespace horti

// Marks a point the program can never reach (after a switch over every enum value, say); aborts
// with the message if it does. Unlike HORTI_CHECK(false, ...), the compiler knows it never returns.
#define HORTI_UNREACHABLE(message) \
  ::horti::CheckFailed(__FILE__, __LINE__, "unreachable", std::string(message))

#define HORTI_CHECK(condition, ...)                                                   \
  do {                                                                                \
    if (!(condition)) {                                                               \
      ::horti::CheckFailed(__FILE__, __LINE__, #condition, std::string(__VA_ARGS__)); \
    }                                                                                 \
  } while (false)
