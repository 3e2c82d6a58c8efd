// QtTest tests of hoi-align driving the real window on a store made by gui_fixture.
// Run under xvfb-run (see CMakeLists.txt).
#include <QApplication>
#include <QInputDialog>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "align_test_util.h"
#include "align_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/gui/mesh_cache.h"
#include "hoi/gui/sample_scene.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/part_maps.h"

namespace fs = std::filesystem;
using hoi::align::AlignOptions;
using hoi::align::AlignWindow;
using hoi::align::Readout;
using hoi::gui_test::GreyStdDev;
using hoi::gui_test::Present;
using hoi::gui_test::SamePose;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::Decision;
using hoi::store::DecisionTarget;

namespace {

hoi::gui_test::GuiFixture PassedFixture(const char* name, const std::vector<std::string>& rejected = {}) {
  return hoi::gui_test::AlignPassedFixture(name, rejected);
}

AlignOptions Options(const hoi::gui_test::GuiFixture& fx, const std::string& annotator) {
  return hoi::gui_test::AlignTestOptions(fx, annotator);
}

// Answers the next modal QInputDialog with `text` (accepted), polling until one is shown.
void AnswerNextInputDialog(const QString& text) {
  auto* timer = new QTimer(qApp);
  timer->setInterval(20);
  QObject::connect(timer, &QTimer::timeout, timer, [timer, text] {
    if (auto* d = qobject_cast<QInputDialog*>(QApplication::activeModalWidget())) {
      d->setTextValue(text);
      d->accept();
      timer->stop();
      timer->deleteLater();
    }
  });
  timer->start();
}

// The draft's pose, or nothing when the draft file is absent.
std::optional<hoi::geometry::Sim3> DraftPose(const fs::path& draft) {
  if (!fs::exists(draft)) return std::nullopt;
  return hoi::store::Sim3FromJson(hoi::ReadJsonFile(draft).at("object_from_canonical"), draft.string());
}

// The readout of the window's current pose on box/s000, computed here from scratch with
// libs/metrics (the app's options: 2,000 collision samples per mesh, seed 20250602).
struct Reference {
  double object_iou, human_object_iou, collision, contact;
};
Reference ReferenceReadout(AlignWindow& w, const hoi::gui_test::GuiFixture& fx) {
  const hoi::gui::SampleScene sc = hoi::gui::LoadSampleScene(w.store(), "box/s000", {hoi::store::kStageCoarse});
  const hoi::geometry::Sim3 cam_from_object = sc.world_from_body * w.pose();
  const auto iou = hoi::metrics::ComputeProjectionIoU(sc.camera, sc.human, sc.ObjectInWorld(w.pose()), sc.person_mask,
                                                      sc.object_mask);
  const double size = hoi::metrics::ObjectSize(sc.object_canonical, "object") * w.pose().scale;
  hoi::metrics::CollisionOptions co;
  co.human_samples = AlignOptions{}.collision_samples;
  const hoi::metrics::CollisionEvaluator collision(
      sc.human, sc.object_canonical,
      hoi::mesh::SampleSurface(sc.object_canonical, AlignOptions{}.collision_samples, 20250602), co);
  const hoi::body::PartMap map = hoi::body::ReadPartMap(fx.part_map);
  const hoi::geometry::MeshQuery query(sc.object_canonical.vertices, sc.object_canonical.faces);
  const double contact =
      hoi::metrics::ContactDistance(cam_from_object.Inverse().Apply(sc.human.vertices), map,
                                    {hoi::body::PartId("left_upper_arm")}, query, w.pose().scale, size)
          .value;
  return {iou.object, iou.human_object, collision.Evaluate(cam_from_object, size).value, contact};
}

// The queue's order settles once the background scorer is done (its figures re-sort the list).
void WaitForQueueOrder(AlignWindow& w) {
  QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
  QCoreApplication::processEvents();
}

}  // namespace

class AlignAppTest : public QObject {
  Q_OBJECT
 private:
  // hoi-align asks before saving a pose with a lower object IoU than it opened with; these
  // tests save such poses on the way (the question is tested in align_refine_test.cc): yes.
  hoi::gui_test::QuestionAnswerer lower_iou_{"confirm_lower_iou", true};

 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  void queueHoldsPassedSamplesLowestIoUFirst() {
    // Truth shifts grow with the sample index, so the coarse IoU falls: s002 < s000. The
    // figures come from the background scorer: before they arrive the queue is in name order.
    const auto fx = PassedFixture("align_queue", {"box/s001"});
    AlignWindow w(Options(fx, "alice"));
    QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
    QTRY_COMPARE(w.queue()->listed(), (QStringList{"box/s002", "box/s000"}));
    QVERIFY(w.OpenFirst());
    QCOMPARE(w.current_sample(), QString("box/s002"));
  }

  // The ordering figures are kept in the store: a second launch (another annotator) orders the
  // queue in its constructor, before any scoring, and recomputes nothing; a figure whose basis
  // changed (a fine pose saved elsewhere) is the only one recomputed, and its value follows the
  // new pose; a window's own save keeps its readout's figure, so nothing is recomputed for it.
  void queueScoresPersistAcrossLaunchesAndRefreshOnlyWhatChanged() {
    const auto fx = PassedFixture("align_scores");
    std::map<QString, double> first;
    double saved = 0;
    {
      AlignWindow w(Options(fx, "alice"));
      QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
      QCoreApplication::processEvents();
      QCOMPARE(w.queue()->listed().size(), 3);
      for (const QString& n : w.queue()->listed()) first[n] = Present(w.queue_score(n));
      QVERIFY(first["box/s002"] < first["box/s001"]);
      QVERIFY(first["box/s001"] < first["box/s000"]);
    }
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      const auto stored = st.QueueScores("align");
      QCOMPARE(stored.size(), size_t(3));
      QCOMPARE(stored.at("box/s000").value, first["box/s000"]);
      QVERIFY(stored.at("box/s000").basis.find("pose:") != std::string::npos);
    }
    {
      AlignWindow w(Options(fx, "bob"));
      // Ordered at once from the stored figures.
      QCOMPARE(w.queue()->listed(), (QStringList{"box/s002", "box/s001", "box/s000"}));
      QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
      QCOMPARE(w.scorer_computed(), 0);
      // bob aligns box/s002 to its truth: its fine pose is the new starting pose, and the
      // window keeps its readout's figure for it (the list shows it at once).
      QVERIFY(w.queue()->Open("box/s002"));
      w.SetPose(fx.truth[2]);
      w.Save();
      saved = w.readout().human_object_iou;
      QCOMPARE(Present(w.queue_score("box/s002")), saved);
    }
    {
      AlignWindow w(Options(fx, "carol"));
      QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
      QCoreApplication::processEvents();
      QCOMPARE(w.scorer_computed(), 0);  // bob's window kept it for the new basis
      QCOMPARE(Present(w.queue_score("box/s002")), saved);
      QVERIFY(saved > first["box/s002"] + 0.05);  // the truth fits better
      QCOMPARE(Present(w.queue_score("box/s000")), first["box/s000"]);
      QCOMPARE(w.queue()->listed().last(), QString("box/s002"));  // now the best: last
    }
    // A pose written by something else (here straight into the store) changes the basis: only
    // that figure is recomputed.
    hoi::store::AnnotationStore::Open(fx.store).AddPose("box/s001", hoi::store::kStageFine, fx.truth[1],
                                                        hoi::store::Author::Annotator("dave"), 1);
    {
      AlignWindow w(Options(fx, "erin"));
      QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
      QCoreApplication::processEvents();
      QCOMPARE(w.scorer_computed(), 1);
      QVERIFY(Present(w.queue_score("box/s001")) > first["box/s001"] + 0.05);
      QCOMPARE(Present(w.queue_score("box/s002")), saved);
    }
  }

  // A store of a few hundred samples: the window is up with its first sample open while the
  // queue's figures are still being computed in the background; they all arrive, and the
  // list ends up ordered by them.
  void windowAppearsBeforeScoringFinishes() {
    const int n = 300;
    auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("align_many"), 2);
    // Replicas of the two samples (hard links: importing them reads the same files).
    const fs::path data = fx.root / "dataset" / "box";
    for (int k = 0; k < n - 2; ++k) {
      const fs::path from = data / (k % 2 ? "s001" : "s000");
      const fs::path to = data / std::string("r").append(std::to_string(1000 + k));
      fs::create_directories(to);
      for (const auto& f : fs::directory_iterator(from)) fs::create_hard_link(f.path(), to / f.path().filename());
    }
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      QCOMPARE(hoi::store::ImportDataset(st, fx.root / "dataset").imported, n - 2);  // s000, s001 skipped
      st.WriteTransaction([&] {
        for (const auto& sample : st.ListSamples()) {
          st.SetDecision(sample.name, DecisionTarget::kHuman, Decision::kPass, "filterer");
          st.SetDecision(sample.name, DecisionTarget::kObject, Decision::kPass, "filterer");
        }
      });
    }
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    QVERIFY(!w.shown_sample().isEmpty());
    QVERIFY(w.scoring_pending());  // scoring 300 samples takes far longer than opening one
    QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 300000);
    QCoreApplication::processEvents();
    const QStringList listed = w.queue()->listed();
    QCOMPARE(listed.size(), n);
    for (int i = 1; i < n; ++i) QVERIFY(Present(w.queue_score(listed[i - 1])) <= Present(w.queue_score(listed[i])));
  }

  // Decimated copies are computed once per mesh content: the second request reads the kept
  // file (identical mesh), another mesh content gets its own entry, a damaged entry is
  // recomputed, and a mesh within the budget is returned as it is.
  void decimatedCopiesAreKeptPerMeshContent() {
    const fs::path dir = TestRoot("align_decimation_cache");
    fs::remove_all(dir);
    const hoi::gui::DecimationCache cache(dir);
    const hoi::mesh::TriangleMesh big = hoi::gui_test::MakeBox({0, 0, 0}, {1, 1, 1}, 24);  // 3,458 vertices
    QVERIFY(big.NumVertices() > 1000);
    const hoi::mesh::TriangleMesh first = cache.Decimated(big, 500);
    QVERIFY(first.NumVertices() <= 500 && first.NumVertices() > 100);
    const fs::path entry = dir / (hoi::gui::DecimationCache::ContentKey(big) + "-500.ply");
    QVERIFY(fs::exists(entry));
    const hoi::mesh::TriangleMesh again = cache.Decimated(big, 500);
    QCOMPARE(again.NumVertices(), first.NumVertices());
    QVERIFY(again.vertices == first.vertices && again.faces == first.faces);
    hoi::mesh::TriangleMesh moved = big;
    moved.vertices(0, 0) += 1e-9;
    QVERIFY(hoi::gui::DecimationCache::ContentKey(moved) != hoi::gui::DecimationCache::ContentKey(big));
    std::ofstream(entry, std::ios::trunc) << "ply\ngarbage";
    const hoi::mesh::TriangleMesh recomputed = cache.Decimated(big, 500);
    QVERIFY(recomputed.vertices == first.vertices && recomputed.faces == first.faces);
    QVERIFY(hoi::mesh::ReadMesh(entry).vertices == first.vertices);  // rewritten
    const hoi::mesh::TriangleMesh small = hoi::gui_test::MakeBox({0, 0, 0}, {1, 1, 1}, 2);
    QCOMPARE(cache.Decimated(small, 500).NumVertices(), small.NumVertices());
  }

  // Return in the jump box opens the typed sample and saves nothing; Return in the category
  // combo saves nothing either; Return with the photo focused saves; Ctrl+S saves anywhere.
  void returnInTheJumpBoxOrACombosSavesNothing() {
    const auto fx = PassedFixture("align_return");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    QTest::keyClick(&w, Qt::Key_D);  // a changed pose that a stray Return would save
    auto* jump = w.queue()->findChild<QLineEdit*>();
    QVERIFY(jump != nullptr);
    jump->setFocus();
    QTest::keyClicks(jump, "box/s001");
    QTest::keyClick(jump, Qt::Key_Return);
    QCOMPARE(w.current_sample(), QString("box/s001"));
    QCOMPARE(QApplication::focusWidget(), static_cast<QWidget*>(jump));  // opening keeps the focus
    QTest::keyClick(jump, Qt::Key_Return);                               // a second Return in the (now empty) jump box
    w.queue()->category_filter()->setFocus();
    QTest::keyClick(w.queue()->category_filter(), Qt::Key_Return);
    for (const std::string& s : fx.samples) QVERIFY(!w.store().LatestPose(s, hoi::store::kStageFine).has_value());
    // With the photo focused (a click, or at start-up) Return saves.
    w.main_view()->setFocus();
    QTest::keyClick(w.main_view(), Qt::Key_Return);
    QVERIFY(w.store().LatestPose("box/s001", hoi::store::kStageFine).has_value());
    QVERIFY(w.queue()->Open("box/s002"));
    jump->setFocus();
    QTest::keyClick(jump, Qt::Key_S, Qt::ControlModifier);
    QVERIFY(w.store().LatestPose("box/s002", hoi::store::kStageFine).has_value());
  }

  // Navigation keys pressed faster than samples load move through the queue but load only the
  // sample it ends on; the neighbours of an open sample are prepared in the background, and
  // opening a prepared one gives exactly what a direct load gives.
  void heldPageDownLoadsOnlyTheFinalSampleAndNeighboursArePrefetched() {
    auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("align_pagedown"), 6);
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      for (const std::string& s : fx.samples) {
        st.SetDecision(s, DecisionTarget::kHuman, Decision::kPass, "filterer");
        st.SetDecision(s, DecisionTarget::kObject, Decision::kPass, "filterer");
      }
    }
    AlignOptions o = Options(fx, "alice");
    o.all_samples = true;
    AlignWindow w(o);
    ShowAndWait(w);
    QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
    QCoreApplication::processEvents();
    const QStringList listed = w.queue()->listed();
    QCOMPARE(listed.size(), 6);
    QVERIFY(w.queue()->Open(listed[0]));
    QCOMPARE(w.shown_sample(), listed[0]);
    const int loads = w.loads_started();
    for (int i = 0; i < 4; ++i) QTest::keyClick(&w, Qt::Key_PageDown);
    QVERIFY(w.load_pending());
    QCOMPARE(w.loads_started(), loads);  // nothing loaded while the keys arrive
    QTRY_COMPARE(w.shown_sample(), listed[4]);
    QCOMPARE(w.loads_started(), loads + 1);
    QCOMPARE(w.current_sample(), listed[4]);
    // listed[5] and listed[3] are being prepared; opening listed[5] takes the prepared one.
    QTRY_VERIFY_WITH_TIMEOUT(!w.prefetch_pending(), 60000);
    QTest::keyClick(&w, Qt::Key_PageDown);
    QTRY_COMPARE(w.shown_sample(), listed[5]);
    const Readout prefetched = w.readout();
    const hoi::geometry::Sim3 pose = w.pose();
    // The same sample loaded directly (a fresh window, no prefetch) reads the same.
    AlignWindow direct(o);
    QVERIFY(direct.queue()->Open(listed[5]));
    QVERIFY(SamePose(direct.pose(), pose, 1e-15));
    direct.FlushUpdates();
    w.FlushUpdates();
    QCOMPARE(w.readout().object_iou, direct.readout().object_iou);
    QCOMPARE(w.readout().collision, direct.readout().collision);
    QCOMPARE(prefetched.human_object_iou, direct.readout().human_object_iou);
  }

  void translatePressMovesTheObjectByTheStepInTheStoredPose() {
    const auto fx = PassedFixture("align_translate");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    const hoi::geometry::Sim3 start = w.pose();
    QVERIFY(SamePose(start, hoi::geometry::Sim3::Identity()));                        // the coarse pose
    QTest::keyClick(&w, Qt::Key_D);                                                   // +x, fine: 1 cm
    QTest::keyClick(&w, Qt::Key_Q, Qt::ShiftModifier);                                // −z, coarse: 10 cm
    QTest::mouseClick(w.findChild<QPushButton*>("translate_plusy"), Qt::LeftButton);  // +y 1 cm
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    const auto saved = w.store().LatestPose("box/s000", hoi::store::kStageFine);
    QVERIFY(saved.has_value());
    QCOMPARE(saved->author.annotator, std::string("alice"));
    const Eigen::Vector3d moved = saved->object_from_canonical.translation - start.translation;
    QVERIFY2((moved - Eigen::Vector3d(0.01, 0.01, -0.10)).norm() < 1e-9,
             qPrintable(QString("moved %1 %2 %3").arg(moved.x()).arg(moved.y()).arg(moved.z())));
    QVERIFY((saved->object_from_canonical.rotation - start.rotation).norm() < 1e-12);
    QVERIFY(w.last_status().contains("saved"));
    // Object axes: a rotated object translates along its own x.
    w.axes()->setCurrentIndex(1);
    QTest::keyClick(&w, Qt::Key_O, Qt::ShiftModifier);  // rotate +z by 15° about the centroid
    const Eigen::Vector3d before = w.pose().translation;
    const Eigen::Matrix3d r = w.pose().rotation;
    QTest::keyClick(&w, Qt::Key_D);
    const Eigen::Vector3d d = w.pose().translation - before;
    QVERIFY((d - 0.01 * r.col(0)).norm() < 1e-9);
  }

  void stepsTowardTheTruthRaiseTheIoUAndUndoRestores() {
    const auto fx = PassedFixture("align_iou");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));  // truth: +6 cm x, +3 cm y from the coarse pose
    const hoi::geometry::Sim3 start = w.pose();
    double iou = w.readout().object_iou;
    const double iou0 = iou;
    for (int i = 0; i < 6; ++i) {
      QTest::keyClick(&w, Qt::Key_D);
      QVERIFY2(w.readout().object_iou > iou,
               qPrintable(QString("step %1: %2 <= %3").arg(i).arg(w.readout().object_iou).arg(iou)));
      iou = w.readout().object_iou;
    }
    for (int i = 0; i < 3; ++i) {
      QTest::keyClick(&w, Qt::Key_S);
      QVERIFY(w.readout().object_iou > iou);
      iou = w.readout().object_iou;
    }
    QVERIFY(iou > 0.95);  // at the truth
    QVERIFY(w.readout().human_object_iou > 0.9);
    // Collision and contact were deferred (key presses coalesce); once run they belong to
    // the final pose and equal libs/metrics computed here from scratch.
    QVERIFY(w.readout().metrics_pending);
    w.FlushUpdates();
    QVERIFY(!w.readout().metrics_pending);
    QVERIFY(w.readout().contact >= 0);  // contact parts are set on s000
    const Reference ref = ReferenceReadout(w, fx);
    QCOMPARE(w.readout().object_iou, ref.object_iou);
    QCOMPARE(w.readout().human_object_iou, ref.human_object_iou);
    QVERIFY(std::abs(w.readout().collision - ref.collision) < 1e-12);
    QVERIFY2(std::abs(w.readout().contact - ref.contact) < 1e-12,
             qPrintable(QString("%1 vs %2").arg(w.readout().contact).arg(ref.contact)));
    // A step away lowers it again.
    QTest::keyClick(&w, Qt::Key_W, Qt::ShiftModifier);
    QVERIFY(w.readout().object_iou < iou);
    // Undo restores the previous pose and readout, step by step back to the start.
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(w.readout().object_iou, iou);
    for (int i = 0; i < 9; ++i) QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(SamePose(w.pose(), start));
    QCOMPARE(w.readout().object_iou, iou0);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);  // redo one
    QVERIFY(std::abs(w.pose().translation.x() - start.translation.x() - 0.01) < 1e-9);
    QTest::keyClick(&w, Qt::Key_Backspace, Qt::ControlModifier);  // reset
    QVERIFY(SamePose(w.pose(), start));
  }

  // Key-repeat events that arrive faster than they are handled: each moves the pose and its
  // IoUs at once; collision, contact and the novel views run once, for the final pose.
  void heldKeyCoalescesTheDeferredUpdateToTheFinalPose() {
    const auto fx = PassedFixture("align_repeat");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    const QImage side_before = w.novel_view(0)->image();
    const hoi::geometry::Sim3 start = w.pose();
    constexpr int kEvents = 5;
    for (int k = 0; k < kEvents; ++k) {
      QMetaObject::invokeMethod(
          &w, [&w] { w.Step(AlignWindow::Op::kTranslate, 2, +1, true); }, Qt::QueuedConnection);
    }
    QTRY_VERIFY_WITH_TIMEOUT(!w.updates_pending() && !w.readout().metrics_pending &&
                                 std::abs(w.pose().translation.z() - start.translation.z() - 0.5) < 1e-9,
                             5000);
    QVERIFY2(w.timings().coalesced > 1, qPrintable(QString::number(w.timings().coalesced)));
    const Reference ref = ReferenceReadout(w, fx);
    QCOMPARE(w.readout().object_iou, ref.object_iou);
    QVERIFY(std::abs(w.readout().collision - ref.collision) < 1e-12);
    QVERIFY(std::abs(w.readout().contact - ref.contact) < 1e-12);
    QVERIFY(w.novel_view(0)->image() != side_before);  // 50 cm along z: the side view shows it
    QVERIFY(!w.readout_text().contains(QStringLiteral("…")));
  }

  void thePoseInProgressIsAutosaved() {
    const auto fx = PassedFixture("align_autosave");
    hoi::geometry::Sim3 in_progress;
    {
      AlignWindow w(Options(fx, "alice"));
      QVERIFY(w.queue()->Open("box/s000"));
      const fs::path draft = w.DraftPath("box/s000");
      QVERIFY(!fs::exists(draft));
      w.Step(AlignWindow::Op::kTranslate, 2, +1, true);
      const hoi::geometry::Sim3 first = w.pose();
      // The event loop writes the draft by itself (throttled, no Save, no flush).
      QTRY_VERIFY_WITH_TIMEOUT(DraftPose(draft).has_value(), 5000);
      QVERIFY(SamePose(*DraftPose(draft), first, 1e-12));
      w.Step(AlignWindow::Op::kScale, 0, +1, false);
      in_progress = w.pose();
      QVERIFY(w.autosave_pending());
      QTRY_VERIFY_WITH_TIMEOUT(SamePose(*DraftPose(draft), in_progress, 1e-12), 5000);
      QVERIFY(!w.autosave_pending());
      // No Save: the window goes away as after a crash (the draft stays).
    }
    {
      AlignWindow w(Options(fx, "alice"));
      QVERIFY(w.queue()->Open("box/s000"));
      QVERIFY(SamePose(w.pose(), in_progress, 1e-12));
      QVERIFY(!w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());
      // A change still pending when the window closes normally is written on the way out.
      w.Step(AlignWindow::Op::kTranslate, 0, +1, false);
      in_progress = w.pose();
    }
    QVERIFY(SamePose(*DraftPose(AlignWindow(Options(fx, "alice")).DraftPath("box/s000")), in_progress, 1e-12));
  }

  void cannotAnnotateFlagIsStoredSkippedByNextUnannotatedAndCleared() {
    const auto fx = PassedFixture("align_flag");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    WaitForQueueOrder(w);
    const QStringList listed = w.queue()->listed();
    QCOMPARE(listed.size(), 3);
    QVERIFY(w.queue()->Open(listed[0]));
    const std::string flagged = listed[0].toStdString();
    QVERIFY(w.flag_label()->isHidden());
    // The button asks for a reason; an empty one flags nothing.
    QVERIFY(!w.MarkCannotAnnotate("   "));
    QVERIFY(!w.store().CannotAnnotate(flagged).has_value());
    AnswerNextInputDialog("object cut off by the photo border");
    QTest::mouseClick(w.findChild<QPushButton*>("cannot_annotate"), Qt::LeftButton);
    // Without a window manager the window does not get the focus back from the dialog.
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    auto flag = w.store().CannotAnnotate(flagged);
    QVERIFY(flag.has_value());
    QCOMPARE(flag->reason, std::string("object cut off by the photo border"));
    QCOMPARE(flag->annotator, std::string("alice"));
    QVERIFY(!flag->created_at.empty());
    QVERIFY(!w.flag_label()->isHidden());
    QVERIFY(w.flag_label()->text().contains("object cut off by the photo border"));
    QCOMPARE(w.store().Status().samples_cannot_annotate, std::int64_t(1));
    // No triplet is written for it any more.
    QVERIFY(w.store().Triplets(flagged).empty());
    // Undo / redo cover the flag.
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(!w.store().CannotAnnotate(flagged).has_value());
    QVERIFY(w.flag_label()->isHidden());
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    flag = w.store().CannotAnnotate(flagged);
    QVERIFY(flag.has_value());
    QCOMPARE(flag->reason, std::string("object cut off by the photo border"));
    // A second flag replaces the first.
    QVERIFY(w.MarkCannotAnnotate("object unrecognisable"));
    QCOMPARE(Present(w.store().CannotAnnotate(flagged)).reason, std::string("object unrecognisable"));
    QCOMPARE(w.store().Status().samples_cannot_annotate, std::int64_t(1));
    // Next unannotated skips the flagged sample: from the last one it wraps past it.
    QVERIFY(w.queue()->Open(listed[2]));
    QTest::keyClick(&w, Qt::Key_N);
    QTRY_COMPARE(w.current_sample(), listed[1]);
    hoi::store::SampleFilter only_flagged;
    only_flagged.cannot_annotate = true;
    QCOMPARE(w.store().ListSamples(only_flagged).size(), size_t(1));
    QCOMPARE(w.store().ListSamples(only_flagged)[0].name, flagged);
    // Clearing (the button) makes it unannotated again; undo brings the flag back.
    QVERIFY(w.queue()->Open(listed[0]));
    QVERIFY(!w.flag_label()->isHidden());
    QTest::mouseClick(w.findChild<QPushButton*>("clear_cannot_annotate"), Qt::LeftButton);
    QVERIFY(!w.store().CannotAnnotate(flagged).has_value());
    QVERIFY(w.flag_label()->isHidden());
    QCOMPARE(w.store().Status().samples_cannot_annotate, std::int64_t(0));
    QVERIFY(!w.ClearCannotAnnotate());  // nothing left to clear
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(Present(w.store().CannotAnnotate(flagged)).reason, std::string("object unrecognisable"));
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QVERIFY(!w.store().CannotAnnotate(flagged).has_value());
    QVERIFY(w.queue()->Open(listed[2]));
    QTest::keyClick(&w, Qt::Key_N);
    QTRY_COMPARE(w.current_sample(), listed[0]);  // unflagged: next unannotated again
  }

  // Dragging in each novel view moves the object in that view's image plane: the object's
  // centroid follows the pointer in that view (by exactly the dragged pixels), its depth in
  // that view is unchanged, and the world axes are the view's (side: z right, y down; top: x
  // right, −z down; back: −x right, y down). The whole drag is one undo step; Save stores it.
  void dragInANovelViewMovesTheObjectInThatViewsPlane() {
    const auto fx = PassedFixture("align_drag");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    const hoi::gui::SampleScene sc = hoi::gui::LoadSampleScene(w.store(), "box/s000", {hoi::store::kStageCoarse});
    const Eigen::Vector3d centroid = sc.object_canonical.VertexCentroid();
    // Expected world direction of a rightward and a downward drag, and the unchanged axis.
    const Eigen::Vector3d right[3] = {{0, 0, 1}, {1, 0, 0}, {-1, 0, 0}};
    const Eigen::Vector3d down[3] = {{0, 1, 0}, {0, 0, -1}, {0, 1, 0}};
    const int fixed_axis[3] = {0, 1, 2};
    for (int view = 0; view < 3; ++view) {
      hoi::gui::ImageView* v = w.novel_view(view);
      const hoi::geometry::Sim3 before = w.pose();
      const hoi::camera::PinholeCamera cam = w.novel_camera(view);
      const Eigen::Vector3d c0 = sc.world_from_body * (before * centroid);
      const QPoint from = v->rect().center();
      const QPoint to = from + QPoint(36, -24);  // right and up
      QTest::mousePress(v, Qt::LeftButton, {}, from);
      for (int k = 1; k <= 4; ++k) QTest::mouseMove(v, from + (to - from) * k / 4);
      QTest::mouseRelease(v, Qt::LeftButton, {}, to);
      w.FlushUpdates();
      const Eigen::Vector3d c1 = sc.world_from_body * (w.pose() * centroid);
      const Eigen::Vector3d moved = c1 - c0;
      // The centroid's projection follows the pointer; its depth in the view stays.
      const QPointF px = v->WidgetToImage(to) - v->WidgetToImage(from);
      const Eigen::Vector3d x0 = cam.cam_from_world_rotation * c0 + cam.cam_from_world_translation;
      const Eigen::Vector3d x1 = cam.cam_from_world_rotation * c1 + cam.cam_from_world_translation;
      QVERIFY(std::abs(x1.z() - x0.z()) < 1e-9);
      QVERIFY2(std::abs(cam.fx * (x1.x() / x1.z() - x0.x() / x0.z()) - px.x()) < 1e-6 &&
                   std::abs(cam.fy * (x1.y() / x1.z() - x0.y() / x0.z()) - px.y()) < 1e-6,
               qPrintable(QString("view %1: moved %2 %3 %4").arg(view).arg(moved.x()).arg(moved.y()).arg(moved.z())));
      QVERIFY(px.x() > 10 && px.y() < -5);  // the image is scaled, but the drag is right and up
      // Axes and signs: right → +right[view], up → −down[view], nothing out of the plane.
      QVERIFY2(moved.dot(right[view]) > 0 && moved.dot(down[view]) < 0 && std::abs(moved(fixed_axis[view])) < 1e-12,
               qPrintable(QString("view %1: moved %2 %3 %4").arg(view).arg(moved.x()).arg(moved.y()).arg(moved.z())));
      QVERIFY(std::abs(moved.dot(right[view]) - px.x() * x0.z() / cam.fx) < 1e-9);
      QVERIFY(std::abs(moved.dot(down[view]) - px.y() * x0.z() / cam.fy) < 1e-9);
      QVERIFY((w.pose().rotation - before.rotation).norm() < 1e-12 && w.pose().scale == before.scale);
      // One undo step for the whole drag.
      QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
      QVERIFY(SamePose(w.pose(), before, 1e-12));
      QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
      QVERIFY((sc.world_from_body * (w.pose() * centroid) - c1).norm() < 1e-12);
    }
    // The saved pose holds all three drags.
    const hoi::geometry::Sim3 dragged = w.pose();
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    const auto saved = w.store().LatestPose("box/s000", hoi::store::kStageFine);
    QVERIFY(saved.has_value());
    QVERIFY(SamePose(saved->object_from_canonical, dragged, 1e-12));
    QVERIFY((saved->object_from_canonical.translation - hoi::geometry::Sim3::Identity().translation).norm() > 0.01);
  }

  // A real SMPL-X body (10,475 vertices) with annotated contact parts: without a model no part
  // map fits it and the readout has no contact; with --smplx-model the model's map comes from
  // the store (derived once, kept by the model's fingerprint) and the contact distance is read.
  void contactReadoutOnA10475VertexBodyUsesTheModelsPartMap() {
    const auto smplx = hoi::gui_test::WriteSmplxTestBody(TestRoot("align_smplx_model"));
    const hoi::body::SmplxModel m = hoi::body::SmplxModel::Load(smplx.npz);
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("align_smplx_contacts"), 1, &smplx.body, 0);
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      st.SetContactParts(fx.samples[0], {hoi::body::PartId("left_palm")}, "hoikit-partmap/1:" + m.Fingerprint(),
                         hoi::store::Author::Annotator("filterer"));
    }
    ::unsetenv("HOI_SMPLX_MODEL");
    AlignOptions o = Options(fx, "alice");
    o.all_samples = true;
    {
      AlignWindow w(o);
      ShowAndWait(w);
      QVERIFY(w.queue()->Open(QString::fromStdString(fx.samples[0])));
      w.FlushUpdates();
      QCOMPARE(w.readout().contact, -1.0);  // the humanoid's map does not fit 10,475 vertices
    }
    o.smplx_model = smplx.npz.string();
    AlignWindow w(o);
    ShowAndWait(w);
    QVERIFY(w.queue()->Open(QString::fromStdString(fx.samples[0])));
    w.FlushUpdates();
    QVERIFY2(w.readout().contact >= 0 && std::isfinite(w.readout().contact),
             qPrintable(QString::number(w.readout().contact)));
    QCOMPARE(Present(hoi::store::StoredPartMap(w.store(), m.Fingerprint())).part_of_vertex,
             hoi::body::BuildPartMap(m).part_of_vertex);
  }

  // The real sheep sample (shared test data): the readout of the coarse pose matches the
  // README's independently measured IoUs (latency: bench/gui/align_bench.cc).
  void sheepReadoutMatchesReference() {
    const fs::path data = fs::path(HOI_TESTDATA_DIR) / "open3dhoi";
    if (!fs::exists(data / "sheep")) QSKIP("shared test data ../shared/testdata/open3dhoi/sheep is absent");
    const fs::path root = TestRoot("align_sheep");
    fs::remove_all(root);
    fs::create_directories(root);
    hoi::store::OpenOptions create;
    create.create = true;
    {
      auto st = hoi::store::AnnotationStore::Open(root / "store.hoidb", create);
      const auto report = hoi::store::ImportDataset(st, data);
      QCOMPARE(report.imported, 1);
    }
    AlignOptions o;
    o.store = root / "store.hoidb";
    o.annotator = "alice";
    o.all_samples = true;
    AlignWindow w(o);
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    // Coarse pose against the masks (README: object 0.5433, human+object 0.6361).
    QVERIFY2(std::abs(w.readout().object_iou - 0.5433) < 0.005, qPrintable(QString::number(w.readout().object_iou)));
    QVERIFY2(std::abs(w.readout().human_object_iou - 0.6361) < 0.005,
             qPrintable(QString::number(w.readout().human_object_iou)));
    // After steps the IoUs (rasterized over the object's box only) equal libs/metrics' full
    // rasterization exactly.
    QTest::keyClick(&w, Qt::Key_D, Qt::ShiftModifier);
    QTest::keyClick(&w, Qt::Key_E);
    QTest::keyClick(&w, Qt::Key_O, Qt::ShiftModifier);
    {
      const hoi::gui::SampleScene sc =
          hoi::gui::LoadSampleScene(w.store(), w.current_sample().toStdString(), {hoi::store::kStageCoarse});
      const auto ref = hoi::metrics::ComputeProjectionIoU(sc.camera, sc.human, sc.ObjectInWorld(w.pose()),
                                                          sc.person_mask, sc.object_mask);
      QCOMPARE(w.readout().object_iou, ref.object);
      QCOMPARE(w.readout().human_object_iou, ref.human_object);
    }
    w.FlushUpdates();
    const fs::path out = fs::path(HOI_BINARY_DIR) / "screenshots";
    fs::create_directories(out);
    QVERIFY(w.grab().toImage().save(QString::fromStdString((out / "align_3_sheep.png").string())));
  }

  void screenshots() {
    const auto fx = PassedFixture("align_screens");
    const fs::path out = fs::path(HOI_BINARY_DIR) / "screenshots";
    fs::create_directories(out);
    AlignWindow w(Options(fx, "alice"));
    w.resize(1500, 950);
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    w.Step(AlignWindow::Op::kTranslate, 0, +1, false);
    QTest::qWait(50);
    QImage shot = w.grab().toImage();
    QVERIFY(shot.save(QString::fromStdString((out / "align_1_main.png").string())));
    QVERIFY(GreyStdDev(shot) > 10);
    for (int i = 0; i < 3; ++i) QVERIFY(GreyStdDev(w.novel_view(i)->image()) > 5);
    QTest::keyClick(&w, Qt::Key_F1);
    QTest::qWait(50);
    QVERIFY(w.grab().toImage().save(QString::fromStdString((out / "align_2_help.png").string())));
  }
};

QTEST_MAIN(AlignAppTest)
#include "align_app_test.moc"
