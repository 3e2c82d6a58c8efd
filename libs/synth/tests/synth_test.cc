#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/synth/overlay.h"
#include "hoi/synth/random.h"
#include "hoi/synth/scene.h"
#include "hoi/synth/shapes.h"

namespace fs = std::filesystem;
using namespace hoi::synth;

namespace {

std::map<std::string, std::string> AllFiles(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).generic_string()] = hoi::ReadFileToString(e.path());
  return out;
}

}  // namespace

TEST(Rng, SameSeedSameStreamAndUniformMoments) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Next(), b.Next());
  EXPECT_NE(Rng(42).Next(), c.Next());
  Rng r(7);
  double sum = 0, sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  sum = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.Normal();
    sum += z, sq += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
  std::set<int> seen;
  for (int i = 0; i < 1000; ++i) {
    const int k = r.UniformInt(5);
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 5);
    seen.insert(k);
  }
  EXPECT_EQ(seen.size(), 5u);
  EXPECT_NEAR(r.UnitVector().norm(), 1.0, 1e-12);
}

TEST(Shapes, ClosedOutwardWithExpectedVolume) {
  const auto box = MakeBox({0.2, 0.4, 0.6});
  EXPECT_NEAR(hoi::mesh::SignedVolume(box), 0.2 * 0.4 * 0.6, 1e-9);
  const auto sphere = MakeSphere(0.5);
  EXPECT_NEAR(hoi::mesh::SignedVolume(sphere), 4.0 / 3.0 * M_PI * 0.125, 0.03 * 4.0 / 3.0 * M_PI * 0.125);
  const auto cyl = MakeCylinder(0.1, 0.5);
  EXPECT_NEAR(hoi::mesh::SignedVolume(cyl), M_PI * 0.01 * 0.5, 0.02 * M_PI * 0.01 * 0.5);
  const auto torus = MakeTorus(0.3, 0.05);
  EXPECT_NEAR(hoi::mesh::SignedVolume(torus), 2 * M_PI * M_PI * 0.3 * 0.05 * 0.05,
              0.03 * 2 * M_PI * M_PI * 0.3 * 0.0025);
  for (const auto* m : {&box, &sphere, &cyl}) {
    const hoi::geometry::MeshQuery q(m->vertices, m->faces);
    EXPECT_NEAR(q.WindingNumberExact(Eigen::Vector3d::Zero()), 1.0, 1e-6);
    EXPECT_NEAR(q.WindingNumberExact(Eigen::Vector3d(2, 0, 0)), 0.0, 1e-6);
  }
  const hoi::geometry::MeshQuery tq(torus.vertices, torus.faces);
  EXPECT_NEAR(tq.WindingNumberExact(Eigen::Vector3d(0.3, 0, 0)), 1.0, 1e-6);
  EXPECT_NEAR(tq.WindingNumberExact(Eigen::Vector3d::Zero()), 0.0, 1e-6);  // the hole
}

TEST(Shapes, EveryKindHasColoursSizeAndCentre) {
  for (ShapeKind k : AllShapeKinds()) {
    Rng rng(3);
    Eigen::Vector3d anchor;
    const auto m = MakeShape(k, 0.8, rng, &anchor);
    SCOPED_TRACE(ShapeName(k));
    EXPECT_TRUE(m.HasColors());
    m.Validate(ShapeName(k));
    const Eigen::Vector3d lo = m.vertices.colwise().minCoeff(), hi = m.vertices.colwise().maxCoeff();
    EXPECT_NEAR((hi - lo).maxCoeff(), 0.8, 1e-9);
    EXPECT_NEAR(((lo + hi) / 2).norm(), 0.0, 1e-9);
    EXPECT_GT(hoi::mesh::SignedVolume(m), 0.0);
    EXPECT_LE(anchor.y(), hi.y() + 1e-9);
    // Closed: every edge is shared by two faces (Size = cbrt(volume) needs it).
    std::map<std::pair<int, int>, int> edges;
    for (int f = 0; f < m.NumFaces(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = m.faces(f, k), b = m.faces(f, (k + 1) % 3);
        ++edges[{std::min(a, b), std::max(a, b)}];
      }
    int boundary = 0;
    for (const auto& [e, n] : edges) boundary += n == 1;
    EXPECT_EQ(boundary, 0);
  }
}

TEST(Synth, SameSeedSameBytesDifferentSeedDifferent) {
  const hoi::ScopedTempDir a_tmp("hoi_synth_test_a"), b_tmp("hoi_synth_test_b"), c_tmp("hoi_synth_test_c");
  const fs::path &a = a_tmp.path(), &b = b_tmp.path(), &c = c_tmp.path();
  SynthOptions o;
  o.count = 2;
  o.seed = 11;
  o.width = 320, o.height = 240;
  GenerateDataset(a, o);
  GenerateDataset(b, o);
  o.seed = 12;
  GenerateDataset(c, o);
  const auto fa = AllFiles(a), fb = AllFiles(b), fc = AllFiles(c);
  ASSERT_GT(fa.size(), 20u);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(bytes == fb.at(name)) << name << " differs between two runs with the same seed";
  }
  int differing = 0;
  for (const auto& [name, bytes] : fa)
    if (name.find("image.jpg") != std::string::npos && (!fc.count(name) || fc.at(name) != bytes)) ++differing;
  EXPECT_GT(differing + static_cast<int>(fa.size() != fc.size()), 0);
  EXPECT_NE(fa.at("synth_manifest.json"), fc.at("synth_manifest.json"));
  fs::remove_all(a), fs::remove_all(b), fs::remove_all(c);
}

// --contact-noise changes the annotation only: every other file is byte-identical, the manifest
// gets a second, later contact row by hoi-synth-noisy whose parts are true parts or their
// neighbours, and the truth stays the first row.
TEST(Synth, ContactNoiseChangesOnlyTheAnnotation) {
  const hoi::ScopedTempDir a_tmp("hoi_synth_test_clean"), b_tmp("hoi_synth_test_noisy");
  SynthOptions o;
  o.count = 3;
  o.seed = 5;
  o.width = 320, o.height = 240;
  GenerateDataset(a_tmp.path(), o);
  o.contact_noise = 0.5;
  const auto noisy = GenerateDataset(b_tmp.path(), o);
  const auto fa = AllFiles(a_tmp.path()), fb = AllFiles(b_tmp.path());
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    const bool annotation =
        name == "manifest.json" || name == "synth_manifest.json" || name.find("annotation.json") != std::string::npos;
    if (!annotation) {
      EXPECT_TRUE(bytes == fb.at(name)) << name << " changed with the contact noise";
    }
  }
  const nlohmann::json m = nlohmann::json::parse(fb.at("manifest.json"));
  const nlohmann::json part_map = nlohmann::json::parse(fb.at("models/part_map.json"));
  int changed = 0;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    const auto& contacts = m["samples"][i]["contacts"];
    ASSERT_EQ(contacts.size(), 2u);
    EXPECT_EQ(contacts[0]["author"]["annotator"], "hoi-synth");
    EXPECT_EQ(contacts[0]["parts"].get<std::vector<int>>(), noisy[i].contact_part_ids);
    EXPECT_EQ(contacts[1]["author"]["annotator"], "hoi-synth-noisy");
    EXPECT_EQ(contacts[1]["parts"].get<std::vector<int>>(), noisy[i].annotated_contact_part_ids);
    EXPECT_FALSE(noisy[i].annotated_contact_part_ids.empty());
    if (noisy[i].annotated_contact_part_ids != noisy[i].contact_part_ids) ++changed;
  }
  EXPECT_GT(changed, 0) << "noise 0.5 changed no sample's parts";
  EXPECT_EQ(nlohmann::json::parse(fa.at("manifest.json"))["samples"][0]["contacts"].size(), 1u);
  o.contact_noise = 1.5;
  const hoi::ScopedTempDir bad("hoi_synth_test_badnoise");
  EXPECT_THROW(GenerateDataset(bad.path(), o), hoi::Error);
}

// Noise 0 keeps the truth; noise 1 drops every true part but one and adds every neighbour.
TEST(Synth, NoisyContactPartsDropAndAddNeighbours) {
  std::vector<std::vector<int>> nb(34);
  nb[20] = {18, 22};
  nb[22] = {20};
  nb[18] = {16, 20};
  Rng rng(3);
  EXPECT_EQ(NoisyContactParts({20, 22}, nb, 0.0, rng), (std::vector<int>{20, 22}));
  const std::vector<int> all = NoisyContactParts({20, 22}, nb, 1.0, rng);
  EXPECT_EQ(all.size(), 2u);  // 18 added, one of 20/22 kept
  EXPECT_TRUE(std::find(all.begin(), all.end(), 18) != all.end());
  EXPECT_TRUE(std::find(all.begin(), all.end(), 20) != all.end() || std::find(all.begin(), all.end(), 22) != all.end());
  EXPECT_THROW(NoisyContactParts({20}, nb, -0.1, rng), hoi::Error);
}

TEST(Synth, SamplesAreConsistent) {
  const hoi::ScopedTempDir out_tmp("hoi_synth_test_consistent");
  const fs::path& out = out_tmp.path();
  SynthOptions o;
  o.count = 4;
  o.seed = 5;
  const auto samples = GenerateDataset(out, o);
  ASSERT_EQ(samples.size(), 4u);
  for (const auto& s : samples) {
    SCOPED_TRACE(s.category + "/" + s.sample_id);
    const fs::path dir = out / s.category / s.sample_id;
    for (const char* f : {"image.jpg", "person_mask.png", "object_mask.png", "depth.png", "box_annotation.json",
                          "smplx_parameters.json", "h_mesh.obj", "object_mesh.obj", "obj_pcd_h_align.obj",
                          "calibration.json", "extrinsic.json", "annotation.json"})
      EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
    const std::string jpeg = hoi::ReadFileToString(dir / "image.jpg");
    EXPECT_EQ(static_cast<unsigned char>(jpeg[0]), 0xFF);
    EXPECT_EQ(static_cast<unsigned char>(jpeg[1]), 0xD8);
    const cv::Mat person = hoi::image::ReadMask(dir / "person_mask.png", 640, 480);
    const cv::Mat object = hoi::image::ReadMask(dir / "object_mask.png", 640, 480);
    cv::Mat both;
    cv::bitwise_and(person, object, both);
    EXPECT_EQ(cv::countNonZero(both), 0) << "masks must not overlap (mutual occlusion)";
    EXPECT_GT(cv::countNonZero(object), 0);
    const cv::Mat depth = hoi::image::ReadDepth(dir / "depth.png");
    EXPECT_GT(depth.at<float>(240, 320), 10.0f);  // OSX camera: everything > 10 m
    EXPECT_GE(s.human_distance_m, 20.0);
    EXPECT_LE(s.human_distance_m, 30.0);
    EXPECT_FALSE(s.contact_parts.empty());
    EXPECT_LE(s.max_penetration_m, 0.0100001);
    EXPECT_GE(s.perturb_translation_m, 0.05);
    EXPECT_LE(s.perturb_translation_m, 0.30);
    EXPECT_LE(s.perturb_rotation_deg, 25.0);
    EXPECT_NEAR(s.perturb_scale, 1.0, 0.25);
    // Same vertices in another order: the ground-truth pose maps the coarse copy onto the truth.
    const auto gt = hoi::mesh::ReadMesh(dir / "object_mesh.obj");
    const auto coarse = hoi::mesh::ReadMesh(dir / "obj_pcd_h_align.obj");
    ASSERT_EQ(gt.NumVertices(), coarse.NumVertices());
    EXPECT_TRUE(gt.HasColors() && coarse.HasColors());
    EXPECT_FALSE(gt.vertices.isApprox(coarse.vertices));
    const auto mapped = coarse.Transformed(s.ground_truth_from_coarse);
    EXPECT_LT((mapped.VertexCentroid() - gt.VertexCentroid()).norm(), 1e-5);
    EXPECT_NEAR((coarse.VertexCentroid() - gt.VertexCentroid()).norm(), s.perturb_translation_m, 1e-5);
    EXPECT_NEAR(std::fabs(hoi::mesh::SignedVolume(mapped)), std::fabs(hoi::mesh::SignedVolume(gt)), 1e-6);
    // No deep interpenetration: object vertices inside the human are at most 1 cm deep.
    const auto human = hoi::mesh::ReadMesh(dir / "h_mesh.obj");
    const hoi::geometry::MeshQuery hq(human.vertices, human.faces);
    const Eigen::VectorXd w = hq.WindingNumbers(gt.vertices);
    for (int i = 0; i < w.size(); ++i)
      if (w[i] > 0.5) {
        EXPECT_LE(hq.Closest(gt.vertices.row(i).transpose()).distance, 0.0101);
      }
    const auto params = hoi::ReadJsonFile(dir / "smplx_parameters.json");
    for (const char* k : {"root_pose", "body_pose", "lhand_pose", "rhand_pose", "jaw_pose", "shape", "expr",
                          "cam_trans", "focal", "princpt"})
      EXPECT_TRUE(params.contains(k)) << k;
  }
  const auto manifest = hoi::ReadJsonFile(out / "manifest.json");
  EXPECT_EQ(manifest["format"], "hoikit-manifest/1");
  EXPECT_EQ(manifest["samples"].size(), 4u);
  // Overlay of the ground truth over the photo.
  const auto& s0 = samples[0];
  const fs::path dir = out / s0.category / s0.sample_id;
  WriteSampleOverlay(dir, {dir / "h_mesh.obj", dir / "object_mesh.obj"}, {"#ffffff", "#00ff00"}, {"human", "truth"},
                     out / "overlay.png");
  const cv::Mat ov = hoi::image::ReadRgb(out / "overlay.png");
  const cv::Mat photo = hoi::image::ReadRgb(dir / "image.jpg");
  EXPECT_EQ(ov.size(), photo.size());
  EXPECT_GT(cv::norm(ov, photo, cv::NORM_L1), 1000.0);
  fs::remove_all(out);
}

TEST(Synth, BadOptionsAreRejected) {
  SynthOptions o;
  o.count = -1;
  const hoi::ScopedTempDir bad("hoi_synth_test_bad");
  EXPECT_THROW(GenerateDataset(bad.path(), o), hoi::Error);
  EXPECT_THROW(ParseCameraKind("fisheye"), hoi::Error);
  EXPECT_THROW(ParseColor("#12345"), hoi::Error);
  EXPECT_EQ(ParseColor("#ff8000"), cv::Vec3b(255, 128, 0));
}
