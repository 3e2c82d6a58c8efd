#pragma once
// Identifiers and timestamps.

#include <chrono>
#include <string>

namespace hoi {

// A random 128-bit identifier as 32 lowercase hex digits (for runs, leases).
std::string NewId();

// Current UTC time as ISO 8601 with milliseconds, e.g. "2026-12-13T04:16:40.123Z"; and a given
// time so. Fixed width, so two such strings compare as their times do.
std::string NowIso8601();
std::string Iso8601(std::chrono::system_clock::time_point time);

// The hoikit version recorded in the store and printed by --version: CMake's project version
// plus the git description of the checkout it was built from, "0.1.0 (git e93ae7b)", or
// "0.1.0" outside a checkout. Defined with the rest of the version in hoi/core/version.h.
std::string Version();

}  // namespace hoi
