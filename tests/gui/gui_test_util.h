#pragma once
// Helpers shared by the QtTest GUI tests (hoi-filter, hoi-align): where a test's data lives, how a
// window is shown and made active under xvfb, and how much a grab varies.
#include <QAbstractButton>
#include <QApplication>
#include <QCoreApplication>
#include <QImage>
#include <QListWidget>
#include <QMessageBox>
#include <QTimer>
#include <QWidget>
#include <QtTest/QtTest>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "hoi/gui/sample_queue.h"
#include "hoi/testing/present.h"

namespace hoi::gui_test {

// <build>/gui_test_data/<name>: the folder for one test's fixture.
inline std::filesystem::path TestRoot(const char* name) {
  return std::filesystem::path(HOI_BINARY_DIR) / "gui_test_data" / name;
}

// Present(opt): hoi/testing/present.h (a QtTest failure at the caller's line for std::nullopt).
using hoi::testing::Present;

// Shows `w` and waits until it is exposed and active (QVERIFY fails the test otherwise).
inline void ShowAndWait(QWidget& w) {
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  // Window shortcuts need the active window (no window manager under xvfb).
  w.activateWindow();
  QVERIFY(QTest::qWaitForWindowActive(&w));
  QCoreApplication::processEvents();
}

// Answers the next modal QMessageBox named `object_name` (Yes or No) and records its text in
// *text; polls every 20 ms until one is shown, then stops.
inline void AnswerNextQuestion(const QString& object_name, bool yes, QString* text = nullptr) {
  auto* timer = new QTimer(qApp);
  timer->setInterval(20);
  QObject::connect(timer, &QTimer::timeout, timer, [timer, object_name, yes, text] {
    auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
    if (!box || box->objectName() != object_name) return;
    if (text) *text = box->text();
    box->button(yes ? QMessageBox::Yes : QMessageBox::No)->click();
    timer->stop();
    timer->deleteLater();
  });
  timer->start();
}

// While it lives, answers every modal QMessageBox named `object_name` (Yes or No) and counts
// them: for a question a test expects on the way but is not about.
class QuestionAnswerer {
 public:
  QuestionAnswerer(const QString& object_name, bool yes) {
    QObject::connect(&timer_, &QTimer::timeout, &timer_, [this, object_name, yes] {
      auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
      if (!box || box->objectName() != object_name) return;
      ++answered_;
      last_text_ = box->text();
      box->button(yes ? QMessageBox::Yes : QMessageBox::No)->click();
    });
    timer_.start(20);
  }
  int answered() const { return answered_; }
  const QString& last_text() const { return last_text_; }

 private:
  QTimer timer_;
  int answered_ = 0;
  QString last_text_;
};

// The text of the queue's row of `name` (empty when it is not listed).
inline QString RowText(hoi::gui::SampleQueue* queue, const QString& name) {
  QListWidget* list = queue->list();
  for (int r = 0; r < list->count(); ++r)
    if (list->item(r)->data(Qt::UserRole).toString() == name) return list->item(r)->text();
  return {};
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
