// QtTest tests of hoi-filter's tools driving the real window on a store made by gui_fixture:
// the mask assist (GrabCut), zoom/pan of the shared canvases (gui::ImageView,
// gui::MaskCanvas), and contacts on a 10,475-vertex SMPL-X body with a part map derived from
// the model. Run under xvfb-run (see CMakeLists.txt).
#include <QProcess>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "align_window.h"
#include "filter_test_util.h"
#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/gui/image_view.h"
#include "hoi/gui/keymap.h"
#include "hoi/image/image.h"
#include "hoi/image/mask_assist.h"
#include "hoi/store/part_maps.h"
#include "hoi/store/sample_masks.h"

namespace fs = std::filesystem;
using hoi::filter::FilterOptions;
using hoi::filter::FilterWindow;
using hoi::gui_test::FilterOptionsFor;
using hoi::gui_test::OpenFirstOn;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;

namespace {

// Starts the mask assist and waits for its worker's result (or failure) to be shown.
void RunAssistAndWait(FilterWindow& w) {
  QVERIFY2(w.RunMaskAssist(), qPrintable(w.last_status()));
  QVERIFY(w.mask_assist_running());
  QTRY_VERIFY_WITH_TIMEOUT(!w.mask_assist_running(), 60000);
}

// A drag through a widget's mouse events with `button`, widget points a → b.
void Drag(QWidget* w, Qt::MouseButton button, const QPointF& a, const QPointF& b, int moves = 10) {
  QTest::mousePress(w, button, {}, a.toPoint());
  for (int i = 1; i <= moves; ++i) {
    const QPointF p = a + (b - a) * (static_cast<double>(i) / moves);
    // QTest::mouseMove sends no buttons; a real drag carries the pressed one.
    QMouseEvent move(QEvent::MouseMove, p, w->mapToGlobal(p), Qt::NoButton, button, Qt::NoModifier);
    QApplication::sendEvent(w, &move);
  }
  QTest::mouseRelease(w, button, {}, b.toPoint());
}

void Stroke(hoi::gui::MaskCanvas* c, Qt::MouseButton button, const cv::Point2d& a, const cv::Point2d& b) {
  Drag(c, button, c->ImageToWidget(a), c->ImageToWidget(b));
}

void Wheel(QWidget* w, const QPointF& at, int delta, Qt::KeyboardModifiers mods = Qt::NoModifier) {
  QWheelEvent e(at, w->mapToGlobal(at), QPoint(), QPoint(0, delta), Qt::NoButton, mods, Qt::NoScrollPhase, false);
  QApplication::sendEvent(w, &e);
}

// Resizes the window to `size` (logical pixels) and checks it took it, that the queue and the
// status line are inside it, and that every button of every screen scrolls into view inside it.
void CheckFits(const QSize& size, const char* root) {
  const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot(root), 1);
  FilterWindow w(FilterOptionsFor(fx, "alice"));
  OpenFirstOn(w, FilterWindow::kHuman);
  // A decision history with a long line (an undone decision, struck through, who undid it).
  w.Pass();
  w.UndoLastDecision();
  w.Pass();
  QVERIFY(w.human_decision_label()->text().contains("revoked by alice"));
  w.resize(size);
  QTRY_COMPARE(w.size(), size);
  const QSize min = w.minimumSizeHint();
  QVERIFY2(min.width() <= size.width() && min.height() <= size.height(),
           qPrintable(QString("minimum %1x%2").arg(min.width()).arg(min.height())));
  const QRect inside(QPoint(0, 0), w.size());
  qsizetype total = 0;
  for (int i = 0; i < w.tabs()->count(); ++i) {
    w.tabs()->setCurrentIndex(i);
    QCoreApplication::processEvents();
    auto* area = qobject_cast<QScrollArea*>(w.tabs()->currentWidget());
    QVERIFY2(area != nullptr, qPrintable(w.tabs()->tabText(i)));
    // The human and object checks fit the width: no sideways scrolling (their decision
    // histories wrap).
    if (i == FilterWindow::kHuman || i == FilterWindow::kObject) {
      QVERIFY2(!area->horizontalScrollBar()->isVisible(), qPrintable(QString("%1 scrolls sideways: %2 wide in %3")
                                                                         .arg(w.tabs()->tabText(i))
                                                                         .arg(area->widget()->minimumSizeHint().width())
                                                                         .arg(area->viewport()->width())));
    }
    const auto buttons = area->widget()->findChildren<QPushButton*>();
    total += buttons.size();
    for (QPushButton* b : buttons) {
      area->ensureWidgetVisible(b, 2, 2);
      QCoreApplication::processEvents();
      const QRect r(b->mapTo(&w, QPoint(0, 0)), b->size());
      QVERIFY2(inside.contains(r), qPrintable(QString("%1: \"%2\" at %3,%4 %5x%6 outside %7x%8")
                                                  .arg(w.tabs()->tabText(i), b->text())
                                                  .arg(r.x())
                                                  .arg(r.y())
                                                  .arg(r.width())
                                                  .arg(r.height())
                                                  .arg(size.width())
                                                  .arg(size.height())));
    }
  }
  QVERIFY(total >= 16);  // the screens' buttons (the contact screen: its Confirm)
  const QRect queue(w.queue()->mapTo(&w, QPoint(0, 0)), QSize(std::min(w.queue()->width(), 1), 1));
  QVERIFY(inside.contains(queue));
}

}  // namespace

class FilterToolsTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  // A rough mask (the object half erased, a blob painted on the background) is refined by the
  // assist back to the object; the preview leaves the mask alone until it is accepted, the
  // accept is one undo step, a discard changes nothing, the saved version holds the result.
  void maskAssistRecoversTheObjectFromARoughMask() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("assist"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kMask);
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    const cv::Mat truth = canvas->model().MaskInImage();
    const cv::Rect obj = cv::boundingRect(truth);
    QVERIFY2(obj.area() > 400, "the fixture's object mask is empty");

    // Rough: the right half of the object erased (right button), a blob beside it painted.
    canvas->SetBrushRadius(std::max(4.0, obj.height / 4.0));
    const double cx = obj.x + 0.75 * obj.width;
    Stroke(canvas, Qt::RightButton, {cx, obj.y - 5.0}, {cx, obj.y + obj.height + 5.0});
    canvas->SetBrushRadius(std::max(3.0, obj.width / 8.0));
    const cv::Point2d blob(obj.x - obj.width * 0.15, obj.y + obj.height * 0.5);
    Stroke(canvas, Qt::LeftButton, blob, blob + cv::Point2d(0, 4));
    const cv::Mat rough = canvas->model().MaskInImage();
    const double rough_iou = hoi::image::MaskIoU(rough, truth);
    QVERIFY2(rough_iou < 0.85, qPrintable(QString("rough IoU %1").arg(rough_iou)));

    // A background mark on the blob (marking on by key M: the mask is not painted).
    QTest::keyClick(&w, Qt::Key_M);
    QVERIFY(canvas->seed_mode());
    Stroke(canvas, Qt::RightButton, blob, blob + cv::Point2d(0, 4));
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != rough), 0);
    QVERIFY(cv::countNonZero(canvas->seeds() == hoi::image::kBackgroundStroke) > 0);

    QTest::keyClick(&w, Qt::Key_R, Qt::ControlModifier);
    QVERIFY(w.mask_assist_running());
    QTRY_VERIFY_WITH_TIMEOUT(!w.mask_assist_running(), 60000);
    QVERIFY2(canvas->has_preview(), qPrintable(w.last_status()));
    QVERIFY(w.last_status().contains("preview"));
    const int m = canvas->model().margin();
    const cv::Mat preview = canvas->preview()(cv::Rect(m, m, truth.cols, truth.rows)).clone();
    const double assist_iou = hoi::image::MaskIoU(preview, truth);
    QVERIFY2(assist_iou > 0.9, qPrintable(QString("assist IoU %1 (rough %2)").arg(assist_iou).arg(rough_iou)));
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != rough), 0);  // only a preview

    // Discard (Esc on the canvas): nothing changes; run again and accept: the mask is the preview.
    canvas->setFocus();
    QTest::keyClick(canvas, Qt::Key_Escape);
    QVERIFY(!canvas->has_preview());
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != rough), 0);
    RunAssistAndWait(w);
    QTest::keyClick(&w, Qt::Key_Return, Qt::ControlModifier);
    QVERIFY(!canvas->has_preview());
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != preview), 0);
    QCOMPARE(cv::countNonZero(canvas->seeds()), 0);  // the marks went with the accepted result
    QVERIFY(fs::exists(w.DraftPath(w.current_sample())));

    // One undo step back to the rough mask, redo forward again.
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != rough), 0);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != preview), 0);

    // Saved as a mask version like any edit.
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    const std::string n = w.current_sample().toStdString();
    const cv::Mat saved = hoi::store::LoadCurrentMask(w.store(), n, w.store().GetAssets(n), "object");
    QCOMPARE(cv::countNonZero(saved != preview), 0);

    // A stroke on the mask while a preview is up drops the stale preview.
    RunAssistAndWait(w);
    QVERIFY(canvas->has_preview());
    QTest::keyClick(&w, Qt::Key_M);
    QVERIFY(!canvas->seed_mode());
    Stroke(canvas, Qt::LeftButton, {20, 20}, {30, 20});
    QVERIFY(!canvas->has_preview());
  }

  // An empty mask and no box or marks: nothing to start from, said so; the sample's box alone is.
  void maskAssistWithNothingToStartFromSaysWhy() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("assist_empty"), 1);
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kMask);
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    cv::Mat empty = cv::Mat::zeros(canvas->model().padded().size(), CV_8UC1);
    canvas->RestorePadded(empty);
    hoi::gui::MaskCanvas::AssistInput input;
    std::string error;
    QVERIFY(canvas->AssistInputFor(cv::Rect(), &input, &error));
    QCOMPARE(cv::countNonZero(input.mask), 0);
    try {
      hoi::image::AssistMask(input.photo, input.mask, cv::Rect(), input.seeds);
      QFAIL("an empty mask without box or marks was accepted");
    } catch (const hoi::Error& e) {
      QVERIFY2(std::string(e.what()).find("nothing to start from") != std::string::npos, e.what());
    }
    // The window adds the sample's object box: that alone is something to start from.
    RunAssistAndWait(w);
    QVERIFY2(canvas->has_preview(), qPrintable(w.last_status()));
    QVERIFY(cv::countNonZero(canvas->preview()) > 0);
  }

  // GrabCut runs on a worker: while it runs (held a little at every iteration) the window
  // handles timers and keys, the progress bar shows the iterations done, and the preview
  // comes after; Esc on the mask cancels before the next iteration (no preview); a result that
  // arrives after the annotator moved to another sample is dropped, not shown on the new one.
  void maskAssistRunsOnAWorkerAndIsDroppedForALeftSample() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("assist_worker"), 2);
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kMask);
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    std::atomic<int> iterations{0};
    std::atomic<bool> hold{false};
    std::atomic<int> hold_at{0};  // the iteration the worker waits at while `hold` (0: never)
    w.SetMaskAssistIterationHookForTests([&](int done, int) {
      iterations = done;
      std::this_thread::sleep_for(std::chrono::milliseconds(60));
      while (hold && done == hold_at) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    });

    // Responsive: a 10 ms timer keeps ticking and a key switches the screen while it runs.
    int ticks = 0, progress_seen = 0;
    QTimer timer;
    QObject::connect(&timer, &QTimer::timeout, [&] {
      ++ticks;
      progress_seen = std::max(progress_seen, w.mask_assist_progress()->value());
    });
    timer.start(10);
    QVERIFY(w.RunMaskAssist());
    QVERIFY(w.mask_assist_running());
    QVERIFY(!canvas->has_preview());
    QTest::keyClick(&w, Qt::Key_2);
    QTRY_COMPARE(w.tabs()->currentIndex(), int(FilterWindow::kObject));
    QVERIFY(w.mask_assist_running());
    QTRY_VERIFY_WITH_TIMEOUT(!w.mask_assist_running(), 60000);
    timer.stop();
    QVERIFY2(ticks >= 10, qPrintable(QString("%1 timer ticks while the assist ran").arg(ticks)));
    QVERIFY2(progress_seen >= 1, "the progress bar never moved");
    const auto& t = w.mask_assist_timings();
    QCOMPARE(t.iterations, 5);
    QVERIFY(t.first_progress_ms > 0 && t.first_progress_ms < t.result_ms);
    QVERIFY2(canvas->has_preview(), qPrintable(w.last_status()));
    w.DiscardMaskAssist();

    // Esc on the mask while the worker waits at iteration 1: cancelled, it stops there.
    w.ShowScreen(FilterWindow::kMask);
    hold_at = 1;
    hold = true;
    QVERIFY(w.RunMaskAssist());
    QTRY_COMPARE(iterations.load(), 1);
    canvas->setFocus();
    QTest::keyClick(canvas, Qt::Key_Escape);
    QVERIFY(!w.mask_assist_running());
    QVERIFY(w.last_status().contains("cancelled"));
    hold = false;
    QTest::qWait(400);  // the worker would be at iteration 2 or further by now
    QCOMPARE(iterations.load(), 1);
    QVERIFY(!canvas->has_preview());

    // The worker holds after its last iteration (past every cancel check) while the annotator
    // moves on; its result then arrives for the sample left and is dropped.
    const QString first = w.shown_sample();
    const cv::Mat second_mask =
        hoi::store::LoadCurrentMask(w.store(), fx.samples[1], w.store().GetAssets(fx.samples[1]), "object");
    hold_at = 5;
    hold = true;
    QVERIFY(w.RunMaskAssist());
    QTRY_VERIFY_WITH_TIMEOUT(iterations.load() == 5, 60000);
    QTest::keyClick(&w, Qt::Key_PageDown);
    QTRY_COMPARE(w.shown_sample(), QString::fromStdString(fx.samples[1]));
    QVERIFY(w.shown_sample() != first);
    QVERIFY(!w.mask_assist_running());
    hold = false;
    QTRY_VERIFY_WITH_TIMEOUT(w.last_status().contains("dropped"), 10000);
    QVERIFY2(w.last_status().contains(first), qPrintable(w.last_status()));
    QVERIFY(!canvas->has_preview());
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != second_mask), 0);
  }

  // The wheel zooms about the cursor (the image point under it stays there), a middle drag
  // pans, a stroke on the zoomed canvas lands on the image pixels under the cursor, Ctrl+wheel
  // still sizes the brush, and a new sample fits again.
  void zoomAndPanOnThePhotoAndMaskCanvases() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("zoom"), 2);
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kMask);
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    const cv::Point2d target(200, 150);
    const QPointF at = canvas->ImageToWidget(target);
    const double step_before = canvas->WidgetToImage(at + QPointF(10, 0)).x - target.x;  // image px per 10 widget px
    Wheel(canvas, at, 3 * 120);
    QVERIFY(std::abs(canvas->zoom() - std::pow(1.25, 3)) < 1e-9);
    const QPointF at_after = canvas->ImageToWidget(target);
    QVERIFY2(std::hypot(at_after.x() - at.x(), at_after.y() - at.y()) < 1e-6,
             qPrintable(QString("(%1, %2) -> (%3, %4)").arg(at.x()).arg(at.y()).arg(at_after.x()).arg(at_after.y())));
    // Ten widget pixels now span 1.25³ times fewer image pixels.
    const double step_after = canvas->WidgetToImage(at + QPointF(10, 0)).x - target.x;
    QVERIFY(std::abs(step_after * std::pow(1.25, 3) - step_before) < 1e-6);

    // Pan with the middle button: the image moves with the mouse.
    const QPointF from = at, to = at + QPointF(-40, 25);
    Drag(canvas, Qt::MiddleButton, from, to, 4);
    const QPointF moved = canvas->ImageToWidget(target);
    // (the press lands on a whole widget pixel: up to half a pixel of rounding)
    QVERIFY2(std::hypot(moved.x() - to.x(), moved.y() - to.y()) < 1.0,
             qPrintable(QString("(%1, %2)").arg(moved.x()).arg(moved.y())));
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != canvas->model().MaskInImage()), 0);

    // A stroke while zoomed paints the image pixels under the cursor.
    canvas->SetBrushRadius(3);
    const cv::Mat before = canvas->model().MaskInImage();
    const cv::Point2d p(40, 30);  // top-left background
    QCOMPARE(int(before.at<uchar>(30, 40)), 0);
    canvas->FitView();
    Wheel(canvas, canvas->ImageToWidget(p), 2 * 120);
    Stroke(canvas, Qt::LeftButton, p, p + cv::Point2d(6, 0));
    const cv::Mat after = canvas->model().MaskInImage();
    QCOMPARE(int(after.at<uchar>(30, 40)), 255);
    QCOMPARE(int(after.at<uchar>(30, 46)), 255);
    QCOMPARE(int(after.at<uchar>(30, 55)), 0);

    // Ctrl+wheel: brush size, no zoom.
    const double zoom = canvas->zoom();
    Wheel(canvas, canvas->ImageToWidget(p), 120, Qt::ControlModifier);
    QCOMPARE(canvas->zoom(), zoom);
    QVERIFY(std::abs(canvas->brush_radius() - 3 * 1.15) < 1e-9);
    // Ctrl+0 fits every picture.
    QTest::keyClick(&w, Qt::Key_0, Qt::ControlModifier);
    QCOMPARE(canvas->zoom(), 1.0);
    Wheel(canvas, canvas->ImageToWidget(p), 2 * 120);
    // Zooming out never goes below the fitted canvas.
    Wheel(canvas, canvas->ImageToWidget(p), -20 * 120);
    QCOMPARE(canvas->zoom(), 1.0);

    // The human check's photo: the same zoom at the cursor, pan, and a fit on the next sample.
    w.ShowScreen(FilterWindow::kHuman);
    QCoreApplication::processEvents();
    auto* photo = w.findChild<hoi::gui::ImageView*>("human_photo");
    QVERIFY(photo != nullptr);
    const QPointF px(300, 220);
    const QPointF pw = photo->ImageToWidget(px);
    Wheel(photo, pw, 2 * 120);
    QVERIFY(std::abs(photo->zoom() - 1.5625) < 1e-9);
    const QPointF pw2 = photo->ImageToWidget(px);
    QVERIFY(std::hypot(pw2.x() - pw.x(), pw2.y() - pw.y()) < 1e-6);
    Drag(photo, Qt::MiddleButton, pw, pw + QPointF(30, -20), 3);
    const QPointF pw3 = photo->ImageToWidget(px);
    QVERIFY(std::hypot(pw3.x() - pw.x() - 30, pw3.y() - pw.y() + 20) < 1.0);
    // An opacity change re-renders the overlay at the same size: the view stays.
    w.human_opacity()->setValue(30);
    QVERIFY(std::abs(photo->zoom() - 1.5625) < 1e-9);
    // Another sample: every view fits its photo again.
    w.ShowScreen(FilterWindow::kMask);
    Wheel(canvas, canvas->ImageToWidget(p), 120);
    QVERIFY(canvas->zoom() > 1);
    w.queue()->Navigate(+1);
    QTRY_COMPARE(w.shown_sample(), QString::fromStdString(fx.samples[1]));
    QCOMPARE(photo->zoom(), 1.0);
    QCOMPARE(canvas->zoom(), 1.0);
  }

  // The body of a real SMPL-X sample (10,475 vertices) against the mannequin-sized map of
  // --part-map: without a model the picker is empty and says what to run; with --smplx-model
  // the map is derived and kept in the store (then read from there), parts are picked from the list alone, and
  // a move to a sample without a fitting map clears the picker.
  void contactsOnA10475VertexBodyWithADerivedPartMap() {
    const auto smplx = hoi::gui_test::WriteSmplxTestBody(TestRoot("smplx_model"));
    const fs::path model = smplx.npz;
    const hoi::body::SmplxModel m = hoi::body::SmplxModel::Load(model);
    QCOMPARE(m.NumVertices(), 10475);
    const hoi::mesh::TriangleMesh& smplx_body = smplx.body;
    // s000: the humanoid (fits --part-map); s001, s002: the SMPL-X body.
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("smplx_contacts"), 3, &smplx_body, 1);
    ::unsetenv("HOI_SMPLX_MODEL");
    const int torso = hoi::body::PartId("torso"), left_hand = hoi::body::PartId("left_palm");
    QVERIFY(torso >= 0 && left_hand >= 0);
    {
      FilterWindow w(FilterOptionsFor(fx, "alice"));
      OpenFirstOn(w, FilterWindow::kContacts);
      QVERIFY(w.picker()->has_body());
      w.picker()->Toggle(torso);
      QCOMPARE(w.picker()->Selected(), std::vector<int>{torso});
      w.queue()->Navigate(+1);
      QTRY_COMPARE(w.shown_sample(), QString::fromStdString(fx.samples[1]));
      // Nothing of s000 stays: no body, nothing ticked, and what to run.
      QVERIFY(!w.picker()->has_body());
      QVERIFY(w.picker()->Selected().empty());
      QVERIFY(!w.picker()->isEnabled());
      const QString why = w.findChild<QLabel*>("contact_label")->text();
      QVERIFY2(why.contains("10475") && why.contains("--smplx-model") && why.contains("hoi-body partmap"),
               qPrintable(why));
    }
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      QVERIFY(!hoi::store::StoredPartMap(st, m.Fingerprint()).has_value());
    }
    FilterOptions o = FilterOptionsFor(fx, "alice");
    o.smplx_model = model.string();
    for (int run = 0; run < 2; ++run) {  // derived and kept in the store, then read from there
      FilterWindow w(o);
      OpenFirstOn(w, FilterWindow::kContacts);
      w.queue()->Navigate(+1);
      QTRY_COMPARE(w.shown_sample(), QString::fromStdString(fx.samples[1]));
      QCoreApplication::processEvents();
      hoi::gui::PartPicker* picker = w.picker();
      QVERIFY(picker->isEnabled());
      QVERIFY(picker->has_body());
      const QString note = w.findChild<QLabel*>("contact_label")->text();
      QVERIFY2(note.contains(run == 0 ? "derived" : "kept in the store"), qPrintable(note));
      QCOMPARE(hoi::gui_test::Present(hoi::store::StoredPartMap(w.store(), m.Fingerprint())).version,
               "hoikit-partmap/1:" + m.Fingerprint());
      QVERIFY(!fs::exists(hoi::store::FolderCacheOfPartMaps(fx.store.string())));  // no folder cache any more
      if (run == 1) {
        // The first run's pick is shown again.
        QCOMPARE(picker->Selected(), std::vector<int>{left_hand});
        break;
      }
      // A click on the list row's name (not its check box) toggles the part and saves it.
      QListWidget* list = picker->list();
      QListWidgetItem* item = list->item(left_hand);
      list->scrollToItem(item);
      const QRect r = list->visualItemRect(item);
      QTest::mouseClick(list->viewport(), Qt::LeftButton, {}, QPoint(r.left() + r.width() * 3 / 4, r.center().y()));
      const auto c = w.store().LatestContactParts(fx.samples[1]);
      QVERIFY(c.has_value());
      QCOMPARE(c->part_ids, std::vector<int>{left_hand});
      QCOMPARE(c->part_map_version, "hoikit-partmap/1:" + m.Fingerprint());
      QVERIFY(QApplication::focusWidget() != list);  // the window's keys are not the list's
      // The body under the view's centre is picked with the derived map's parts.
      const QPoint centre(picker->view()->width() / 2, picker->view()->height() / 2);
      const int face = picker->FaceAtPixel(centre);
      QVERIFY2(face >= 0, "no body under the view's centre");
      const hoi::body::PartMap derived = hoi::body::BuildPartMap(m);
      const int v0 = smplx_body.faces(face, 0), v1 = smplx_body.faces(face, 1), v2 = smplx_body.faces(face, 2);
      const int p = picker->PartAtPixel(centre);
      QVERIFY(p == derived.part_of_vertex(v0) || p == derived.part_of_vertex(v1) || p == derived.part_of_vertex(v2));
      // Back to s000 (the humanoid and --part-map): its own body and its own contacts.
      w.queue()->Navigate(-1);
      QTRY_COMPARE(w.shown_sample(), QString::fromStdString(fx.samples[0]));
      QVERIFY(picker->has_body());
      QCOMPARE(picker->Selected(), std::vector<int>{torso});
    }
  }

  // One keymap: a key is one row of the table (one meaning in both apps), every action the
  // filter window registers has the table's key, and the letters that meant different things
  // in the two apps (D, A, U, E) are the alignment's movement keys only.
  void oneKeymapForBothApps() {
    const auto& table = hoi::gui::Keymap();
    for (std::size_t i = 0; i < table.size(); ++i) {
      for (std::size_t j = i + 1; j < table.size(); ++j) {
        QVERIFY2(table[i].key != table[j].key,
                 qPrintable(table[i].key.toString() + " twice: " + table[i].meaning + " / " + table[j].meaning));
      }
    }
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("keymap"), 1);
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    int checked = 0;
    for (const auto& e : w.shortcuts()->entries()) {
      QCOMPARE(e.default_key, hoi::gui::DefaultKey(hoi::gui::App::kFilter, e.id));
      ++checked;
    }
    QVERIFY(checked >= 30);
    for (Qt::Key k : {Qt::Key_D, Qt::Key_A, Qt::Key_U, Qt::Key_E}) {
      for (const auto& e : w.shortcuts()->entries()) QVERIFY2(e.default_key != QKeySequence(k), qPrintable(e.id));
    }
    QCOMPARE(hoi::gui::DefaultKey(hoi::gui::App::kAlign, "refine"), QKeySequence(Qt::CTRL | Qt::Key_R));
    QCOMPARE(hoi::gui::DefaultKey(hoi::gui::App::kFilter, "mask_assist_run"), QKeySequence(Qt::CTRL | Qt::Key_R));
    QCOMPARE(hoi::gui::DefaultKey(hoi::gui::App::kAlign, "cannot_annotate"), QKeySequence(Qt::CTRL | Qt::Key_K));
    bool threw = false;
    try {
      hoi::gui::DefaultKey(hoi::gui::App::kFilter, "no_such_action");
    } catch (const hoi::Error& e) {
      threw = QString(e.what()).contains("no_such_action") && QString(e.what()).contains("hoi-filter");
    }
    QVERIFY(threw);
    // The help lists the new keys.
    QVERIFY(w.shortcuts()->HelpText().contains("Del"));
    // The alignment window's keys are the table's too (each action it registers).
    hoi::align::AlignOptions ao;
    ao.store = fx.store;
    ao.annotator = "bob";
    hoi::align::AlignWindow a(ao);
    int align_checked = 0;
    for (const auto& e : a.shortcuts()->entries()) {
      QCOMPARE(e.default_key, hoi::gui::DefaultKey(hoi::gui::App::kAlign, e.id));
      ++align_checked;
    }
    QVERIFY(align_checked >= 40);
  }

  // The window fits a 1280×720 screen: it takes that size (no minimum forces it larger) and
  // every button of every screen can be scrolled into view inside it.
  void fitsA1280x720Screen() { CheckFits(QSize(1280, 720), "fit_1280x720"); }

  // The same at QT_SCALE_FACTOR=2 (a 1280×720 screen is 640×360 logical pixels): run in a child
  // process of this test binary, which QT_SCALE_FACTOR must reach before QApplication starts.
  void fitsAtScaleFactorTwo() {
    if (qEnvironmentVariableIsSet("HOI_SCALE_CHILD")) {
      QCOMPARE(qApp->devicePixelRatio(), 2.0);
      CheckFits(QSize(640, 360), "fit_scale2");
      return;
    }
    QProcess child;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.insert("QT_SCALE_FACTOR", "2");
    env.insert("HOI_SCALE_CHILD", "1");
    child.setProcessEnvironment(env);
    child.setProcessChannelMode(QProcess::MergedChannels);
    child.start(QCoreApplication::applicationFilePath(), {"fitsAtScaleFactorTwo"});
    QVERIFY(child.waitForFinished(240000));
    const QString out = QString::fromLocal8Bit(child.readAll());
    QVERIFY2(child.exitStatus() == QProcess::NormalExit && child.exitCode() == 0, qPrintable(out));
    QVERIFY2(out.contains("PASS   : FilterToolsTest::fitsAtScaleFactorTwo"), qPrintable(out));
  }
};

QTEST_MAIN(FilterToolsTest)
#include "filter_tools_test.moc"
