#include "hoi/splat/body_pose_correction.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <filesystem>
#include <random>

#include "hoi/body/mannequin.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/mesh/primitives.h"
#include "hoi/splat/hoi_optimizer.h"
#include "hoi/splat/losses.h"
#include "hoi/splat/rasterizer.h"
#include "hoi/testing/toy_scene.h"

namespace fs = std::filesystem;

namespace hoi::splat {
namespace {

const body::SmplxModel& Mannequin() {
  static const body::SmplxModel m = [] {
    const fs::path dir = fs::path(HOI_BINARY_DIR) / "test_cache";
    fs::create_directories(dir);
    const fs::path path = dir / ("splat-mannequin-" + std::to_string(::getpid()) + ".npz");
    body::WriteMannequinModel(path);
    body::SmplxModel model = body::SmplxModel::Load(path);
    fs::remove(path);
    return model;
  }();
  return m;
}

// Arms lowered from the T-pose, elbows slightly bent.
body::SmplxParams RelaxedPose() {
  body::SmplxParams p;
  p.body_pose.segment<3>(3 * 15) = Eigen::Vector3d(0, 0, -0.9);  // left shoulder (joint 16)
  p.body_pose.segment<3>(3 * 16) = Eigen::Vector3d(0, 0, 0.9);   // right shoulder (joint 17)
  p.body_pose.segment<3>(3 * 17) = Eigen::Vector3d(0, -0.3, 0);  // left elbow
  p.body_pose.segment<3>(3 * 18) = Eigen::Vector3d(0, 0.3, 0);   // right elbow
  return p;
}

// Body frame → camera frame: turned to face the camera (the model looks along +z, the camera
// along +z with y down): rotate 180° about x, 3.2 m away.
geometry::Sim3 WorldFromBody() {
  geometry::Sim3 s;
  s.rotation = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  s.translation = Eigen::Vector3d(0, 0, 3.2);
  return s;
}

TEST(BodyPoseCorrection, GradientMatchesCentralDifferencesInTheWorkingFrame) {
  BodyPoseCorrectionOptions o;
  o.prior_weight = 0.3;
  o.learn_root = true;
  geometry::Sim3 w = WorldFromBody();
  w.scale = 1.3;
  BodyPoseCorrection c(Mannequin(), RelaxedPose(), w, o);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0, 1);
  Points g(c.Vertices().rows(), 3);
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = n01(rng);
  // Move δ away from zero first (one step), so the prior's gradient is non-zero too.
  c.Step(g);
  ASSERT_GT(c.Correction().cwiseAbs().maxCoeff(), 0.0);
  const body::PoseGradientMatrix a = c.Gradient(g);
  // L(δ) = Σ g·x(δ) + w·|δ|², evaluated through the model directly.
  auto loss = [&](const body::PoseGradientMatrix& delta) {
    body::SmplxParams p = RelaxedPose();
    p.root_pose += delta.row(0).transpose();
    for (int j = 0; j < 21; ++j) p.body_pose.segment<3>(3 * j) += delta.row(1 + j).transpose();
    const Points x = PosedHumanMesh(Mannequin(), p, w).vertices;
    return (x.array() * g.array()).sum() + o.prior_weight * delta.squaredNorm();
  };
  double max_err = 0, max_g = 0;
  for (int j = 0; j < 22; ++j) {
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-4;
      body::PoseGradientMatrix dp = c.Correction(), dm = c.Correction();
      dp(j, k) += h;
      dm(j, k) -= h;
      const double fd = (loss(dp) - loss(dm)) / (2 * h);
      max_err = std::max(max_err, std::abs(fd - a(j, k)));
      max_g = std::max(max_g, std::abs(fd));
    }
  }
  std::printf("working-frame pose gradient: max |grad| %.4g, max abs error %.3g\n", max_g, max_err);
  EXPECT_GT(max_g, 1.0);
  EXPECT_LT(max_err, 1e-4 * max_g);
  // Without learn_root the root row is zero.
  o.learn_root = false;
  BodyPoseCorrection fixed_root(Mannequin(), RelaxedPose(), w, o);
  EXPECT_EQ(fixed_root.Gradient(g).row(0).norm(), 0.0);
  EXPECT_THROW(fixed_root.Gradient(Points::Zero(3, 3)), Error);
}

TEST(BodyPoseCorrection, StepsDescendAQuadraticVertexLoss) {
  // L = ½|x − x_true|²: the corrections recover a perturbed shoulder from vertex targets.
  const body::SmplxParams truth = RelaxedPose();
  body::SmplxParams start = truth;
  start.body_pose.segment<3>(3 * 15) += Eigen::Vector3d(0.1, 0.05, 0.3);
  const Points target = PosedHumanMesh(Mannequin(), truth, WorldFromBody()).vertices;
  BodyPoseCorrectionOptions o;
  o.learning_rate = 0.02;
  BodyPoseCorrection c(Mannequin(), start, WorldFromBody(), o);
  const double e0 = (c.Vertices() - target).rowwise().norm().mean();
  for (int it = 0; it < 400; ++it) c.Step(Points(c.Vertices() - target));
  const double e1 = (c.Vertices() - target).rowwise().norm().mean();
  EXPECT_LT(e1, 0.1 * e0) << e0 << " -> " << e1;
  const Eigen::Vector3d recovered = c.CorrectedParams().body_pose.segment<3>(3 * 15);
  EXPECT_LT((recovered - truth.body_pose.segment<3>(3 * 15)).norm(), 0.08);  // the collar shares the motion
}

TEST(BodyPoseCorrection, RotatesAnisotropicCovariancesWithTheLimb) {
  BodyPoseCorrectionOptions o;
  BodyPoseCorrection c(Mannequin(), RelaxedPose(), WorldFromBody(), o);
  const int nv = static_cast<int>(c.Vertices().rows());
  Covariances iso(nv, 6), aniso(nv, 6);
  for (int i = 0; i < nv; ++i) {
    iso.row(i) << 1e-4, 0, 0, 1e-4, 0, 1e-4;
    aniso.row(i) << 4e-4, 0, 0, 1e-4, 0, 1e-4;  // long along x
  }
  Covariances cov = aniso;
  EXPECT_FALSE(c.UpdateCovariances(iso, &cov, 0));
  // Drive the left elbow by a known rotation through the prior-free quadratic loss.
  body::SmplxParams bent = RelaxedPose();
  bent.body_pose.segment<3>(3 * 17) += Eigen::Vector3d(0, -0.5, 0);
  const Points target = PosedHumanMesh(Mannequin(), bent, WorldFromBody()).vertices;
  o.learning_rate = 0.02;
  BodyPoseCorrection d(Mannequin(), RelaxedPose(), WorldFromBody(), o);
  for (int it = 0; it < 150; ++it) d.Step(Points(d.Vertices() - target));
  ASSERT_TRUE(d.UpdateCovariances(aniso, &cov, 0));
  // A vertex near the left wrist (largest +x in the body frame) turns with the forearm: its
  // covariance stays a rotation of the original (same eigenvalues), no longer axis-aligned.
  const Points rest = Mannequin().Template();
  Eigen::Index wrist = 0;
  rest.col(0).maxCoeff(&wrist);
  const Eigen::Matrix3d m = CovarianceMatrix(cov, static_cast<int>(wrist));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
  EXPECT_NEAR(es.eigenvalues()(2), 4e-4, 2e-6);
  EXPECT_NEAR(es.eigenvalues()(0), 1e-4, 2e-6);
  EXPECT_GT(std::abs(m(0, 2)) + std::abs(m(0, 1)), 3e-5);
}

// A camera 3.2 m in front of the mannequin; photo and masks rendered from meshes.
// The toy scene's parts (hoi/testing/toy_scene.h) with the mannequin as the human, in its TRUE pose.
using BodyScene = hoi::testing::ToyHoiScene;

BodyScene MakeBodyScene(const body::SmplxParams& truth) {
  BodyScene s;
  // About 190 px of body height, as a dataset human at 28 m, f ≈ 3,150 px after rescaling.
  s.camera.width = 200;
  s.camera.height = 256;
  s.camera.fx = s.camera.fy = 360;
  s.camera.cx = 99.5;
  s.camera.cy = 127.5;
  s.human = PosedHumanMesh(Mannequin(), truth, WorldFromBody());
  s.human.colors = mesh::Colors::Constant(s.human.NumVertices(), 3, 0.8f);
  for (int i = 0; i < s.human.NumVertices(); ++i) s.human.colors(i, 2) = 0.3f;
  mesh::TriangleMesh ball = mesh::MakeIcosphere(3, 0.15);
  ball.colors = mesh::Colors::Constant(ball.NumVertices(), 3, 0.2f);
  for (int i = 0; i < ball.NumVertices(); ++i) ball.colors(i, 1) = 0.9f;
  s.object = ball.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.45, 0.45, 3.0), 1.0});
  s.Render();
  return s;
}

TEST(BodyPoseCorrection, SilhouetteLossGradientThroughTheRasterizerMatchesFiniteDifferences) {
  const body::SmplxParams truth = RelaxedPose();
  const BodyScene s = MakeBodyScene(truth);
  body::SmplxParams start = truth;
  start.body_pose.segment<3>(3 * 15) += Eigen::Vector3d(0, 0, 0.35);
  BodyPoseCorrection c(Mannequin(), start, WorldFromBody(), {});
  const int nv = static_cast<int>(c.Vertices().rows());
  Covariances cov(nv, 6);
  for (int i = 0; i < nv; ++i) cov.row(i) << 4e-5, 0, 0, 4e-5, 0, 4e-5;  // σ ≈ 6 mm ≈ 0.7 px
  const Eigen::VectorXd logits = Eigen::VectorXd::Constant(nv, Logit(0.5));
  const Colors3 colors = Colors3::Constant(nv, 3, 0.5);
  cv::Mat target;
  s.human_mask.convertTo(target, CV_64FC1, 1.0 / 255.0);
  RasterSettings rs;
  rs.double_precision = true;
  auto loss = [&](const Points& means, Points* g_means) {
    GaussianRasterizer r(nullptr, rs);
    const RenderImages out = r.Forward(s.camera, {&means, &cov, &logits, &colors});
    cv::Mat g;
    const double l = MaskL2Loss(out.alpha, target, &g);
    if (g_means) *g_means = r.Backward(cv::Mat(), g, cv::Mat()).means;
    return l;
  };
  Points g_means;
  loss(c.Vertices(), &g_means);
  const body::PoseGradientMatrix a = c.Gradient(g_means);
  double max_err = 0;
  for (const int j : {16, 18, 1, 3}) {  // left shoulder, left elbow, left hip, spine1
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-3;  // smaller steps see the 1/255 alpha cut-off's jumps
      body::SmplxParams p = start, m = start;
      p.body_pose[3 * (j - 1) + k] += h;
      m.body_pose[3 * (j - 1) + k] -= h;
      const double fd = (loss(PosedHumanMesh(Mannequin(), p, WorldFromBody()).vertices, nullptr) -
                         loss(PosedHumanMesh(Mannequin(), m, WorldFromBody()).vertices, nullptr)) /
                        (2 * h);
      std::printf("joint %d axis %d: analytic %.6g, central difference %.6g\n", j, k, a(j, k), fd);
      max_err = std::max(max_err, std::abs(fd - a(j, k)));
    }
  }
  // Raising the arm back down (−z on the left shoulder) lowers the silhouette loss.
  EXPECT_GT(a(16, 2), 0.0);
  EXPECT_LT(max_err, 0.1 * a.cwiseAbs().maxCoeff());  // measured 4.6 %: the cut-offs make the loss piecewise
}

// Runs stage 1 (rendering losses only) from `start`, with and without corrections; returns
// the mean vertex errors to the true body (metres).
struct ArmRun {
  double without = 0, with = 0;
  OptimizerResult result_with;
};

ArmRun RunArm(const BodyScene& s, const body::SmplxParams& start) {
  OptimizerInput in;
  in.image = s.image;
  in.human_mask = s.human_mask;
  in.object_mask = s.object_mask;
  in.camera = s.camera;
  in.object = s.object;
  in.smplx_model = &Mannequin();
  in.smplx_params = start;
  in.world_from_body = WorldFromBody();
  in.human = PosedHumanMesh(Mannequin(), start, WorldFromBody());
  nlohmann::json cfg = DefaultOptimizerConfig();
  cfg["image_long_side"] = 256;
  cfg["init"]["object_gaussians"] = 500;
  cfg["iterations"]["stage1"] = 60;
  cfg["iterations"]["stage2"] = 0;
  cfg["threads"] = 2;
  ArmRun r;
  r.result_with = OptimizeHoi(in, cfg);
  cfg["learn"]["body_pose"] = false;
  const OptimizerResult without = OptimizeHoi(in, cfg);
  auto error = [&](const Points& v) { return (v - s.human.vertices).rowwise().norm().mean(); };
  std::printf("optimizer wall time: %.3f s with corrections, %.3f s without (%zu iterations)\n", r.result_with.seconds,
              without.seconds, without.losses.size());
  r.without = error(without.human_vertices);
  r.with = error(r.result_with.human_vertices);
  EXPECT_NEAR(r.without, error(in.human.vertices), 1e-12) << "the human must stay fixed without corrections";
  EXPECT_FALSE(without.body_params.has_value());
  return r;
}

TEST(BodyPoseCorrection, OptimizerCorrectsAPerturbedArmFromTheImage) {
  const body::SmplxParams truth = RelaxedPose();
  const BodyScene s = MakeBodyScene(truth);
  ASSERT_GT(cv::countNonZero(s.human_mask), 3000);
  body::SmplxParams start = truth;
  start.body_pose.segment<3>(3 * 15) += Eigen::Vector3d(0, 0, 0.35);  // left arm raised by 20°
  const ArmRun r = RunArm(s, start);
  std::printf("mean vertex error to the true pose: without corrections %.2f mm, with %.2f mm\n", 1e3 * r.without,
              1e3 * r.with);
  ASSERT_TRUE(r.result_with.body_params.has_value());
  EXPECT_EQ(r.result_with.body_pose_correction.rows(), 22);
  ASSERT_TRUE(r.result_with.losses.back().terms.count("pose_prior"));
  EXPECT_LT(r.with, 0.8 * r.without);
  // The arm comes down: shoulder + collar rotations about the body's forward axis go negative.
  const Eigen::MatrixXd& d = r.result_with.body_pose_correction;
  EXPECT_LT(d(16, 2) + d(13, 2), -0.05);
  // Started from the truth, the corrections stay put (no drift from the Gaussian render's bias).
  const ArmRun at_truth = RunArm(s, truth);
  std::printf("started from the true pose: %.2f mm after\n", 1e3 * at_truth.with);
  EXPECT_LT(at_truth.with, 2e-3);
}

TEST(BodyPoseCorrection, OptimizerRejectsAHumanThatIsNotTheModel) {
  const BodyScene s = MakeBodyScene(RelaxedPose());
  OptimizerInput in;
  in.image = s.image;
  in.human_mask = s.human_mask;
  in.object_mask = s.object_mask;
  in.camera = s.camera;
  in.object = s.object;
  in.smplx_model = &Mannequin();
  in.smplx_params = body::SmplxParams();  // T-pose, but the mesh is the relaxed pose
  in.world_from_body = WorldFromBody();
  in.human = s.human;
  EXPECT_THROW(OptimizeHoi(in, DefaultOptimizerConfig()), Error);
  nlohmann::json cfg = DefaultOptimizerConfig();
  cfg["hoi_loss"]["pose_prior"]["weight"] = -1.0;
  EXPECT_THROW(OptimizerOptions::FromJson(cfg), Error);
}

}  // namespace
}  // namespace hoi::splat
