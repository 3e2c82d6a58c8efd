#pragma once
// Identifiers and timestamps.

#include <string>

namespace hoi {

// A random 128-bit identifier as 32 lowercase hex digits (for runs, leases).
std::string NewId();

// Current UTC time as ISO 8601 with milliseconds, e.g. "2026-12-13T04:16:40.123Z".
std::string NowIso8601();

// Version string of hoikit (from CMake's project version).
std::string Version();

}  // namespace hoi
