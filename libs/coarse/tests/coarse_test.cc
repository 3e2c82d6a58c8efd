#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/coarse/coarse_align.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/synth/scene.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/temp_dirs.h"

namespace fs = std::filesystem;
using namespace hoi::coarse;
using hoi::geometry::Points;

TEST(Spread, MeanPairwiseAndRmsOfKnownSets) {
  Points two(2, 3);
  two << 0, 0, 0, 2, 0, 0;
  // (1/N²) ΣΣ ‖pi − pj‖ = (2 + 2) / 4 = 1; RMS distance to the centroid = 1.
  EXPECT_NEAR(Spread(two, ScaleStatistic::kMeanPairwise, 1000), 1.0, 1e-12);
  EXPECT_NEAR(Spread(two, ScaleStatistic::kRms, 1000), 1.0, 1e-12);
  Points sq(4, 3);
  sq << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  // Pairs: 4 sides of 1, 2 diagonals of √2 → 2·(4 + 2√2) / 16.
  EXPECT_NEAR(Spread(sq, ScaleStatistic::kMeanPairwise, 1000), 2 * (4 + 2 * std::sqrt(2.0)) / 16, 1e-12);
  // Scale equivariance: the statistic the fit relies on.
  EXPECT_NEAR(Spread(sq * 3.0, ScaleStatistic::kMeanPairwise, 1000),
              3 * Spread(sq, ScaleStatistic::kMeanPairwise, 1000), 1e-12);
}

TEST(Parse, NamesRoundTripAndRejectUnknown) {
  EXPECT_EQ(ParseHumanPoints(ToString(HumanPoints::kFrontHalf)), HumanPoints::kFrontHalf);
  EXPECT_EQ(ParseObjectScale(ToString(ObjectScale::kDepth)), ObjectScale::kDepth);
  EXPECT_EQ(ParseScaleStatistic(ToString(ScaleStatistic::kRms)), ScaleStatistic::kRms);
  EXPECT_THROW(ParseHumanPoints("all"), hoi::Error);
}

namespace {

struct Loaded {
  CoarseInput input;              // object in the perturbed (coarse) pose
  hoi::mesh::TriangleMesh truth;  // world frame
  double depth_scale = 1;
};

// Loads a generated sample the way hoi-coarse does (world = body + cam_trans).
Loaded Load(const fs::path& dir) {
  Loaded l;
  const cv::Mat photo = hoi::image::ReadRgb(dir / "image.jpg");
  l.input.camera =
      hoi::camera::CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json", photo.cols, photo.rows);
  const Eigen::Vector3d ct = hoi::body::CamTranslation(hoi::ReadJsonFile(dir / "smplx_parameters.json"));
  const hoi::geometry::Sim3 w{Eigen::Matrix3d::Identity(), ct, 1.0};
  l.input.human = hoi::mesh::ReadMesh(dir / "h_mesh.obj").Transformed(w);
  l.input.object = hoi::mesh::ReadMesh(dir / "obj_pcd_h_align.obj").Transformed(w);
  l.truth = hoi::mesh::ReadMesh(dir / "object_mesh.obj").Transformed(w);
  l.input.depth = hoi::image::ReadDepth(dir / "depth.png");
  l.input.person_mask = hoi::image::ReadMask(dir / "person_mask.png");
  l.input.object_mask = hoi::image::ReadMask(dir / "object_mask.png");
  l.depth_scale = hoi::ReadJsonFile(dir / "annotation.json")["truth"]["depth_scale"].get<double>();
  return l;
}

// The sample with its depth replaced by the exact rendered depth × 1.07 (background 40 m) and
// the object at its true rotation and scale displaced by (5, −4, 20) cm: only translation is
// wrong. `buf` gets the render (mesh ids: 0 human, 1 object, −1 background).
CoarseInput ExactDepthInput(const Loaded& l, hoi::camera::MultiRasterBuffers* buf) {
  CoarseInput in = l.input;
  *buf = hoi::camera::RasterizeMany(in.camera, {&in.human, &l.truth});
  in.depth = buf->depth.clone();
  in.depth.setTo(40.0f, buf->depth == 0);
  in.depth *= 1.07;
  in.object = l.truth.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, -0.04, 0.2), 1.0});
  return in;
}

class CoarseOnSynth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = hoi::testing::ProcessTempDir() / "dataset";
    fs::remove_all(dir_);
    hoi::synth::SynthOptions o;
    o.count = 6;
    o.seed = 21;
    samples_ = hoi::synth::GenerateDataset(dir_, o);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path SampleDir(size_t i) { return dir_ / samples_[i].category / samples_[i].sample_id; }
  static inline fs::path dir_;
  static inline std::vector<hoi::synth::SampleSummary> samples_;
};

}  // namespace

TEST_F(CoarseOnSynth, RecoversDepthScaleAndImprovesTranslation) {
  int improved = 0;
  std::vector<double> before, after, scale_before, scale_after;
  for (size_t i = 0; i < samples_.size(); ++i) {
    SCOPED_TRACE(samples_[i].category + "/" + samples_[i].sample_id);
    const Loaded l = Load(SampleDir(i));
    const CoarseResult r = CoarseAlign(l.input);
    // metric = s · depth: s undoes the depth map's global scale (noise and the per-object
    // bias leave the human fit nearly untouched).
    EXPECT_NEAR(r.depth_scale * l.depth_scale, 1.0, 0.02);
    EXPECT_GT(r.human_pairs, 100);
    // Size from the depth points: closer to the truth than the perturbed input's.
    const double input_scale = hoi::ReadJsonFile(SampleDir(i) / "annotation.json")["truth"]["perturbation"]["scale"];
    scale_before.push_back(std::fabs(input_scale - 1));
    scale_after.push_back(std::fabs(input_scale * r.object_scale - 1));
    EXPECT_TRUE(r.object_delta.rotation.isIdentity());
    const auto placed = l.input.object.Transformed(r.object_delta);
    const double e0 = (l.input.object.VertexCentroid() - l.truth.VertexCentroid()).norm();
    const double e1 = (placed.VertexCentroid() - l.truth.VertexCentroid()).norm();
    before.push_back(e0), after.push_back(e1);
    if (e1 < e0) ++improved;
  }
  std::sort(before.begin(), before.end());
  std::sort(after.begin(), after.end());
  EXPECT_GE(improved, static_cast<int>(samples_.size()) - 1);
  EXPECT_LT(after[after.size() / 2], before[before.size() / 2]);
  std::sort(scale_before.begin(), scale_before.end());
  std::sort(scale_after.begin(), scale_after.end());
  EXPECT_LT(scale_after[scale_after.size() / 2], scale_before[scale_before.size() / 2]);
}

TEST_F(CoarseOnSynth, KeepModeKeepsSizeAndRotation) {
  const Loaded l = Load(SampleDir(2));
  CoarseOptions o;
  o.object_scale = ObjectScale::kKeep;
  const CoarseResult r = CoarseAlign(l.input, o);
  EXPECT_DOUBLE_EQ(r.object_scale, 1.0);
  EXPECT_DOUBLE_EQ(r.object_delta.scale, 1.0);
  EXPECT_TRUE(r.object_delta.rotation.isIdentity());
  const auto placed = l.input.object.Transformed(r.object_delta);
  EXPECT_LT((placed.VertexCentroid() - l.truth.VertexCentroid()).norm(),
            (l.input.object.VertexCentroid() - l.truth.VertexCentroid()).norm());
}

TEST_F(CoarseOnSynth, ExactDepthGivesNearExactPlacement) {
  // Replace the noisy depth by the exact rendered depth times 1.07: the pose must come back
  // to within a few cm (only the perturbed rotation/scale differ from the truth).
  const Loaded l = Load(SampleDir(0));
  hoi::camera::MultiRasterBuffers buf;
  const CoarseInput in = ExactDepthInput(l, &buf);
  CoarseOptions keep;
  keep.object_scale = ObjectScale::kKeep;
  const CoarseResult r = CoarseAlign(in, keep);
  EXPECT_NEAR(r.depth_scale, 1.0 / 1.07, 0.002);
  const auto placed = in.object.Transformed(r.object_delta);
  EXPECT_LT((placed.VertexCentroid() - l.truth.VertexCentroid()).norm(), 0.02);
}

TEST_F(CoarseOnSynth, TrimmingDropsDepthOutliersOnThePerson) {
  // Exact depth × 1.07 as above, then one person pixel in 13 bleeds to 1.5× its depth (as at a
  // mask edge onto the background): the trimming pass drops those pairs and keeps the scale.
  const Loaded l = Load(SampleDir(0));
  hoi::camera::MultiRasterBuffers buf;
  CoarseInput in = ExactDepthInput(l, &buf);
  int corrupted = 0;
  for (int v = 0; v < in.depth.rows; ++v) {
    for (int u = 0; u < in.depth.cols; ++u) {
      if (in.person_mask.at<uchar>(v, u) > 127 && (u + v) % 13 == 0) {
        in.depth.at<float>(v, u) *= 1.5f;
        ++corrupted;
      }
    }
  }
  ASSERT_GT(corrupted, 20);
  CoarseOptions trimmed;
  trimmed.object_scale = ObjectScale::kKeep;
  CoarseOptions untrimmed = trimmed;
  untrimmed.trim_factor = 0;
  const CoarseResult t = CoarseAlign(in, trimmed), raw = CoarseAlign(in, untrimmed);
  EXPECT_NEAR(t.depth_scale, 1.0 / 1.07, 0.003);
  EXPECT_GT(std::abs(raw.depth_scale - 1.0 / 1.07), 0.01);  // what the trimming prevents
  EXPECT_LT(t.human_pairs, raw.human_pairs);
  EXPECT_GT(t.human_pairs, raw.human_pairs * 8 / 10);  // only the outliers went
}

TEST_F(CoarseOnSynth, DepthBandDropsObjectMaskPixelsOnTheBackground) {
  // Exact depth × 1.07; the object mask grown by 2 px onto the background (a segmenter's
  // boundary error, the depth there 40 m): the band drops those pixels, so size and depth come
  // back; without it the background points inflate the size and push the object back.
  const Loaded l = Load(SampleDir(0));
  hoi::camera::MultiRasterBuffers buf;
  CoarseInput in = ExactDepthInput(l, &buf);
  cv::Mat grown;
  cv::dilate(in.object_mask, grown, cv::Mat::ones(5, 5, CV_8U));
  cv::Mat background_in_mask = grown & (buf.mesh_id < 0);
  ASSERT_GT(cv::countNonZero(background_in_mask), 20);
  in.object_mask = grown & ~(in.person_mask > 127);
  CoarseOptions banded, open = banded;
  open.object_depth_band = 0;
  const CoarseResult b = CoarseAlign(in, banded), o = CoarseAlign(in, open);
  EXPECT_GE(b.object_outliers, cv::countNonZero(background_in_mask) * 9 / 10);
  EXPECT_EQ(o.object_outliers, 0);
  const double truth_z = l.truth.VertexCentroid().z();
  const double eb = std::fabs(in.object.Transformed(b.object_delta).VertexCentroid().z() - truth_z);
  const double eo = std::fabs(in.object.Transformed(o.object_delta).VertexCentroid().z() - truth_z);
  EXPECT_LT(eb, 0.05);
  EXPECT_GT(eo, 3 * eb);
  EXPECT_LT(std::fabs(b.object_scale - 1), 0.1);
  EXPECT_GT(o.object_scale, 1.3);
}

TEST_F(CoarseOnSynth, BadInputsNameTheProblem) {
  const Loaded l = Load(SampleDir(1));
  CoarseInput in = l.input;
  in.depth = cv::Mat(10, 10, CV_32FC1, cv::Scalar(1.0f));
  EXPECT_THAT(hoi::testing::ErrorOf([&] { CoarseAlign(in); }), ::testing::HasSubstr("depth map"));
  in = l.input;
  in.person_mask.setTo(0);
  EXPECT_THAT(hoi::testing::ErrorOf([&] { CoarseAlign(in); }), ::testing::HasSubstr("person mask"));
}
