#include "hoi/splat/rasterizer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

namespace hoi::splat {
namespace {

camera::PinholeCamera SmallCamera() {
  camera::PinholeCamera c;
  c.width = 40;
  c.height = 30;
  c.fx = c.fy = 60;
  c.cx = 19.5;
  c.cy = 14;
  // A non-trivial extrinsic so the world→camera chain is exercised.
  c.cam_from_world_rotation = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  c.cam_from_world_translation = Eigen::Vector3d(0.05, -0.02, 0.1);
  return c;
}

// A random scene in front of SmallCamera (means in its world frame).
GaussianCloud RandomScene(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  const camera::PinholeCamera cam = SmallCamera();
  GaussianCloud g;
  g.means.resize(n, 3);
  g.scales.resize(n, 3);
  g.rotations.resize(n, 4);
  g.opacity_logits.resize(n);
  g.colors.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x_cam(0.5 * u(rng), 0.35 * u(rng), 2.0 + 0.5 * u(rng));
    const Eigen::Vector3d x_world = cam.cam_from_world_rotation.transpose() * (x_cam - cam.cam_from_world_translation);
    g.means.row(i) = x_world.transpose();
    g.scales.row(i) << 0.03 + 0.08 * u01(rng), 0.03 + 0.08 * u01(rng), 0.03 + 0.08 * u01(rng);
    g.rotations.row(i) << u(rng), u(rng), u(rng), u(rng);
    g.opacity_logits(i) = 1.5 * u(rng);
    g.colors.row(i) << u01(rng), u01(rng), u01(rng);
  }
  return g;
}

struct LossWeights {
  cv::Mat color, alpha, depth;
};

LossWeights RandomWeights(const camera::PinholeCamera& cam, std::uint32_t seed, bool c, bool a, bool d) {
  LossWeights w;
  cv::RNG rng(seed);
  if (c) {
    w.color.create(cam.height, cam.width, CV_64FC3);
    rng.fill(w.color, cv::RNG::UNIFORM, -1, 1);
  }
  if (a) {
    w.alpha.create(cam.height, cam.width, CV_64FC1);
    rng.fill(w.alpha, cv::RNG::UNIFORM, -1, 1);
  }
  if (d) {
    w.depth.create(cam.height, cam.width, CV_64FC1);
    rng.fill(w.depth, cv::RNG::UNIFORM, -1, 1);
  }
  return w;
}

double Dot(const cv::Mat& a, const cv::Mat& b) { return b.empty() ? 0.0 : a.dot(b); }

double Loss(GaussianRasterizer& r, const camera::PinholeCamera& cam, const GaussianCloud& g, const LossWeights& w) {
  const Covariances cov = CovariancesFromScaleRotation(g.scales, g.rotations);
  RasterInput in{&g.means, &cov, &g.opacity_logits, &g.colors};
  const RenderImages img = r.Forward(cam, in);
  return Dot(img.color, w.color) + Dot(img.alpha, w.alpha) + Dot(img.depth, w.depth);
}

// Analytic gradients of the scale/rotation cloud.
struct CloudGrad {
  Points means, scales;
  Quaternions rotations;
  Eigen::VectorXd opacity;
  Colors3 colors;
};

CloudGrad Analytic(GaussianRasterizer& r, const camera::PinholeCamera& cam, const GaussianCloud& g,
                   const LossWeights& w) {
  Loss(r, cam, g, w);
  const RasterGradients rg = r.Backward(w.color, w.alpha, w.depth);
  CloudGrad cg;
  cg.means = rg.means;
  cg.opacity = rg.opacity_logits;
  cg.colors = rg.colors;
  ScaleRotationBackward(g.scales, g.rotations, rg.covariances, &cg.scales, &cg.rotations);
  return cg;
}

// Checks every parameter of a few Gaussians against central differences.
void CheckGradients(bool c, bool a, bool d, std::uint32_t seed) {
  const camera::PinholeCamera cam = SmallCamera();
  GaussianCloud g = RandomScene(12, seed);
  RasterSettings settings;
  settings.double_precision = true;
  ThreadPool pool(2);
  GaussianRasterizer r(&pool, settings);
  const LossWeights w = RandomWeights(cam, seed + 7, c, a, d);
  const CloudGrad an = Analytic(r, cam, g, w);
  int checked = 0;
  auto check = [&](double* param, double analytic, double h, const std::string& what) {
    const double saved = *param;
    *param = saved + h;
    const double lp = Loss(r, cam, g, w);
    *param = saved - h;
    const double lm = Loss(r, cam, g, w);
    *param = saved;
    const double numeric = (lp - lm) / (2 * h);
    const double tol = 2e-4 * std::max(1.0, std::abs(numeric)) + 1e-3 * std::abs(numeric);
    EXPECT_NEAR(analytic, numeric, tol) << what;
    ++checked;
  };
  for (int i = 0; i < g.Size(); ++i) {
    for (int k = 0; k < 3; ++k) check(&g.means(i, k), an.means(i, k), 1e-6, "mean " + std::to_string(i));
    for (int k = 0; k < 3; ++k) check(&g.scales(i, k), an.scales(i, k), 1e-6, "scale " + std::to_string(i));
    for (int k = 0; k < 4; ++k) check(&g.rotations(i, k), an.rotations(i, k), 1e-6, "rot " + std::to_string(i));
    check(&g.opacity_logits(i), an.opacity(i), 1e-6, "opacity " + std::to_string(i));
    for (int k = 0; k < 3; ++k) check(&g.colors(i, k), an.colors(i, k), 1e-6, "colour " + std::to_string(i));
  }
  EXPECT_EQ(checked, 12 * 14);
  // The gradient must not be trivially zero.
  EXPECT_GT(an.means.norm() + an.opacity.norm(), 1e-3);
}

TEST(GaussianRasterizer, GradientsFromColour) { CheckGradients(true, false, false, 1); }
TEST(GaussianRasterizer, GradientsFromAlpha) { CheckGradients(false, true, false, 2); }
TEST(GaussianRasterizer, GradientsFromDepth) { CheckGradients(false, false, true, 3); }
TEST(GaussianRasterizer, GradientsFromAllOutputs) { CheckGradients(true, true, true, 4); }

TEST(GaussianRasterizer, SingleGaussianMatchesClosedForm) {
  camera::PinholeCamera cam = SmallCamera();
  cam.cam_from_world_rotation.setIdentity();
  cam.cam_from_world_translation.setZero();
  Points means(1, 3);
  means << 0.0, 0.0, 2.0;  // projects to the principal point (19.5, 14)
  Covariances cov(1, 6);
  cov << 0.01 * 0.01, 0, 0, 0.01 * 0.01, 0, 0.01 * 0.01;
  Eigen::VectorXd logit(1);
  logit << Logit(0.5);
  Colors3 col(1, 3);
  col << 1.0, 0.5, 0.25;
  RasterSettings settings;
  settings.double_precision = true;
  GaussianRasterizer r(nullptr, settings);
  const RenderImages img = r.Forward(cam, {&means, &cov, &logit, &col});
  // σ2D² = (60·0.01/2)² + 0.3 = 0.39 px²; pixel (20, 14) is 0.5 px from the centre.
  const double var = 0.09 + 0.3;
  const double alpha = 0.5 * std::exp(-0.5 * 0.25 / var);
  EXPECT_NEAR(img.alpha.at<double>(14, 20), alpha, 1e-12);
  EXPECT_NEAR(img.color.at<cv::Vec3d>(14, 20)[1], 0.5 * alpha, 1e-12);
  EXPECT_NEAR(img.depth.at<double>(14, 20), 2.0 * alpha, 1e-12);
  EXPECT_EQ(img.alpha.at<double>(0, 0), 0.0);
}

// Two Gaussians 1 mm apart in depth at 28 m: the nearer one's colour must dominate,
// whichever order they are given in.
TEST(GaussianRasterizer, DepthOrderAt28MetresWithMillimetreGap) {
  camera::PinholeCamera cam;
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 3150;
  cam.cx = 31.5;
  cam.cy = 23.5;
  for (int order = 0; order < 2; ++order) {
    Points means(2, 3);
    const double z_near = 28.0, z_far = 28.001;
    means.row(order) << 0, 0, z_near;
    means.row(1 - order) << 0, 0, z_far;
    Covariances cov(2, 6);
    const double s2 = 0.02 * 0.02;
    cov.row(0) << s2, 0, 0, s2, 0, s2;
    cov.row(1) << s2, 0, 0, s2, 0, s2;
    Eigen::VectorXd logit = Eigen::VectorXd::Constant(2, Logit(0.9));
    Colors3 col(2, 3);
    col.row(order) << 1, 0, 0;      // near: red
    col.row(1 - order) << 0, 0, 1;  // far: blue
    GaussianRasterizer r(nullptr, {});
    const RenderImages img = r.Forward(cam, {&means, &cov, &logit, &col});
    const cv::Vec3f c = img.color.at<cv::Vec3f>(24, 32);
    // Near alpha a ≈ 0.86 at this pixel: red = a, blue = (1 − a)·a ≈ 0.12 (swapped if wrong).
    EXPECT_GT(c[0], 0.8f) << "order " << order;
    EXPECT_LT(c[2], 0.15f) << "order " << order;
    EXPECT_GT(c[0], 5 * c[2]) << "order " << order;
  }
}

TEST(GaussianRasterizer, FloatAndDoubleAgreeAndThreadsAreDeterministicInForward) {
  const camera::PinholeCamera cam = SmallCamera();
  const GaussianCloud g = RandomScene(60, 11);
  const Covariances cov = CovariancesFromScaleRotation(g.scales, g.rotations);
  RasterInput in{&g.means, &cov, &g.opacity_logits, &g.colors};
  RasterSettings sd;
  sd.double_precision = true;
  GaussianRasterizer rd(nullptr, sd);
  ThreadPool pool(2);
  GaussianRasterizer rf(&pool, {});
  const RenderImages a = rd.Forward(cam, in);
  const RenderImages b = rf.Forward(cam, in);
  cv::Mat bc;
  b.color.convertTo(bc, CV_64F);
  EXPECT_LT(cv::norm(a.color, bc, cv::NORM_INF), 1e-4);
  EXPECT_GT(cv::norm(a.alpha, cv::NORM_INF), 0.5);
  // Float backward against double backward.
  cv::Mat ga(cam.height, cam.width, CV_64FC1, cv::Scalar(1.0)), gaf(cam.height, cam.width, CV_32FC1, cv::Scalar(1.0));
  const RasterGradients gd = rd.Backward({}, ga, {});
  const RasterGradients gf = rf.Backward({}, gaf, {});
  EXPECT_LT((gd.means - gf.means).norm(), 1e-3 * gd.means.norm());
  EXPECT_LT((gd.opacity_logits - gf.opacity_logits).norm(), 1e-3 * gd.opacity_logits.norm());
}

TEST(GaussianRasterizer, IncludeMaskAndCulling) {
  const camera::PinholeCamera cam = SmallCamera();
  GaussianCloud g = RandomScene(10, 5);
  // Put Gaussian 0 behind the camera.
  g.means.row(0) =
      (cam.cam_from_world_rotation.transpose() * (Eigen::Vector3d(0, 0, -1) - cam.cam_from_world_translation))
          .transpose();
  const Covariances cov = CovariancesFromScaleRotation(g.scales, g.rotations);
  std::vector<std::uint8_t> include(10, 1);
  include[3] = 0;
  GaussianRasterizer r(nullptr, {});
  r.Forward(cam, {&g.means, &cov, &g.opacity_logits, &g.colors, &include});
  EXPECT_LE(r.NumVisible(), 8);
  cv::Mat ga(cam.height, cam.width, CV_32FC1, cv::Scalar(1.0f));
  const RasterGradients grad = r.Backward({}, ga, {});
  EXPECT_EQ(grad.means.row(0).norm(), 0.0);
  EXPECT_EQ(grad.means.row(3).norm(), 0.0);
  EXPECT_THROW(r.Backward({}, cv::Mat(3, 3, CV_32FC1), {}), hoi::Error);
}

// A denser scene than the gradient checks: many overlapping Gaussians of very different sizes
// (narrow and wider than a tile), so every code path of the tile kernels runs.
GaussianCloud DenseScene(int n, std::uint32_t seed) {
  GaussianCloud g = RandomScene(n, seed);
  std::mt19937 rng(seed + 1);
  std::uniform_real_distribution<double> u01(0, 1);
  for (int i = 0; i < n; ++i) {
    const double s = (i % 3 == 0) ? 0.004 : (i % 3 == 1 ? 0.03 : 0.25);  // ≈ 0.1, 1 and 7 px σ
    g.scales.row(i) << s * (0.5 + u01(rng)), s * (0.5 + u01(rng)), s * (0.5 + u01(rng));
  }
  return g;
}

struct RenderAndGrad {
  RenderImages img;
  RasterGradients grad;
};

RenderAndGrad RenderWith(const GaussianCloud& g, const camera::PinholeCamera& cam, int threads, RasterSettings settings,
                         bool with_depth_grad) {
  const Covariances cov = CovariancesFromScaleRotation(g.scales, g.rotations);
  ThreadPool pool(threads);
  GaussianRasterizer r(threads > 1 ? &pool : nullptr, settings);
  RenderAndGrad out;
  out.img = r.Forward(cam, {&g.means, &cov, &g.opacity_logits, &g.colors});
  const int type = settings.double_precision ? CV_64F : CV_32F;
  cv::Mat gc(cam.height, cam.width, CV_MAKETYPE(type, 3)), ga(cam.height, cam.width, type),
      gd(cam.height, cam.width, type);
  cv::RNG rng(9);
  rng.fill(gc, cv::RNG::UNIFORM, -1, 1);
  rng.fill(ga, cv::RNG::UNIFORM, -1, 1);
  rng.fill(gd, cv::RNG::UNIFORM, -1, 1);
  out.grad = r.Backward(gc, ga, with_depth_grad ? gd : cv::Mat());
  return out;
}

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

void ExpectIdentical(const RenderAndGrad& a, const RenderAndGrad& b, const std::string& what) {
  EXPECT_TRUE(SameBits(a.img.color, b.img.color)) << what;
  EXPECT_TRUE(SameBits(a.img.alpha, b.img.alpha)) << what;
  EXPECT_TRUE(SameBits(a.img.depth, b.img.depth)) << what;
  EXPECT_TRUE(a.grad.means == b.grad.means) << what;
  EXPECT_TRUE(a.grad.covariances == b.grad.covariances) << what;
  EXPECT_TRUE(a.grad.opacity_logits == b.grad.opacity_logits) << what;
  EXPECT_TRUE(a.grad.colors == b.grad.colors) << what;
}

camera::PinholeCamera WideCamera() {
  camera::PinholeCamera cam = SmallCamera();
  cam.width = 83;  // partial tiles on the right and at the bottom
  cam.height = 61;
  cam.fx = cam.fy = 120;
  cam.cx = 41;
  cam.cy = 30.5;
  return cam;
}

// Per-tile gradient records are summed per Gaussian in a fixed order: the images and the
// gradients do not depend on the number of threads, bit for bit.
TEST(GaussianRasterizer, ForwardAndBackwardIndependentOfThreadCount) {
  const camera::PinholeCamera cam = WideCamera();
  const GaussianCloud g = DenseScene(300, 21);
  const RenderAndGrad one = RenderWith(g, cam, 1, {}, true);
  EXPECT_GT(cv::norm(one.img.alpha, cv::NORM_INF), 0.5);
  EXPECT_GT(one.grad.means.norm(), 0.0);
  for (const int threads : {2, 3, 5}) {
    ExpectIdentical(one, RenderWith(g, cam, threads, {}, true), "threads " + std::to_string(threads));
  }
  // Without a depth gradient the depth term drops out of the backward and nothing else changes.
  const RenderAndGrad no_depth = RenderWith(g, cam, 2, {}, false);
  EXPECT_TRUE(no_depth.grad.colors == one.grad.colors);
  EXPECT_FALSE(no_depth.grad.means == one.grad.means);
}

// The AVX2 / AVX-512 builds of the kernels (where the CPU has them) evaluate the same float
// expressions as the baseline build: bit-identical results, in float and in double.
TEST(GaussianRasterizer, SimdBuildsMatchBaselineExactly) {
#if defined(__x86_64__) || defined(__i386__)
  // Without AVX2 both renders would take the baseline kernel and the comparison would be of the
  // baseline with itself.
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: no SIMD kernel to compare";
#else
  GTEST_SKIP() << "SIMD kernels exist only on x86-64";
#endif
  const camera::PinholeCamera cam = WideCamera();
  const GaussianCloud g = DenseScene(200, 23);
  for (const bool dbl : {false, true}) {
    RasterSettings simd, base;
    simd.double_precision = base.double_precision = dbl;
    base.use_simd = false;
    ExpectIdentical(RenderWith(g, cam, 2, simd, true), RenderWith(g, cam, 2, base, true), dbl ? "double" : "float");
  }
}

// The float kernels against the double ones on the dense scene (images and gradients), so a
// float-only mistake in a code path the small gradient scenes miss would show.
TEST(GaussianRasterizer, FloatMatchesDoubleOnDenseScene) {
  const camera::PinholeCamera cam = WideCamera();
  const GaussianCloud g = DenseScene(300, 25);
  RasterSettings sd;
  sd.double_precision = true;
  const RenderAndGrad f = RenderWith(g, cam, 2, {}, true), d = RenderWith(g, cam, 2, sd, true);
  cv::Mat fc, fa;
  f.img.color.convertTo(fc, CV_64F);
  f.img.alpha.convertTo(fa, CV_64F);
  EXPECT_LT(cv::norm(fc, d.img.color, cv::NORM_INF), 1e-4);
  EXPECT_LT(cv::norm(fa, d.img.alpha, cv::NORM_INF), 1e-4);
  EXPECT_LT((f.grad.colors - d.grad.colors).norm(), 1e-4 * d.grad.colors.norm());
  EXPECT_LT((f.grad.opacity_logits - d.grad.opacity_logits).norm(), 1e-3 * d.grad.opacity_logits.norm());
  EXPECT_LT((f.grad.means - d.grad.means).norm(), 1e-3 * d.grad.means.norm());
  EXPECT_LT((f.grad.covariances - d.grad.covariances).norm(), 1e-3 * d.grad.covariances.norm());
}

}  // namespace
}  // namespace hoi::splat
