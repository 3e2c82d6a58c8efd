// QtTest tests of hoi-filter driving the real window on a store made by gui_fixture.
// Run under xvfb-run (see CMakeLists.txt).
#include <pwd.h>
#include <unistd.h>

#include <QDateTime>
#include <QFileDialog>
#include <QInputDialog>
#include <QPushButton>
#include <QScreen>
#include <QSettings>
#include <QStandardPaths>
#include <QTimer>
#include <QtTest/QtTest>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "filter_test_util.h"
#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/body/part_map.h"
#include "hoi/gui/app_main.h"
#include "hoi/gui/image_view.h"
#include "hoi/gui/sample_scene.h"
#include "hoi/image/image.h"
#include "hoi/store/sample_masks.h"

namespace fs = std::filesystem;
using hoi::filter::FilterOptions;
using hoi::filter::FilterWindow;
using hoi::gui_test::FilterOptionsFor;
using hoi::gui_test::GreyStdDev;
using hoi::gui_test::OpenFirstOn;
using hoi::gui_test::Present;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::Decision;
using hoi::store::DecisionTarget;

namespace {

// Opens the first sample (box/s000) and passes its human and object by key (P on each check).
void OpenFirstAndPassBoth(FilterWindow& w) {
  OpenFirstOn(w, FilterWindow::kHuman);
  QCOMPARE(w.current_sample(), QString("box/s000"));
  QTest::keyClick(&w, Qt::Key_P);
  w.ShowScreen(FilterWindow::kObject);
  QTest::keyClick(&w, Qt::Key_P);
}

// A brush stroke through the mask canvas's mouse events, image coordinates a → b.
void Stroke(hoi::gui::MaskCanvas* canvas, const cv::Point2d& a, const cv::Point2d& b, int moves = 8) {
  QTest::mousePress(canvas, Qt::LeftButton, {}, canvas->ImageToWidget(a).toPoint());
  for (int i = 1; i <= moves; ++i)
    QTest::mouseMove(canvas, canvas->ImageToWidget(a + (b - a) * (static_cast<double>(i) / moves)).toPoint());
  QTest::mouseRelease(canvas, Qt::LeftButton, {}, canvas->ImageToWidget(b).toPoint());
}

cv::Mat DecodeStored(const hoi::store::MaskVersion& v) {
  const cv::Mat grey = cv::imdecode(v.png, cv::IMREAD_GRAYSCALE);
  return grey.empty() ? grey : cv::Mat(grey > 127);
}

cv::Mat CurrentMask(hoi::store::AnnotationStore& st, const std::string& sample) {
  return hoi::store::LoadCurrentMask(st, sample, st.GetAssets(sample), "object");
}

// Seconds between an ISO 8601 UTC time and now.
double SecondsAgo(const std::string& iso) {
  QDateTime t = QDateTime::fromString(QString::fromStdString(iso), Qt::ISODateWithMs);
  if (!t.isValid()) t = QDateTime::fromString(QString::fromStdString(iso), Qt::ISODate);
  if (!t.isValid()) return 1e9;
  return std::abs(t.secsTo(QDateTime::currentDateTimeUtc()));
}

// A screenshot of the window into <build>/screenshots/<name>.png (for the walk through the app).
void SaveShot(QWidget& w, const std::string& name) {
  const fs::path out = fs::path(HOI_BINARY_DIR) / "screenshots";
  fs::create_directories(out);
  QTest::qWait(50);
  QVERIFY(w.grab().toImage().save(QString::fromStdString((out / (name + ".png")).string())));
}

}  // namespace

class FilterAppTest : public QObject {
  Q_OBJECT
 private slots:
  // A start from the desktop menu (no arguments): a file dialog asks for the store, then a
  // dialog for the name, pre-filled with the login name; cancelling either gives false.
  void startDialogsAskForStoreAndName() {
    const fs::path dir = TestRoot("start_dialogs");
    fs::create_directories(dir);
    const fs::path picked = dir / "picked.hoidb";
    std::ofstream(picked) << "";
    enum class Answer { kAccept, kCancelFile, kCancelName } answer = Answer::kAccept;
    QString prefilled;
    int file_dialogs = 0, name_dialogs = 0;
    QTimer answer_dialogs;
    answer_dialogs.setInterval(20);
    connect(&answer_dialogs, &QTimer::timeout, [&] {
      QWidget* modal = QApplication::activeModalWidget();
      if (auto* fd = qobject_cast<QFileDialog*>(modal)) {
        ++file_dialogs;
        QVERIFY(fd->nameFilters().join(";").contains("*.hoidb"));
        if (answer == Answer::kCancelFile) {
          fd->reject();
        } else {
          fd->selectFile(QString::fromStdString(picked.string()));
          static_cast<QDialog*>(fd)->accept();  // QFileDialog::accept is protected; virtual
        }
      } else if (auto* in = qobject_cast<QInputDialog*>(modal)) {
        ++name_dialogs;
        prefilled = in->textValue();
        if (answer == Answer::kCancelName) {
          in->reject();
        } else {
          in->setTextValue("  carol ");
          in->accept();
        }
      }
    });
    answer_dialogs.start();

    fs::path store;
    std::string annotator;
    QVERIFY(hoi::gui::AskForStartOptions("hoi-filter", store, annotator));
    QCOMPARE(fs::canonical(store), fs::canonical(picked));
    QCOMPARE(annotator, std::string("carol"));
    QCOMPARE(file_dialogs, 1);
    QCOMPARE(name_dialogs, 1);
    const passwd* pw = getpwuid(getuid());
    QVERIFY(pw != nullptr);
    QCOMPARE(prefilled, QString(pw->pw_name));

    // Given on the command line: no dialog at all.
    QVERIFY(hoi::gui::AskForStartOptions("hoi-filter", store, annotator));
    QCOMPARE(file_dialogs, 1);
    QCOMPARE(name_dialogs, 1);

    answer = Answer::kCancelFile;
    fs::path no_store;
    std::string no_name;
    QVERIFY(!hoi::gui::AskForStartOptions("hoi-filter", no_store, no_name));
    QVERIFY(no_store.empty());
    QCOMPARE(name_dialogs, 1);  // not asked after the store was cancelled

    answer = Answer::kCancelName;
    QVERIFY(!hoi::gui::AskForStartOptions("hoi-filter", store, no_name));
    QCOMPARE(name_dialogs, 2);
    QVERIFY(no_name.empty());
  }

  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  void decisionsAreRecordedWithAnnotatorAndTime() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("decisions"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kHuman);
    QCOMPARE(w.current_sample(), QString("box/s000"));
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
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QVERIFY(!w.store().LatestDecision("box/s000", DecisionTarget::kObject).has_value());
    QVERIFY(w.store().LatestDecision("box/s000", DecisionTarget::kHuman).has_value());
    QVERIFY(w.queue()->progress_text().contains("done 0 / 3"));
    // The audit log names the annotator.
    bool audited = false;
    for (const auto& e : w.store().AuditLog("box/s000"))
      if (e.actor.find("alice") != std::string::npos) audited = true;
    QVERIFY(audited);
  }

  // A sample is done when every step is (store::FilterStepsDone): decisions alone leave it
  // open; the contact picks do not move on (one click per part); the mask save that completes
  // it opens the next sample not done, on the human screen.
  void theWindowMovesOnWhenEveryStepIsDone() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("auto_advance"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstAndPassBoth(w);
    QCOMPARE(w.current_sample(), QString("box/s000"));
    QVERIFY(!w.queue()->state("box/s000").done);
    QVERIFY2(w.queue()->state("box/s000").status.contains("to do: mask, contacts"),
             qPrintable(w.queue()->state("box/s000").status));
    QVERIFY(w.queue()->progress_text().contains("done 0 / 3"));
    SaveShot(w, "filter_done_needs_mask_and_contacts");
    w.ShowScreen(FilterWindow::kContacts);
    QCoreApplication::processEvents();
    QVERIFY(w.picker()->has_body());
    w.picker()->Toggle(hoi::body::PartId("torso"));
    w.picker()->Toggle(hoi::body::PartId("head"));  // still here: parts are picked one by one
    QCOMPARE(w.current_sample(), QString("box/s000"));
    QCOMPARE(Present(w.store().LatestContactParts("box/s000")).part_ids.size(), size_t{2});
    QVERIFY(!w.queue()->state("box/s000").done);  // no mask version yet
    QVERIFY2(w.queue()->state("box/s000").status.contains("to do: mask"),
             qPrintable(w.queue()->state("box/s000").status));
    w.ShowScreen(FilterWindow::kMask);
    QCoreApplication::processEvents();
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);  // the imported mask, confirmed as version 1
    QCOMPARE(Present(w.store().LatestMask("box/s000", "object")).version, 1);
    QVERIFY(w.queue()->state("box/s000").done);
    QTRY_COMPARE(w.shown_sample(), QString("box/s001"));
    QCOMPARE(w.current_sample(), QString("box/s001"));
    QCOMPARE(w.tabs()->currentIndex(), int(FilterWindow::kHuman));
    QVERIFY2(w.last_status().contains("box/s000 has every step done: on to box/s001"), qPrintable(w.last_status()));
    QVERIFY(w.queue()->progress_text().contains("done 1 / 3"));
    SaveShot(w, "filter_done_moved_on");
    // A deleted object ends a sample at once (nothing of it is annotated further).
    w.ShowScreen(FilterWindow::kObject);
    QTest::keyClick(&w, Qt::Key_Delete);
    QTRY_COMPARE(w.shown_sample(), QString("box/s002"));
    QCOMPARE(w.tabs()->currentIndex(), int(FilterWindow::kHuman));
    // Changing a done sample again does not jump away from it.
    QVERIFY(w.queue()->Open("box/s000"));
    QTRY_COMPARE(w.shown_sample(), QString("box/s000"));
    w.ShowScreen(FilterWindow::kMask);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(Present(w.store().LatestMask("box/s000", "object")).version, 2);
    QCOMPARE(w.current_sample(), QString("box/s000"));
  }

  // The contact step is one key like the others: Return on the contact screen confirms the
  // ticked set (none ticked: "no contact", saved as an empty set), and goes on — to the next
  // sample not done when that completed the sample, else to this sample's first step not done.
  // A confirm of the set already saved by this annotator writes nothing new.
  void returnConfirmsTheContactSetAndMovesOn() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("contacts_confirm"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstAndPassBoth(w);
    w.ShowScreen(FilterWindow::kMask);
    QCoreApplication::processEvents();
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(w.current_sample(), QString("box/s000"));  // contacts still to do
    // Key 5 opens the contact screen, which takes the keys; nothing ticked: Return is "no contact".
    QTest::keyClick(&w, Qt::Key_5);
    QCOMPARE(w.tabs()->currentIndex(), int(FilterWindow::kContacts));
    QVERIFY(w.picker()->Selected().empty());
    QWidget* focus = QApplication::focusWidget();
    QVERIFY(focus != nullptr && w.tabs()->currentWidget()->isAncestorOf(focus));
    QTest::keyClick(focus, Qt::Key_Return);
    const auto none = w.store().LatestAnnotatedContactParts("box/s000");
    QVERIFY(none.has_value());
    QVERIFY(none->part_ids.empty());
    QCOMPARE(none->author.annotator, std::string("alice"));
    QVERIFY(w.queue()->state("box/s000").done);
    QTRY_COMPARE(w.shown_sample(), QString("box/s001"));
    QCOMPARE(w.tabs()->currentIndex(), int(FilterWindow::kHuman));
    QVERIFY2(w.last_status().contains("no contact confirmed for box/s000"), qPrintable(w.last_status()));

    // box/s001: two parts ticked (each click saves), Return confirms without a new record and,
    // the human and object being undecided, goes to the human screen of the same sample.
    QTest::keyClick(&w, Qt::Key_5);
    w.picker()->Toggle(hoi::body::PartId("torso"));
    w.picker()->Toggle(hoi::body::PartId("head"));
    const std::size_t records = w.store().ContactHistory("box/s001").size();
    QCOMPARE(records, std::size_t{2});
    QTest::keyClick(QApplication::focusWidget(), Qt::Key_Return);
    QCOMPARE(w.store().ContactHistory("box/s001").size(), records);
    QCOMPARE(w.current_sample(), QString("box/s001"));
    QCOMPARE(w.tabs()->currentIndex(), int(FilterWindow::kHuman));
    QVERIFY2(w.last_status().contains("the human is not decided yet"), qPrintable(w.last_status()));
    // The button does the same as the key (here: the mask of a decided sample is next).
    QTest::keyClick(&w, Qt::Key_P);
    w.ShowScreen(FilterWindow::kObject);
    QTest::keyClick(&w, Qt::Key_P);
    w.ShowScreen(FilterWindow::kContacts);
    QCoreApplication::processEvents();
    auto* confirm = w.findChild<QPushButton*>("confirm_contacts");
    QVERIFY(confirm != nullptr);
    confirm->click();
    QCOMPARE(w.tabs()->currentIndex(), int(FilterWindow::kMask));
    QCOMPARE(w.current_sample(), QString("box/s001"));
    // Return elsewhere (the mask screen) confirms nothing.
    w.mask_canvas()->setFocus();
    QTest::keyClick(w.mask_canvas(), Qt::Key_Return);
    QCOMPARE(w.store().ContactHistory("box/s001").size(), records);
  }

  // Undo writes a revocation; the decision label keeps it in the history, struck through, with
  // who revoked it and when.
  void undoneDecisionsStayInTheShownHistory() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("history"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kHuman);
    QTest::keyClick(&w, Qt::Key_Delete);  // ends the sample: the window moves on
    QTRY_COMPARE(w.shown_sample(), QString("box/s001"));
    QVERIFY(w.queue()->Open("box/s000"));
    QTRY_COMPARE(w.shown_sample(), QString("box/s000"));
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the delete
    QVERIFY(!w.store().LatestDecision("box/s000", DecisionTarget::kHuman).has_value());
    QTest::keyClick(&w, Qt::Key_P);
    const auto all = w.store().DecisionHistory("box/s000", DecisionTarget::kHuman, true);
    QCOMPARE(all.size(), size_t{2});
    QCOMPARE(all[0].decision, Decision::kDelete);
    QCOMPARE(all[0].revoked_by, std::string("alice"));
    const QString label = w.human_decision_label()->text();
    QVERIFY2(label.contains("<s>delete by alice at " + QString::fromStdString(all[0].created_at) +
                            "</s> revoked by alice at " + QString::fromStdString(all[0].revoked_at)),
             qPrintable(label));
    QVERIFY2(label.contains("pass by alice at " + QString::fromStdString(all[1].created_at)), qPrintable(label));
    QVERIFY(label.indexOf("pass by alice") < label.indexOf("<s>delete"));  // newest first
    SaveShot(w, "filter_history_with_undo");
    bool audited = false;
    for (const auto& e : w.store().AuditLog("box/s000")) audited |= e.action == "revoke_decision";
    QVERIFY(audited);
  }

  void brushStrokeChangesTheMaskPixelsItCovers() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("brush"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kMask);
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    canvas->SetBrushRadius(10);
    const cv::Mat before = canvas->model().MaskInImage();
    // A horizontal stroke in the background (top-left, away from human and object).
    const cv::Point2d a(60, 60), b(140, 60);
    QCOMPARE(cv::countNonZero(before(cv::Rect(40, 40, 130, 40))), 0);
    // What the screen shows (the X server's pixels, so only the repainted dirty rectangles
    // count), at the stroke's middle and well away from it.
    auto on_screen = [&](const cv::Point2d& image_px) {
      QCoreApplication::processEvents();
      const QPoint wp = canvas->ImageToWidget(image_px).toPoint();
      const QImage shot = canvas->screen()->grabWindow(canvas->winId(), wp.x(), wp.y(), 1, 1).toImage();
      return shot.pixelColor(0, 0);
    };
    const QColor mid_before = on_screen({100, 60}), away_before = on_screen({100, 200});
    Stroke(canvas, a, b, 20);
    const QColor mid_after = on_screen({100, 60}), away_after = on_screen({100, 200});
    // The overlay tint (255, 40, 160) at 50 %: red up, green down.
    QVERIFY2(mid_after.red() > mid_before.red() + 40 && mid_after.green() < mid_before.green() - 20,
             qPrintable(QString("screen pixel %1 -> %2").arg(mid_before.name(), mid_after.name())));
    QCOMPARE(away_after, away_before);
    const cv::Mat after = canvas->model().MaskInImage();
    // Covered: within 8 px of the segment (radius 10, less the widget-pixel rounding).
    for (int y = 54; y <= 66; ++y)
      for (int x = 62; x <= 138; ++x) QCOMPARE(int(after.at<uchar>(y, x)), 255);
    // Not covered: further than 12 px from it.
    QCOMPARE(cv::countNonZero(after(cv::Rect(0, 0, 640, 47))), 0);
    QCOMPARE(cv::countNonZero(after(cv::Rect(0, 73, 640, 480 - 73)) != before(cv::Rect(0, 73, 640, 480 - 73))), 0);
    QVERIFY(fs::exists(w.DraftPath(w.current_sample())));  // autosaved draft after the stroke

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
    const cv::Mat saved = CurrentMask(w.store(), "box/s000");
    QCOMPARE(saved.cols, 640);
    QCOMPARE(int(saved.at<uchar>(60, 100)), 255);
    QCOMPARE(int(saved.at<uchar>(20, 100)), 0);
    QVERIFY(!fs::exists(w.DraftPath(w.current_sample())));
  }

  void clickOnAKnownFaceTogglesTheRightPart() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("picker"));
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kContacts);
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
    QTest::mouseClick(picker->view(), Qt::LeftButton, {}, px);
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
    QVERIFY(c2.has_value());
    QCOMPARE(c2->part_ids, (std::vector<int>{std::min(head, torso), std::max(head, torso)}));
    // A second click on the head toggles it off.
    QTest::mouseClick(picker->view(), Qt::LeftButton, {}, px);
    QCOMPARE(Present(w.store().LatestContactParts("box/s000")).part_ids, std::vector<int>{torso});
    // Undo of the last decision restores the previous contact set.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QCOMPARE(Present(w.store().LatestContactParts("box/s000")).part_ids, c2->part_ids);
    // Orbiting to the back picks the head's back side at that pixel (face ids follow the camera).
    hoi::gui::Orbit back = picker->view()->orbit();
    back.yaw += M_PI;
    picker->view()->SetOrbit(back);
    const int back_face = picker->FaceAtPixel(px);
    QVERIFY2(back_face >= 0 && back_face < 192 && back_face != face,
             qPrintable(QString("front face %1, back face %2").arg(face).arg(back_face)));
    QCOMPARE(picker->PartAtPixel(px), head);
  }

  void paintBeyondTheBorderSurvivesSaveAndReopen() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("canvas"));
    const std::string s0 = "box/s000";
    cv::Mat saved_padded, in_photo;
    {
      FilterWindow w(FilterOptionsFor(fx, "alice"));
      OpenFirstOn(w, FilterWindow::kMask);
      QCOMPARE(w.current_sample(), QString::fromStdString(s0));
      hoi::gui::MaskCanvas* canvas = w.mask_canvas();
      canvas->SetBrushRadius(8);
      const int m = canvas->model().margin();
      QCOMPARE(m, 64);
      // A stroke from inside the photo across its right border, and one beyond the left border.
      Stroke(canvas, {600, 200}, {675, 200});
      Stroke(canvas, {-40, 300}, {-20, 300});
      QCOMPARE(int(canvas->model().padded().at<uchar>(200 + m, 665 + m)), 255);
      QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
      const auto v = w.store().LatestMask(s0, "object");
      QVERIFY(v.has_value());
      QCOMPARE(v->version, 1);
      QCOMPARE(v->annotator, std::string("alice"));
      // The stored version is the whole canvas with its offset.
      QCOMPARE(v->offset_x, -m);
      QCOMPARE(v->offset_y, -m);
      const cv::Mat stored = DecodeStored(*v);
      QCOMPARE(stored.cols, 640 + 2 * m);
      QCOMPARE(stored.rows, 480 + 2 * m);
      const int ox = -v->offset_x, oy = -v->offset_y;            // canvas pixel of image pixel (0, 0)
      QCOMPARE(int(stored.at<uchar>(200 + oy, 665 + ox)), 255);  // beyond the right border
      QCOMPARE(int(stored.at<uchar>(200 + oy, 645 + ox)), 255);
      QCOMPARE(int(stored.at<uchar>(300 + oy, -30 + ox)), 255);  // beyond the left border
      QCOMPARE(int(stored.at<uchar>(100 + oy, -30 + ox)), 0);    // margin nobody painted
      QCOMPARE(int(stored.at<uchar>(200 + oy, 695 + ox)), 0);    // past the stroke's end
      // LoadCurrentMask (what the CLIs use) is exactly the in-photo part of the canvas.
      const cv::Mat cropped = CurrentMask(w.store(), s0);
      QCOMPARE(cropped.cols, 640);
      QCOMPARE(cropped.rows, 480);
      QCOMPARE(cv::countNonZero(cropped != stored(cv::Rect(ox, oy, 640, 480))), 0);
      QCOMPARE(cv::countNonZero(cropped != canvas->model().MaskInImage()), 0);
      QCOMPARE(int(cropped.at<uchar>(200, 630)), 255);  // the stroke's in-photo part
      const auto full = hoi::store::LoadCurrentMaskCanvas(w.store(), s0, w.store().GetAssets(s0), "object");
      QCOMPARE(full.version, 1);
      QCOMPARE(cv::countNonZero(full.mask != stored), 0);
      QVERIFY(!fs::exists(w.DraftPath(w.current_sample())));
      saved_padded = canvas->model().padded().clone();
      in_photo = cropped.clone();
    }
    // Reopening the sample shows the saved canvas, also beyond the border.
    {
      FilterWindow w(FilterOptionsFor(fx, "alice"));
      ShowAndWait(w);
      QVERIFY(w.OpenFirst());
      QCOMPARE(w.current_sample(), QString::fromStdString(s0));
      const hoi::gui::MaskEditModel& model = w.mask_canvas()->model();
      QCOMPARE(model.margin(), 64);
      QCOMPARE(cv::countNonZero(model.padded() != saved_padded), 0);
      QCOMPARE(int(model.padded().at<uchar>(200 + 64, 665 + 64)), 255);
      QCOMPARE(int(model.padded().at<uchar>(300 + 64, -30 + 64)), 255);
      QCOMPARE(cv::countNonZero(model.MaskInImage() != in_photo), 0);
      QVERIFY(!model.modified());
    }
    // A window with a smaller margin grows it to hold the saved canvas.
    {
      FilterOptions o = FilterOptionsFor(fx, "alice");
      o.mask_margin = 16;
      FilterWindow w(o);
      ShowAndWait(w);
      QVERIFY(w.OpenFirst());
      const hoi::gui::MaskEditModel& model = w.mask_canvas()->model();
      QCOMPARE(model.margin(), 64);
      QCOMPARE(int(model.padded().at<uchar>(200 + 64, 665 + 64)), 255);
      // A sample without an edited version gets the requested margin.
      QVERIFY(w.queue()->Open("box/s001"));
      QCOMPARE(w.mask_canvas()->model().margin(), 16);
    }
  }

  void aWideCanvasIsSavedWithinWhatTheStoreAccepts() {
    // A margin wider than the photo: the saved canvas stops one photo width/height beyond each
    // border (the store's limit); paint further out is not part of the version.
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("wide_canvas"), 1);
    FilterOptions o = FilterOptionsFor(fx, "alice");
    o.mask_margin = 700;
    FilterWindow w(o);
    OpenFirstOn(w, FilterWindow::kMask);
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    QCOMPARE(canvas->model().margin(), 700);
    canvas->SetBrushRadius(12);
    Stroke(canvas, {-600, 100}, {-600, 100});  // within one width of the border
    Stroke(canvas, {-690, 700}, {-690, 700});  // x −702…−678: all beyond one width (−640)
    QCOMPARE(int(canvas->model().padded().at<uchar>(700 + 700, -690 + 700)), 255);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    const auto v = w.store().LatestMask("box/s000", "object");
    QVERIFY2(v.has_value(), qPrintable(w.last_status()));
    QCOMPARE(v->offset_x, -640);
    QCOMPARE(v->offset_y, -480);
    const cv::Mat stored = DecodeStored(*v);
    QCOMPARE(stored.cols, 3 * 640);
    QCOMPARE(stored.rows, 3 * 480);
    QCOMPARE(int(stored.at<uchar>(100 + 480, -600 + 640)), 255);
    QCOMPARE(cv::countNonZero(stored.col(0)), 0);  // nothing of the far dab
    QVERIFY(w.last_status().contains("saved"));
  }

  void undoCoversMaskSavesAndTemplatesInOrder() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("undo"));
    const std::string s0 = "box/s000";
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    QCOMPARE(w.current_sample(), QString::fromStdString(s0));
    const cv::Mat imported = CurrentMask(w.store(), s0);
    QCOMPARE(int(imported.at<uchar>(60, 100)), 0);
    // In this order: a decision, mask versions 1 and 2, two template assignments.
    w.ShowScreen(FilterWindow::kHuman);
    QTest::keyClick(&w, Qt::Key_P);
    QVERIFY(w.store().LatestDecision(s0, DecisionTarget::kHuman).has_value());
    w.ShowScreen(FilterWindow::kMask);
    QCoreApplication::processEvents();
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    canvas->SetBrushRadius(8);
    Stroke(canvas, {60, 60}, {140, 60});
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).version, 1);
    Stroke(canvas, {60, 120}, {140, 120});
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).version, 2);
    QCOMPARE(int(CurrentMask(w.store(), s0).at<uchar>(120, 100)), 255);
    w.ShowScreen(FilterWindow::kTemplate);
    QCOMPARE(w.templates()->count(), 2);
    w.templates()->setCurrentRow(0);
    QTest::keyClick(&w, Qt::Key_T, Qt::ControlModifier);  // assign template
    w.templates()->setCurrentRow(1);
    QTest::keyClick(&w, Qt::Key_T, Qt::ControlModifier);  // assign template
    QVERIFY(QString::fromStdString(Present(w.store().LatestTemplate(s0)).template_path).endsWith("tall.obj"));

    // Undo, newest first: the second template → the first one is current again.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QVERIFY(QString::fromStdString(Present(w.store().LatestTemplate(s0)).template_path).endsWith("cube.obj"));
    QVERIFY2(w.last_status().contains("undone") && w.last_status().contains("tall.obj") &&
                 w.last_status().contains("now") && w.last_status().contains("cube.obj"),
             qPrintable(w.last_status()));
    // The first template → none.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QVERIFY(!w.store().LatestTemplate(s0).has_value());
    QVERIFY2(w.last_status().contains("template") && w.last_status().contains("none"), qPrintable(w.last_status()));
    // Mask version 2 → version 1 is current again, in the store and in the editor.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).version, 1);
    QCOMPARE(w.store().MaskHistory(s0, "object").size(), size_t{1});
    QVERIFY2(w.last_status().contains("mask version 2") && w.last_status().contains("now version 1"),
             qPrintable(w.last_status()));
    QCOMPARE(int(CurrentMask(w.store(), s0).at<uchar>(120, 100)), 0);
    QCOMPARE(int(CurrentMask(w.store(), s0).at<uchar>(60, 100)), 255);
    QCOMPARE(int(canvas->model().MaskInImage().at<uchar>(120, 100)), 0);
    QCOMPARE(int(canvas->model().MaskInImage().at<uchar>(60, 100)), 255);
    // Mask version 1 → no edited version: the imported mask is current.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QVERIFY(!w.store().LatestMask(s0, "object").has_value());
    QVERIFY2(w.last_status().contains("mask version 1") && w.last_status().contains("imported"),
             qPrintable(w.last_status()));
    QCOMPARE(cv::countNonZero(CurrentMask(w.store(), s0) != imported), 0);
    QCOMPARE(cv::countNonZero(canvas->model().MaskInImage() != imported), 0);
    // Then the decision, and nothing more.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QVERIFY(!w.store().LatestDecision(s0, DecisionTarget::kHuman).has_value());
    QVERIFY2(w.last_status().contains("human decision pass") && w.last_status().contains("now undecided"),
             qPrintable(w.last_status()));
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QCOMPARE(w.last_status(), QString("nothing to undo"));
    // Version numbers are never reused: the next save is version 3.
    Stroke(canvas, {60, 60}, {140, 60});
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).version, 3);
  }

  void undoLeavesAnotherAnnotatorsLaterDecisions() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("undo_other"));
    const std::string s0 = "box/s000";
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    OpenFirstOn(w, FilterWindow::kHuman);
    QTest::keyClick(&w, Qt::Key_P);
    w.ShowScreen(FilterWindow::kMask);
    QCoreApplication::processEvents();
    Stroke(w.mask_canvas(), {60, 60}, {140, 60});
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).version, 1);
    // Another tool writes mask version 2 and a human decision (e.g. after alice's lease ended).
    {
      auto other = hoi::store::AnnotationStore::Open(fx.store);
      const auto v1 = other.LatestMask(s0, "object");
      QVERIFY(v1.has_value());
      other.AddMaskVersion(s0, "object", v1->png, "bob", v1->offset_x, v1->offset_y);
      other.SetDecision(s0, DecisionTarget::kHuman, Decision::kDelete, "bob");
    }
    // Alice's undo leaves bob's later records alone and says so.
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).version, 2);
    QCOMPARE(Present(w.store().LatestMask(s0, "object")).annotator, std::string("bob"));
    QVERIFY2(w.last_status().contains("cannot undo"), qPrintable(w.last_status()));
    QTest::keyClick(&w, Qt::Key_U, Qt::ControlModifier);  // undo the last decision
    QCOMPARE(Present(w.store().LatestDecision(s0, DecisionTarget::kHuman)).annotator, std::string("bob"));
    QCOMPARE(Present(w.store().LatestDecision(s0, DecisionTarget::kHuman)).decision, Decision::kDelete);
    QVERIFY2(w.last_status().contains("cannot undo"), qPrintable(w.last_status()));
  }

  void leaseKeepsASecondAnnotatorOff() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("lease"));
    auto alice = std::make_unique<FilterWindow>(FilterOptionsFor(fx, "alice"));
    QVERIFY(alice->OpenFirst());
    QCOMPARE(alice->current_sample(), QString("box/s000"));
    FilterWindow bob(FilterOptionsFor(fx, "bob"));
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
      FilterWindow w(FilterOptionsFor(fx, "alice"));
      OpenFirstOn(w, FilterWindow::kTemplate);
      QCOMPARE(w.templates()->count(), 2);
      QVERIFY(!w.templates()->item(0)->icon().isNull());
      w.templates()->setCurrentRow(1);
      QTest::keyClick(&w, Qt::Key_T, Qt::ControlModifier);  // assign template
      const auto t = w.store().LatestTemplate("box/s000");
      QVERIFY(t.has_value());
      QVERIFY(QString::fromStdString(t->template_path).endsWith("tall.obj"));
      QCOMPARE(t->annotator, std::string("alice"));
      w.shortcuts()->SetKey("pass", QKeySequence(Qt::Key_F5));
    }
    {
      FilterWindow w(FilterOptionsFor(fx, "alice"));  // a new window reads the remapped key
      ShowAndWait(w);
      QVERIFY(w.OpenFirst());
      QCOMPARE(w.shortcuts()->Key("pass"), QKeySequence(Qt::Key_F5));
      w.ShowScreen(FilterWindow::kHuman);
      QTest::keyClick(&w, Qt::Key_P);  // unbound now
      QVERIFY(!w.store().LatestDecision("box/s000", DecisionTarget::kHuman).has_value());
      QTest::keyClick(&w, Qt::Key_F5);
      QCOMPARE(Present(w.store().LatestDecision("box/s000", DecisionTarget::kHuman)).decision, Decision::kPass);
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
    FilterWindow w(FilterOptionsFor(fx, "alice"));
    w.resize(1400, 900);
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    // Some content on the screens: a contact, a template, and a mask stroke across the photo's
    // right border (the canvas beyond the border shows in the mask screenshot).
    w.picker()->Toggle(hoi::body::PartId("left_upper_arm"));
    w.ShowScreen(FilterWindow::kMask);
    QTest::qWait(50);
    w.mask_canvas()->SetBrushRadius(14);
    Stroke(w.mask_canvas(), {560, 80}, {690, 120});
    w.ShowScreen(FilterWindow::kTemplate);
    w.templates()->setCurrentRow(0);
    QTest::keyClick(&w, Qt::Key_T, Qt::ControlModifier);  // assign template
    const char* names[] = {"filter_1_human", "filter_2_object", "filter_3_mask", "filter_4_template",
                           "filter_5_contacts"};
    for (int i = 0; i < 5; ++i) {
      w.ShowScreen(static_cast<FilterWindow::Screen>(i));
      QTest::qWait(50);
      const QImage shot = w.grab().toImage();
      const fs::path file = out / (std::string(names[i]) + ".png");
      QVERIFY(shot.save(QString::fromStdString(file.string())));
      QVERIFY2(GreyStdDev(shot) > 10, names[i]);
      // Every picture on the screen itself shows content, not only the window around it.
      QWidget* page = w.tabs()->currentWidget();
      QList<QWidget*> pictures;
      for (auto* v : page->findChildren<hoi::gui::ImageView*>()) pictures << v;
      for (auto* v : page->findChildren<hoi::gui::MaskCanvas*>()) pictures << v;
      for (auto* v : page->findChildren<hoi::gui::OrbitView*>()) pictures << v;
      if (i == FilterWindow::kTemplate) pictures << w.templates()->viewport();
      QVERIFY2(!pictures.isEmpty(), names[i]);
      for (QWidget* p : pictures) {
        const double sd = GreyStdDev(p->grab().toImage());
        QVERIFY2(sd > 8,
                 qPrintable(QString("%1: %2 grey std dev %3").arg(names[i], p->metaObject()->className()).arg(sd)));
      }
    }
    w.ShowScreen(FilterWindow::kHuman);
    QTest::keyClick(&w, Qt::Key_F1);
    QTest::qWait(50);
    QVERIFY(w.shortcuts()->help_visible());
    const QImage help = w.grab().toImage();
    QVERIFY(help.save(QString::fromStdString((out / "filter_6_help.png").string())));
    QVERIFY(GreyStdDev(help) > 10);
    qInfo("screenshots in %s", out.string().c_str());
  }
};

QTEST_MAIN(FilterAppTest)
#include "filter_app_test.moc"
