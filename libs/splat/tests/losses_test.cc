#include "hoi/splat/losses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "hoi/core/error.h"

namespace hoi::splat {
namespace {

cv::Mat RandomImage(int h, int w, int ch, std::uint64_t seed, double lo = 0, double hi = 1) {
  cv::Mat m(h, w, CV_MAKETYPE(CV_64F, ch));
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, lo, hi);
  return m;
}

// Central-difference check of dL/dpred at a sample of entries.
void CheckImageGradient(const std::function<double(const cv::Mat&, cv::Mat*)>& loss, cv::Mat pred, double h = 1e-6,
                        double tol = 1e-6) {
  cv::Mat grad;
  loss(pred, &grad);
  ASSERT_EQ(grad.size(), pred.size());
  ASSERT_EQ(grad.type(), pred.type());
  double* p = pred.ptr<double>();
  const double* g = grad.ptr<double>();
  const std::size_t n = pred.total() * pred.channels();
  int checked = 0;
  for (std::size_t i = 0; i < n; i += 7) {
    const double saved = p[i];
    p[i] = saved + h;
    const double lp = loss(pred, nullptr);
    p[i] = saved - h;
    const double lm = loss(pred, nullptr);
    p[i] = saved;
    EXPECT_NEAR(g[i], (lp - lm) / (2 * h), tol * std::max(1.0, std::abs(g[i]))) << "entry " << i;
    ++checked;
  }
  EXPECT_GT(checked, 10);
  EXPECT_GT(cv::norm(grad), 0.0);
}

TEST(Losses, L1ValueAndGradient) {
  const cv::Mat t = RandomImage(9, 11, 3, 1);
  const cv::Mat p = RandomImage(9, 11, 3, 2);
  cv::Mat diff = cv::abs(p - t);
  EXPECT_NEAR(L1Loss(p, t, nullptr), cv::sum(diff).dot(cv::Scalar::all(1)) / (9 * 11 * 3), 1e-12);
  CheckImageGradient([&](const cv::Mat& x, cv::Mat* g) { return L1Loss(x, t, g); }, p.clone());
}

TEST(Losses, L1GradientIsZeroWhereEqual) {
  // Entries equal to the target pay nothing and get no gradient (not −1/n).
  cv::Mat t(2, 2, CV_64FC1, cv::Scalar(0.5)), p = t.clone();
  p.at<double>(0, 0) = 0.75;
  p.at<double>(1, 1) = 0.25;
  cv::Mat grad;
  EXPECT_NEAR(L1Loss(p, t, &grad), 0.5 / 4, 1e-15);
  EXPECT_EQ(grad.at<double>(0, 0), 1.0 / 4);
  EXPECT_EQ(grad.at<double>(1, 1), -1.0 / 4);
  EXPECT_EQ(grad.at<double>(0, 1), 0.0);
  EXPECT_EQ(grad.at<double>(1, 0), 0.0);
}

TEST(Losses, MaskL2ValueAndGradient) {
  const cv::Mat t = RandomImage(8, 10, 1, 3) > 0.5;
  cv::Mat tf;
  t.convertTo(tf, CV_64F, 1.0 / 255);
  const cv::Mat p = RandomImage(8, 10, 1, 4);
  EXPECT_NEAR(MaskL2Loss(tf, tf, nullptr), 0.0, 1e-15);
  CheckImageGradient([&](const cv::Mat& x, cv::Mat* g) { return MaskL2Loss(x, tf, g); }, p.clone());
}

TEST(Losses, DssimIsZeroForIdenticalAndGradientMatches) {
  const cv::Mat t = RandomImage(20, 24, 3, 5);
  EXPECT_NEAR(DssimLoss(t, t, nullptr), 0.0, 1e-12);
  const cv::Mat p = RandomImage(20, 24, 3, 6);
  const double l = DssimLoss(p, t, nullptr);
  EXPECT_GT(l, 0.3);  // independent noise images are far from similar
  EXPECT_LT(l, 1.2);
  CheckImageGradient([&](const cv::Mat& x, cv::Mat* g) { return DssimLoss(x, t, g); }, p.clone(), 1e-6, 1e-5);
}

TEST(Losses, DssimOfA1x1ImageHasTheClosedForm) {
  // x = 0.2, y = 0.6 on a 1×1 image: with zero padding every statistic is the window's centre
  // weight w0 (11×11 Gaussian, σ 1.5, normalised to 1) times the pixel's: μx = 0.2·w0,
  // σx² = 0.04·w0 − μx², σxy = 0.12·w0 − μx·μy. Then SSIM by its formula with C1 = 0.01²,
  // C2 = 0.03² (other constants move the value by > 1e-4).
  double norm = 0;
  for (int dy = -5; dy <= 5; ++dy) {
    for (int dx = -5; dx <= 5; ++dx) norm += std::exp(-(dx * dx + dy * dy) / (2 * 1.5 * 1.5));
  }
  const double w0 = 1.0 / norm, c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  const double mx = 0.2 * w0, my = 0.6 * w0;
  const double sxx = w0 * 0.04 - mx * mx, syy = w0 * 0.36 - my * my, sxy = w0 * 0.12 - mx * my;
  const double ssim = (2 * mx * my + c1) * (2 * sxy + c2) / ((mx * mx + my * my + c1) * (sxx + syy + c2));
  const cv::Mat x(1, 1, CV_64FC1, cv::Scalar(0.2)), y(1, 1, CV_64FC1, cv::Scalar(0.6));
  EXPECT_NEAR(DssimLoss(x, y, nullptr), 1 - ssim, 1e-9);
}

TEST(Losses, CentroidAndAreaGradients) {
  cv::Mat m = cv::Mat::zeros(16, 20, CV_64F);
  m(cv::Rect(3, 4, 6, 5)).setTo(1.0);
  const cv::Mat p = RandomImage(16, 20, 1, 7, 0, 0.5);
  EXPECT_NEAR(CentroidLoss(m, m, nullptr), 0.0, 1e-15);
  EXPECT_NEAR(AreaLoss(m, m, nullptr), 0.0, 1e-15);
  // A mask shifted by 2 px in x: centroid loss 4 / 30.
  cv::Mat shifted = cv::Mat::zeros(16, 20, CV_64F);
  shifted(cv::Rect(5, 4, 6, 5)).setTo(1.0);
  EXPECT_NEAR(CentroidLoss(shifted, m, nullptr), 4.0 / 30.0, 1e-12);
  CheckImageGradient([&](const cv::Mat& x, cv::Mat* g) { return CentroidLoss(x, m, g); }, p.clone());
  CheckImageGradient([&](const cv::Mat& x, cv::Mat* g) { return AreaLoss(x, m, g); }, p.clone());
  EXPECT_THROW(AreaLoss(p, cv::Mat::zeros(16, 20, CV_64F), nullptr), hoi::Error);
}

TEST(Losses, OrdinalDepthPenalisesWrongOrderOnlyAndGradientsMatch) {
  const int h = 12, w = 14;
  cv::Mat ah = RandomImage(h, w, 1, 8, 0.6, 1.0), ao = RandomImage(h, w, 1, 9, 0.6, 1.0);
  // Depth images D = d·A with d around 28 m.
  cv::Mat dh = RandomImage(h, w, 1, 10, 27.5, 28.5).mul(ah), dob = RandomImage(h, w, 1, 11, 27.5, 28.5).mul(ao);
  cv::Mat mh = cv::Mat::zeros(h, w, CV_64F), mo = cv::Mat::zeros(h, w, CV_64F);
  mh(cv::Rect(0, 0, 7, h)).setTo(1.0);
  mo(cv::Rect(7, 0, 7, h)).setTo(1.0);
  OrdinalDepthOptions opt;
  int used = 0;
  const double l = OrdinalDepthLoss(dh, ah, dob, ao, mh, mo, opt, nullptr, nullptr, nullptr, nullptr, &used);
  EXPECT_GT(used, 10);
  EXPECT_LT(used, h * w);
  EXPECT_GT(l, 0.0);
  // Human in front everywhere on the left, object in front on the right: no loss.
  cv::Mat dh2 = dh.clone(), do2 = dob.clone();
  dh2(cv::Rect(0, 0, 7, h)) = ah(cv::Rect(0, 0, 7, h)) * 27.0;
  do2(cv::Rect(7, 0, 7, h)) = ao(cv::Rect(7, 0, 7, h)) * 27.0;
  EXPECT_EQ(OrdinalDepthLoss(dh2, ah, do2, ao, mh, mo, opt, nullptr, nullptr, nullptr, nullptr, &used), 0.0);
  EXPECT_EQ(used, 0);
  auto wrt = [&](int which) {
    return [&, which](const cv::Mat& x, cv::Mat* g) {
      cv::Mat gs[4];
      const cv::Mat& a = which == 0 ? x : dh;
      const cv::Mat& b = which == 1 ? x : ah;
      const cv::Mat& c = which == 2 ? x : dob;
      const cv::Mat& d = which == 3 ? x : ao;
      const double v = OrdinalDepthLoss(a, b, c, d, mh, mo, opt, &gs[0], &gs[1], &gs[2], &gs[3]);
      if (g) *g = gs[which];
      return v;
    };
  };
  CheckImageGradient(wrt(0), dh.clone(), 1e-7);
  CheckImageGradient(wrt(1), ah.clone(), 1e-7);
  CheckImageGradient(wrt(2), dob.clone(), 1e-7);
  CheckImageGradient(wrt(3), ao.clone(), 1e-7);
}

geometry::MeshQuery UnitCube() {
  geometry::Points v(8, 3);
  v << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  geometry::Faces f(12, 3);
  f << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
  return geometry::MeshQuery(v, f);
}

TEST(Losses, InsideDepthOfPointsInACube) {
  const geometry::MeshQuery cube = UnitCube();
  geometry::Points p(3, 3);
  p << 0.2, 0.5, 0.5,  // inside, 0.2 from the x = 0 face
      0.5, 0.5, 0.9,   // inside, 0.1 from z = 1
      1.5, 0.5, 0.5;   // outside
  geometry::Points grad;
  std::vector<int> inside;
  const double l = InsideDepthLoss(cube, p, &grad, nullptr, &inside);
  EXPECT_NEAR(l, (0.2 + 0.1) / 3, 1e-9);
  EXPECT_EQ(inside, (std::vector<int>{0, 1}));
  // Gradient: unit vector from the closest surface point, over N.
  EXPECT_NEAR(grad(0, 0), 1.0 / 3, 1e-9);
  EXPECT_NEAR(grad(1, 2), -1.0 / 3, 1e-9);
  EXPECT_EQ(grad.row(2).norm(), 0.0);
  // Central differences on the inside points.
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < 3; ++k) {
      geometry::Points q = p;
      q(i, k) += 1e-6;
      const double lp = InsideDepthLoss(cube, q, nullptr);
      q(i, k) -= 2e-6;
      const double lm = InsideDepthLoss(cube, q, nullptr);
      EXPECT_NEAR(grad(i, k), (lp - lm) / 2e-6, 1e-5);
    }
  }
}

TEST(Losses, ChamferToGradients) {
  geometry::Points target(4, 3);
  target << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const geometry::KdTree tree(target);
  geometry::Points from(2, 3);
  from << 0.9, 0.1, 0.0, 0.1, 0.0, 1.2;
  geometry::Points gf, gt;
  const double l = ChamferToLoss(from, tree, target, &gf, &gt);
  EXPECT_NEAR(l, ((0.01 + 0.01) + (0.01 + 0.04)) / 2, 1e-12);
  EXPECT_NEAR(gf(0, 0), 2 * (-0.1) / 2, 1e-12);
  EXPECT_NEAR(gt(1, 0), -2 * (-0.1) / 2, 1e-12);
  EXPECT_NEAR(gt(3, 2), -2 * 0.2 / 2, 1e-12);
  EXPECT_EQ(gt.row(0).norm(), 0.0);
}

// Each part counts with its closest point only: part {0, 1} is in contact through point 1
// (0.02 m from target 1) whatever point 0 does; part {2} is 0.5 m away (linear regime).
TEST(Losses, PartContactUsesEachPartsClosestPoint) {
  geometry::Points target(3, 3);
  target << 0, 0, 0, 1, 0, 0, 0, 2, 0;
  const geometry::KdTree tree(target);
  geometry::Points from(4, 3);
  from << 0.4, 0.4, 0.0, 1.02, 0.0, 0.0, 0.0, 2.5, 0.0, 9, 9, 9;
  const double delta = 0.05;
  geometry::Points gf, gt;
  int used = 0;
  const double l = PartContactLoss(from, {{0, 1}, {2}, {}}, tree, target, delta, 0.01, &gf, &gt, &used);
  EXPECT_EQ(used, 2);
  const double h1 = std::sqrt(0.02 * 0.02 + delta * delta), h2 = std::sqrt(0.25 + delta * delta);
  EXPECT_NEAR(l, ((h1 - delta) + (h2 - delta)) / 2, 1e-12);
  EXPECT_EQ(gf.row(0).norm(), 0.0);  // not the part's closest point
  EXPECT_EQ(gf.row(3).norm(), 0.0);  // in no part
  EXPECT_NEAR(gf(1, 0), 0.02 / (h1 * 2), 1e-12);
  EXPECT_NEAR(gt(1, 0), -0.02 / (h1 * 2), 1e-12);
  EXPECT_NEAR(gf(2, 1), 0.5 / (h2 * 2), 1e-12);  // ≈ 1/2: constant pull far away
  EXPECT_NEAR(gt(2, 1), -0.5 / (h2 * 2), 1e-12);
  // Finite differences of the moved point of part {2}.
  geometry::Points q = from;
  q(2, 1) += 1e-6;
  const double lp = PartContactLoss(q, {{0, 1}, {2}}, tree, target, delta, 0.01, nullptr, nullptr);
  q(2, 1) -= 2e-6;
  const double lm = PartContactLoss(q, {{0, 1}, {2}}, tree, target, delta, 0.01, nullptr, nullptr);
  EXPECT_NEAR(gf(2, 1), (lp - lm) / 2e-6, 1e-6);
  EXPECT_EQ(PartContactLoss(from, {{}}, tree, target, delta, 0.01, nullptr, nullptr, &used), 0.0);
  EXPECT_EQ(used, 0);
  EXPECT_THROW(PartContactLoss(from, {{4}}, tree, target, delta, 0.01, nullptr, nullptr), hoi::Error);
  EXPECT_THROW(PartContactLoss(from, {{0}}, tree, target, 0.0, 0.01, nullptr, nullptr), hoi::Error);
  EXPECT_THROW(PartContactLoss(from, {{0}}, tree, target, delta, 0.0, nullptr, nullptr), hoi::Error);
  // closest_fraction 1: part {0, 1} averages both points (0 at 0.566 m from target 0).
  const double d0 = std::sqrt(0.32), h0 = std::sqrt(0.32 + delta * delta);
  EXPECT_NEAR(PartContactLoss(from, {{0, 1}}, tree, target, delta, 1.0, &gf, nullptr),
              ((h0 - delta) + (h1 - delta)) / 2, 1e-12);
  EXPECT_NEAR(gf(0, 0), 0.4 / (h0 * 2), 1e-12);
  EXPECT_GT(d0, 0.5);
}

TEST(Adam, ConvergesOnAQuadraticAndChecksSizes) {
  Eigen::VectorXd x(2);
  x << 3, -2;
  Adam adam(Eigen::VectorXd::Constant(2, 0.1));
  for (int i = 0; i < 500; ++i) adam.Step(x, 2 * x);
  EXPECT_LT(x.norm(), 0.05);
  EXPECT_EQ(adam.Steps(), 500);
  // The first step moves each entry by ≈ lr regardless of the gradient's scale.
  Eigen::VectorXd y(1);
  y << 1.0;
  Adam a2(Eigen::VectorXd::Constant(1, 0.01));
  a2.Step(y, Eigen::VectorXd::Constant(1, 1e-3));
  EXPECT_NEAR(y(0), 0.99, 1e-6);
  EXPECT_THROW(a2.Step(y, Eigen::VectorXd::Zero(2)), hoi::Error);
}

}  // namespace
}  // namespace hoi::splat
