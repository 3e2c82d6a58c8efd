// QtTest tests of hoi-align driving the real window on a store made by gui_fixture.
// Run under xvfb-run (see CMakeLists.txt).
#include <QPushButton>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>

#include <filesystem>

#include "align_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/store/dataset_io.h"

namespace fs = std::filesystem;
using hoi::align::AlignOptions;
using hoi::align::AlignWindow;
using hoi::gui_test::GreyStdDev;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::Decision;
using hoi::store::DecisionTarget;

namespace {

// The fixture with every sample passed by filtering (except those in `rejected`).
hoi::gui_test::GuiFixture PassedFixture(const char* name, const std::vector<std::string>& rejected = {}) {
  auto fx = hoi::gui_test::MakeGuiFixture(TestRoot(name));
  auto st = hoi::store::AnnotationStore::Open(fx.store);
  for (const std::string& s : fx.samples) {
    const bool reject = std::find(rejected.begin(), rejected.end(), s) != rejected.end();
    st.SetDecision(s, DecisionTarget::kHuman, reject ? Decision::kDelete : Decision::kPass, "filterer");
    st.SetDecision(s, DecisionTarget::kObject, Decision::kPass, "filterer");
  }
  // Contacts for the readout: the left upper arm is nearest the box.
  st.SetContactParts(fx.samples[0], {hoi::body::PartId("left_upper_arm")}, "hoikit-partmap/1:gui-test-humanoid",
                     hoi::store::Author::Annotator("filterer"));
  return fx;
}

AlignOptions Options(const hoi::gui_test::GuiFixture& fx, const std::string& annotator) {
  AlignOptions o;
  o.store = fx.store;
  o.annotator = annotator;
  o.part_map = fx.part_map;
  o.novel_view_size = 220;
  return o;
}

bool SamePose(const hoi::geometry::Sim3& a, const hoi::geometry::Sim3& b, double tol = 1e-9) {
  return (a.translation - b.translation).norm() < tol && (a.rotation - b.rotation).norm() < tol &&
         std::abs(a.scale - b.scale) < tol;
}

}  // namespace

class AlignAppTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  void queueHoldsPassedSamplesLowestIoUFirst() {
    // Truth shifts grow with the sample index, so the coarse IoU falls: s002 < s000.
    const auto fx = PassedFixture("align_queue", {"box/s001"});
    AlignWindow w(Options(fx, "alice"));
    QCOMPARE(w.queue()->listed(), (QStringList{"box/s002", "box/s000"}));
    QVERIFY(w.OpenFirst());
    QCOMPARE(w.current_sample(), QString("box/s002"));
  }

  void translatePressMovesTheObjectByTheStepInTheStoredPose() {
    const auto fx = PassedFixture("align_translate");
    AlignWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.queue()->Open("box/s000"));
    const hoi::geometry::Sim3 start = w.pose();
    QVERIFY(SamePose(start, hoi::geometry::Sim3::Identity()));  // the coarse pose
    QTest::keyClick(&w, Qt::Key_D);                              // +x, fine: 1 cm
    QTest::keyClick(&w, Qt::Key_Q, Qt::ShiftModifier);           // −z, coarse: 10 cm
    QTest::mouseClick(w.findChild<QPushButton*>("translate_plusy"), Qt::LeftButton);  // +y 1 cm
    QTest::keyClick(&w, Qt::Key_Return);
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
    double worst_ms = 0, sum_ms = 0;
    int n = 0;
    for (int i = 0; i < 6; ++i) {
      QTest::keyClick(&w, Qt::Key_D);
      QVERIFY2(w.readout().object_iou > iou, qPrintable(QString("step %1: %2 <= %3").arg(i).arg(w.readout().object_iou).arg(iou)));
      iou = w.readout().object_iou;
      worst_ms = std::max(worst_ms, w.readout().ms);
      sum_ms += w.readout().ms, ++n;
    }
    for (int i = 0; i < 3; ++i) {
      QTest::keyClick(&w, Qt::Key_S);
      QVERIFY(w.readout().object_iou > iou);
      iou = w.readout().object_iou;
      sum_ms += w.readout().ms, ++n;
    }
    QVERIFY(iou > 0.95);  // at the truth
    QVERIFY(w.readout().human_object_iou > 0.9);
    QVERIFY(w.readout().contact >= 0);  // contact parts are set on s000
    qInfo("readout (IoU + collision + contact) mean %.1f ms, worst %.1f ms; novel views %.1f ms; whole update %.1f ms",
          sum_ms / n, worst_ms, w.last_views_ms(), w.last_update_ms());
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
    QTest::keyClick(&w, Qt::Key_R, Qt::ControlModifier);  // reset
    QVERIFY(SamePose(w.pose(), start));
  }

  void thePoseInProgressIsAutosaved() {
    const auto fx = PassedFixture("align_autosave");
    hoi::geometry::Sim3 in_progress;
    {
      AlignWindow w(Options(fx, "alice"));
      QVERIFY(w.queue()->Open("box/s000"));
      w.Step(AlignWindow::Op::kTranslate, 2, +1, true);
      w.Step(AlignWindow::Op::kScale, 0, +1, false);
      in_progress = w.pose();
      QVERIFY(fs::exists(w.DraftPath("box/s000")));
      // No Save: the window goes away as after a crash (the draft stays).
    }
    AlignWindow w(Options(fx, "alice"));
    QVERIFY(w.queue()->Open("box/s000"));
    QVERIFY(SamePose(w.pose(), in_progress, 1e-12));
    QVERIFY(!w.store().LatestPose("box/s000", hoi::store::kStageFine).has_value());
    w.MarkCannotAnnotate("object hidden");
    QVERIFY(w.last_status().contains("cannot annotate"));
    QCOMPARE(w.store().Triplets("box/s000").size(), size_t(1));
  }

  // The real sheep sample (shared test data): the readout of the coarse pose matches the
  // README's independently measured IoUs, and the per-step latency is printed.
  void sheepReadoutMatchesReferenceAndIsTimed() {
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
    double sum = 0, worst = 0, views = 0, update = 0;
    const int kSteps = 6;
    for (int i = 0; i < kSteps; ++i) {
      QTest::keyClick(&w, i % 2 ? Qt::Key_A : Qt::Key_D);
      sum += w.readout().ms, worst = std::max(worst, w.readout().ms);
      views += w.last_views_ms(), update += w.last_update_ms();
    }
    qInfo("sheep (20,848 object + 10,475 human vertices, 800x426): readout mean %.1f ms, worst %.1f ms; "
          "3 novel views %.1f ms; whole update %.1f ms",
          sum / kSteps, worst, views / kSteps, update / kSteps);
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
