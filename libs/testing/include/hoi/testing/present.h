#pragma once
// Test support (header-only; every test target built by hoi_add_test, and the QtTest GUI tests
// of tests/gui, see libs/testing/include).
//
// Present(opt): the value of an optional a test is about to use, never a dereference of
// std::nullopt (undefined behaviour: a wrong result must fail with a message, not crash). An
// empty optional is a failure at the caller's line: in a GoogleTest executable plus an exception
// that ends the test; in a QtTest one (<QtTest/QtTest> included before this header) QTest::qFail
// and a default-constructed value (an exception would end the whole QtTest run).
//
//   EXPECT_EQ(Present(store.LatestMask(name, "object")).version, 5);

#include <optional>
#include <stdexcept>
#include <utility>

#if !defined(QTESTCASE_H)
#include <gtest/gtest.h>
#endif

namespace hoi::testing {

// The caller's file and line come from __builtin_FILE/__builtin_LINE (GCC and clang alike;
// std::source_location needs a builtin clang-14, the sanitizer preset's compiler, lacks).
template <typename T>
T Present(std::optional<T> value, const char* file = __builtin_FILE(), int line = __builtin_LINE()) {
  if (!value.has_value()) {
#if defined(QTESTCASE_H)
    QTest::qFail("expected a value, got std::nullopt", file, line);
    return T{};
#else
    ADD_FAILURE_AT(file, line) << "expected a value, got std::nullopt";
    throw std::runtime_error("Present(): std::nullopt where a value was expected");
#endif
  }
  return *std::move(value);
}

}  // namespace hoi::testing
