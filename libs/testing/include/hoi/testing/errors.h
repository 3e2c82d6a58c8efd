#pragma once
// Test support: the text of the hoi::Error a call throws, for matching with HasSubstr.
//
//   EXPECT_THAT(hoi::testing::ErrorOf([&] { ReadMesh(path); }), HasSubstr("bad.obj:3"));
//
// ErrorOf returns "(no hoi::Error thrown)" when the call returns normally, so a matcher on an
// expected message fails with that text; any other exception propagates and fails the test.

#include <string>
#include <utility>

#include "hoi/core/error.h"

namespace hoi::testing {

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    std::forward<F>(f)();
  } catch (const hoi::Error& e) {
    return e.what();
  }
  return "(no hoi::Error thrown)";
}

}  // namespace hoi::testing
