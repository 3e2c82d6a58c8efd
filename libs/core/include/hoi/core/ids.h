#pragma once
// Identifiers and timestamps.

#include <string>

namespace hoi {

// A random 128-bit identifier as 32 lowercase hex digits (for runs, leases).
std::string NewId();

// Current UTC time as ISO 8601 with milliseconds, e.g. "2026-12-13T04:16:40.123Z".
std::string NowIso8601();

// The hoikit version recorded in the store and printed by --version: CMake's project version
// plus the git description of the checkout it was built from, "0.1.0 (git e93ae7b)", or
// "0.1.0" outside a checkout. Defined with the rest of the version in hoi/core/version.h.
std::string Version();

}  // namespace hoi
