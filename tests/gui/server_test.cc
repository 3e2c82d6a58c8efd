// QtTest of hoi-align and hoi-filter on a PostgreSQL store whose server stalls: the real windows
// on a database of a throw-away cluster (scripts/postgres-test-cluster.sh); the whole server is
// stopped (SIGSTOP: it neither answers nor refuses, as a hung machine or a dropped network) while
// a pose or a painted mask is in progress. Run under xvfb-run (see CMakeLists.txt).
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "align_window.h"
#include "filter_test_util.h"
#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/store/store_copy.h"
#include "hoi/testing/postgres.h"

namespace fs = std::filesystem;
using hoi::align::AlignOptions;
using hoi::align::AlignWindow;
using hoi::filter::FilterOptions;
using hoi::filter::FilterWindow;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::Decision;
using hoi::store::DecisionTarget;

namespace {

// The whole server stopped while the object lives.
struct StalledServer : hoi::testing::StalledProcesses {
  StalledServer() : StalledProcesses(hoi::testing::ServerProcesses()) {}
};

// The fixture's `n` samples copied onto a new database of the test cluster, the windows' limits
// shortened through the URL: 1 s per statement (so 3 s for an answer), 2 s to connect.
// `filtered`: both decisions passed by "filterer" first (what hoi-align's queue lists).
struct ServerStore {
  hoi::gui_test::GuiFixture fx;
  std::string db, url;
};
ServerStore MakeServerStore(const char* root, bool filtered) {
  auto& cluster = hoi::testing::PostgresCluster::Get();
  ServerStore out{hoi::gui_test::MakeGuiFixture(TestRoot(root), 2), cluster.CreateDatabase(), ""};
  out.url = cluster.SocketUrl(out.db) + "&statement_timeout_ms=1000&connect_timeout=2";
  auto file = hoi::store::AnnotationStore::Open(out.fx.store);
  for (const std::string& s : out.fx.samples) {
    if (!filtered) break;
    file.SetDecision(s, DecisionTarget::kHuman, Decision::kPass, "filterer");
    file.SetDecision(s, DecisionTarget::kObject, Decision::kPass, "filterer");
  }
  auto server = hoi::store::AnnotationStore::Open(out.url, {.create = true});
  hoi::store::CopyStore(file, server);
  return out;
}

AlignOptions AlignOn(const ServerStore& s) {
  AlignOptions o;
  o.store = s.url;
  o.annotator = "alice";
  o.part_map = s.fx.part_map;
  o.novel_view_size = 160;
  return o;
}

bool SamePose(const hoi::geometry::Sim3& a, const hoi::geometry::Sim3& b) {
  return (a.translation - b.translation).norm() < 1e-12 && (a.rotation - b.rotation).norm() < 1e-12 &&
         std::abs(a.scale - b.scale) < 1e-12;
}

}  // namespace

class ServerTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
    // A server store's drafts live in this machine's state folder: the test's own.
    setenv("XDG_STATE_HOME", (TestRoot("align_server") / "state").c_str(), 1);
  }

  // Save while the server is stalled: within a few seconds the status bar says the pose was
  // not saved, naming the server and that it did not answer; the pose stays in the window and
  // in the autosave draft, and the window goes on; once the server answers, Save stores it.
  void saveWhileTheServerStallsKeepsThePoseAndSavesOnceItAnswers() {
    auto& cluster = hoi::testing::PostgresCluster::Get();
    if (!cluster.available()) QSKIP(qPrintable("PostgreSQL: " + QString::fromStdString(cluster.skip_reason())));
    const ServerStore server = MakeServerStore("align_server", true);
    const std::string& db = server.db;
    const AlignOptions o = AlignOn(server);
    AlignWindow w(o);
    ShowAndWait(w);
    QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
    QVERIFY(w.queue()->Open("box/s000"));
    QCOMPARE(w.current_sample(), QString("box/s000"));
    hoi::geometry::Sim3 moved = w.pose();
    moved.translation += Eigen::Vector3d(0.03, -0.02, 0.01);
    w.SetPose(moved);
    const fs::path draft = w.DraftPath("box/s000");
    QVERIFY(draft.string().find((TestRoot("align_server") / "state").string()) == 0);

    {
      StalledServer stalled;
      QVERIFY(stalled.size() >= 2);  // the postmaster and its sessions
      QElapsedTimer timer;
      timer.start();
      QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
      const qint64 ms = timer.elapsed();
      qInfo("save with the server stalled: the message after %lld ms", static_cast<long long>(ms));
      QVERIFY2(ms < 6000, qPrintable(QString("the save took %1 ms").arg(ms)));
      const QString status = w.last_status();
      QVERIFY2(status.startsWith("not saved"), qPrintable(status));
      QVERIFY2(status.contains(QString::fromStdString("store postgresql:///" + db)), qPrintable(status));
      QVERIFY2(status.contains("did not answer within 3000 ms"), qPrintable(status));
      // The pose in progress stays, in the window and in the draft.
      QVERIFY(SamePose(w.pose(), moved));
      QVERIFY(fs::exists(draft));
      QVERIFY(SamePose(hoi::store::Sim3FromJson(hoi::ReadJsonFile(draft).at("object_from_canonical"), draft.string()),
                       moved));
      // The window goes on: its event loop runs, and an edit is taken at once.
      bool ticked = false;
      QTimer::singleShot(0, &w, [&] { ticked = true; });
      QTRY_VERIFY_WITH_TIMEOUT(ticked, 1000);
      hoi::geometry::Sim3 again = moved;
      again.translation.x() += 0.01;
      timer.restart();
      w.SetPose(again);
      QVERIFY(timer.elapsed() < 1000);
      moved = again;
    }  // the server answers again
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QVERIFY2(w.last_status().startsWith("saved box/s000 fine pose"), qPrintable(w.last_status()));
    QVERIFY(!fs::exists(draft));
    auto check = hoi::store::AnnotationStore::Open(cluster.SocketUrl(db));
    const auto saved = check.LatestPose("box/s000", hoi::store::kStageFine);
    QVERIFY(saved.has_value());
    QVERIFY(SamePose(saved->object_from_canonical, moved));
    QCOMPARE(saved->author.annotator, std::string("alice"));
    QCOMPARE(check.PoseHistory("box/s000", hoi::store::kStageFine).size(), size_t(1));  // saved once
  }

  // While the server stalls, the steps the queue takes by itself (its refresh timer, here every
  // 100 ms) fail once, within the reply timeout, and then hold back (10 s) instead of freezing
  // the window on every tick: over 8 s the queue reports one failure and the event loop keeps
  // running; the annotator's own move goes to the store at once, and succeeds once it answers.
  void queueTimersBackOffWhileTheServerStalls() {
    auto& cluster = hoi::testing::PostgresCluster::Get();
    if (!cluster.available()) QSKIP(qPrintable("PostgreSQL: " + QString::fromStdString(cluster.skip_reason())));
    const ServerStore server = MakeServerStore("align_server_backoff", true);
    const AlignOptions o = AlignOn(server);
    AlignWindow w(o);
    ShowAndWait(w);
    QTRY_VERIFY_WITH_TIMEOUT(!w.scoring_pending(), 60000);
    QVERIFY(w.queue()->Open("box/s000"));
    QStringList failures;
    connect(w.queue(), &hoi::gui::SampleQueue::message, &w, [&](const QString& m) {
      if (m.startsWith("the queue could not reach the store")) failures << m;
    });
    int ticks = 0;
    QTimer ticker;
    connect(&ticker, &QTimer::timeout, &w, [&] { ++ticks; });
    ticker.start(50);
    {
      StalledServer stalled;
      QVERIFY(stalled.size() >= 2);
      w.queue()->SetRefreshInterval(std::chrono::milliseconds(100));
      QTest::qWait(8000);
      w.queue()->SetRefreshInterval(std::chrono::seconds(0));
      qInfo("8 s of a stalled server: %lld queue failure(s), %d of 160 ticks of a 50 ms timer",
            static_cast<long long>(failures.size()), ticks);
      QCOMPARE(failures.size(), qsizetype(1));
      QVERIFY2(failures[0].contains("did not answer within 3000 ms"), qPrintable(failures[0]));
      QVERIFY2(failures[0].contains("tries again by itself in 10 s"), qPrintable(failures[0]));
      QVERIFY(w.queue()->unattended_backoff().count() > 0);
      QVERIFY2(ticks >= 60, qPrintable(QString("the event loop ran %1 ticks of 160").arg(ticks)));
    }  // the server answers again
    // The annotator's own move is not held back by the pause.
    QVERIFY(w.queue()->unattended_backoff().count() > 0);
    QVERIFY(w.queue()->Open("box/s001"));
    QCOMPARE(w.current_sample(), QString("box/s001"));
  }

  // hoi-filter while the server stalls: a mask painted and saved, and a decision, fail within
  // the reply timeout naming the server; the painted mask stays in the editor and its draft, no
  // decision is recorded, the window goes on; once the server answers both are saved, once.
  void filterSavesWhileTheServerStallsKeepTheMaskAndSaveOnceItAnswers() {
    auto& cluster = hoi::testing::PostgresCluster::Get();
    if (!cluster.available()) QSKIP(qPrintable("PostgreSQL: " + QString::fromStdString(cluster.skip_reason())));
    const ServerStore server = MakeServerStore("filter_server", false);
    const std::string& db = server.db;
    FilterOptions o = hoi::gui_test::FilterOptionsFor(server.fx, "alice", 160);
    o.store = server.url;
    FilterWindow w(o);
    ShowAndWait(w);
    QVERIFY(w.OpenFirst());
    const QString sample = w.current_sample();
    w.ShowScreen(FilterWindow::kMask);
    QCoreApplication::processEvents();
    hoi::gui::MaskCanvas* canvas = w.mask_canvas();
    canvas->SetBrushRadius(10);
    const cv::Point2d a(60, 60), b(140, 60);  // background, away from human and object
    QTest::mousePress(canvas, Qt::LeftButton, {}, canvas->ImageToWidget(a).toPoint());
    for (int i = 1; i <= 8; ++i) {
      QTest::mouseMove(canvas, canvas->ImageToWidget(a + (b - a) * (i / 8.0)).toPoint());
    }
    QTest::mouseRelease(canvas, Qt::LeftButton, {}, canvas->ImageToWidget(b).toPoint());
    QCOMPARE(int(canvas->model().MaskInImage().at<uchar>(60, 100)), 255);
    const fs::path draft = w.DraftPath(sample);
    QVERIFY(draft.string().find((TestRoot("align_server") / "state").string()) == 0);  // the test's state folder
    {
      StalledServer stalled;
      QVERIFY(stalled.size() >= 2);
      QElapsedTimer timer;
      timer.start();
      QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
      qInfo("mask save with the server stalled: the message after %lld ms", static_cast<long long>(timer.elapsed()));
      QVERIFY(timer.elapsed() < 6000);
      QVERIFY2(w.last_status().startsWith("mask not saved"), qPrintable(w.last_status()));
      QVERIFY2(w.last_status().contains(QString::fromStdString("store postgresql:///" + db)),
               qPrintable(w.last_status()));
      QVERIFY2(w.last_status().contains("did not answer within 3000 ms"), qPrintable(w.last_status()));
      QCOMPARE(int(canvas->model().MaskInImage().at<uchar>(60, 100)), 255);  // still in the editor
      QVERIFY(fs::exists(draft));
      const cv::Mat kept = hoi::image::ReadMask(draft);
      const int m = canvas->model().margin();
      QCOMPARE(int(kept.at<uchar>(60 + m, 100 + m)), 255);
      // A decision: not recorded, said so, within the timeout.
      w.ShowScreen(FilterWindow::kHuman);
      timer.restart();
      QTest::keyClick(&w, Qt::Key_P);
      QVERIFY(timer.elapsed() < 6000);
      // (The failed save closed the connection: this is a new one the stalled server does not take.)
      QVERIFY2(w.last_status().startsWith("not saved"), qPrintable(w.last_status()));
      QVERIFY2(w.last_status().contains(QString::fromStdString("store postgresql:///" + db)),
               qPrintable(w.last_status()));
      QVERIFY2(w.last_status().contains("cannot connect to the server"), qPrintable(w.last_status()));
      bool ticked = false;
      QTimer::singleShot(0, &w, [&] { ticked = true; });
      QTRY_VERIFY_WITH_TIMEOUT(ticked, 1000);
    }  // the server answers again
    auto check = hoi::store::AnnotationStore::Open(cluster.SocketUrl(db));
    QVERIFY(!check.LatestDecision(sample.toStdString(), DecisionTarget::kHuman).has_value());
    QVERIFY(!check.LatestMask(sample.toStdString(), "object").has_value());
    QTest::keyClick(&w, Qt::Key_P);
    QCOMPARE(check.LatestDecision(sample.toStdString(), DecisionTarget::kHuman)->annotator, std::string("alice"));
    w.ShowScreen(FilterWindow::kMask);
    QTest::keyClick(&w, Qt::Key_S, Qt::ControlModifier);
    QVERIFY2(w.last_status().startsWith("saved " + sample + " object mask version 1"), qPrintable(w.last_status()));
    const auto saved = check.LatestMask(sample.toStdString(), "object");
    QVERIFY(saved.has_value());
    QCOMPARE(saved->version, 1);
    QCOMPARE(saved->annotator, std::string("alice"));
    QCOMPARE(check.DecisionHistory(sample.toStdString(), DecisionTarget::kHuman, true).size(), size_t(1));  // once
    QVERIFY(!fs::exists(draft));
  }
};

QTEST_MAIN(ServerTest)
#include "server_test.moc"
