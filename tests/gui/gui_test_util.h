#pragma once
// Helpers shared by the QtTest GUI tests (hoi-filter, hoi-align): where a test's data lives, how a
// window is shown and made active under xvfb, and how much a grab varies.
#include <QCoreApplication>
#include <QImage>
#include <QWidget>
#include <QtTest/QtTest>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <source_location>

namespace hoi::gui_test {

// <build>/gui_test_data/<name>: the folder for one test's fixture.
inline std::filesystem::path TestRoot(const char* name) {
  return std::filesystem::path(HOI_BINARY_DIR) / "gui_test_data" / name;
}

// The value of an optional the test is about to use; an empty one fails the test at the
// caller's line (QTest::qFail) and yields a default value instead of dereferencing std::nullopt.
template <typename T>
T Present(std::optional<T> value, std::source_location where = std::source_location::current()) {
  if (!value.has_value()) {
    QTest::qFail("expected a value, got std::nullopt", where.file_name(), static_cast<int>(where.line()));
    return T{};
  }
  return *std::move(value);
}

// Shows `w` and waits until it is exposed and active (QVERIFY fails the test otherwise).
inline void ShowAndWait(QWidget& w) {
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  // Window shortcuts need the active window (no window manager under xvfb).
  w.activateWindow();
  QVERIFY(QTest::qWaitForWindowActive(&w));
  QCoreApplication::processEvents();
}

// Standard deviation of the grey values of a widget grab: a blank screen has ≈ 0.
inline double GreyStdDev(const QImage& image) {
  const QImage g = image.convertToFormat(QImage::Format_Grayscale8);
  double sum = 0, sum2 = 0;
  const double n = static_cast<double>(g.width()) * g.height();
  for (int y = 0; y < g.height(); ++y) {
    const uchar* row = g.constScanLine(y);
    for (int x = 0; x < g.width(); ++x) sum += row[x], sum2 += double(row[x]) * row[x];
  }
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

}  // namespace hoi::gui_test
