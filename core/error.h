// The project's one exception type and CHECK-style macros that throw.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace offsite {

// Raised for environment failures (missing file, bad format, no GL context) and
// violated preconditions. The message names the file (if any) and what is wrong.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "<path>: <what>"
[[noreturn]] void ThrowFileError(const std::string& path, const std::string& what);

}  // namespace offsite

// OFFSITE_CHECK(cond, "format {}", args...): throws offsite::Error when cond is false.
#define OFFSITE_CHECK(cond, ...)                                                     \
  do {                                                                               \
    if (!(cond)) {                                                                   \
      throw ::offsite::Error(fmt::format("check failed: {} ({}:{}): {}", #cond,      \
                                         __FILE__, __LINE__, fmt::format(__VA_ARGS__))); \
    }                                                                                \
  } while (0)

// OFFSITE_REQUIRE(cond, "message {}", args...): a user-facing precondition; the message alone.
#define OFFSITE_REQUIRE(cond, ...)                              \
  do {                                                          \
    if (!(cond)) throw ::offsite::Error(fmt::format(__VA_ARGS__)); \
  } while (0)
