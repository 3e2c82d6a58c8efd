#pragma once
// Logging through spdlog. Everything logs to stderr so that stdout stays machine-readable.

#include <spdlog/spdlog.h>

#include <string_view>

namespace hoi {

// Sets up the default stderr logger once; level is one of trace, debug, info, warn, error, off.
void InitLogging(std::string_view level = "info");

}  // namespace hoi
