// Analytic tests of Size and the object-pose errors (docs/metrics.md §1–2).
#include "hoi/metrics/object_pose.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "hoi/core/error.h"
#include "hoi/geometry/chamfer.h"
#include "hoi/mesh/primitives.h"
#include "hoi/testing/errors.h"

namespace hoi::metrics {
namespace {

using geometry::Points;
using geometry::Sim3;
using ::testing::HasSubstr;

// Continuous one-way Chamfer of a cube of side a against itself shifted by d along an axis
// (d <= a/2): the leading face lies at distance d, the trailing face (inside the original) at
// min(d, distance to its border), and the side faces overlap except for a strip of width d
// whose mean distance is d/2.
double CubeShiftOneWay(double a, double d) {
  const double leading = a * a * d;
  const double trailing = (a * a * a - std::pow(a - 2 * d, 3)) / 6.0;
  const double sides = 4 * (a * d) * (d / 2);
  return (leading + trailing + sides) / (6 * a * a);
}

using hoi::testing::ErrorOf;

TEST(ObjectSize, CubeAndSphere) {
  EXPECT_NEAR(ObjectSize(mesh::MakeBox({0.5, 1.0, 2.0})), std::cbrt(1.0 * 2.0 * 4.0), 1e-12);
  const auto sphere = mesh::MakeIcosphere(4, 0.3);
  EXPECT_NEAR(ObjectSize(sphere), std::cbrt(std::abs(mesh::SignedVolume(sphere))), 1e-15);
  EXPECT_NEAR(ObjectSize(sphere), std::cbrt(4.0 / 3.0 * M_PI) * 0.3, 0.002);
}

TEST(ObjectSize, EmptyAndOpenMeshesAreClearErrors) {
  EXPECT_THAT(ErrorOf([] { ObjectSize(mesh::TriangleMesh{}, "chair.obj"); }), HasSubstr("chair.obj: empty mesh"));
  auto open = mesh::MakeBox({1, 1, 1});
  open.faces.conservativeResize(open.NumFaces() - 1, 3);  // drop one triangle
  EXPECT_EQ(CountBoundaryEdges(open), 3);
  EXPECT_THAT(ErrorOf([&] { ObjectSize(open, "cup.obj"); }), HasSubstr("cup.obj: open mesh (3 boundary edges)"));
  EXPECT_EQ(CountBoundaryEdges(mesh::MakeIcosphere(2)), 0);
}

TEST(ObjectSize, DuplicatedSeamVerticesStillCountAsClosed) {
  // Generators write seams with duplicated vertices (same position, new index): the mesh is
  // still closed. Give face 0 its own copies of its three corners.
  auto box = mesh::MakeBox({0.5, 0.5, 0.5});
  const int n = box.NumVertices();
  box.vertices.conservativeResize(n + 3, 3);
  for (int k = 0; k < 3; ++k) {
    box.vertices.row(n + k) = box.vertices.row(box.faces(0, k));
    box.faces(0, k) = n + k;
  }
  EXPECT_EQ(CountBoundaryEdges(box), 0);
  EXPECT_NEAR(ObjectSize(box), 1.0, 1e-12);
  const auto rep = WeldedVertexIds(box);
  EXPECT_LT(rep[n], n);  // welded to an original vertex
  EXPECT_EQ(box.vertices.row(rep[n]), box.vertices.row(n));
}

TEST(ChamferDistance, CubeCornersAtKnownOffset) {
  const auto box = mesh::MakeBox({0.5, 0.5, 0.5});
  Points moved = box.vertices;
  moved.col(0).array() += 0.2;  // every corner's nearest neighbour is its own original
  EXPECT_NEAR(geometry::ChamferDistance(box.vertices, moved), 2 * 0.2, 1e-12);
}

TEST(ObjectPoseEvaluator, CubeAtKnownOffsetMatchesContinuousChamfer) {
  PoseErrorOptions options;
  options.chamfer_samples = 100000;  // sampling floor ≈ 1e-3 of the side
  const ObjectPoseEvaluator eval(mesh::MakeBox({0.5, 0.5, 0.5}), options);
  for (const double d : {0.25, 0.5}) {
    Sim3 shifted;
    shifted.translation = {0, d, 0};
    const PoseErrors e = eval.Evaluate(shifted, Sim3::Identity());
    // Sampling floor: where the shifted surface overlaps the original (side faces, area
    // 4(1 − d)), the nearest sample lies 1/(2√λ) away on average (2-D Poisson, λ = N / 6).
    const double floor = 4 * (1 - d) / 6 * 0.5 / std::sqrt(options.chamfer_samples / 6.0);
    EXPECT_NEAR(e.chamfer_cm, 100 * (2 * CubeShiftOneWay(1.0, d) + 2 * floor), 0.05) << "d = " << d;
    EXPECT_NEAR(e.translation_cm, 100 * d, 1e-9);
    EXPECT_DOUBLE_EQ(e.rotation_frobenius, 0);
    EXPECT_DOUBLE_EQ(e.scale, 0);
  }
}

TEST(ObjectPoseEvaluator, RotationOfKnownAngle) {
  const ObjectPoseEvaluator eval(mesh::MakeIcosphere(2, 0.2));
  for (const double deg : {0.03, 5.0, 90.0, 179.0}) {
    const double rad = deg * M_PI / 180;
    Sim3 rotated;
    rotated.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(1, 2, 2).normalized() * rad);
    Sim3 gt;
    gt.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0, 0, 0.7));
    gt.translation = {1, 2, 3};
    Sim3 pred = gt;
    pred.rotation = rotated.rotation * gt.rotation;  // R_pred·R_gtᵀ = rotated
    const PoseErrors e = eval.Evaluate(pred, gt);
    EXPECT_NEAR(e.rotation_deg, deg, 1e-6 * std::max(1.0, deg));
    EXPECT_NEAR(e.rotation_frobenius, 2 * std::sqrt(2.0) * std::sin(rad / 2), 1e-9);
  }
}

TEST(ObjectPoseEvaluator, ScaleAndCentroidTranslation) {
  // Centroid off the origin so that scaling about the origin moves it.
  auto m = mesh::MakeBox({0.1, 0.2, 0.3});
  m.vertices.col(0).array() += 1.0;
  const ObjectPoseEvaluator eval(m);
  Sim3 pred;
  pred.scale = 1.25;
  const PoseErrors e = eval.Evaluate(pred, Sim3::Identity());
  EXPECT_NEAR(e.scale, 0.25, 1e-12);
  EXPECT_NEAR(e.translation_cm, 25.0, 1e-9);  // centroid (1,0,0) → (1.25,0,0)
  EXPECT_GT(e.chamfer_cm, 0);
}

TEST(ObjectPoseEvaluator, ScaleTranslationRotationAtAGeneralPose) {
  // Box with its vertex centroid at c = (1, 0.5, -0.2); P = (1.25, Rz(90°), (0.1, 0, 0)),
  // G = (0.8, I, (0, 0, 0.05)). By hand: P(c) = 1.25·(−0.5, 1, −0.2) + (0.1, 0, 0)
  // = (−0.525, 1.25, −0.25); G(c) = (0.8, 0.4, −0.11); difference (−1.325, 0.85, −0.14).
  auto m = mesh::MakeBox({0.1, 0.2, 0.3});
  m.vertices.rowwise() += Eigen::RowVector3d(1.0, 0.5, -0.2);
  const ObjectPoseEvaluator eval(m);
  Sim3 pred, gt;
  pred.scale = 1.25;
  pred.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0, 0, M_PI / 2));
  pred.translation = {0.1, 0, 0};
  gt.scale = 0.8;
  gt.translation = {0, 0, 0.05};
  const PoseErrors e = eval.Evaluate(pred, gt);
  EXPECT_NEAR(e.scale, 1.25 / 0.8 - 1, 1e-12);  // 0.5625, not |1.25 − 0.8| nor |0.8/1.25 − 1|
  EXPECT_NEAR(e.translation_cm, 100 * std::sqrt(1.325 * 1.325 + 0.85 * 0.85 + 0.14 * 0.14), 1e-9);
  EXPECT_NEAR(e.rotation_frobenius, 2.0, 1e-12);  // ‖Rz(90°) − I‖_F² = 2·(3 − tr) = 4
  EXPECT_NEAR(e.rotation_deg, 90.0, 1e-9);
}

TEST(ObjectPoseEvaluator, ChamferAtDifferentScalesEqualsChamferOfTheMovedSamples) {
  // With s_pred ≠ s_gt the single-KD-tree shortcut must scale each direction by its own
  // pose's scale: compare with a direct Chamfer of P(S) and G(S) (two KD-trees).
  auto m = mesh::MakeBox({0.1, 0.2, 0.3});
  m.vertices.col(0).array() += 0.4;
  PoseErrorOptions options;
  options.chamfer_samples = 3000;
  const ObjectPoseEvaluator eval(m, options);
  Sim3 pred, gt;
  pred.scale = 1.3;
  pred.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0.2, -0.4, 0.1));
  pred.translation = {0.05, -0.02, 0.1};
  gt.scale = 0.7;
  gt.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(-0.1, 0.3, 0.2));
  gt.translation = {0, 0.01, 0};
  const Points& s = eval.CanonicalSamples();
  const Points a = pred.Apply(s), b = gt.Apply(s);
  const double direct = 100 * geometry::ChamferDistance(a, b);
  EXPECT_NEAR(eval.Evaluate(pred, gt).chamfer_cm, direct, 1e-9 * direct);
  EXPECT_NEAR(eval.Evaluate(gt, pred).chamfer_cm, direct, 1e-9 * direct);  // symmetric
  // And the direct Chamfer itself against brute-force nearest neighbours.
  double ab = 0, ba = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    ab += std::sqrt((b.rowwise() - a.row(i)).rowwise().squaredNorm().minCoeff());
    ba += std::sqrt((a.rowwise() - b.row(i)).rowwise().squaredNorm().minCoeff());
  }
  EXPECT_NEAR(direct, 100 * (ab + ba) / static_cast<double>(a.rows()), 1e-9 * direct);
}

TEST(ObjectPoseEvaluator, PoseAgainstItselfIsExactlyZero) {
  const ObjectPoseEvaluator eval(mesh::MakeIcosphere(3, 0.35));
  Sim3 pose;
  pose.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0.3, -1.1, 0.4));
  pose.translation = {-0.012, 0.366, 28.539};
  pose.scale = 1.37;
  const PoseErrors e = eval.Evaluate(pose, pose);
  EXPECT_EQ(e.scale, 0.0);
  EXPECT_EQ(e.translation_cm, 0.0);
  EXPECT_EQ(e.rotation_frobenius, 0.0);
  EXPECT_EQ(e.rotation_deg, 0.0);
  EXPECT_EQ(e.chamfer_cm, 0.0);
}

TEST(ObjectPoseEvaluator, IndependentSamplesLeaveANoiseFloor) {
  // Why samples are drawn once: the same mesh with independent samples is not at 0.
  const auto m = mesh::MakeIcosphere(3, 0.35);
  const PoseErrors e = MeshPoseErrors(m, m);
  EXPECT_GT(e.chamfer_cm, 0.1);
  EXPECT_EQ(e.translation_cm, 0.0);
  EXPECT_TRUE(std::isnan(e.rotation_deg));
}

TEST(ObjectPoseEvaluator, BadInputs) {
  EXPECT_THAT(ErrorOf([] { ObjectPoseEvaluator(mesh::TriangleMesh{}, {}, "vase.obj"); }),
              HasSubstr("vase.obj: empty mesh"));
  const ObjectPoseEvaluator eval(mesh::MakeBox({1, 1, 1}));
  Sim3 bad;
  bad.scale = -1;
  EXPECT_THAT(ErrorOf([&] { eval.Evaluate(bad, Sim3::Identity()); }), HasSubstr("predicted pose"));
}

TEST(ObjectPoseEvaluator, SamplesAreDeterministic) {
  const auto m = mesh::MakeIcosphere(2, 0.5);
  const ObjectPoseEvaluator a(m), b(m);
  EXPECT_EQ(a.CanonicalSamples(), b.CanonicalSamples());
  EXPECT_EQ(a.CanonicalSamples().rows(), 10000);
}

}  // namespace
}  // namespace hoi::metrics
