// Contact distance, Co², contact classification, body-pose errors, projection IoU and the
// per-sample evaluator (docs/metrics.md §4–8).
#include "hoi/metrics/contact.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "hoi/core/error.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/mesh/primitives.h"
#include "hoi/metrics/body_pose.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"
#include "hoi/metrics/sample_evaluator.h"

namespace hoi::metrics {
namespace {

using geometry::Points;
using geometry::Sim3;
using ::testing::HasSubstr;

// A "human" of two flat quads over the top face (z = 0.5) of the unit cube at the origin:
// quad A (part 10) at height h_a above it, quad B (part 20) at h_b, inside the face's footprint.
struct TwoPatches {
  mesh::TriangleMesh human;
  std::shared_ptr<body::PartMap> map = std::make_shared<body::PartMap>();
  TwoPatches(double h_a, double h_b) {
    human.vertices.resize(8, 3);
    const double z_a = 0.5 + h_a, z_b = 0.5 + h_b;
    human.vertices << -0.4, -0.4, z_a, -0.1, -0.4, z_a, -0.1, -0.1, z_a, -0.4, -0.1, z_a,  //
        0.1, 0.1, z_b, 0.4, 0.1, z_b, 0.4, 0.4, z_b, 0.1, 0.4, z_b;
    human.faces.resize(4, 3);
    human.faces << 0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7;
    map->version = "test-map";
    map->part_of_vertex.resize(8);
    map->part_of_vertex << 10, 10, 10, 10, 20, 20, 20, 20;
  }
};

TEST(ContactDistance, PartsAtKnownDistances) {
  const auto cube = mesh::MakeBox({0.5, 0.5, 0.5});
  const geometry::MeshQuery query(cube.vertices, cube.faces);
  const TwoPatches p(0.03, 0.07);
  const ContactResult mean = ContactDistance(p.human.vertices, *p.map, {10, 20}, query, 1.0, 1.0);
  EXPECT_NEAR(mean.raw_m, 0.05, 1e-12);
  ASSERT_EQ(mean.parts.size(), 2u);
  EXPECT_NEAR(mean.parts[0].mean_m, 0.03, 1e-12);
  EXPECT_NEAR(mean.parts[1].mean_m, 0.07, 1e-12);
  ContactOptions sum;
  sum.sum_over_parts = true;
  EXPECT_NEAR(ContactDistance(p.human.vertices, *p.map, {20, 10, 10}, query, 1.0, 2.0, sum).value, 0.10 / 2.0, 1e-12);
  // Query in a frame scaled by 1/2: distances scale back by 2.
  const Points half = p.human.vertices * 0.5;
  const auto small = mesh::MakeBox({0.25, 0.25, 0.25});
  const geometry::MeshQuery small_query(small.vertices, small.faces);
  EXPECT_NEAR(ContactDistance(half, *p.map, {10}, small_query, 2.0, 1.0).value, 0.03, 1e-12);
  EXPECT_EQ(ContactDistance(p.human.vertices, *p.map, {}, query, 1.0, 1.0).value, 0.0);
}

TEST(ContactDistance, BadInputs) {
  const auto cube = mesh::MakeBox({0.5, 0.5, 0.5});
  const geometry::MeshQuery query(cube.vertices, cube.faces);
  const TwoPatches p(0.03, 0.07);
  EXPECT_THROW(ContactDistance(p.human.vertices, *p.map, {34}, query, 1, 1), Error);
  EXPECT_THROW(ContactDistance(p.human.vertices, *p.map, {5}, query, 1, 1), Error);  // no vertices
  EXPECT_THROW(ContactDistance(p.human.vertices.topRows(4), *p.map, {10}, query, 1, 1), Error);
  EXPECT_THROW(ContactDistance(p.human.vertices, *p.map, {10}, query, 1, 0), Error);
}

TEST(Co2, Squashes) {
  EXPECT_EQ(Co2(0, 0), 0.0);
  EXPECT_EQ(Co2(0, 0, Squash::kSigmoid), 1.0);
  EXPECT_EQ(Co2(0.083, 0.165, Squash::kNone), 0.083 + 0.165);
  const double s = 1 / (1 + std::exp(-0.3));
  EXPECT_NEAR(ApplySquash(0.3, Squash::kTwoSigmoidMinusOne), 2 * s - 1, 1e-15);
  EXPECT_NEAR(ApplySquash(0.3, Squash::kSigmoid), s, 1e-15);
  EXPECT_EQ(ParseSquash("2sigmoid-1"), Squash::kTwoSigmoidMinusOne);
  EXPECT_EQ(SquashName(ParseSquash("sigmoid")), "sigmoid");
  EXPECT_THROW(ParseSquash("tanh"), Error);
}

TEST(ContactClassification, KnownCounts) {
  // Sample 0: P = {1,2,3}, G = {2,3,4}: TP 2, FP 1, FN 1. Sample 1: P = G = {}: all negative.
  // Sample 2: P = {5}, G = {6}: TP 0, FP 1, FN 1.
  const ContactClassification c = ClassifyContacts({{1, 2, 3}, {}, {5}}, {{4, 3, 2, 2}, {}, {6}});
  EXPECT_EQ(c.true_positives, 2);
  EXPECT_EQ(c.false_positives, 2);
  EXPECT_EQ(c.false_negatives, 2);
  EXPECT_EQ(c.true_negatives, 3 * 34 - 6);
  EXPECT_NEAR(c.micro_f1, 4.0 / 8.0, 1e-15);
  EXPECT_NEAR(c.hamming_loss, 4.0 / (3 * 34), 1e-15);
  EXPECT_NEAR(c.jaccard, (0.5 + 1.0 + 0.0) / 3, 1e-15);
  EXPECT_THROW(ClassifyContacts({{40}}, {{1}}), Error);
  EXPECT_THROW(ClassifyContacts({{1}}, {{1}, {2}}), Error);
}

TEST(ContactClassification, AsymmetricCountsKeepFalsePositivesAndNegativesApart) {
  // Sample 0: P = {1,2,3,4} ⊃ G = {2,3}: TP 2, FP 2, FN 0, TN 30.
  // Sample 1: P = {} , G = {5,6,7}: TP 0, FP 0, FN 3, TN 31.
  const ContactClassification c = ClassifyContacts({{1, 2, 3, 4}, {}}, {{2, 3}, {7, 6, 5}});
  EXPECT_EQ(c.samples, 2);
  EXPECT_EQ(c.true_positives, 2);
  EXPECT_EQ(c.false_positives, 2);
  EXPECT_EQ(c.false_negatives, 3);
  EXPECT_EQ(c.true_negatives, 30 + 31);
  EXPECT_NEAR(c.micro_f1, 4.0 / (4 + 2 + 3), 1e-15);
  EXPECT_NEAR(c.hamming_loss, 5.0 / 68.0, 1e-15);
  EXPECT_NEAR(c.jaccard, (2.0 / 4.0 + 0.0) / 2, 1e-15);
  // Nothing predicted and nothing true anywhere: F1 1, Hamming 0, Jaccard 1.
  const ContactClassification empty = ClassifyContacts({{}, {}}, {{}, {}});
  EXPECT_EQ(empty.true_negatives, 68);
  EXPECT_EQ(empty.micro_f1, 1.0);
  EXPECT_EQ(empty.hamming_loss, 0.0);
  EXPECT_EQ(empty.jaccard, 1.0);
}

TEST(BodyPose, RootAlignedErrors) {
  Points joints(3, 3), verts(2, 3);
  joints << 0, 0, 0, 0, 1, 0, 1, 0, 0;
  verts << 0, 2, 0, 2, 0, 0;
  Points pj = joints, pv = verts;
  pj.rowwise() += Eigen::RowVector3d(5, 5, 5);  // a global shift is removed by root alignment
  pv.rowwise() += Eigen::RowVector3d(5, 5, 5);
  BodyPoseErrors e = ComputeBodyPoseErrors(pj, pv, joints, verts);
  EXPECT_NEAR(e.mpjpe_mm, 0, 1e-9);
  EXPECT_NEAR(e.mpvpe_mm, 0, 1e-9);
  pj(2, 2) += 0.03;  // one of three joints 30 mm off
  pv(0, 0) += 0.004;
  e = ComputeBodyPoseErrors(pj, pv, joints, verts);
  EXPECT_NEAR(e.mpjpe_mm, 10.0, 1e-9);
  EXPECT_NEAR(e.mpvpe_mm, 2.0, 1e-9);
  EXPECT_THROW(ComputeBodyPoseErrors(pj.topRows(2), pv, joints, verts), Error);
}

TEST(BodyPose, PlainAndProcrustesAlignedErrorsOfAPredictedHuman) {
  Points gt(5, 3);
  gt << 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 1, 1, 1;
  // A similarity of the reference (s = 1.5, 40° about a general axis, moved): plain errors by
  // hand from the moved rows, Procrustes-aligned errors 0.
  Sim3 t;
  t.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  t.translation = {0.3, -0.1, 0.05};
  t.scale = 1.5;
  const Points pred = t.Apply(gt);
  const double plain = 1000 * (pred - gt).rowwise().norm().mean();
  const HumanPoseErrors e = ComputeHumanPoseErrors(pred, pred, gt, gt);
  EXPECT_NEAR(e.mpjpe_mm, plain, 1e-9);
  EXPECT_NEAR(e.mpvpe_mm, plain, 1e-9);
  EXPECT_GT(plain, 100.0);
  EXPECT_NEAR(e.pa_mpjpe_mm, 0.0, 1e-9);
  EXPECT_NEAR(e.pa_mpvpe_mm, 0.0, 1e-9);
  // A shift of 5 cm: 50 mm plain, 0 aligned.
  Points shifted = gt;
  shifted.rowwise() += Eigen::RowVector3d(0.05, 0, 0);
  EXPECT_NEAR(MeanPointError(shifted, gt), 50.0, 1e-9);
  EXPECT_NEAR(ProcrustesAlignedMeanError(shifted, gt), 0.0, 1e-9);
  // One row off: Procrustes cannot remove it, and the aligned RMS stays below the plain RMS.
  Points off = gt;
  off(4, 2) += 0.2;
  const double pa = ProcrustesAlignedMeanError(off, gt);
  EXPECT_GT(pa, 1.0);
  EXPECT_LT(pa, 1000 * 0.2 / std::sqrt(5.0));
  EXPECT_THROW(MeanPointError(gt.topRows(4), gt), Error);
  EXPECT_THROW(ProcrustesAlignedMeanError(gt.topRows(2), gt.topRows(2)), Error);
}

TEST(ContactVertices, WithinTheThresholdOrInsideTheObject) {
  const mesh::TriangleMesh box = mesh::MakeBox({0.5, 0.5, 0.5});  // unit cube at the origin
  const geometry::MeshQuery q(box.vertices, box.faces);
  Points v(5, 3);
  v << 0, 0, 0.52,  // 2 cm above the top face
      0, 0, 0.56,   // 6 cm above
      0, 0, 0.2,    // inside, 30 cm from the surface
      0.5, 0, 0,    // on a face
      2, 2, 2;      // far
  const std::vector<bool> at5 = GeometricContactVertices(v, q, 0.05);
  EXPECT_EQ(at5, (std::vector<bool>{true, false, true, true, false}));
  const std::vector<bool> at1 = GeometricContactVertices(v, q, 0.01);
  EXPECT_EQ(at1, (std::vector<bool>{false, false, true, true, false}));
  EXPECT_THROW(GeometricContactVertices(v, q, -0.01), Error);
}

TEST(ProjectionIoU, FromSilhouettesKnownAreas) {
  cv::Mat hs = cv::Mat::zeros(10, 20, CV_8UC1), os = hs.clone(), hm = hs.clone(), om = hs.clone();
  hs(cv::Rect(0, 0, 10, 10)) = 255;  // 100 px
  hm(cv::Rect(5, 0, 10, 10)) = 255;  // overlap 50, union 150
  os(cv::Rect(15, 0, 5, 10)) = 255;  // 50 px
  om(cv::Rect(15, 0, 5, 10)) = 200;  // > 127 counts as foreground
  const ProjectionIoU r = ProjectionIoUFromSilhouettes(hs, os, hm, om);
  EXPECT_NEAR(r.human, 50.0 / 150.0, 1e-15);
  EXPECT_NEAR(r.object, 1.0, 1e-15);
  EXPECT_NEAR(r.human_object, 100.0 / 200.0, 1e-15);  // sil 150 px, masks 150 px, overlap 100
  EXPECT_THROW(ProjectionIoUFromSilhouettes(hs, os, hm, cv::Mat::zeros(9, 20, CV_8UC1)), Error);
  EXPECT_NEAR(MaskIoU(hs, hm), r.human, 1e-15);  // one silhouette against one mask
  EXPECT_THROW(MaskIoU(hs, cv::Mat::zeros(9, 20, CV_8UC1), "person mask"), Error);
}

TEST(ProjectionIoU, ForegroundIsStrictlyAbove127) {
  // Columns 0–9 of the human silhouette hold 128 (foreground), 10–19 hold 127 (background);
  // the human mask is 128 on columns 5–14, 127 elsewhere. Object: silhouette 128 on 15–19,
  // mask 200 on 15–19 and 127 on 0–4.
  cv::Mat hs(10, 20, CV_8UC1, cv::Scalar(127)), hm = hs.clone(), os = cv::Mat::zeros(10, 20, CV_8UC1);
  cv::Mat om = os.clone();
  hs(cv::Rect(0, 0, 10, 10)) = 128;
  hm(cv::Rect(5, 0, 10, 10)) = 128;
  os(cv::Rect(15, 0, 5, 10)) = 128;
  om(cv::Rect(15, 0, 5, 10)) = 200;
  om(cv::Rect(0, 0, 5, 10)) = 127;
  const ProjectionIoU r = ProjectionIoUFromSilhouettes(hs, os, hm, om);
  EXPECT_NEAR(r.human, 5.0 / 15.0, 1e-15);          // columns 5–9 of 0–14
  EXPECT_NEAR(r.object, 1.0, 1e-15);                // the 127 columns of the mask do not count
  EXPECT_NEAR(r.human_object, 10.0 / 20.0, 1e-15);  // {5–9, 15–19} of 0–19
  const cv::Mat all127(10, 20, CV_8UC1, cv::Scalar(127));
  EXPECT_EQ(ProjectionIoUFromSilhouettes(all127, all127, all127, all127).human, 0.0);  // both empty
}

// A sample where the object (unit cube) is touched by two parts exactly at two of its corners
// (one vertex each, every other human vertex outside and in an unannotated part): collision 0,
// contact 0 and Co² 0 under 2σ−1.
SampleData TouchingSample() {
  SampleData d;
  d.name = "test/touching";
  d.category = "test";
  d.human.vertices.resize(6, 3);
  d.human.vertices << 0.5, 0.5, 0.5, 0.9, 0.6, 0.8, 0.6, 0.9, 0.9,  //
      -0.5, -0.5, 0.5, -0.9, -0.6, 0.8, -0.6, -0.9, 0.9;
  d.human.faces.resize(2, 3);
  d.human.faces << 0, 1, 2, 3, 5, 4;
  auto map = std::make_shared<body::PartMap>();
  map->version = "test-map";
  map->part_of_vertex.resize(6);
  map->part_of_vertex << 10, 0, 0, 20, 0, 0;
  d.part_map = map;
  d.object_canonical = mesh::MakeBox({0.5, 0.5, 0.5});
  d.contact_parts = std::vector<int>{10, 20};
  return d;
}

// A 64×48 camera looking down +z from `eye` (R = I: x_cam = x − eye).
camera::PinholeCamera SmallCamera(const Eigen::Vector3d& eye) {
  camera::PinholeCamera cam;
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 50;
  cam.cx = 32;
  cam.cy = 24;
  cam.cam_from_world_translation = -eye;
  return cam;
}

TEST(SampleEvaluator, TouchingPoseAgainstItselfIsExactlyZero) {
  const SampleEvaluator eval(TouchingSample());
  Sim3 pose;  // a non-trivial pose of both the object and (below) the human
  const SampleMetrics m = eval.Evaluate(pose, pose);
  for (const char* k :
       {"scale", "translation_cm", "rotation_frobenius", "rotation_deg", "chamfer_cm", "collision", "contact", "co2"}) {
    ASSERT_TRUE(m.values.count(k)) << k;
    EXPECT_EQ(m.values.at(k), 0.0) << k;
  }
  EXPECT_EQ(m.values.at("size_m"), 1.0);
  ASSERT_EQ(m.errors.size(), 1u);  // no camera: IoU reported as not computed
  EXPECT_THAT(m.errors[0], HasSubstr("iou: sample test/touching has no camera"));
}

TEST(SampleEvaluator, MovedPoseAndSquashes) {
  MetricOptions options;
  options.squash = Squash::kSigmoid;
  const SampleEvaluator eval(TouchingSample(), options);
  Sim3 lowered;
  lowered.translation = {0, 0, -0.1};
  const SampleMetrics m = eval.Evaluate(lowered, Sim3::Identity());
  EXPECT_NEAR(m.values.at("contact"), 0.1, 1e-12);  // both corners 0.1 m above the top face
  EXPECT_NEAR(m.values.at("translation_cm"), 10.0, 1e-12);
  EXPECT_EQ(m.values.at("collision"), 0.0);
  EXPECT_NEAR(m.values.at("co2"), 0.5 + 1 / (1 + std::exp(-0.1)), 1e-12);
}

TEST(SampleEvaluator, ScaledPoseDividesByThePosedSize) {
  // The unit cube posed at s = 0.5 (side 0.5, Size 0.5): each annotated corner vertex
  // (±0.5, ±0.5, 0.5) lies 0.25·√3 from the cube [−0.25, 0.25]³.
  const SampleEvaluator eval(TouchingSample());
  Sim3 half;
  half.scale = 0.5;
  const SampleMetrics m = eval.Evaluate(half, Sim3::Identity());
  ASSERT_TRUE(m.values.count("size_m") && m.values.count("contact") && m.values.count("co2"));
  EXPECT_NEAR(m.values.at("size_m"), 0.5, 1e-12);
  EXPECT_NEAR(m.values.at("contact_m"), 0.25 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(m.values.at("contact"), 0.25 * std::sqrt(3.0) / 0.5, 1e-12);
  EXPECT_EQ(m.values.at("collision"), 0.0);
  const double x = 0.5 * std::sqrt(3.0);
  EXPECT_NEAR(m.values.at("co2"), 2 / (1 + std::exp(-x)) - 1, 1e-12);  // 2σ(x) − 1
  EXPECT_NEAR(m.values.at("scale"), 0.5, 1e-12);
  EXPECT_EQ(m.values.at("translation_cm"), 0.0);  // the centroid is at the origin
}

TEST(SampleEvaluator, MissingMasksPartMapAndReferenceAreReportedAndTheRestGoesOn) {
  SampleData d = TouchingSample();
  d.part_map = nullptr;
  d.camera = SmallCamera({0, 0, -5});  // but no masks
  const SampleEvaluator eval(std::move(d));
  const SampleMetrics m = eval.Evaluate(Sim3::Identity(), std::nullopt);
  EXPECT_FALSE(m.values.count("chamfer_cm"));  // no reference: no pose errors
  EXPECT_TRUE(m.values.count("collision"));
  EXPECT_FALSE(m.values.count("co2"));
  ASSERT_EQ(m.errors.size(), 2u);
  EXPECT_THAT(m.errors[0], HasSubstr("contact: sample test/touching: no body part map"));
  EXPECT_THAT(m.errors[1], HasSubstr("has no human (person) mask"));
}

// The translation split by the camera on constructed poses: the camera looks down +z from
// (0.3, −0.2, −5) (a tilted ray through the cube's centroid); a shift along that ray is all
// depth, one perpendicular to it all image plane, and the two add in quadrature.
TEST(SampleEvaluator, TranslationSplitsAlongAndAcrossTheViewingRay) {
  SampleData d = TouchingSample();
  const Eigen::Vector3d eye(0.3, -0.2, -5.0);
  d.camera = SmallCamera(eye);
  const SampleEvaluator eval(std::move(d));
  Sim3 reference;
  reference.translation = {0.1, 0.05, 0.2};
  const Eigen::Vector3d centroid = reference * Eigen::Vector3d(0, 0, 0);  // the cube's vertex centroid
  const Eigen::Vector3d u = (centroid - eye).normalized();
  const Eigen::Vector3d v = u.cross(Eigen::Vector3d::UnitX()).normalized();  // ⟂ the ray
  Sim3 along = reference, across = reference, both = reference;
  along.translation += 0.3 * u;
  across.translation += 0.07 * v;
  both.translation += -0.3 * u + 0.07 * v;
  const SampleMetrics a = eval.Evaluate(along, reference);
  EXPECT_NEAR(a.values.at("translation_ray_cm"), 30.0, 1e-9);
  EXPECT_NEAR(a.values.at("translation_image_cm"), 0.0, 1e-9);
  EXPECT_NEAR(a.values.at("translation_cm"), 30.0, 1e-9);
  const SampleMetrics c = eval.Evaluate(across, reference);
  EXPECT_NEAR(c.values.at("translation_ray_cm"), 0.0, 1e-9);
  EXPECT_NEAR(c.values.at("translation_image_cm"), 7.0, 1e-9);
  const SampleMetrics b = eval.Evaluate(both, reference);  // toward the camera: still positive
  EXPECT_NEAR(b.values.at("translation_ray_cm"), 30.0, 1e-9);
  EXPECT_NEAR(b.values.at("translation_image_cm"), 7.0, 1e-9);
  EXPECT_NEAR(b.values.at("translation_cm"), std::hypot(30.0, 7.0), 1e-9);
  // Without a camera the split is absent (the IoU group reports the missing camera).
  const SampleEvaluator no_camera(TouchingSample());
  const SampleMetrics n = no_camera.Evaluate(along, reference);
  EXPECT_TRUE(n.values.count("translation_cm"));
  EXPECT_FALSE(n.values.count("translation_ray_cm"));
  EXPECT_THROW(SplitTranslationAlongRay(Eigen::Vector3d::Zero(), eye, eye), Error);
}

TEST(SampleEvaluator, OpenObjectMeshKeepsPoseErrors) {
  SampleData d = TouchingSample();
  d.object_canonical.faces.conservativeResize(11, 3);
  const SampleEvaluator eval(std::move(d));
  Sim3 moved;
  moved.translation = {0.02, 0, 0};
  const SampleMetrics m = eval.Evaluate(moved, Sim3::Identity());
  EXPECT_NEAR(m.values.at("translation_cm"), 2.0, 1e-12);
  EXPECT_FALSE(m.values.count("collision"));
  EXPECT_THAT(m.errors.at(0), HasSubstr("open mesh"));
}

}  // namespace
}  // namespace hoi::metrics

namespace hoi::metrics {
namespace {

// The distance on the flat grid between vertices (dx, dy) cells apart: the straight line.
double GridDistance(int dx, int dy, double h) { return h * std::hypot(dx, dy); }

TEST(GeodesicContactError, ExactOnAGridWithDecosEmptySetRules) {
  const int n = 5;
  const double h = 0.01;
  const mesh::TriangleMesh grid = mesh::MakeGrid(n, h);
  auto labels = [&](std::vector<std::pair<int, int>> cells) {
    std::vector<bool> b(n * n, false);
    for (auto [i, j] : cells) b[i + n * j] = true;
    return b;
  };
  // P = {(3, 0), (0, 2)}, G = {(0, 0)}: 3 and 2 cells along the rows.
  ContactGeodesicError e = GeodesicContactError(grid.vertices, grid.faces, labels({{3, 0}, {0, 2}}), labels({{0, 0}}));
  EXPECT_NEAR(e.predicted_m, 0.025, 1e-15);
  EXPECT_NEAR(e.missed_m, 0.02, 1e-15);
  EXPECT_EQ(e.unreachable, 0);
  // G = ∅: every vertex is "true", so each predicted vertex is at 0; the other direction is the
  // mean over all vertices of the distance to P.
  e = GeodesicContactError(grid.vertices, grid.faces, labels({{3, 0}}), labels({}));
  double all_to_p = 0, all_to_g = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      all_to_p += GridDistance(i - 3, j, h) / (n * n);
      all_to_g += GridDistance(i, j, h) / (n * n);
    }
  }
  EXPECT_DOUBLE_EQ(e.predicted_m, 0.0);
  EXPECT_NEAR(e.missed_m, all_to_p, 1e-14);
  // P = ∅: the mean over all vertices of the distance to G; nothing missed is far from "P".
  e = GeodesicContactError(grid.vertices, grid.faces, labels({}), labels({{0, 0}}));
  EXPECT_NEAR(e.predicted_m, all_to_g, 1e-14);
  EXPECT_DOUBLE_EQ(e.missed_m, 0.0);
  e = GeodesicContactError(grid.vertices, grid.faces, labels({}), labels({}));
  EXPECT_DOUBLE_EQ(e.predicted_m, 0.0);
  EXPECT_DOUBLE_EQ(e.missed_m, 0.0);
  // P = G: 0 both ways.
  e = GeodesicContactError(grid.vertices, grid.faces, labels({{1, 1}, {4, 2}}), labels({{4, 2}, {1, 1}}));
  EXPECT_DOUBLE_EQ(e.predicted_m, 0.0);
  EXPECT_DOUBLE_EQ(e.missed_m, 0.0);
  EXPECT_THROW(GeodesicContactError(grid.vertices, grid.faces, std::vector<bool>(3), labels({})), Error);
}

TEST(GeodesicContactError, CylinderArcAndUnreachableComponents) {
  const int segments = 32, rings = 5;
  const double r = 0.1, height = 0.4;
  const mesh::TriangleMesh c = mesh::MakeOpenCylinder(segments, rings, r, height);
  std::vector<bool> p(c.NumVertices(), false), g(c.NumVertices(), false);
  g[0] = true;                       // ring 0, angle 0
  p[segments / 2] = true;            // ring 0, half way round: the polygon's half perimeter
  p[segments * (rings - 1)] = true;  // the top ring above it: the height
  const double chords = segments / 2 * 2 * r * std::sin(M_PI / segments);
  const ContactGeodesicError e = GeodesicContactError(c.vertices, c.faces, p, g);
  EXPECT_NEAR(e.predicted_m, (chords + height) / 2, 1e-14);
  // The other direction marches from two sources at once (half way round and the top); where
  // their fronts meet, fast marching's virtual source mixes the two and vertex 0 comes out 0.63 %
  // short of the ring's chords (measured; docs/metrics.md §8). From one source it is exact above.
  EXPECT_NEAR(e.missed_m / chords, 1 - 0.0063, 5e-4);
  // Two components: a predicted vertex on the other one has no distance; it is counted, not averaged.
  geometry::Points v(6, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0;
  geometry::Faces f(2, 3);
  f << 0, 1, 2, 3, 4, 5;
  const ContactGeodesicError u =
      GeodesicContactError(v, f, {false, true, false, false, true, false}, {true, false, false, false, false, false});
  EXPECT_DOUBLE_EQ(u.predicted_m, 1.0);
  EXPECT_DOUBLE_EQ(u.missed_m, 1.0);
  EXPECT_EQ(u.unreachable, 1);
}

}  // namespace
}  // namespace hoi::metrics
