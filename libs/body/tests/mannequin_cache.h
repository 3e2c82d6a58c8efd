#pragma once
// Test helper: one mannequin .npz per test binary build, shared by the test processes that
// CTest starts (one per test case). The file name carries the binary's modification time,
// so a rebuilt generator never reads a stale file; writes are atomic, so parallel tests
// cannot see half a file.

#include <chrono>
#include <filesystem>
#include <string>

#include "hoi/body/mannequin.h"

namespace hoi::body::testing {

inline std::filesystem::path CachedMannequinPath() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto stamp = fs::last_write_time("/proc/self/exe", ec);
  const long long ticks = ec ? 0 : static_cast<long long>(stamp.time_since_epoch().count());
  const fs::path dir = fs::path(HOI_BINARY_DIR) / "test_cache";
  fs::create_directories(dir, ec);
  const fs::path path = dir / ("mannequin-" + std::to_string(ticks) + ".npz");
  if (!fs::exists(path)) WriteMannequinModel(path);
  return path;
}

}  // namespace hoi::body::testing
