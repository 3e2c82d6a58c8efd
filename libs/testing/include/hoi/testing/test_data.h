#pragma once
// Test support: paths into the shared test data (HOI_TESTDATA_DIR, ../shared/testdata: every
// folder has a README) and the one skip message for a checkout without them.
//
//   const fs::path sheep = hoi::testing::TestData("open3dhoi/sheep");
//   HOI_SKIP_WITHOUT_TEST_DATA(sheep / "h_mesh.obj");
//
// hoi_add_test defines HOI_TESTDATA_DIR for every test executable.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace hoi::testing {

// HOI_TESTDATA_DIR / relative.
inline std::filesystem::path TestData(const std::filesystem::path& relative) {
  return std::filesystem::path(HOI_TESTDATA_DIR) / relative;
}

// "" when `path` exists, else the skip message "shared test data absent: <path>".
inline std::string TestDataAbsent(const std::filesystem::path& path) {
  return std::filesystem::exists(path) ? std::string() : "shared test data absent: " + path.string();
}

}  // namespace hoi::testing

// Skips the current test (GTEST_SKIP, with the message above) when `path` does not exist.
#define HOI_SKIP_WITHOUT_TEST_DATA(path)                                                                            \
  if (const std::string hoi_test_data_absent = ::hoi::testing::TestDataAbsent(path); !hoi_test_data_absent.empty()) \
  GTEST_SKIP() << hoi_test_data_absent
