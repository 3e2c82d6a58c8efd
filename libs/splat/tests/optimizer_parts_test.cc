#include "hoi/splat/optimizer_parts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "hoi/core/error.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/mesh/primitives.h"
#include "hoi/splat/losses.h"
#include "hoi/testing/toy_scene.h"

namespace hoi::splat {
namespace {

// A 64×48 camera at the origin looking down +z, f = 80 px.
camera::PinholeCamera SmallCamera() { return hoi::testing::CentredCamera(64, 48, 80); }

TEST(OptimizerParts, InitGaussiansSizesEachGaussianByItsNeighboursAndColoursItFromItsPixel) {
  const camera::PinholeCamera cam = SmallCamera();
  // Working image: red = column/255, green = row/255, so a colour says which pixel it came from.
  cv::Mat img(cam.height, cam.width, CV_32FC3);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) img.at<cv::Vec3f>(v, u) = cv::Vec3f(u / 255.0f, v / 255.0f, 0.5f);
  // Human: a box of half extents (0.1, 0.2, 0.05) 3 m away; each corner's 3 nearest corners are
  // at 0.1, 0.2 (edges) and √0.05 m (the diagonal of the 0.2 × 0.1 face).
  const mesh::TriangleMesh human =
      mesh::MakeBox(Eigen::Vector3d(0.1, 0.2, 0.05)).Transformed({Eigen::Matrix3d::Identity(), {0, 0, 3}, 1.0});
  // Object: a regular tetrahedron of edge a (every vertex's 3 neighbours at a), no colours.
  const double a = 0.3;
  mesh::TriangleMesh object;
  object.vertices.resize(4, 3);
  object.vertices << 1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1;
  object.vertices *= a / std::sqrt(8.0);
  object.vertices.rowwise() += Eigen::RowVector3d(0.2, 0, 3.5);
  object.faces.resize(4, 3);
  object.faces << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;
  OptimizerOptions::Init init;
  init.object_source = "vertices";  // fewer vertices than object_gaussians: exactly the vertices
  init.knn = 3;
  init.human_sigma2_factor = 0.1;
  init.object_sigma2_factor = 2.0;
  init.opacity = 0.2;
  init.backface_opacity = 1e-3;

  const InitialGaussians g = InitGaussians(human, object, img, cam, init, 1);
  ASSERT_EQ(g.num_human, 8);
  ASSERT_EQ(g.NumObject(), 4);
  const double d_h = (0.1 + 0.2 + std::sqrt(0.05)) / 3.0;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d x = g.means.row(i).transpose();
    const Eigen::Vector3d expected = i < 8 ? Eigen::Vector3d(human.vertices.row(i).transpose())
                                           : Eigen::Vector3d(object.vertices.row(i - 8).transpose());
    EXPECT_EQ(x, expected);
    const double s2 = i < 8 ? 0.1 * d_h * d_h : 2.0 * a * a;
    EXPECT_NEAR(g.covariances(i, 0), s2, 1e-12) << i;
    EXPECT_EQ(g.covariances(i, 1), 0.0);
    EXPECT_EQ(g.covariances(i, 3), g.covariances(i, 0));
    EXPECT_EQ(g.covariances(i, 5), g.covariances(i, 0));
    // The far corners (z = 3.05) face away from the camera; the object never gets the back-face opacity.
    const double opacity = i < 8 && x.z() > 3 ? 1e-3 : 0.2;
    EXPECT_NEAR(Sigmoid(g.opacity_logits(i)), opacity, 1e-12) << i;
    const Eigen::Vector2d px = cam.Project(x);
    EXPECT_FLOAT_EQ(static_cast<float>(g.colors(i, 0)), std::lround(px.x()) / 255.0f) << i;
    EXPECT_FLOAT_EQ(static_cast<float>(g.colors(i, 1)), std::lround(px.y()) / 255.0f) << i;
  }
}

TEST(OptimizerParts, HoiLengthScaleIsTheCubeRootOfTheVolumeOrTheLongestSide) {
  EXPECT_NEAR(HoiLengthScale(mesh::MakeBox(Eigen::Vector3d(0.1, 0.2, 0.4))), std::cbrt(0.2 * 0.4 * 0.8), 1e-12);
  mesh::TriangleMesh flat;  // one triangle: no volume
  flat.vertices.resize(3, 3);
  flat.vertices << 0, 0, 0, 0.5, 0, 0, 0, 0.25, 0;
  flat.faces.resize(1, 3);
  flat.faces << 0, 1, 2;
  EXPECT_DOUBLE_EQ(HoiLengthScale(flat), 0.5);
}

// L(x, Σ) = Σ_i a_i·x_i + Σ_i tr(B_i Σ_i) over moved object Gaussians, for the gradient checks.
struct LinearLoss {
  Points a;
  std::vector<Eigen::Matrix3d> b;  // symmetric
  double operator()(const Points& means, const Covariances& cov) const {
    double l = 0;
    for (int i = 0; i < means.rows(); ++i) l += a.row(i).dot(means.row(i)) + (b[i] * CovarianceMatrix(cov, i)).trace();
    return l;
  }
};

TEST(OptimizerParts, PoseParameterisationGradientMatchesFiniteDifferences) {
  camera::PinholeCamera cam = SmallCamera();
  cam.cam_from_world_rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0.1, -0.2, 0.05));
  cam.cam_from_world_translation = Eigen::Vector3d(0.3, -0.1, 0.5);
  const Eigen::Vector3d centre(0.2, 0.1, 4.0);
  const ObjectPoseParameterisation pose(centre, cam);
  // The basis is orthonormal and its third column the ray from the camera centre through c.
  EXPECT_TRUE((pose.Basis().transpose() * pose.Basis()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_TRUE(pose.Ray().isApprox((centre - CameraCentre(cam)).normalized(), 1e-12));

  std::srand(7);
  const int no = 5;
  const Points means0 = Points::Random(no, 3) * 0.2 + Eigen::VectorXd::Ones(no) * centre.transpose();
  Covariances cov0(no, 6);
  LinearLoss loss;
  loss.a = Points::Random(no, 3);
  for (int i = 0; i < no; ++i) {
    const Eigen::Matrix3d m = Eigen::Matrix3d::Random();
    SetCovariance(cov0, i, 0.01 * (m * m.transpose() + Eigen::Matrix3d::Identity()));
    const Eigen::Matrix3d r = Eigen::Matrix3d::Random();
    loss.b.push_back(r + r.transpose());
  }
  Eigen::VectorXd p(7);
  p << 0.3, -0.2, 0.4, 0.05, -0.03, 0.2, 0.15;
  auto evaluate = [&](const Eigen::VectorXd& q) {
    Points means(no, 3);
    Covariances cov(no, 6);
    pose.Apply(pose.Unpack(q), means0, cov0, 0, &means, &cov);
    return loss(means, cov);
  };
  Points means(no, 3);
  Covariances cov(no, 6), g_cov(no, 6);
  const ObjectPoseParameterisation::Pose now = pose.Unpack(p);
  pose.Apply(now, means0, cov0, 0, &means, &cov);
  for (int i = 0; i < no; ++i) SetCovarianceGradient(g_cov, i, loss.b[i]);
  ObjectPoseParameterisation::Gradient g;
  pose.AddGaussianGradients(now, means, cov, loss.a, g_cov, 0, no, &g);
  const Eigen::Matrix<double, 7, 1> analytic = pose.ParameterGradient(p, g);
  for (int k = 0; k < 7; ++k) {
    Eigen::VectorXd hi = p, lo = p;
    hi(k) += 1e-6;
    lo(k) -= 1e-6;
    const double fd = (evaluate(hi) - evaluate(lo)) / 2e-6;
    EXPECT_NEAR(analytic(k), fd, 1e-6 * std::max(1.0, std::abs(fd))) << "parameter " << k;
  }
  // Delta is the same map as Apply.
  const geometry::Sim3 delta = pose.Delta(now);
  for (int i = 0; i < no; ++i)
    EXPECT_TRUE((delta * Eigen::Vector3d(means0.row(i).transpose())).isApprox(means.row(i).transpose(), 1e-12));
  // The contact rule: a point gradient without the scale leaves dL/dlog_s alone.
  ObjectPoseParameterisation::Gradient contact;
  pose.AddPointGradient(now, means.row(0).transpose(), Eigen::Vector3d(1, 2, 3), false, &contact);
  EXPECT_EQ(contact.log_scale, 0.0);
  EXPECT_EQ(contact.translation, Eigen::Vector3d(1, 2, 3));
}

TEST(OptimizerParts, VisibilityWeightIsZeroOnTheDilatedOtherMask) {
  cv::Mat other = cv::Mat::zeros(9, 9, CV_32FC1);
  other.at<float>(4, 4) = 1;
  other.at<float>(0, 8) = 0.25f;  // a soft border pixel
  const cv::Mat w0 = VisibilityWeight(other, 0), w1 = VisibilityWeight(other, 1);
  EXPECT_EQ(w0.at<float>(4, 4), 0.0f);
  EXPECT_EQ(w0.at<float>(4, 5), 1.0f);
  EXPECT_EQ(w0.at<float>(0, 8), 0.75f);
  for (int v = 0; v < 9; ++v)
    for (int u = 0; u < 9; ++u) {
      const bool near_centre = std::abs(v - 4) <= 1 && std::abs(u - 4) <= 1;
      const bool near_corner = v <= 1 && u >= 7;
      EXPECT_EQ(w1.at<float>(v, u), near_centre ? 0.0f : near_corner ? 0.75f : 1.0f) << v << "," << u;
    }
  EXPECT_THROW(VisibilityWeight(other, -1), Error);
}

TEST(OptimizerParts, RenderTargetsWeightTheSingleBodyMasksByTheOthersVisibility) {
  // Human on the left half, object on the right half (full resolution 8×4, working 8×4).
  cv::Mat image(4, 8, CV_8UC3, cv::Scalar(255, 128, 0)), human = cv::Mat::zeros(4, 8, CV_8UC1);
  cv::Mat object = cv::Mat::zeros(4, 8, CV_8UC1);
  human.colRange(0, 4).setTo(255);
  object.colRange(4, 8).setTo(255);
  OptimizerOptions::RenderLoss o;
  o.occlusion.object = true;
  o.occlusion.human = false;
  o.occlusion.dilate_px = 1;
  const RenderTargets t = MakeRenderTargets(image, human, object, cv::Size(8, 4), o);
  EXPECT_TRUE(t.visible[0].empty());
  EXPECT_TRUE(t.visible[1].empty());
  // The object's target: its mask where the dilated human mask does not cover (column 4 is next to it).
  EXPECT_EQ(t.mask[2].at<float>(1, 4), 0.0f);
  EXPECT_EQ(t.mask[2].at<float>(1, 5), 1.0f);
  EXPECT_EQ(t.mask[1].at<float>(1, 3), 1.0f);
  EXPECT_EQ(t.mask[0].at<float>(1, 6), 1.0f);
  EXPECT_NEAR(t.color[2].at<cv::Vec3f>(1, 5)[1], 128 / 255.0, 1e-6);
  EXPECT_EQ(t.color[2].at<cv::Vec3f>(1, 4)[0], 0.0f);
  EXPECT_THROW(MakeRenderTargets(image, human, cv::Mat::zeros(4, 8, CV_8UC1), cv::Size(8, 4), o), Error);
}

TEST(OptimizerParts, SpillCalibrationBalancesTheStartRender) {
  RenderImages start;
  start.alpha = cv::Mat(1, 3, CV_32FC1, cv::Scalar(0.8));
  start.color = cv::Mat(1, 3, CV_32FC3, cv::Scalar(0.5, 0.25, 1.0));
  cv::Mat silhouette = (cv::Mat_<float>(1, 3) << 1, 0, 0);
  cv::Mat visible = (cv::Mat_<float>(1, 3) << 1, 1, 0);
  cv::Mat mask(1, 3, CV_32FC1, cv::Scalar(0.5)), color(1, 3, CV_32FC3, cv::Scalar(0.1, 0.1, 0.1));
  CalibrateSpill(start, silhouette, visible, &mask, &color);
  // M′ = clamp(M + w·(A₀ − S₀), 0, 1): 0.5 − 0.2 inside, 0.5 + 0.8 → 1 outside, unchanged where w = 0.
  EXPECT_NEAR(mask.at<float>(0, 0), 0.3f, 1e-6);
  EXPECT_EQ(mask.at<float>(0, 1), 1.0f);
  EXPECT_EQ(mask.at<float>(0, 2), 0.5f);
  // T′ = T + w·C₀·(1 − S₀).
  EXPECT_NEAR(color.at<cv::Vec3f>(0, 0)[0], 0.1f, 1e-6);
  EXPECT_NEAR(color.at<cv::Vec3f>(0, 1)[0], 0.6f, 1e-6);
  EXPECT_NEAR(color.at<cv::Vec3f>(0, 1)[1], 0.35f, 1e-6);
  EXPECT_NEAR(color.at<cv::Vec3f>(0, 2)[2], 0.1f, 1e-6);
}

TEST(OptimizerParts, RenderTermsGradientMatchesFiniteDifferencesAndVanishesWhereOccluded) {
  const cv::Size size(12, 10);
  cv::RNG rng(3);
  RenderTargets t;
  for (int k = 0; k < 3; ++k) {
    t.mask[k].create(size, CV_32FC1);
    rng.fill(t.mask[k], cv::RNG::UNIFORM, 0.0, 1.0);
    t.color[k].create(size, CV_32FC3);
    rng.fill(t.color[k], cv::RNG::UNIFORM, 0.0, 1.0);
  }
  t.visible[2] = cv::Mat::ones(size, CV_32FC1);
  t.visible[2].colRange(0, 3).setTo(0);  // the human hides the three left columns
  RenderImages renders[3];
  for (auto& r : renders) {
    r.alpha.create(size, CV_32FC1);
    rng.fill(r.alpha, cv::RNG::UNIFORM, 0.05, 0.95);
    r.color.create(size, CV_32FC3);
    rng.fill(r.color, cv::RNG::UNIFORM, 0.05, 0.95);
  }
  OptimizerOptions::RenderLoss o;
  o.ssim = {0.0, 0.0, 0.0};  // D-SSIM has its own check (losses_test); float steps are too coarse for it here
  o.l1 = {0.3, 0.7, 1.1};
  o.mask = {0.05, 0.2, 0.4};
  o.centroid = 2.0;
  o.area = 1.5;
  LossTerms terms;
  RenderTermGradients g;
  RenderTerms(o, renders, t, &terms, &g);
  ASSERT_EQ(terms.terms.count("ssim_all"), 0u);
  double sum = 0;
  for (const auto& [key, value] : terms.terms) sum += value;
  EXPECT_DOUBLE_EQ(terms.total, sum);
  // l1_object is the weight times L1 of the visible part of the render.
  cv::Mat w3;
  cv::cvtColor(t.visible[2], w3, cv::COLOR_GRAY2RGB);
  EXPECT_DOUBLE_EQ(terms.terms.at("l1_object"), 1.1 * L1Loss(renders[2].color.mul(w3), t.color[2], nullptr));
  // The occluded pixels get no gradient.
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < 3; ++u) {
      EXPECT_EQ(g.alpha[2].at<float>(v, u), 0.0f);
      EXPECT_EQ(g.color[2].at<cv::Vec3f>(v, u), cv::Vec3f(0, 0, 0));
    }
  // Central differences of the total at a few pixels of each render (L1 kinks avoided: steps far
  // smaller than the pixel's distance to its target).
  auto total = [&]() {
    LossTerms l;
    RenderTermGradients unused;
    RenderTerms(o, renders, t, &l, &unused);
    return l.total;
  };
  const float h = 2e-3f;
  auto central_difference = [&](float& x) {
    const float x0 = x;
    x = x0 + h;
    const double up = total();
    x = x0 - h;
    const double down = total();
    x = x0;
    return (up - down) / (2 * h);
  };
  for (int k = 0; k < 3; ++k)
    for (const auto& [v, u] : {std::pair{2, 5}, std::pair{7, 9}, std::pair{4, 1}}) {
      const float ga = g.alpha[k].at<float>(v, u);
      EXPECT_NEAR(ga, central_difference(renders[k].alpha.at<float>(v, u)), 2e-3 * std::abs(ga) + 2e-6)
          << "alpha of render " << k << " at " << v << "," << u;
      float& c = renders[k].color.at<cv::Vec3f>(v, u)[1];
      if (std::abs(c - t.color[k].at<cv::Vec3f>(v, u)[1]) < 10 * h) continue;
      const float gc = g.color[k].at<cv::Vec3f>(v, u)[1];
      EXPECT_NEAR(gc, central_difference(c), 2e-3 * std::abs(gc) + 2e-6)
          << "green of render " << k << " at " << v << "," << u;
    }
}

TEST(OptimizerParts, ContactScoreNormalisesOpacityAndDistance) {
  Points human(3, 3);
  human << 0, 0, 0, 1, 0, 0, 2, 0, 0;  // distances 0, 1, 2 to the one object point
  const Points object = Points::Zero(1, 3);
  Eigen::VectorXd logits(3);
  logits << Logit(0.5), Logit(0.5), Logit(0.9);  // Norm(α) = 0, 0, 1
  OptimizerOptions::ContactScore o;
  o.w_alpha = 0.2;
  o.w_d = 0.8;
  o.tau = 0.5;
  const ContactScore c = ScoreContact(human, logits, object, o, 1.0);
  EXPECT_NEAR(c.score(0), 0.0, 1e-12);
  EXPECT_NEAR(c.score(1), 0.4, 1e-12);
  EXPECT_NEAR(c.score(2), 1.0, 1e-12);
  EXPECT_EQ(c.vertices, (std::vector<int>{0, 1}));
  o.max_distance_factor = 0.25;  // d <= 0.25 · length scale 2
  EXPECT_EQ(ScoreContact(human, logits, object, o, 2.0).vertices, (std::vector<int>{0}));
  // Constant opacities: Norm(α) = 0 everywhere.
  logits.setConstant(0.3);
  EXPECT_NEAR(ScoreContact(human, logits, object, o, 1.0).score(2), 0.8, 1e-12);
}

TEST(OptimizerParts, FacingRegionKeepsEachPartsLowestScores) {
  Eigen::VectorXd score(10);
  score << 0.9, 0.1, 0.5, 0.3, 0.2, 0.3, 0.7, 0.8, 0.0, 0.6;
  std::vector<std::vector<int>> kept = FacingRegion({{5, 3, 9, 1}, {0, 8, 7}}, score, 0.5);
  for (auto& part : kept) std::sort(part.begin(), part.end());
  // Part 1: 2 of 4, scores 0.3 (3 and 5 tie: 3 first) and 0.1 (1). Part 2: round(1.5) = 2 of 3.
  EXPECT_EQ(kept[0], (std::vector<int>{1, 3}));
  EXPECT_EQ(kept[1], (std::vector<int>{7, 8}));
  EXPECT_EQ(FacingRegion({{4, 6}}, score, 0.01)[0], (std::vector<int>{4}));  // at least one
}

TEST(OptimizerParts, PartRegionAndContactParts) {
  body::PartMap map;
  map.part_of_vertex = Eigen::VectorXi::Zero(6);
  map.part_of_vertex << 3, 3, 5, 5, 5, 7;
  const auto region = PartRegion(map, {5, 9, 3});  // part 9 has no vertex: dropped
  ASSERT_EQ(region.size(), 2u);
  EXPECT_EQ(region[0], (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(region[1], (std::vector<int>{0, 1}));
  EXPECT_EQ(ContactParts(map, {0, 1, 2, 3, 5}, 2), (std::vector<int>{3, 5}));
  EXPECT_EQ(ContactParts(map, {0, 1, 2, 3, 5}, 1), (std::vector<int>{3, 5, 7}));
}

// A box human (half extents 0.2) at the origin and a small box object, for the HOI terms.
struct HoiScene {
  mesh::TriangleMesh human = mesh::MakeBox(Eigen::Vector3d(0.2, 0.2, 0.2));
  mesh::TriangleMesh object =
      mesh::MakeBox(Eigen::Vector3d(0.05, 0.05, 0.05)).Transformed({Eigen::Matrix3d::Identity(), {0.6, 0, 0}, 1.0});
  geometry::MeshQuery human_query{human.vertices, human.faces};
  geometry::MeshQuery object_query{object.vertices, object.faces};
  Points object_points;
  HoiTermsInput Input() const {
    HoiTermsInput in;
    in.object_points = &object_points;
    in.human_vertices = &human.vertices;
    in.human_query = &human_query;
    in.object = &object;
    in.object_query = &object_query;
    in.pose = {Eigen::Matrix3d::Identity(), 1.0, Eigen::Vector3d::Zero()};
    in.centre = object.VertexCentroid();
    in.length_scale = 0.5;
    return in;
  }
};

OptimizerOptions::HoiLoss OnlyTerm(const std::string& name) {
  OptimizerOptions::HoiLoss o;
  o.depth.enabled = false;
  o.collision.enabled = name == "collision";
  o.contact.enabled = name == "contact";
  return o;
}

TEST(OptimizerParts, CollisionTermPushesObjectGaussiansOutOfTheHuman) {
  HoiScene s;
  s.object_points.resize(2, 3);
  s.object_points << 0.15, 0.0, 0.0,  // 0.05 inside the human's +x face
      0.6, 0.0, 0.0;                  // outside
  const OptimizerOptions::HoiLoss o = OnlyTerm("collision");
  LossTerms terms;
  cv::Mat alpha_human;
  HoiTermGradients g;
  HoiTermsInput in = s.Input();
  HoiTerms(o, in, &terms, &alpha_human, &g);
  // weight · (0.05 / 2 points) / length scale; no human vertex is inside the object.
  EXPECT_NEAR(terms.terms.at("collision"), o.collision.weight * 0.025 / 0.5, 1e-9);
  EXPECT_TRUE(g.surface_points.empty());
  // Moving the inside point by +x lowers the loss: the gradient at it is −x, at the other 0.
  EXPECT_NEAR(g.object_points(0, 0), -o.collision.weight / 0.5 / 2, 1e-9);
  EXPECT_EQ(g.object_points.row(1).norm(), 0.0);

  // The object moved into the human's corner: it spans [0.17, 0.27] on every axis, so the corner
  // (0.2, 0.2, 0.2) is 0.03 m inside it (the object Gaussians are moved out of the human).
  s.object_points.setConstant(1.0);
  in.pose.translation = Eigen::Vector3d(0.22, 0.22, 0.22) - in.centre;
  LossTerms moved;
  HoiTerms(o, in, &moved, &alpha_human, &g);
  ASSERT_EQ(g.surface_points.size(), 1u);
  EXPECT_NEAR(moved.terms.at("collision"), o.collision.weight * (0.03 / 8) / 0.5, 1e-9);
}

TEST(OptimizerParts, AnnotatedContactRampsUpOverTheFirstIterations) {
  HoiScene s;
  s.object_points = Points::Random(30, 3) * 0.05;
  s.object_points.rowwise() += Eigen::RowVector3d(0.6, 0, 0);
  OptimizerOptions::HoiLoss o = OnlyTerm("contact");
  o.contact.annotated.ramp_iters = 10;
  o.contact.annotated.barrier = 0;
  const std::vector<std::vector<int>> parts = {{1, 3, 5}};
  HoiTermsInput in = s.Input();
  in.use_region = true;
  in.region_parts = &parts;
  const geometry::KdTree tree(s.object_points);
  const double l = PartContactLoss(s.human.vertices, parts, tree, s.object_points, o.contact.annotated.delta_m,
                                   o.contact.annotated.closest_fraction, nullptr, nullptr);
  ASSERT_GT(l, 0.1);
  for (const auto& [it2, ramp] : {std::pair{0, 0.1}, std::pair{4, 0.5}, std::pair{25, 1.0}}) {
    in.stage2_iteration = it2;
    LossTerms terms;
    cv::Mat alpha_human;
    HoiTermGradients g;
    HoiTerms(o, in, &terms, &alpha_human, &g);
    EXPECT_NEAR(terms.terms.at("contact"), o.contact.annotated.weight * ramp * l / 0.5, 1e-12) << it2;
    EXPECT_EQ(g.contact_points.rows(), 30);
    EXPECT_TRUE(g.human_points.size() == 0);
  }
}

TEST(OptimizerParts, PredictedContactIsTheChamferOverTheSquaredLengthScale) {
  HoiScene s;
  s.object_points.resize(1, 3);
  s.object_points << 0.3, 0.2, 0.2;  // 0.1 m from the human's corner 7 (0.2, 0.2, 0.2)
  OptimizerOptions::HoiLoss o = OnlyTerm("contact");
  o.contact.weight = 0.25;
  const std::vector<int> vertices = {7};
  ASSERT_EQ(s.human.vertices.row(7), Eigen::RowVector3d(0.2, 0.2, 0.2));
  HoiTermsInput in = s.Input();
  in.predicted_vertices = &vertices;
  in.human_gradients = true;
  LossTerms terms;
  cv::Mat alpha_human;
  HoiTermGradients g;
  HoiTerms(o, in, &terms, &alpha_human, &g);
  EXPECT_NEAR(terms.terms.at("contact"), 0.25 * 0.01 / 0.25, 1e-12);
  // d(weight·|h − p|²/L²)/dp = −2·weight·(h − p)/L² = (0.2, 0, 0) · 2 · 0.25 / 0.25.
  EXPECT_NEAR(g.contact_points(0, 0), 0.2, 1e-12);
  EXPECT_NEAR(g.human_points(7, 0), -0.2, 1e-12);
  EXPECT_EQ(g.human_points.row(0).norm(), 0.0);
}

}  // namespace
}  // namespace hoi::splat
