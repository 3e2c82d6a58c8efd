// QtTest tests of hoi-align's refine (Ctrl+R: the HOI-Gaussian optimizer from the current pose on
// a worker thread, a candidate to accept or discard, cancel) and of its rough edges (a save with a
// lower object IoU asks, Enter/Escape in a pose field give the keys back, the autosave indicator,
// Ctrl+K with preset reasons, the queue's IoU is the readout's), driving the real window on a
// store made by gui_fixture. Run under xvfb-run (see CMakeLists.txt).
#include <QApplication>
#include <QInputDialog>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>

#include "align_test_util.h"
#include "align_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/store/annotation_store.h"

using hoi::align::AlignOptions;
using hoi::align::AlignWindow;
using hoi::gui_test::AnswerNextQuestion;
using hoi::gui_test::Present;
using hoi::gui_test::QuestionAnswerer;
using hoi::gui_test::RowText;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;

namespace {

hoi::gui_test::GuiFixture PassedFixture(const char* name) { return hoi::gui_test::AlignPassedFixture(name); }

AlignOptions Options(const hoi::gui_test::GuiFixture& fx, const std::string& annotator) {
  return hoi::gui_test::AlignTestOptions(fx, annotator, 160);
}

bool SamePose(const hoi::geometry::Sim3& a, const hoi::geometry::Sim3& b) {
  return hoi::gui_test::SamePose(a, b, 1e-12);
}

// Pixels of the candidate's wireframe colour (magenta) in a grab of a view.
int MagentaPixels(const QImage& image) {
  const QImage rgb = image.convertToFormat(QImage::Format_RGB888);
  int n = 0;
  for (int y = 0; y < rgb.height(); ++y)
    for (int x = 0; x < rgb.width(); ++x) {
      const QColor c = rgb.pixelColor(x, y);
      if (c.red() > 230 && c.green() < 90 && c.blue() > 190) ++n;
    }
  return n;
}

// Without a window manager the window does not get the focus back from a dialog.
void ActivateAgain(QWidget& w) {
  w.activateWindow();
  QVERIFY(QTest::qWaitForWindowActive(&w));
}

void Log(const char* what, const hoi::align::RefineTimings& t) {
  qInfo("%s: first progress after %.1f ms, result after %.1f ms (%d/%d iterations, %d progress updates, contact %s)",
        what, t.first_progress_ms, t.result_ms, t.iterations, t.total, t.progress_events, t.contact_source.c_str());
}

}  // namespace

class AlignRefineTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  // Ctrl+R runs the optimizer (the default budget, 160 iterations) from the current pose while
  // the window keeps handling keys; the result is a candidate beside the current readout and
  // over the photo; Ctrl+Return makes it the pose in one undoable step, and Save stores it.
  void refineThenAcceptIsOneUndoableStep() {
    const auto fx = PassedFixture("refine_accept");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));  // the coarse pose: 6 cm, 3 cm off the truth
    const hoi::geometry::Sim3 start = w.pose();
    const double iou0 = w.readout().object_iou;
    QVERIFY(MagentaPixels(w.main_view()->image()) == 0);
    QTest::keyClick(&w, Qt::Key_R, Qt::ControlModifier);
    QVERIFY(w.refine_running());
    // The window stays responsive: a step and its undo while the optimizer runs.
    QTest::keyClick(&w, Qt::Key_D);
    QVERIFY(w.refine_running());
    QVERIFY(std::abs(w.pose().translation.x() - start.translation.x() - 0.01) < 1e-12);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(SamePose(w.pose(), start));
    QVERIFY(!w.StartRefine());  // one at a time
    QTRY_VERIFY_WITH_TIMEOUT(w.candidate().has_value(), 120000);
    QVERIFY(!w.refine_running());
    const hoi::align::RefineTimings t = w.refine_timings();
    Log("refine box/s000 (default budget)", t);
    QCOMPARE(t.total, 100);
    QCOMPARE(t.iterations, 100);
    QCOMPARE(t.progress_events, 100);  // every iteration reached the progress bar
    QCOMPARE(w.refine_progress()->value(), 100);
    QVERIFY(t.first_progress_ms > 0 && t.first_progress_ms < t.result_ms);
    QVERIFY(!t.cancelled);
    QCOMPARE(t.contact_source, std::string("annotated"));  // s000's annotated parts (source auto)
    // The pose is unchanged until accepted; the candidate is better and shown.
    QVERIFY(SamePose(w.pose(), start));
    const hoi::geometry::Sim3 refined = *w.candidate();
    QVERIFY((refined.translation - start.translation).norm() > 1e-3);
    const double refined_iou = w.candidate_readout().object_iou;
    QVERIFY2(refined_iou > iou0 + 0.02, qPrintable(QString("%1 -> %2").arg(iou0).arg(refined_iou)));
    QVERIFY(w.readout_text().contains("→ " + QString::number(refined_iou, 'f', 4)));
    QVERIFY(w.readout_text().contains(QString::number(refined_iou, 'f', 4)));
    QVERIFY(w.readout_text().contains(QString::number(iou0, 'f', 4)));
    QVERIFY(MagentaPixels(w.main_view()->image()) > 20);
    QVERIFY(w.last_status().contains("refined in"));
    // Accept: the pose becomes the candidate; its readout is the candidate's.
    QTest::keyClick(&w, Qt::Key_Return, Qt::ControlModifier);
    QVERIFY(!w.candidate().has_value());
    QVERIFY(SamePose(w.pose(), refined));
    w.FlushUpdates();
    QCOMPARE(w.readout().object_iou, refined_iou);
    QCOMPARE(w.readout().collision, w.candidate_readout().collision);
    QCOMPARE(w.readout().contact, w.candidate_readout().contact);
    QVERIFY(MagentaPixels(w.main_view()->image()) == 0);
    QVERIFY(!w.readout_text().contains("→"));
    // One step: undo restores the start, redo the refined pose.
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(SamePose(w.pose(), start));
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QVERIFY(SamePose(w.pose(), refined));
    // The normal save path stores it (a higher IoU: no question).
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    const auto saved = w.store().LatestPose("box/s000", hoi::store::kStageFine);
    QVERIFY(saved.has_value());
    QVERIFY(SamePose(saved->object_from_canonical, refined));
    QCOMPARE(saved->author.annotator, std::string("alice"));
  }

  // Esc on the photo discards the candidate: the pose and the undo history stay as they were.
  void refineThenDiscardChangesNothing() {
    const auto fx = PassedFixture("refine_discard");
    AlignOptions o = Options(fx, "alice");
    o.refine_settings = {"iterations.stage1=30", "iterations.stage2=10"};
    AlignWindow w(o);
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s001"));  // no annotated contact parts
    const hoi::geometry::Sim3 start = w.pose();
    QVERIFY(w.StartRefine());
    QTRY_VERIFY_WITH_TIMEOUT(w.candidate().has_value(), 120000);
    QCOMPARE(w.refine_timings().total, 40);
    QCOMPARE(w.refine_timings().contact_source, std::string("predicted"));
    Log("refine box/s001 (40 iterations)", w.refine_timings());
    QVERIFY(MagentaPixels(w.main_view()->image()) > 20);
    w.main_view()->setFocus();
    QTest::keyClick(w.main_view(), Qt::Key_Escape);
    QVERIFY(!w.candidate().has_value());
    QVERIFY(SamePose(w.pose(), start));
    QVERIFY(MagentaPixels(w.main_view()->image()) == 0);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);  // nothing to undo
    QVERIFY(SamePose(w.pose(), start));
    QVERIFY(!w.store().LatestPose("box/s001", hoi::store::kStageFine).has_value());
  }

  // Esc while the optimizer runs stops it (through its CancelToken, before its next iteration):
  // no candidate, the pose unchanged. Opening another sample stops a running refine too.
  void cancelStopsTheWorkerAndChangesNothing() {
    const auto fx = PassedFixture("refine_cancel");
    AlignOptions o = Options(fx, "alice");
    o.refine_settings = {"iterations.stage1=100000"};
    AlignWindow w(o);
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    const hoi::geometry::Sim3 start = w.pose();
    QVERIFY(w.StartRefine());
    QTRY_VERIFY_WITH_TIMEOUT(w.refine_timings().iterations >= 3, 60000);
    w.main_view()->setFocus();
    QElapsedTimer stop;
    stop.start();
    QTest::keyClick(w.main_view(), Qt::Key_Escape);
    QTRY_VERIFY_WITH_TIMEOUT(!w.refine_running(), 10000);
    qInfo("cancel: the worker stopped %lld ms after Esc, after %d iterations", stop.elapsed(),
          w.refine_timings().iterations);
    QVERIFY(w.refine_timings().cancelled);
    QVERIFY(w.refine_timings().iterations < w.refine_timings().total);
    QVERIFY(!w.candidate().has_value());
    QVERIFY(SamePose(w.pose(), start));
    QVERIFY2(w.last_status().contains("cancelled"), qPrintable(w.last_status()));
    // Running again, then moving on to another sample: stopped at once, nothing arrives later.
    QVERIFY(w.StartRefine());
    QTRY_VERIFY_WITH_TIMEOUT(w.refine_timings().iterations >= 1, 60000);
    QVERIFY(w.queue()->Open("box/s001"));
    QVERIFY(!w.refine_running());
    QTest::qWait(200);
    QVERIFY(!w.candidate().has_value());
    QCOMPARE(w.refine_progress()->value(), 0);
  }

  // A setting the optimizer's configuration does not have refuses to start, naming it.
  void aBadRefineSettingIsReported() {
    const auto fx = PassedFixture("refine_bad_setting");
    AlignOptions o = Options(fx, "alice");
    o.refine_settings = {"iterations.stage9=1"};
    QVERIFY_THROWS_EXCEPTION(std::exception, hoi::align::RefineConfig(o.refine_settings));
    AlignWindow w(o);
    QVERIFY(w.queue()->Open("box/s000"));
    QVERIFY(!w.StartRefine());
    QVERIFY(!w.refine_running());
    QVERIFY2(w.last_status().contains("stage9"), qPrintable(w.last_status()));
  }

  // A pose whose object IoU fell below the starting pose's is saved only after a Yes.
  void aSaveWithALowerObjectIoUAsksFirst() {
    const auto fx = PassedFixture("refine_lower_iou");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    const double iou0 = w.readout().object_iou;
    for (int i = 0; i < 3; ++i) QTest::keyClick(&w, Qt::Key_A, Qt::ShiftModifier);  // 30 cm away from the truth
    QVERIFY(w.readout().object_iou < iou0);
    QString question;
    AnswerNextQuestion("confirm_lower_iou", false, &question);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QVERIFY2(question.contains(QString::number(iou0, 'f', 4)), qPrintable(question));
    QVERIFY2(question.contains(QString::number(w.readout().object_iou, 'f', 4)), qPrintable(question));
    QVERIFY2(w.last_status().startsWith("not saved"), qPrintable(w.last_status()));
    QVERIFY(!w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());
    ActivateAgain(w);
    AnswerNextQuestion("confirm_lower_iou", true);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QVERIFY(w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());
    ActivateAgain(w);
    // Toward the truth the IoU rises: saved without a question.
    QuestionAnswerer none("confirm_lower_iou", false);
    for (int i = 0; i < 3; ++i) QTest::keyClick(&w, Qt::Key_D, Qt::ShiftModifier);
    QVERIFY(w.readout().object_iou > 0.5);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(none.answered(), 0);
    QCOMPARE(w.store().PoseHistory("box/s000", hoi::store::kStageFine).size(), size_t(2));
  }

  // Enter in a pose field applies it and Escape reverts it; both give the keys back to the
  // photo (the movement keys work again) and neither saves.
  void enterAndEscapeInAPoseFieldReturnToTheCanvas() {
    const auto fx = PassedFixture("refine_fields");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    QDoubleSpinBox* tx = w.pose_field(0);
    tx->setFocus();
    tx->selectAll();
    QTest::keyClicks(tx, "0.05");
    QTest::keyClick(tx, Qt::Key_Return);
    QVERIFY(std::abs(w.pose().translation.x() - 0.05) < 1e-9);
    QCOMPARE(QApplication::focusWidget(), static_cast<QWidget*>(w.main_view()));
    QTest::keyClick(QApplication::focusWidget(), Qt::Key_D);  // a movement key works again
    QVERIFY(std::abs(w.pose().translation.x() - 0.06) < 1e-9);
    QVERIFY(!w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());
    const double ty = w.pose().translation.y();
    QDoubleSpinBox* field_y = w.pose_field(1);
    field_y->setFocus();
    field_y->selectAll();
    QTest::keyClicks(field_y, "3");
    QTest::keyClick(field_y, Qt::Key_Escape);
    QCOMPARE(w.pose().translation.y(), ty);
    QVERIFY(std::abs(field_y->value() - ty) < 1e-9);
    QCOMPARE(QApplication::focusWidget(), static_cast<QWidget*>(w.main_view()));
    QVERIFY(!w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());
  }

  // The status bar says where the pose in progress is: pending, autosaved (a draft), saved.
  void theAutosaveIndicatorFollowsTheDraft() {
    const auto fx = PassedFixture("refine_autosave");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    QVERIFY2(w.autosave_label()->text().contains("nothing to save"), qPrintable(w.autosave_label()->text()));
    QTest::keyClick(&w, Qt::Key_D);
    QVERIFY2(w.autosave_label()->text().contains("pending"), qPrintable(w.autosave_label()->text()));
    QTRY_VERIFY_WITH_TIMEOUT(w.autosave_label()->text().startsWith("autosaved"), 5000);
    QVERIFY(std::filesystem::exists(w.DraftPath("box/s000")));
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QVERIFY2(w.autosave_label()->text().startsWith("saved to the store"), qPrintable(w.autosave_label()->text()));
    QVERIFY(!std::filesystem::exists(w.DraftPath("box/s000")));
  }

  // Ctrl+K asks for a reason with the preset ones offered; a preset flags the sample.
  void ctrlKFlagsWithAPresetReason() {
    const auto fx = PassedFixture("refine_ctrl_k");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s001"));
    const QString preset = AlignWindow::CannotAnnotateReasons()[1];
    QStringList offered;
    auto* timer = new QTimer(&w);
    timer->setInterval(20);
    QObject::connect(timer, &QTimer::timeout, timer, [timer, preset, &offered] {
      if (auto* d = qobject_cast<QInputDialog*>(QApplication::activeModalWidget())) {
        offered = d->comboBoxItems();
        d->setTextValue(preset);
        d->accept();
        timer->stop();
      }
    });
    timer->start();
    QTest::keyClick(&w, Qt::Key_K, Qt::ControlModifier);
    QCOMPARE(offered, AlignWindow::CannotAnnotateReasons());
    QCOMPARE(Present(w.store().CannotAnnotate("box/s001")).reason, preset.toStdString());
    QVERIFY(w.flag_label()->text().contains(preset));
  }

  // The queue's figure of a sample is the readout's human+object IoU (the same computation at
  // the photo's resolution) and follows a save.
  void theQueuesIoUIsTheReadoutsAndFollowsASave() {
    const auto fx = PassedFixture("refine_queue_iou");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
    QCoreApplication::processEvents();
    QVERIFY(w.queue()->Open("box/s000"));
    const QString start = QString::number(w.readout().human_object_iou, 'f', 4);
    QVERIFY2(RowText(w.queue(), "box/s000").contains("human+obj IoU " + start),
             qPrintable(RowText(w.queue(), "box/s000") + " vs " + start));
    for (int i = 0; i < 6; ++i) QTest::keyClick(&w, Qt::Key_D);  // toward the truth
    w.FlushUpdates();
    const QString moved = QString::number(w.readout().human_object_iou, 'f', 4);
    QVERIFY(moved != start);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QVERIFY2(RowText(w.queue(), "box/s000").contains("human+obj IoU " + moved),
             qPrintable(RowText(w.queue(), "box/s000") + " vs " + moved));
    QVERIFY(RowText(w.queue(), "box/s000").contains("fine by alice"));
    // Kept for the saved pose's basis: a new window takes it from the store, computing nothing.
    AlignWindow again(Options(fx, "bob"));
    QTRY_VERIFY_WITH_TIMEOUT(!again.scoring_pending(), 60000);
    QCOMPARE(again.scorer_computed(), 0);
    QVERIFY(std::abs(Present(again.queue_score("box/s000")) - moved.toDouble()) < 1e-4);
  }
};

QTEST_MAIN(AlignRefineTest)
#include "align_refine_test.moc"
