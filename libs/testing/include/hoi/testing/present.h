#pragma once
// Test support (header-only; every test target built by hoi_add_test sees libs/testing/include).
//
// Present(opt): the value of an optional a test is about to use. An empty optional is a test
// failure at the caller's line plus an exception that ends the test, never a dereference of
// std::nullopt (undefined behaviour: a wrong result must fail with a message, not crash).
//
//   EXPECT_EQ(Present(store.LatestMask(name, "object")).version, 5);

#include <gtest/gtest.h>

#include <optional>
#include <stdexcept>
#include <utility>

namespace hoi::testing {

// The caller's file and line come from __builtin_FILE/__builtin_LINE (GCC and clang alike;
// std::source_location needs a builtin clang-14, the sanitizer preset's compiler, lacks).
template <typename T>
T Present(std::optional<T> value, const char* file = __builtin_FILE(), int line = __builtin_LINE()) {
  if (!value.has_value()) {
    ADD_FAILURE_AT(file, line) << "expected a value, got std::nullopt";
    throw std::runtime_error("Present(): std::nullopt where a value was expected");
  }
  return *std::move(value);
}

}  // namespace hoi::testing
