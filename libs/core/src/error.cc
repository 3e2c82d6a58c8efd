#include "hoi/core/error.h"

#include <filesystem>

namespace hoi::internal {

void ThrowCheckFailure(const char* file, int line, const char* condition, const std::string& message) {
  const std::string base = std::filesystem::path(file).filename().string();
  throw Error(fmt::format("{} [check '{}' failed at {}:{}]", message, condition, base, line));
}

}  // namespace hoi::internal
