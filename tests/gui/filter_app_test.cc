// QtTest tests of hoi-filter driving the real window on a store made by gui_fixture.
// Run under xvfb-run (see CMakeLists.txt).
#include <QDateTime>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <thread>

#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/body/part_map.h"
#include "hoi/gui/sample_scene.h"
#include "hoi/image/image.h"

namespace fs = std::filesystem;
using hoi::filter::FilterOptions;
using hoi::filter::FilterWindow;
using hoi::gui_test::GreyStdDev;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::Decision;
using hoi::store::DecisionTarget;

namespace {

FilterOptions Options(const hoi::gui_test::GuiFixture& fx, const std::string& annotator) {
  FilterOptions o;
  o.store = fx.store;
  o.annotator = annotator;
  o.templates = fx.templates;
  o.part_map = fx.part_map;
  o.six_view_size = 160;
  return o;
}

// Seconds between an ISO 8601 UTC time and now.
double SecondsAgo(const std::string& iso) {
  QDateTime t = QDateTime::fromString(QString::fromStdString(iso), Qt::ISODateWithMs);
  if (!t.isValid()) t = QDateTime::fromString(QString::fromStdString(iso), Qt::ISODate);
  if (!t.isValid()) return 1e9;
  return std::abs(t.secsTo(QDateTime::currentDateTimeUtc()));
}

}  // namespace

class FilterAppTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  void decisionsAreRecordedWithAnnotatorAndTime() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("decisions"));
    FilterWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    QCOMPARE(w.current_sample(), QString("box/s000"));
    w.ShowScreen(FilterWindow::kHuman);
    QTest::keyClick(&w, Qt::Key_P);
    auto h = w.store().LatestDecision("box/s000", DecisionTarget::kHuman);
    QVERIFY(h.has_value());
    QCOMPARE(h->decision, Decision::kPass);
    QCOMPARE(h->annotator, std::string("alice"));
    QVERIFY2(SecondsAgo(h->created_at) < 120, h->created_at.c_str());
    QVERIFY(w.last_status().contains("saved"));
    QVERIFY(w.last_status().contains("alice"));

    w.ShowScreen(FilterWindow::kObject);
    QTest::keyClick(&w, Qt::Key_R);
    auto o = w.store().LatestDecision("box/s000", DecisionTarget::kObject);
    QVERIFY(o.has_value());
    QCOMPARE(o->decision, Decision::kNeedsReconstruction);
    QCOMPARE(o->annotator, std::string("alice"));
    QVERIFY(w.queue()->progress_text().contains("done 1 / 3"));
    QVERIFY(w.queue()->progress_text().contains("alice 1"));

    // Undo revokes the last decision only.
    QTest::keyClick(&w, Qt::Key_U);
    QVERIFY(!w.store().LatestDecision("box/s000", DecisionTarget::kObject).has_value());
    QVERIFY(w.store().LatestDecision("box/s000", DecisionTarget::kHuman).has_value());
    QVERIFY(w.queue()->progress_text().contains("done 0 / 3"));
    // The audit log names the annotator.
    bool audited = false;
    for (const auto& e : w.store().AuditLog("box/s000"))
      if (e.actor.find("alice") != std::string::npos) audited = true;
    QVERIFY(audited);
    qInfo("six-view render (6 x 160 px, VTK offscreen incl. upload): %.1f ms", w.last_six_view_ms());
  }

  void brushStrokeChangesTheMaskPixelsItCovers() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("brush"));
    FilterWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    w.ShowScreen(FilterWindow::kMask);
    QCoreApplication::processEvents();
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    canvas->SetBrushRadius(10);
    const cv::Mat before = canvas->model().MaskInImage();
    // A horizontal stroke in the background (top-left, away from human and object).
    const cv::Point2d a(60, 60), b(140, 60);
    QCOMPARE(cv::countNonZero(before(cv::Rect(40, 40, 130, 40))), 0);
    QElapsedTimer timer;
    timer.start();
    QTest::mousePress(canvas, Qt::LeftButton, {}, canvas->ImageToWidget(a).toPoint());
    const int kMoves = 20;
    for (int i = 1; i <= kMoves; ++i) {
      const cv::Point2d p = a + (b - a) * (static_cast<double>(i) / kMoves);
      QTest::mouseMove(canvas, canvas->ImageToWidget(p).toPoint());
      canvas->repaint();  // include the paint in the measured latency
    }
    QTest::mouseRelease(canvas, Qt::LeftButton, {}, canvas->ImageToWidget(b).toPoint());
    const double stroke_ms = timer.nsecsElapsed() / 1e6;
    const cv::Mat after = canvas->model().MaskInImage();
    // Covered: within 8 px of the segment (radius 10, less the widget-pixel rounding).
    for (int y = 54; y <= 66; ++y)
      for (int x = 62; x <= 138; ++x) QCOMPARE(int(after.at<uchar>(y, x)), 255);
    // Not covered: further than 12 px from it.
    QCOMPARE(cv::countNonZero(after(cv::Rect(0, 0, 640, 47))), 0);
    QCOMPARE(cv::countNonZero(after(cv::Rect(0, 73, 640, 480 - 73)) != before(cv::Rect(0, 73, 640, 480 - 73))), 0);
    QVERIFY(fs::exists(w.DraftPath(w.current_sample())));  // autosaved draft after the stroke
    qInfo("brush stroke: %d moves painted and repainted in %.1f ms (%.2f ms per move); draft write %.1f ms",
          kMoves, stroke_ms, stroke_ms / kMoves, w.last_stroke_ms());

    // Per-stroke undo / redo.
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != before), 0);
    QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != after), 0);

    // Painting beyond the photo's border: the padded canvas changes, the photo crop not.
    const int m = canvas->model().margin();
    const cv::Mat padded_before = canvas->model().padded().clone();
    QTest::mousePress(canvas, Qt::LeftButton, {}, canvas->ImageToWidget({-30, 300}).toPoint());
    QTest::mouseRelease(canvas, Qt::LeftButton, {}, canvas->ImageToWidget({-30, 300}).toPoint());
    QCOMPARE(int(canvas->model().padded().at<uchar>(300 + m, -30 + m)), 255);
    QCOMPARE(int(padded_before.at<uchar>(300 + m, -30 + m)), 0);
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != after), 0);
    const cv::Mat draft = hoi::image::ReadMask(w.DraftPath(w.current_sample()));
    QCOMPARE(int(draft.at<uchar>(300 + m, -30 + m)), 255);

    // Save → a new mask version in the store with the stroke in it.
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    const auto v = w.store().LatestMask("box/s000", "object");
    QVERIFY(v.has_value());
    QCOMPARE(v->version, 1);
    QCOMPARE(v->annotator, std::string("alice"));
    const cv::Mat saved = hoi::gui::DecodeMask(v->png, "saved");
    QCOMPARE(saved.cols, 640);
    QCOMPARE(int(saved.at<uchar>(60, 100)), 255);
    QCOMPARE(int(saved.at<uchar>(20, 100)), 0);
    QVERIFY(!fs::exists(w.DraftPath(w.current_sample())));
  }

  void clickOnAKnownFaceTogglesTheRightPart() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("picker"));
    FilterWindow w(Options(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    w.ShowScreen(FilterWindow::kContacts);
    QCoreApplication::processEvents();
    hoi::gui::PartPicker* picker = w.picker();
    QVERIFY(picker->has_body());
    picker->view()->Refresh();
    // The head box is the first 6·4·4·2 = 192 faces of the humanoid. Project the centre of
    // its front face (z = −0.1 m, facing the default view) with the view's camera.
    const Eigen::Vector3d head_front = Eigen::Vector3d(0.0, -0.75, -0.1) + fx.cam_trans;
    const hoi::camera::PinholeCamera cam = picker->view()->Camera();
    const Eigen::Vector3d c = cam.cam_from_world_rotation * head_front + cam.cam_from_world_translation;
    const QPoint px(static_cast<int>(std::lround(cam.fx * c.x() / c.z() + cam.cx)),
                    static_cast<int>(std::lround(cam.fy * c.y() / c.z() + cam.cy)));
    const int face = picker->FaceAtPixel(px);
    QVERIFY2(face >= 0 && face < 192, qPrintable(QString("face %1 at (%2, %3)").arg(face).arg(px.x()).arg(px.y())));
    const int head = hoi::body::PartId("head");

    QTest::mouseMove(picker->view(), px);
    QCOMPARE(picker->hovered_part(), head);
    const double hover_ms = picker->last_hover_ms();
    QTest::mouseClick(picker->view(), Qt::LeftButton, {}, px);
    const double click_ms = picker->last_click_ms();
    auto c1 = w.store().LatestContactParts("box/s000");
    QVERIFY(c1.has_value());
    QCOMPARE(c1->part_ids, std::vector<int>{head});
    QCOMPARE(c1->part_map_version, std::string("hoikit-partmap/1:gui-test-humanoid"));
    QCOMPARE(c1->author.annotator, std::string("alice"));
    QCOMPARE(picker->list()->item(head)->checkState(), Qt::Checked);
    // The list is synced both ways: checking torso there saves it too.
    const int torso = hoi::body::PartId("torso");
    picker->list()->item(torso)->setCheckState(Qt::Checked);
    auto c2 = w.store().LatestContactParts("box/s000");
    QCOMPARE(c2->part_ids, (std::vector<int>{std::min(head, torso), std::max(head, torso)}));
    // A second click on the head toggles it off.
    QTest::mouseClick(picker->view(), Qt::LeftButton, {}, px);
    QCOMPARE(w.store().LatestContactParts("box/s000")->part_ids, std::vector<int>{torso});
    // Undo of the last decision restores the previous contact set.
    QTest::keyClick(&w, Qt::Key_U);
    QCOMPARE(w.store().LatestContactParts("box/s000")->part_ids, c2->part_ids);
    qInfo("picker: hover %.1f ms, click (pick, save, recolour, VTK render + face-id raster) %.1f ms; view render %.1f ms",
          hover_ms, click_ms, picker->view()->last_render_ms());
  }

  void leaseKeepsASecondAnnotatorOff() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("lease"));
    auto alice = std::make_unique<FilterWindow>(Options(fx, "alice"));
    QVERIFY(alice->OpenFirst());
    QCOMPARE(alice->current_sample(), QString("box/s000"));
    FilterWindow bob(Options(fx, "bob"));
    QVERIFY(bob.OpenFirst());
    QCOMPARE(bob.current_sample(), QString("box/s001"));  // s000 is alice's
    QVERIFY(!bob.queue()->Open("box/s000"));
    QCOMPARE(bob.current_sample(), QString("box/s001"));
    QCOMPARE(bob.store().ActiveLease("box/s000", "filter")->annotator, std::string("alice"));
    // Bob's decisions land on his own sample only.
    bob.ShowScreen(FilterWindow::kHuman);
    bob.Pass();
    QVERIFY(!bob.store().LatestDecision("box/s000", DecisionTarget::kHuman).has_value());
    QCOMPARE(bob.store().LatestDecision("box/s001", DecisionTarget::kHuman)->annotator, std::string("bob"));
    // An expired lease is reclaimable.
    {
      auto other = hoi::store::AnnotationStore::Open(fx.store);
      QVERIFY(other.TryClaim("box/s002", "filter", "carol", std::chrono::milliseconds(1)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    QVERIFY(bob.queue()->Open("box/s002"));
    // Closing alice's window releases her lease.
    alice.reset();
    QVERIFY(!bob.store().ActiveLease("box/s000", "filter").has_value());
    QVERIFY(bob.queue()->Open("box/s000"));
  }

  void templatesAndRemappedShortcuts() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("templates"));
    {
      FilterWindow w(Options(fx, "alice"));
      ShowAndWait(w);
      QVERIFY(w.OpenFirst());
      w.ShowScreen(FilterWindow::kTemplate);
      QCOMPARE(w.templates()->count(), 2);
      QVERIFY(!w.templates()->item(0)->icon().isNull());
      w.templates()->setCurrentRow(1);
      QTest::keyClick(&w, Qt::Key_A);
      const auto t = w.store().LatestTemplate("box/s000");
      QVERIFY(t.has_value());
      QVERIFY(QString::fromStdString(t->template_path).endsWith("tall.obj"));
      QCOMPARE(t->annotator, std::string("alice"));
      w.shortcuts()->SetKey("pass", QKeySequence(Qt::Key_F5));
    }
    {
      FilterWindow w(Options(fx, "alice"));  // a new window reads the remapped key
      ShowAndWait(w);
      QVERIFY(w.OpenFirst());
      QCOMPARE(w.shortcuts()->Key("pass"), QKeySequence(Qt::Key_F5));
      w.ShowScreen(FilterWindow::kHuman);
      QTest::keyClick(&w, Qt::Key_P);  // unbound now
      QVERIFY(!w.store().LatestDecision("box/s000", DecisionTarget::kHuman).has_value());
      QTest::keyClick(&w, Qt::Key_F5);
      QCOMPARE(w.store().LatestDecision("box/s000", DecisionTarget::kHuman)->decision, Decision::kPass);
      QTest::keyClick(&w, Qt::Key_F1);
      QVERIFY(w.shortcuts()->help_visible());
      QVERIFY(w.shortcuts()->HelpText().contains("F5"));
      w.shortcuts()->ResetAll();
    }
  }

  void screenshotsOfEveryScreen() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("screens"));
    const fs::path out = fs::path(HOI_BINARY_DIR) / "screenshots";
    fs::create_directories(out);
    FilterWindow w(Options(fx, "alice"));
    w.resize(1400, 900);
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    // Some content on the screens: a contact and a mask stroke.
    w.picker()->Toggle(hoi::body::PartId("left_upper_arm"));
    const char* names[] = {"filter_1_human", "filter_2_object", "filter_3_mask", "filter_4_template",
                           "filter_5_contacts"};
    for (int i = 0; i < 5; ++i) {
      w.ShowScreen(static_cast<FilterWindow::Screen>(i));
      QTest::qWait(50);
      const QImage shot = w.grab().toImage();
      const fs::path file = out / (std::string(names[i]) + ".png");
      QVERIFY(shot.save(QString::fromStdString(file.string())));
      QVERIFY2(GreyStdDev(shot) > 10, names[i]);
    }
    w.ShowScreen(FilterWindow::kHuman);
    QTest::keyClick(&w, Qt::Key_F1);
    QTest::qWait(50);
    QVERIFY(w.grab().toImage().save(QString::fromStdString((out / "filter_6_help.png").string())));
    qInfo("screenshots in %s", out.string().c_str());
  }
};

QTEST_MAIN(FilterAppTest)
#include "filter_app_test.moc"
