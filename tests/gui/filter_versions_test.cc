// QtTest of hoi-filter's object mesh versions: after `import-object` (ImportObjectMeshes) the
// object screen shows the new version and flips (V) to the previous one and back, each with its
// own pose, and the queue's "new reconstruction" filter lists exactly the re-imported sample.
// Run under xvfb-run (see CMakeLists.txt).
#include <QComboBox>
#include <QSettings>
#include <QStandardPaths>
#include <QtTest/QtTest>
#include <filesystem>

#include "filter_test_util.h"
#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/gui/image_view.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/reconstruction_io.h"

namespace fs = std::filesystem;
using hoi::filter::FilterWindow;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::DecisionTarget;

namespace {

// Mean absolute difference of two images of one size (RGB), 0..255; 255 for different sizes.
double MeanAbsDiff(const QImage& a, const QImage& b) {
  if (a.size() != b.size() || a.isNull()) return 255;
  const QImage x = a.convertToFormat(QImage::Format_RGB888), y = b.convertToFormat(QImage::Format_RGB888);
  double sum = 0;
  for (int r = 0; r < x.height(); ++r) {
    const uchar* p = x.constScanLine(r);
    const uchar* q = y.constScanLine(r);
    for (int c = 0; c < 3 * x.width(); ++c) sum += std::abs(int(p[c]) - int(q[c]));
  }
  return sum / (3.0 * x.width() * x.height());
}

}  // namespace

class FilterVersionsTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  void objectScreenFlipsBetweenMeshVersions() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("versions"));
    const std::string sample = fx.samples[1];
    {
      // The reconstruction tool's answer for sample 1: a taller box, rotated and scaled.
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      st.SetDecision(sample, DecisionTarget::kObject, hoi::store::Decision::kNeedsReconstruction, "alice");
      const fs::path dir = fx.root / "recon";
      const hoi::geometry::Sim3 tool{
          Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix(),
          Eigen::Vector3d(5, -2, 1), 3.0};
      hoi::mesh::WriteMesh(dir / sample / "object_mesh.obj",
                           hoi::gui_test::MakeBox({-0.1, -0.3, -0.1}, {0.1, 0.3, 0.1}, 3).Transformed(tool));
      const auto report = hoi::store::ImportObjectMeshes(st, dir);
      QCOMPARE(report.imported.size(), std::size_t{1});
      QCOMPARE(hoi::store::LatestMeshVersion(st, sample), 2);
    }
    FilterWindow w(hoi::gui_test::FilterOptionsFor(fx, "bob"));
    ShowAndWait(w);
    w.ShowScreen(FilterWindow::kObject);

    // A sample with one version: no flip.
    QVERIFY(w.queue()->Open(QString::fromStdString(fx.samples[0])));
    QCOMPARE(w.shown_mesh_version(), 1);
    QVERIFY(w.mesh_version_label()->text().contains("version 1 of 1"));
    QTest::keyClick(&w, Qt::Key_V);
    QCOMPARE(w.shown_mesh_version(), 1);
    QVERIFY(w.last_status().contains("one object mesh version"));

    // The re-imported sample opens on its new version, placed by import-object (stage input).
    QVERIFY(w.queue()->Open(QString::fromStdString(sample)));
    QCOMPARE(w.shown_mesh_version(), 2);
    QVERIFY2(w.mesh_version_label()->text().contains("version 2 of 2"), qPrintable(w.mesh_version_label()->text()));
    QVERIFY(w.mesh_version_label()->text().contains("reconstruction by import-object"));
    QVERIFY(w.mesh_version_label()->text().contains("pose: input"));
    const QImage v2 = w.six_views()->image();
    QVERIFY(!v2.isNull());

    QTest::keyClick(&w, Qt::Key_V);
    QCOMPARE(w.shown_mesh_version(), 1);
    QVERIFY2(w.mesh_version_label()->text().startsWith("PREVIOUS VERSION"), qPrintable(w.mesh_version_label()->text()));
    QVERIFY(w.mesh_version_label()->text().contains("pose: coarse"));
    const QImage v1 = w.six_views()->image();
    // A 0.3 m cube against a 0.2 × 0.6 × 0.2 m box: the six views differ clearly.
    QVERIFY2(MeanAbsDiff(v1, v2) > 2, qPrintable(QString::number(MeanAbsDiff(v1, v2))));

    QTest::keyClick(&w, Qt::Key_V);  // back to the new version: the same views as before
    QCOMPARE(w.shown_mesh_version(), 2);
    QVERIFY2(MeanAbsDiff(w.six_views()->image(), v2) < 0.01,
             qPrintable(QString::number(MeanAbsDiff(w.six_views()->image(), v2))));

    // Deciding on the new version takes the sample out of the "new reconstruction" filter.
    QComboBox* status = w.queue()->status_filter();
    const int recon = status->findText("new reconstruction");
    QVERIFY(recon >= 0);
    status->setCurrentIndex(recon);
    QCOMPARE(w.queue()->listed(), QStringList{QString::fromStdString(sample)});
    QTest::keyClick(&w, Qt::Key_P);
    QCOMPARE(w.store().LatestDecision(sample, DecisionTarget::kObject)->decision, hoi::store::Decision::kPass);
    QVERIFY(w.queue()->listed().isEmpty());
    status->setCurrentIndex(0);
    QCOMPARE(w.queue()->listed().size(), 3);
  }
};

QTEST_MAIN(FilterVersionsTest)
#include "filter_versions_test.moc"
