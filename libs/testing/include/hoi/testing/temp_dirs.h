#pragma once
// Test support: the test process's scratch folder, for tests whose helpers share one root
// (CLI tests writing stores, logs and outputs side by side). One hoi::ScopedTempDir per test
// executable ("hoi_test_<pid>_<random id>" under the system temp dir), made on first use and
// removed with everything in it when the process exits; a test that needs a folder of its own
// makes a hoi::ScopedTempDir (hoi/core/temp_dir.h) instead.
//
//   fs::path Root() { return hoi::testing::ProcessTempDir(); }

#include <filesystem>

#include "hoi/core/temp_dir.h"

namespace hoi::testing {

inline const std::filesystem::path& ProcessTempDir() {
  static const hoi::ScopedTempDir dir("hoi_test");
  return dir.path();
}

}  // namespace hoi::testing
