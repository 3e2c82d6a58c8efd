#pragma once
// Errors: libraries throw hoi::Error for broken preconditions and bad input; only main()
// and the GUI catch. HOI_CHECK(cond, fmt, args...) throws with the message and the source
// location.

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace hoi {

// The one exception type of hoikit. what() is a complete, user-facing message that names
// the file or object and the problem.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* file, int line, const char* condition, const std::string& message);
}  // namespace internal

}  // namespace hoi

// Throws hoi::Error("<message> [<condition> failed at file:line]") when `cond` is false.
#define HOI_CHECK(cond, ...)                                                                     \
  do {                                                                                           \
    if (!(cond)) {                                                                               \
      ::hoi::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond, ::fmt::format(__VA_ARGS__)); \
    }                                                                                            \
  } while (false)

// Throws hoi::Error with a formatted message (no condition).
#define HOI_THROW(...) throw ::hoi::Error(::fmt::format(__VA_ARGS__))
