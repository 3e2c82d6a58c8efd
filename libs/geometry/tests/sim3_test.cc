#include "hoi/geometry/sim3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "hoi/core/error.h"

namespace hoi::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

Sim3 MakeSim3(const Eigen::Vector3d& aa, const Eigen::Vector3d& t, double s) {
  Sim3 x;
  x.rotation = RotationFromAxisAngle(aa);
  x.translation = t;
  x.scale = s;
  return x;
}

TEST(Sim3Test, ComposeAppliesRightOperandFirst) {
  const Sim3 a = MakeSim3({0, 0, kPi / 2}, {1, 0, 0}, 2.0);
  const Sim3 b = MakeSim3({kPi / 2, 0, 0}, {0, 0, 3}, 0.5);
  const Eigen::Vector3d x(0.3, -0.2, 0.7);
  EXPECT_LT(((a * b) * x - a * (b * x)).norm(), 1e-12);
  // Hand check of a: rotate (1,0,0) by 90° about z -> (0,1,0), scale 2, then +(1,0,0).
  EXPECT_LT((a * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 2, 0)).norm(), 1e-12);
}

TEST(Sim3Test, InverseUndoes) {
  const Sim3 a = MakeSim3({0.3, -0.4, 1.1}, {0.5, -2, 7}, 1.7);
  const Eigen::Vector3d x(1, 2, 3);
  EXPECT_LT((a.Inverse() * (a * x) - x).norm(), 1e-12);
  const Sim3 id = a * a.Inverse();
  EXPECT_NEAR(id.scale, 1.0, 1e-12);
  EXPECT_LT(id.translation.norm(), 1e-12);
  EXPECT_LT((id.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(Sim3Test, MatrixRoundTripAndApply) {
  const Sim3 a = MakeSim3({-0.7, 0.2, 0.1}, {3, 4, 5}, 0.25);
  const Eigen::Matrix4d m = a.ToMatrix();
  EXPECT_NEAR((m.topLeftCorner<3, 3>().determinant()), std::pow(0.25, 3), 1e-12);
  const Sim3 b = Sim3::FromMatrix(m);
  EXPECT_NEAR(b.scale, 0.25, 1e-12);
  EXPECT_LT((b.rotation - a.rotation).norm(), 1e-12);
  EXPECT_LT((b.translation - a.translation).norm(), 1e-12);
  Points p(2, 3);
  p << 1, 0, 0, 0, 1, 2;
  const Points q = a.Apply(p);
  for (int i = 0; i < 2; ++i)
    EXPECT_LT((q.row(i).transpose() - a * Eigen::Vector3d(p.row(i).transpose())).norm(), 1e-12);
  Eigen::Matrix4d bad = m;
  bad(0, 0) = -bad(0, 0);
  EXPECT_THROW(Sim3::FromMatrix(bad), hoi::Error);
}

TEST(Sim3Test, IsValidRejectsBadScaleAndReflection) {
  Sim3 a;
  EXPECT_TRUE(a.IsValid());
  a.scale = 0;
  EXPECT_FALSE(a.IsValid());
  a.scale = 1;
  a.rotation(0, 0) = -1;
  EXPECT_FALSE(a.IsValid());
  a.rotation(0, 0) = std::nan("");
  EXPECT_FALSE(a.IsValid());
}

TEST(RotationTest, AxisAngleRoundTripIncludingNearZeroAndPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  for (double angle : {0.0, 1e-12, 1e-8, 1e-4, 0.5, 2.0, kPi - 1e-6, kPi - 1e-9, kPi}) {
    const Eigen::Vector3d aa = angle * axis;
    const Eigen::Matrix3d r = RotationFromAxisAngle(aa);
    const Eigen::Matrix3d ref = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_LT((r - ref).norm(), 1e-14 + 1e-15) << angle;
    const Eigen::Vector3d back = AxisAngleFromRotation(r);
    if (angle > kPi - 1e-3) {
      // At π the axis sign is ambiguous.
      EXPECT_NEAR(back.norm(), angle, 1e-7) << angle;
      EXPECT_NEAR(std::abs(back.normalized().dot(axis)), 1.0, 1e-9) << angle;
    } else {
      EXPECT_LT((back - aa).norm(), 1e-12 + 1e-9 * angle) << angle;
    }
    EXPECT_NEAR(RotationAngle(Eigen::Matrix3d::Identity(), r), angle, 1e-7) << angle;
  }
  // Tiny angles keep full relative precision (no 1 − cos cancellation).
  const Eigen::Vector3d tiny(3e-10, -1e-10, 2e-10);
  EXPECT_LT((AxisAngleFromRotation(RotationFromAxisAngle(tiny)) - tiny).norm(), 1e-20);
}

TEST(RotationTest, ProjectToRotation) {
  Eigen::Matrix3d m = RotationFromAxisAngle({0.1, 0.2, 0.3}) * 1.5;
  m(0, 1) += 1e-3;
  const Eigen::Matrix3d r = ProjectToRotation(m);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT(RotationAngle(r, RotationFromAxisAngle({0.1, 0.2, 0.3})), 1e-3);
  // A reflection projects to a proper rotation.
  EXPECT_NEAR(ProjectToRotation(Eigen::Vector3d(1, 1, -1).asDiagonal()).determinant(), 1.0, 1e-12);
}

TEST(UmeyamaTest, RecoversKnownSimilarity) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;  // values only; the test does not depend on exact draws
  Points src(50, 3);
  for (int i = 0; i < 50; ++i) src.row(i) << n01(rng), n01(rng), n01(rng);
  const Sim3 truth = MakeSim3({0.4, -1.2, 2.5}, {0.3, -0.1, 28.5}, 1.37);
  const Points dst = truth.Apply(src);
  const Sim3 fit = UmeyamaFit(src, dst);
  EXPECT_NEAR(fit.scale, 1.37, 1e-12);
  EXPECT_LT(RotationAngle(fit.rotation, truth.rotation), 1e-12);
  EXPECT_LT((fit.translation - truth.translation).norm(), 1e-10);
  // Without scale, the rotation is still right and s = 1.
  const Sim3 rigid = UmeyamaFit(src, MakeSim3({0.4, -1.2, 2.5}, {1, 2, 3}, 1.0).Apply(src), false);
  EXPECT_EQ(rigid.scale, 1.0);
  EXPECT_LT(RotationAngle(rigid.rotation, truth.rotation), 1e-12);
}

TEST(UmeyamaTest, WeightsIgnoreOutliers) {
  Points src(6, 3), dst(6, 3);
  src << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0, 5, 5, 5;
  const Sim3 truth = MakeSim3({0, 0, 0.3}, {1, 1, 1}, 2.0);
  dst = truth.Apply(src);
  dst.row(5) << 100, -100, 40;  // outlier
  Eigen::VectorXd w = Eigen::VectorXd::Ones(6);
  w(5) = 0;
  const Sim3 fit = UmeyamaFit(src, dst, true, &w);
  EXPECT_NEAR(fit.scale, 2.0, 1e-12);
  EXPECT_LT((fit.translation - truth.translation).norm(), 1e-12);
  const Sim3 unweighted = UmeyamaFit(src, dst);
  EXPECT_GT(std::abs(unweighted.scale - 2.0), 0.1);
}

TEST(UmeyamaTest, HandlesReflectionCaseAndRejectsDegenerate) {
  // A planar configuration: the SVD sign fix must keep det = +1.
  Points src(4, 3);
  src << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  const Sim3 truth = MakeSim3({kPi * 0.9, 0, 0}, {0, 0, 0}, 1.0);
  const Sim3 fit = UmeyamaFit(src, truth.Apply(src));
  EXPECT_NEAR(fit.rotation.determinant(), 1.0, 1e-12);
  EXPECT_LT(RotationAngle(fit.rotation, truth.rotation), 1e-9);
  Points line(3, 3);
  line << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  EXPECT_THROW(UmeyamaFit(line, line), hoi::Error);
  EXPECT_THROW(UmeyamaFit(src.topRows(2), src.topRows(2)), hoi::Error);
}

}  // namespace
}  // namespace hoi::geometry

namespace hoi::geometry {
namespace {
TEST(HatTest, IsTheCrossProductMatrix) {
  const Eigen::Vector3d v(0.3, -1.2, 2.5), x(-0.7, 0.4, 1.1);
  EXPECT_LT((Hat(v) * x - v.cross(x)).norm(), 1e-15);
  EXPECT_LT((Hat(v) + Hat(v).transpose()).norm(), 1e-15);  // skew-symmetric
}

// Exp(ω + h·e_i) ≈ Exp(h·J_l(ω)·e_i)·Exp(ω): the column i of J_l is the rotation increment, read
// off by central differences, at a generic angle and near zero.
TEST(So3LeftJacobianTest, MatchesFiniteDifferences) {
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(0.4, -1.1, 0.7), Eigen::Vector3d(2e-7, -1e-7, 3e-7)}) {
    const Eigen::Matrix3d j = So3LeftJacobian(w);
    const Eigen::Matrix3d r0 = RotationFromAxisAngle(w);
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(i) * h;
      const Eigen::Matrix3d dr = RotationFromAxisAngle(w + e) * r0.transpose();
      const Eigen::Matrix3d dl = RotationFromAxisAngle(w - e) * r0.transpose();
      const Eigen::Vector3d col = (AxisAngleFromRotation(dr) - AxisAngleFromRotation(dl)) / (2 * h);
      EXPECT_LT((col - j.col(i)).norm(), 1e-6) << "column " << i << " at |w| = " << w.norm();
    }
  }
  EXPECT_GT((So3LeftJacobian(Eigen::Vector3d(0.4, -1.1, 0.7)) - Eigen::Matrix3d::Identity()).norm(), 0.1);
}
}  // namespace
}  // namespace hoi::geometry
