#include "hoi/body/pose_gradient.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/testing/test_data.h"
#include "mannequin_cache.h"

namespace fs = std::filesystem;

namespace hoi::body {
namespace {

// L = Σ_i g_i·x_i with a fixed random g, so dL/dx = g.
double Loss(const SmplxModel& m, const SmplxParams& p, const Points& g, const ForwardOptions& o) {
  return (m.Forward(p, o).vertices.array() * g.array()).sum();
}

struct CheckResult {
  double max_abs_error = 0, max_abs_gradient = 0;
};

// Analytic gradient against central differences (step h) on all 66 root + body coordinates.
CheckResult Check(const SmplxModel& m, const SmplxParams& p, const ForwardOptions& options, double h,
                  std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  Points g(m.NumVertices(), 3);
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = n01(rng);
  ForwardOptions keep = options;
  keep.keep_rest = true;
  const SmplxOutput fwd = m.Forward(p, keep);
  const SmplxPoseGradient grad(m);
  const PoseGradientMatrix a = grad.Compute(p, fwd, g, options);
  CheckResult r;
  for (int j = 0; j < kNumPoseGradientJoints; ++j) {
    for (int c = 0; c < 3; ++c) {
      SmplxParams plus = p, minus = p;
      double& vp = j == 0 ? plus.root_pose[c] : plus.body_pose[3 * (j - 1) + c];
      double& vm = j == 0 ? minus.root_pose[c] : minus.body_pose[3 * (j - 1) + c];
      vp += h;
      vm -= h;
      const double fd = (Loss(m, plus, g, options) - Loss(m, minus, g, options)) / (2 * h);
      r.max_abs_error = std::max(r.max_abs_error, std::abs(fd - a(j, c)));
      r.max_abs_gradient = std::max(r.max_abs_gradient, std::abs(fd));
    }
  }
  return r;
}

SmplxParams RandomPose(std::uint32_t seed, double amplitude, int betas) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  SmplxParams p;
  for (int k = 0; k < 3; ++k) p.root_pose[k] = u(rng);
  for (int k = 0; k < 63; ++k) p.body_pose[k] = u(rng);
  for (int k = 0; k < 45; ++k) p.lhand_pose[k] = 0.3 * u(rng), p.rhand_pose[k] = 0.3 * u(rng);
  p.jaw_pose = Eigen::Vector3d(0.1, 0, 0);
  p.betas = Eigen::VectorXd::Zero(betas);
  for (int k = 0; k < betas; ++k) p.betas[k] = u(rng);
  p.transl = Eigen::Vector3d(0.1, -0.2, 3.0);
  return p;
}

const SmplxModel& Mannequin() {
  static const SmplxModel m = SmplxModel::Load(testing::CachedMannequinPath());
  return m;
}

TEST(PoseGradient, RodriguesDerivativesMatchFiniteDifferences) {
  for (const Eigen::Vector3d& v :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e-7, -2e-7, 3e-8), Eigen::Vector3d(0.003, -0.002, 0.001),
        Eigen::Vector3d(0.4, -0.7, 0.2), Eigen::Vector3d(0, 3.1, 0.02)}) {
    Eigen::Matrix3d r, dr[3];
    RodriguesWithDerivatives(v, &r, dr);
    EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
    for (int c = 0; c < 3; ++c) {
      const double h = 1e-6;
      Eigen::Matrix3d rp, rm, tmp[3];
      RodriguesWithDerivatives(v + h * Eigen::Vector3d::Unit(c), &rp, tmp);
      RodriguesWithDerivatives(v - h * Eigen::Vector3d::Unit(c), &rm, tmp);
      EXPECT_LT(((rp - rm) / (2 * h) - dr[c]).cwiseAbs().maxCoeff(), 1e-8) << "v " << v.transpose() << " k " << c;
    }
  }
  // At zero, dR/dv_k = [e_k]×.
  Eigen::Matrix3d r, dr[3];
  RodriguesWithDerivatives(Eigen::Vector3d::Zero(), &r, dr);
  EXPECT_DOUBLE_EQ(dr[2](1, 0), 1.0);
  EXPECT_DOUBLE_EQ(dr[2](0, 1), -1.0);
}

TEST(PoseGradient, MannequinMatchesCentralDifferencesWithoutPoseBlendShapes) {
  ForwardOptions o;
  o.pose_blend_shapes = false;
  const CheckResult r = Check(Mannequin(), RandomPose(7, 0.6, 10), o, 1e-5, 11);
  std::printf("mannequin, no pose blend shapes: max |grad| %.4g, max abs error %.3g (relative %.3g)\n",
              r.max_abs_gradient, r.max_abs_error, r.max_abs_error / r.max_abs_gradient);
  EXPECT_GT(r.max_abs_gradient, 1.0);
  EXPECT_LT(r.max_abs_error, 1e-6 * r.max_abs_gradient);
}

TEST(PoseGradient, MannequinMatchesCentralDifferencesWithPoseBlendShapes) {
  // The forward pass rounds the pose feature and posedirs to float32, so the step is larger.
  const CheckResult r = Check(Mannequin(), RandomPose(8, 0.6, 10), {}, 1e-4, 12);
  std::printf("mannequin, with pose blend shapes: max |grad| %.4g, max abs error %.3g (relative %.3g)\n",
              r.max_abs_gradient, r.max_abs_error, r.max_abs_error / r.max_abs_gradient);
  EXPECT_LT(r.max_abs_error, 1e-4 * r.max_abs_gradient);
  // Dropping the pose blend shapes from the analytic side must show up: the check is sensitive.
  const SmplxModel& m = Mannequin();
  const SmplxParams p = RandomPose(8, 0.6, 10);
  Points g = Points::Zero(m.NumVertices(), 3);
  g.col(1).setOnes();
  ForwardOptions keep;
  keep.keep_rest = true;
  const SmplxOutput fwd = m.Forward(p, keep);
  ForwardOptions no_blend;
  no_blend.pose_blend_shapes = false;
  const SmplxPoseGradient grad(m);
  const double diff = (grad.Compute(p, fwd, g, {}) - grad.Compute(p, fwd, g, no_blend)).cwiseAbs().maxCoeff();
  EXPECT_GT(diff, 1e-4) << "the mannequin's pose correctives should change the gradient";
}

TEST(PoseGradient, MannequinAtZeroAndNearPiRotations) {
  SmplxParams p;  // T-pose: every rotation exactly zero
  CheckResult r = Check(Mannequin(), p, {}, 1e-4, 13);
  EXPECT_LT(r.max_abs_error, 1e-4 * r.max_abs_gradient) << "zero pose";
  p.body_pose.segment<3>(3 * 17) = Eigen::Vector3d(0.05, 3.05, 0.1);  // left elbow (joint 18) near π
  p.root_pose = Eigen::Vector3d(0, 0, -3.1);
  r = Check(Mannequin(), p, {}, 1e-4, 14);
  EXPECT_LT(r.max_abs_error, 1e-4 * r.max_abs_gradient) << "near π";
}

TEST(PoseGradient, SharedSyntheticModelMatchesCentralDifferences) {
  const fs::path dir = hoi::testing::TestData("smplx");
  if (!fs::exists(dir / "cases.json")) GTEST_SKIP() << "no shared SMPL-X test model at " << dir;
  const nlohmann::json cases = ReadJsonFile(dir / "cases.json");
  const SmplxModel m = SmplxModel::Load(dir / cases["model"]["deflate"].get<std::string>());
  for (const bool blend : {false, true}) {
    ForwardOptions o;
    o.pose_blend_shapes = blend;
    const CheckResult r = Check(m, RandomPose(21, 0.8, 20), o, blend ? 1e-4 : 1e-5, 22);
    std::printf("synthetic SMPL-X model, pose blend shapes %d: max |grad| %.4g, max abs error %.3g (relative %.3g)\n",
                blend, r.max_abs_gradient, r.max_abs_error, r.max_abs_error / r.max_abs_gradient);
    EXPECT_GT(r.max_abs_gradient, 1.0);
    EXPECT_LT(r.max_abs_error, (blend ? 1e-4 : 1e-6) * r.max_abs_gradient) << "pose blend shapes " << blend;
  }
}

TEST(PoseGradient, RejectsAForwardPassWithoutRestData) {
  const SmplxModel& m = Mannequin();
  const SmplxParams p;
  const SmplxOutput fwd = m.Forward(p);  // keep_rest off
  EXPECT_EQ(fwd.rest_vertices.rows(), 0);
  const SmplxPoseGradient grad(m);
  EXPECT_THROW(grad.Compute(p, fwd, Points::Zero(m.NumVertices(), 3)), Error);
  ForwardOptions keep;
  keep.keep_rest = true;
  EXPECT_THROW(grad.Compute(p, m.Forward(p, keep), Points::Zero(3, 3)), Error);
}

}  // namespace
}  // namespace hoi::body
