// The realistic profile: each perturbation has the size its parameter says, measured on the
// generated files against the ideal profile's files of the same seed (the scene is the same).
#include "hoi/synth/realistic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/geometry/sim3.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/synth/scene.h"

namespace fs = std::filesystem;
using namespace hoi::synth;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr int kW = 320, kH = 240, kCount = 2;
constexpr std::uint64_t kSeed = 21;

struct Dataset {
  std::unique_ptr<hoi::ScopedTempDir> dir;
  std::vector<SampleSummary> samples;
  fs::path Sample(int i) const { return dir->path() / samples[i].category / samples[i].sample_id; }
  nlohmann::json Truth(int i) const { return hoi::ReadJsonFile(Sample(i) / "annotation.json")["truth"]["realistic"]; }
};

Dataset Generate(const std::string& name, const RealisticOptions* realistic) {
  Dataset d;
  d.dir = std::make_unique<hoi::ScopedTempDir>("hoi_realistic_" + name);
  SynthOptions o;
  o.count = kCount;
  o.seed = kSeed;
  o.width = kW, o.height = kH;
  o.jobs = 1;
  if (realistic) {
    o.profile = Profile::kRealistic;
    o.realistic = *realistic;
  }
  d.samples = GenerateDataset(d.dir->path(), o);
  return d;
}

// The ideal profile of the same seed, generated once for the suite.
const Dataset& Ideal() {
  static const Dataset ideal = Generate("ideal", nullptr);
  return ideal;
}

cv::Mat Depth(const Dataset& d, int i) { return hoi::image::ReadDepth(d.Sample(i) / "depth.png"); }
cv::Mat Mask(const Dataset& d, int i, const char* name) { return hoi::image::ReadMask(d.Sample(i) / name, kW, kH); }

// Labels of the ideal masks: 0 human, 1 object, -1 background; and the pixels next to a change.
cv::Mat LabelEdges(int i) {
  const cv::Mat person = Mask(Ideal(), i, "person_mask.png"), object = Mask(Ideal(), i, "object_mask.png");
  auto lab = [&](int y, int x) { return person.at<uchar>(y, x) ? 0 : object.at<uchar>(y, x) ? 1 : -1; };
  cv::Mat edge(kH, kW, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (x + 1 < kW && lab(y, x) != lab(y, x + 1)) edge.at<uchar>(y, x) = edge.at<uchar>(y, x + 1) = 255;
      if (y + 1 < kH && lab(y, x) != lab(y + 1, x)) edge.at<uchar>(y, x) = edge.at<uchar>(y + 1, x) = 255;
    }
  return edge;
}

// Distance of every pixel to the nearest nonzero pixel of `m`.
cv::Mat DistanceTo(const cv::Mat& m) {
  cv::Mat inv, dist;
  cv::bitwise_not(m, inv);
  cv::distanceTransform(inv, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return dist;
}

cv::Mat Boundary(const cv::Mat& mask) {
  cv::Mat eroded, b;
  cv::erode(mask, eroded, cv::Mat::ones(3, 3, CV_8U));
  cv::subtract(mask, eroded, b);
  return b;
}

Matrix3d GtRotation(const Dataset& d, int i) {
  const auto m = hoi::ReadJsonFile(d.dir->path() / "manifest.json");
  const auto& r = m["samples"][i]["poses"]["ground_truth"][0]["R"];
  Matrix3d R;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) R(a, b) = r[a][b].get<double>();
  return R;
}

double Extent(const hoi::geometry::Points& v, const Vector3d& axis) {
  const Eigen::VectorXd p = v * axis;
  return p.maxCoeff() - p.minCoeff();
}

Vector3d JsonVec(const nlohmann::json& j) {
  return Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

}  // namespace

// With every size 0 the realistic path writes the ideal inputs byte for byte (only the
// annotation's truth and the manifest's profile record differ, plus the two truth meshes).
TEST(Realistic, SizesZeroWriteTheIdealInputs) {
  const RealisticOptions none = RealisticOptions::None();
  const Dataset zero = Generate("zero", &none);
  for (int i = 0; i < kCount; ++i) {
    SCOPED_TRACE(zero.samples[i].sample_id);
    for (const char* f :
         {"image.jpg", "person_mask.png", "object_mask.png", "depth.png", "smplx_parameters.json", "h_mesh.obj",
          "object_mesh.obj", "obj_pcd_h_align.obj", "calibration.json", "box_annotation.json"})
      EXPECT_EQ(hoi::ReadFileToString(zero.Sample(i) / f), hoi::ReadFileToString(Ideal().Sample(i) / f)) << f;
    EXPECT_EQ(hoi::ReadFileToString(zero.Sample(i) / "h_mesh_true.obj"),
              hoi::ReadFileToString(Ideal().Sample(i) / "h_mesh.obj"));
  }
  EXPECT_EQ(hoi::ReadFileToString(zero.dir->path() / "manifest.json"),
            hoi::ReadFileToString(Ideal().dir->path() / "manifest.json"));
  const auto sm = hoi::ReadJsonFile(zero.dir->path() / "synth_manifest.json");
  EXPECT_EQ(sm["profile"], "realistic");
  EXPECT_EQ(sm["realistic"]["depth_warp"].get<double>(), 0.0);
  EXPECT_EQ(hoi::ReadJsonFile(Ideal().dir->path() / "synth_manifest.json")["profile"], "ideal");
}

// Depth affine error, object bias (thin objects more), canonical rotation error, anisotropic
// scale, body pose and shape noise, assumed focal.
TEST(Realistic, AffineDepthRotationAnisotropyBodyAndFocalHaveTheirSizes) {
  RealisticOptions o = RealisticOptions::None();
  o.depth_scale_error = 0.1;
  o.depth_shift_m = 0.7;
  o.mesh_rotation_deg = 12;
  o.mesh_anisotropy = 0.2;
  o.body_pose_deg = 6;
  o.body_shape = 0.5;
  o.assumed_focal_px = 6000;
  const Dataset r = Generate("affine", &o);
  for (int i = 0; i < kCount; ++i) {
    SCOPED_TRACE(r.samples[i].sample_id);
    // Depth: d' = a·d + b on every pixel (least squares over the image).
    const cv::Mat d0 = Depth(Ideal(), i), d1 = Depth(r, i);
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const double a = d0.at<float>(y, x), b = d1.at<float>(y, x);
        sx += a, sy += b, sxx += a * a, sxy += a * b, ++n;
      }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), shift = (sy - slope * sx) / n;
    EXPECT_NEAR(std::fabs(slope - 1), 0.1, 2e-4);
    EXPECT_NEAR(std::fabs(shift), 0.7, 5e-3);
    // Canonical orientation: the ground-truth rotation differs from the ideal one by 12°.
    EXPECT_NEAR(hoi::geometry::RotationAngle(GtRotation(r, i), GtRotation(Ideal(), i)) * 180 / M_PI, 12.0, 1e-3);
    // Anisotropy: extents along the recorded axes scale by 1.2, 1/1.2, 1 (same vertex order).
    const auto truth_mesh = hoi::mesh::ReadMesh(r.Sample(i) / "object_true.obj");
    const auto given = hoi::mesh::ReadMesh(r.Sample(i) / "object_mesh.obj");
    const auto axes = r.Truth(i)["object_mesh"]["anisotropy_axes"];
    const double expected[] = {1.2, 1 / 1.2, 1.0};
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(Extent(given.vertices, JsonVec(axes[k])) / Extent(truth_mesh.vertices, JsonVec(axes[k])), expected[k],
                  1e-4);
    EXPECT_NEAR(hoi::mesh::SignedVolume(given) / hoi::mesh::SignedVolume(truth_mesh), 1.0, 1e-4);
    // Body fit: every body joint is off by 6°, every shape coefficient by 0.5; the root is exact.
    const auto p0 = hoi::body::ParamsFromJson(hoi::ReadJsonFile(Ideal().Sample(i) / "smplx_parameters.json"));
    const auto p1 = hoi::body::ParamsFromJson(hoi::ReadJsonFile(r.Sample(i) / "smplx_parameters.json"));
    for (int j = 0; j < 21; ++j)
      EXPECT_NEAR(hoi::geometry::RotationAngle(hoi::geometry::RotationFromAxisAngle(p1.body_pose.segment<3>(3 * j)),
                                               hoi::geometry::RotationFromAxisAngle(p0.body_pose.segment<3>(3 * j))) *
                      180 / M_PI,
                  6.0, 1e-3)
          << "joint " << j + 1;
    EXPECT_LT((p1.root_pose - p0.root_pose).norm(), 1e-9);
    for (int k = 0; k < p0.betas.size(); ++k) EXPECT_NEAR(std::fabs(p1.betas[k] - p0.betas[k]), 0.5, 1e-9);
    EXPECT_NE(hoi::ReadFileToString(r.Sample(i) / "h_mesh.obj"),
              hoi::ReadFileToString(Ideal().Sample(i) / "h_mesh.obj"));
    EXPECT_EQ(hoi::ReadFileToString(r.Sample(i) / "h_mesh_true.obj"),
              hoi::ReadFileToString(Ideal().Sample(i) / "h_mesh.obj"));
    // Focal: 6000 px given; the human moved along z so that its projection stays (< 1 px).
    const auto k0 = hoi::ReadJsonFile(Ideal().Sample(i) / "calibration.json")["K"];
    const auto k1 = hoi::ReadJsonFile(r.Sample(i) / "calibration.json")["K"];
    EXPECT_DOUBLE_EQ(k1[0][0].get<double>(), 6000.0);
    EXPECT_EQ(k1[0][2], k0[0][2]);
    const auto j0 = hoi::ReadJsonFile(Ideal().Sample(i) / "smplx_parameters.json");
    const auto j1 = hoi::ReadJsonFile(r.Sample(i) / "smplx_parameters.json");
    const auto human = hoi::mesh::ReadMesh(r.Sample(i) / "h_mesh_true.obj");
    const Vector3d t0 = JsonVec(j0["cam_trans"]), t1 = JsonVec(j1["cam_trans"]);
    const double f0 = k0[0][0].get<double>();
    EXPECT_NE(f0, 6000.0);
    double worst = 0;
    for (int v = 0; v < human.NumVertices(); v += 50) {
      const Vector3d a = human.vertices.row(v).transpose() + t0, b = human.vertices.row(v).transpose() + t1;
      worst = std::max(worst, (f0 * a.head<2>() / a.z() - 6000.0 * b.head<2>() / b.z()).norm());
    }
    EXPECT_LT(worst, 1.0);
    EXPECT_GT(std::fabs(t1.z() - t0.z()), 1.0);
  }
}

// Low-frequency warp: d'/d − 1 spans ±depth_warp; object bias on object pixels; smoothing.
TEST(Realistic, WarpObjectBiasAndSmoothingHaveTheirSizes) {
  RealisticOptions o = RealisticOptions::None();
  o.depth_warp = 0.01;
  const Dataset warp = Generate("warp", &o);
  o = RealisticOptions::None();
  o.object_depth_bias_m = 0.3;
  o.mesh_smooth_iterations = 5;
  const Dataset bias = Generate("bias", &o);
  for (int i = 0; i < kCount; ++i) {
    SCOPED_TRACE(warp.samples[i].sample_id);
    const cv::Mat d0 = Depth(Ideal(), i), dw = Depth(warp, i), db = Depth(bias, i);
    double lo = 1, hi = -1;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const double r = dw.at<float>(y, x) / d0.at<float>(y, x) - 1;
        lo = std::min(lo, r), hi = std::max(hi, r);
      }
    EXPECT_NEAR(hi, 0.01, 5e-4);
    EXPECT_NEAR(lo, -0.01, 5e-4);
    // Bias: object pixels (the ideal object mask) shift by ±0.3 m × max(1, min(3, 0.2 m / thickness)).
    const double thickness = bias.Truth(i)["depth"]["object_thickness_m"].get<double>();
    const auto obj = hoi::mesh::ReadMesh(bias.Sample(i) / "object_true.obj");
    const Vector3d aabb = obj.vertices.colwise().maxCoeff() - obj.vertices.colwise().minCoeff();
    EXPECT_GT(thickness, 0.0);
    EXPECT_LE(thickness, aabb.minCoeff() + 1e-6);  // the shape's own smallest extent
    const double expected = 0.3 * std::clamp(0.2 / thickness, 1.0, 3.0);
    const cv::Mat object = Mask(Ideal(), i, "object_mask.png");
    double sum = 0, other = 0;
    int n = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const double diff = db.at<float>(y, x) - d0.at<float>(y, x);
        if (object.at<uchar>(y, x))
          sum += diff, ++n;
        else
          other = std::max(other, std::fabs(diff));
      }
    ASSERT_GT(n, 0);
    EXPECT_NEAR(std::fabs(sum / n), expected, 1e-3);
    EXPECT_LT(other, 1e-6);  // nothing else moved
    // Smoothing: corners move (> 2 mm), the volume stays within 3 % (Taubin does not shrink).
    const auto given = hoi::mesh::ReadMesh(bias.Sample(i) / "object_mesh.obj");
    ASSERT_EQ(given.NumVertices(), obj.NumVertices());
    EXPECT_GT((given.vertices - obj.vertices).rowwise().norm().maxCoeff(), 0.002);
    EXPECT_NEAR(hoi::mesh::SignedVolume(given) / hoi::mesh::SignedVolume(obj), 1.0, 0.03);
  }
}

// Edge blur and flying pixels stay in their bands; the back side flattens by its fraction.
TEST(Realistic, EdgeBlurFlyingPixelsAndFlatteningHaveTheirSizes) {
  RealisticOptions o = RealisticOptions::None();
  o.edge_blur_px = 2;
  o.mesh_back_flatten = 0.4;
  const Dataset blur = Generate("blur", &o);
  o = RealisticOptions::None();
  o.flying_fraction = 0.5;
  const Dataset flying = Generate("flying", &o);
  for (int i = 0; i < kCount; ++i) {
    SCOPED_TRACE(blur.samples[i].sample_id);
    const cv::Mat d0 = Depth(Ideal(), i), db = Depth(blur, i), df = Depth(flying, i);
    const cv::Mat edge = LabelEdges(i), dist = DistanceTo(edge);
    double farthest = 0;
    int changed = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        if (std::fabs(db.at<float>(y, x) - d0.at<float>(y, x)) > 0.05) {
          farthest = std::max(farthest, static_cast<double>(dist.at<float>(y, x)));
          ++changed;
        }
    EXPECT_GT(changed, 0);
    EXPECT_LE(farthest, 4.0 + 0.5);  // band = 2σ around the edges
    EXPECT_GE(farthest, 2.0);        // and the blur reaches σ into it
    cv::Mat band;
    cv::dilate(edge, band, cv::Mat::ones(3, 3, CV_8U));
    int in_band = 0, moved = 0, outside = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const bool m = df.at<float>(y, x) != d0.at<float>(y, x);
        if (band.at<uchar>(y, x))
          ++in_band, moved += m;
        else
          outside += m;
      }
    EXPECT_EQ(outside, 0);
    ASSERT_GT(in_band, 100);
    EXPECT_NEAR(static_cast<double>(moved) / in_band, 0.5, 0.08);
    // Flattening: the extent along the view direction is 60 % of the truth's.
    const auto truth_mesh = hoi::mesh::ReadMesh(blur.Sample(i) / "object_true.obj");
    const auto given = hoi::mesh::ReadMesh(blur.Sample(i) / "object_mesh.obj");
    const Vector3d view = JsonVec(blur.Truth(i)["object_mesh"]["view_direction"]);
    EXPECT_NEAR(Extent(given.vertices, view) / Extent(truth_mesh.vertices, view), 0.6, 1e-4);
  }
}

// Mask boundary offset, holes, spurs and bleed into the person.
TEST(Realistic, MaskNoiseHolesSpursAndBleedHaveTheirSizes) {
  RealisticOptions o = RealisticOptions::None();
  o.mask_boundary_px = 3;
  const Dataset boundary = Generate("boundary", &o);
  o = RealisticOptions::None();
  o.mask_holes = 2;
  o.mask_hole_px = 3;
  o.mask_spurs = 2;
  o.mask_spur_px = 8;
  const Dataset holes = Generate("holes", &o);
  o = RealisticOptions::None();
  o.mask_bleed_probability = 1;
  o.mask_bleed_px = 4;
  const Dataset bleed = Generate("bleed", &o);
  for (int i = 0; i < kCount; ++i) {
    SCOPED_TRACE(boundary.samples[i].sample_id);
    for (const char* name : {"person_mask.png", "object_mask.png"}) {
      SCOPED_TRACE(name);
      const cv::Mat m0 = Mask(Ideal(), i, name);
      // Boundary: every new boundary pixel lies within 3 px (+ rasterisation) of the old one.
      const cv::Mat mb = Mask(boundary, i, name), dist = DistanceTo(Boundary(m0));
      const cv::Mat b1 = Boundary(mb);
      double worst = 0, mean = 0;
      int nb = 0;
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          if (b1.at<uchar>(y, x))
            worst = std::max(worst, static_cast<double>(dist.at<float>(y, x))), mean += dist.at<float>(y, x), ++nb;
      ASSERT_GT(nb, 0);
      EXPECT_LE(worst, 3.0 + 1.5);
      EXPECT_GT(mean / nb, 0.3);
      // Holes: removed pixels form the recorded number of disks of radius 3.
      const cv::Mat mh = Mask(holes, i, name);
      const std::string key = std::string(name) == "person_mask.png" ? "person" : "object";
      const auto rec = holes.Truth(i)["masks"][key];
      cv::Mat removed, added, labels, stats, centroids;
      cv::bitwise_and(m0, ~mh, removed);
      cv::bitwise_and(mh, ~m0, added);
      const int nh = cv::connectedComponentsWithStats(removed, labels, stats, centroids, 8) - 1;
      EXPECT_EQ(nh, rec["holes"].get<int>());
      for (int c = 1; c <= nh; ++c) EXPECT_NEAR(stats.at<int>(c, cv::CC_STAT_AREA), M_PI * 9, 0.35 * M_PI * 9);
      // Spurs: added pixels form the recorded number of strokes reaching 8 px out.
      const int ns = cv::connectedComponents(added, labels, 8) - 1;
      EXPECT_EQ(ns, rec["spurs"].get<int>());
      const cv::Mat out_dist = DistanceTo(m0);
      double reach = 0;
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          if (added.at<uchar>(y, x)) reach = std::max(reach, static_cast<double>(out_dist.at<float>(y, x)));
      EXPECT_LE(reach, 8.0 + 1.5);
      EXPECT_GE(reach, 8.0 - 1.5);
    }
    // Bleed: the object mask gains person pixels up to 4 px from its true boundary.
    const cv::Mat o0 = Mask(Ideal(), i, "object_mask.png"), p0 = Mask(Ideal(), i, "person_mask.png");
    const cv::Mat o1 = Mask(bleed, i, "object_mask.png");
    cv::Mat gained;
    cv::bitwise_and(o1, ~o0, gained);
    EXPECT_EQ(bleed.Truth(i)["masks"]["object"]["bleed"].get<bool>(), cv::countNonZero(gained) > 0);
    const cv::Mat dist = DistanceTo(o0);
    double reach = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        if (gained.at<uchar>(y, x)) {
          EXPECT_TRUE(p0.at<uchar>(y, x)) << "bled outside the person at " << x << "," << y;
          reach = std::max(reach, static_cast<double>(dist.at<float>(y, x)));
        }
    if (cv::countNonZero(gained) > 0) {
      EXPECT_LE(reach, 4.0 + 0.5);
      EXPECT_GE(reach, 3.0);
    }
    EXPECT_EQ(hoi::ReadFileToString(bleed.Sample(i) / "person_mask.png"),
              hoi::ReadFileToString(Ideal().Sample(i) / "person_mask.png"));
  }
}

TEST(Realistic, ParametersAreSetByNameAndBadOnesRejected) {
  RealisticOptions o;
  o.Set("depth_warp=0.02");
  EXPECT_DOUBLE_EQ(o.depth_warp, 0.02);
  o.Set("mask_holes=4");
  EXPECT_EQ(o.mask_holes, 4);
  EXPECT_EQ(o.ToJson()["mask_holes"].get<int>(), 4);
  EXPECT_THROW(o.Set("depth_wrap=0.1"), hoi::Error);
  EXPECT_THROW(o.Set("depth_warp=abc"), hoi::Error);
  EXPECT_THROW(o.Set("depth_warp=-1"), hoi::Error);
  EXPECT_THROW(o.Set("mask_holes=1.5"), hoi::Error);
  EXPECT_THROW(o.Set("flying_fraction=2"), hoi::Error);
  EXPECT_THROW(o.Set("depth_warp"), hoi::Error);
  EXPECT_EQ(ParseProfile("realistic"), Profile::kRealistic);
  EXPECT_THROW(ParseProfile("real"), hoi::Error);
  // Every parameter ToJson() lists can be set back by its name.
  const nlohmann::json names = RealisticOptions().ToJson();
  for (const auto& [key, value] : names.items()) EXPECT_NO_THROW(o.Set(key + "=0")) << key;
}
