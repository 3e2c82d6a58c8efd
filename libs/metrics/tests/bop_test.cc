// BOP-style errors (docs/metrics.md §2b): ADD, ADD-S, MSSD, MSPD against hand values,
// symmetries (a symmetric object rotated by its symmetry scores 0 with --symmetry and not
// without), the symmetry file's errors, and the recall curves over thresholds.
#include "hoi/metrics/bop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/mesh/primitives.h"
#include "hoi/metrics/report.h"
#include "hoi/metrics/sample_evaluator.h"
#include "hoi/testing/errors.h"

namespace hoi::metrics {
namespace {

using ::testing::HasSubstr;

geometry::Sim3 RotZAbout(double deg, const Eigen::Vector3d& c) {
  geometry::Sim3 r;
  r.rotation = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  r.translation = c - r.rotation * c;
  return r;
}

TEST(BopErrors, HandValuesForAShiftAndARotation) {
  const mesh::TriangleMesh box = mesh::MakeBox({0.1, 0.1, 0.05});  // diameter 2·√0.0225 = 0.3 m
  const BopEvaluator bop(box.vertices);
  geometry::Sim3 ref;
  ref.translation = {0.2, -0.1, 5.0};
  ref.scale = 2.0;  // posed diameter 0.6 m
  geometry::Sim3 shifted = ref;
  shifted.translation.x() += 0.03;
  camera::PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 1000;
  cam.cx = 320;
  cam.cy = 240;
  const BopErrors s = bop.Evaluate(shifted, ref, nullptr, cam);
  EXPECT_NEAR(s.add_cm, 3.0, 1e-9);
  EXPECT_NEAR(s.mssd_cm, 3.0, 1e-9);
  EXPECT_LE(s.adds_cm, s.add_cm + 1e-12);
  EXPECT_NEAR(s.diameter_cm, 60.0, 1e-9);
  // MSPD of a shift along x: f·d / z, largest at the nearest vertices (z = 5 − 2·0.05).
  ASSERT_TRUE(s.mspd_px.has_value());
  EXPECT_NEAR(*s.mspd_px, 1000 * 0.03 / 4.9, 1e-9);
  // 40° about the box's vertical axis through its centre: corners move 2·r·sin(20°),
  // r = s·√(0.1² + 0.1²); ADD averages the same over all 8 corners (all at that r).
  const geometry::Sim3 rotated = ref * RotZAbout(40, Eigen::Vector3d::Zero());
  const BopErrors r = bop.Evaluate(rotated, ref, nullptr, std::nullopt);
  const double corner = 100 * 2 * 2 * std::sqrt(0.02) * std::sin(20 * M_PI / 180);
  EXPECT_NEAR(r.mssd_cm, corner, 1e-9);
  EXPECT_NEAR(r.add_cm, corner, 1e-9);
  EXPECT_FALSE(r.mspd_px.has_value());
  EXPECT_NEAR(r.rotation_sym_deg, 40, 1e-9);
  const BopErrors same = bop.Evaluate(ref, ref, nullptr, cam);
  EXPECT_EQ(same.add_cm, 0.0);
  EXPECT_EQ(same.mssd_cm, 0.0);
  EXPECT_EQ(*same.mspd_px, 0.0);
}

// A 4-fold symmetric box (square in x, y) turned by 90° about its axis through the centroid.
SampleMetrics EvaluateTurnedBox(const std::optional<Symmetry>& symmetry, double turn_deg) {
  SampleData d;
  d.name = "toys/box";
  d.category = "toys";
  d.human = mesh::MakeIcosphere(2, 0.3);
  d.object_canonical = mesh::MakeBox({0.1, 0.1, 0.05});
  d.object_canonical.vertices.rowwise() += Eigen::RowVector3d(0.02, -0.01, 0.03);  // centroid off the origin
  d.symmetry = symmetry;
  const Eigen::Vector3d c = d.object_canonical.vertices.colwise().mean().transpose();
  SampleEvaluator e(std::move(d));
  geometry::Sim3 ref;
  ref.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  ref.translation = {0.5, 0.1, 0.2};
  ref.scale = 1.3;
  return e.Evaluate(ref * RotZAbout(turn_deg, c), ref);
}

TEST(BopErrors, SymmetricObjectRotatedByItsSymmetryScoresZeroOnlyWithTheSymmetry) {
  Symmetry four_fold;
  for (int k = 1; k < 4; ++k) {
    four_fold.rotations.push_back(Eigen::AngleAxisd(k * M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  }
  const SampleMetrics with = EvaluateTurnedBox(four_fold, 90);
  EXPECT_NEAR(with.values.at("rotation_deg"), 0.0, 1e-6);
  EXPECT_NEAR(with.values.at("rotation_frobenius"), 0.0, 1e-7);
  EXPECT_NEAR(with.values.at("mssd_cm"), 0.0, 1e-9);
  EXPECT_NEAR(with.values.at("translation_cm"), 0.0, 1e-9);
  const SampleMetrics without = EvaluateTurnedBox(std::nullopt, 90);
  EXPECT_NEAR(without.values.at("rotation_deg"), 90.0, 1e-6);
  EXPECT_NEAR(without.values.at("mssd_cm"), 100 * 1.3 * 2 * std::sqrt(0.02) * std::sin(M_PI / 4), 1e-7);
  // A turn that is not a symmetry (30°) still counts, modulo the nearest symmetry (0°): 30°.
  EXPECT_NEAR(EvaluateTurnedBox(four_fold, 120).values.at("rotation_deg"), 30.0, 1e-6);
  // A continuous axis: any turn about it is free, a tilt is not.
  Symmetry axis;
  axis.axis = Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(EvaluateTurnedBox(axis, 57).values.at("rotation_deg"), 0.0, 1e-6);
  EXPECT_NEAR(SymmetricRotationDeg(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                       Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                   Eigen::Matrix3d::Identity(), &axis),
              0.3 * 180 / M_PI, 1e-9);
}

TEST(BopErrors, SymmetryFileEntriesAndErrors) {
  const ScopedTempDir tmp("hoi_bop_symmetry");
  const auto file = tmp.path() / "sym.json";
  WriteFileAtomic(file, R"({"bottle": {"axis": [0, 0, 2]}, "table": {"axis": [0, 0, 1], "order": 4},
                            "cup/c1": {"rotations": [[[-1, 0, 0], [0, -1, 0], [0, 0, 1]]]}})");
  const auto s = ReadSymmetries(file);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_TRUE(s.at("bottle").axis.has_value());
  EXPECT_NEAR(s.at("bottle").axis->z(), 1.0, 1e-12);  // normalised
  EXPECT_EQ(s.at("table").rotations.size(), 3u);
  EXPECT_EQ(FindSymmetry(s, "cup/c1", "cup"), &s.at("cup/c1"));
  EXPECT_EQ(FindSymmetry(s, "table/t9", "table"), &s.at("table"));
  EXPECT_EQ(FindSymmetry(s, "chair/x", "chair"), nullptr);
  WriteFileAtomic(file, R"({"cup": {"rotations": [[[2, 0, 0], [0, 1, 0], [0, 0, 1]]]}})");
  EXPECT_THAT(hoi::testing::ErrorOf([&] { ReadSymmetries(file); }),
              ::testing::HasSubstr(file.string() + ": \"cup\" rotations[0]: not a rotation"));
  WriteFileAtomic(file, R"({"cup": {"axis": [0, 0, 0]}})");
  EXPECT_THROW(ReadSymmetries(file), Error);
}

TEST(BopErrors, RecallOverThresholdsCountsMissingValuesAsMisses) {
  std::vector<EvalRecord> records;
  for (double v : {0.01, 0.07, 0.12, 0.3, 0.6})
    records.push_back({"a/" + std::to_string(v), "a", "m", {{"mssd_rel", v}}, {}, {}});
  records.push_back({"a/missing", "a", "m", {}, {"pose: no prediction"}, {}});
  SummaryOptions o;
  o.bootstrap_resamples = 0;
  const Summaries s = SummarizeAll(records, o);
  const BopRecall& b = s.bop.at("m");
  EXPECT_EQ(b.records, 6);
  const auto recall = b.MssdRecall();    // thresholds 0.05 … 0.5
  EXPECT_DOUBLE_EQ(recall[0], 1.0 / 6);  // < 0.05: 0.01
  EXPECT_DOUBLE_EQ(recall[1], 2.0 / 6);  // < 0.10: 0.01, 0.07
  EXPECT_DOUBLE_EQ(recall[2], 3.0 / 6);  // < 0.15
  EXPECT_DOUBLE_EQ(recall[9], 4.0 / 6);  // < 0.50: not 0.6, not the missing one
  double auc = 0;
  for (double r : recall) auc += r / recall.size();
  EXPECT_DOUBLE_EQ(b.MssdAuc(), auc);
}

}  // namespace
}  // namespace hoi::metrics
