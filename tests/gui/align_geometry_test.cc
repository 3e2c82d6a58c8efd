// QtTest of hoi-align's window geometry on a 1280×720 screen: built twice, at QT_SCALE_FACTOR 1
// (hoi_gui_align_geometry_tests: a 1280×720 window) and 2 (hoi_gui_align_scale2_tests: the same
// device pixels, 640×360 logical). The window must shrink to it with Save, Refine and the readout
// in view, and the side panel's fields within reach by scrolling (a 640 px wide window scrolls
// the panel sideways too). Run under xvfb-run.
#include <QApplication>
#include <QDockWidget>
#include <QListWidget>
#include <QScrollArea>
#include <QScrollBar>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>

#include "align_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/gui/annotation_window.h"

#ifndef HOI_TEST_SCALE_FACTOR
#error "HOI_TEST_SCALE_FACTOR (1 or 2) must be defined"
#endif

using hoi::align::AlignWindow;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;

namespace {

// True when `child` is shown, not clipped away, and lies inside `window`'s rectangle.
bool InView(QWidget* window, QWidget* child) {
  if (!child->isVisible() || child->visibleRegion().isEmpty()) return false;
  const QRect r(child->mapTo(window, QPoint(0, 0)), child->size());
  return window->rect().contains(r);
}

// True when enough of `child` shows inside `window` to click and type into it: its left part,
// at least 40 px wide (or all of it) and its full height.
bool Reachable(QWidget* window, QWidget* child) {
  if (!child->isVisible()) return false;
  const QRect shown = child->visibleRegion().boundingRect();
  const QRect r(child->mapTo(window, shown.topLeft()), shown.size());
  return shown.left() == 0 && shown.width() >= std::min(40, child->width()) && shown.height() == child->height() &&
         window->rect().contains(r);
}

}  // namespace

class AlignGeometryTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  void fitsA1280x720Screen() {
    auto fx = hoi::gui_test::MakeGuiFixture(TestRoot(HOI_TEST_SCALE_FACTOR == 1 ? "align_geometry" : "align_scale2"));
    hoi::align::AlignOptions o;
    o.store = fx.store;
    o.annotator = "alice";
    o.part_map = fx.part_map;
    o.all_samples = true;
    AlignWindow w(o);
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    QCOMPARE(w.devicePixelRatio(), double(HOI_TEST_SCALE_FACTOR));
    const QSize target(1280 / HOI_TEST_SCALE_FACTOR, 720 / HOI_TEST_SCALE_FACTOR);  // logical pixels
    const QSize hint = w.minimumSizeHint().expandedTo(w.minimumSize());
    QVERIFY2(hint.width() <= target.width() && hint.height() <= target.height(),
             qPrintable(QString("minimum %1×%2 for a %3×%4 screen")
                            .arg(hint.width())
                            .arg(hint.height())
                            .arg(target.width())
                            .arg(target.height())));
    w.resize(target);
    QTRY_COMPARE(w.size(), target);
    QCoreApplication::processEvents();
    QVERIFY(InView(&w, w.save_button()));
    QVERIFY(InView(&w, w.readout_label()));
    QVERIFY(InView(&w, w.findChild<QPushButton*>("refine")));
    QVERIFY(InView(&w, w.main_view()));
    // The readout is whole: its text fits the label.
    QVERIFY2(
        w.readout_label()->height() >= w.readout_label()->sizeHint().height(),
        qPrintable(QString("%1 < %2").arg(w.readout_label()->height()).arg(w.readout_label()->sizeHint().height())));
    // Every pose field is within reach: the side panel scrolls to it.
    auto* panel = w.findChild<QScrollArea*>("side_panel");
    QVERIFY(panel != nullptr);
    for (int i = 0; i < 7; ++i) {
      panel->ensureWidgetVisible(w.pose_field(i));
      QCoreApplication::processEvents();
      QVERIFY2(Reachable(&w, w.pose_field(i)), qPrintable(QString("pose field %1").arg(i)));
    }
    QVERIFY(InView(&w, w.save_button()));  // Save stays where it was
    QTest::mouseClick(w.save_button(), Qt::LeftButton);
    QVERIFY(w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());

    // The sample list takes at most a third of the width; its rows are cut at the list's edge
    // (no sideways scrolling), each with its whole text as the tooltip.
    QDockWidget* dock = hoi::gui::QueueDock(&w);
    QVERIFY(dock != nullptr && dock->isVisible());
    QVERIFY2(dock->width() * 3 <= target.width(),
             qPrintable(QString("the sample list is %1 of %2 pixels wide").arg(dock->width()).arg(target.width())));
    QListWidget* list = w.queue()->list();
    QVERIFY(list->count() >= 1);
    QVERIFY(!list->horizontalScrollBar()->isVisible());
    QListWidgetItem* row = list->item(0);
    QCOMPARE(row->toolTip(), row->text());
    QVERIFY(list->textElideMode() == Qt::ElideRight);
    // Ctrl+L hides it (the photo gets the width) and brings it back; hidden, it stays hidden in
    // the next window (QSettings).
    const int photo_width = w.main_view()->width();
    QTest::keyClick(&w, Qt::Key_L, Qt::ControlModifier);
    QTRY_VERIFY(!dock->isVisible());
    QTRY_VERIFY(w.main_view()->width() > photo_width);
    QTest::keyClick(&w, Qt::Key_L, Qt::ControlModifier);
    QTRY_VERIFY(dock->isVisible());
    QTest::keyClick(&w, Qt::Key_L, Qt::ControlModifier);
    QTRY_VERIFY(!dock->isVisible());
    w.close();
    {
      AlignWindow again(o);
      ShowAndWait(again);
      QVERIFY(!hoi::gui::QueueDock(&again)->isVisible());
      QTest::keyClick(&again, Qt::Key_L, Qt::ControlModifier);
      QTRY_VERIFY(hoi::gui::QueueDock(&again)->isVisible());
    }
    QVERIFY(QSettings().value("view/sample_list_visible").toBool());
  }
};

int main(int argc, char** argv) {
  qputenv("QT_SCALE_FACTOR", QByteArray::number(HOI_TEST_SCALE_FACTOR));
  QApplication app(argc, argv);
  AlignGeometryTest test;
  return QTest::qExec(&test, argc, argv);
}
#include "align_geometry_test.moc"
