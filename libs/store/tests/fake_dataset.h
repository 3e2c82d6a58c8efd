#pragma once
// Tiny generated samples in the dataset layout, for store and CLI tests (header-only).
// Each sample: 48×32 image, masks, smplx_parameters.json, box_annotation.json,
// calibration.json, extrinsic.json, h_mesh.obj, and the object as obj_pcd_h_align.obj (coarse)
// plus obj_annot1.obj = the same mesh under a known Sim3 with its vertices permuted.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/geometry/sim3.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store::testing {

namespace fs = std::filesystem;

inline constexpr int kWidth = 48;
inline constexpr int kHeight = 32;

// A fresh empty folder under the system temp dir, removed on destruction.
class TempDir : public ScopedTempDir {
 public:
  TempDir() : ScopedTempDir("hoi_store_test") {}
};

// A closed UV sphere (radius r, metres) with distinct per-vertex colours.
// The assets of a sample that only needs to exist (an 8×8 photo, no files): for tests of records.
inline SampleAssets RecordOnlyAssets() {
  SampleAssets a;
  a.image = "c/s/image.jpg";
  a.object_mesh = "c/s/obj.obj";
  a.image_width = 8;
  a.image_height = 8;
  a.content_hash = "h";
  return a;
}

inline mesh::TriangleMesh MakeObjectMesh(int rings = 8, int segments = 12, double r = 0.2, unsigned seed = 7) {
  mesh::TriangleMesh m;
  const int nv = 2 + (rings - 1) * segments;
  m.vertices.resize(nv, 3);
  m.colors.resize(nv, 3);
  m.vertices.row(0) << 0, 0, r;
  int k = 1;
  for (int i = 1; i < rings; ++i) {
    const double th = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * M_PI * j / segments;
      // Slightly squashed, so the shape has no rotational symmetry.
      m.vertices.row(k++) << 1.3 * r * std::sin(th) * std::cos(ph), 0.8 * r * std::sin(th) * std::sin(ph),
          r * std::cos(th) + 0.05 * std::cos(2 * ph);
    }
  }
  m.vertices.row(k) << 0, 0, -r;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int i = 0; i < nv; ++i) m.colors.row(i) << u(rng), u(rng), u(rng);
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < segments; ++j) faces.push_back({0, 1 + j, 1 + (j + 1) % segments});
  for (int i = 0; i < rings - 2; ++i) {
    for (int j = 0; j < segments; ++j) {
      const int a = 1 + i * segments + j, b = 1 + i * segments + (j + 1) % segments;
      const int c = a + segments, d = b + segments;
      faces.push_back({a, c, d});
      faces.push_back({a, d, b});
    }
  }
  const int last = nv - 1, base = 1 + (rings - 2) * segments;
  for (int j = 0; j < segments; ++j) faces.push_back({last, base + (j + 1) % segments, base + j});
  m.faces.resize(static_cast<int>(faces.size()), 3);
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) m.faces.row(f) = faces[f];
  return m;
}

// The same mesh with vertices reordered by `perm` (new vertex i = old vertex perm[i]).
inline mesh::TriangleMesh Permuted(const mesh::TriangleMesh& m, unsigned seed) {
  std::vector<int> perm(m.NumVertices());
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<int> inverse(perm.size());
  for (int i = 0; i < static_cast<int>(perm.size()); ++i) inverse[perm[i]] = i;
  mesh::TriangleMesh out = m;
  for (int i = 0; i < m.NumVertices(); ++i) {
    out.vertices.row(i) = m.vertices.row(perm[i]);
    out.colors.row(i) = m.colors.row(perm[i]);
  }
  for (int f = 0; f < m.NumFaces(); ++f) {
    for (int c = 0; c < 3; ++c) out.faces(f, c) = inverse[m.faces(f, c)];
  }
  return out;
}

// The similarity between the coarse and the annotated copy of generated sample `index`.
inline geometry::Sim3 TruePose(int index) {
  geometry::Sim3 s;
  s.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0.02, -0.05 + 0.01 * index, 0.1));
  s.translation = Eigen::Vector3d(0.1 + 0.01 * index, -0.05, 0.2);
  s.scale = 1.02;
  return s;
}

inline nlohmann::json SmplxJson() {
  nlohmann::json j;
  j["root_pose"] = {{3.0, -0.1, 0.0}};
  j["body_pose"] = {std::vector<double>(63, 0.01)};
  j["lhand_pose"] = {std::vector<double>(45, 0.0)};
  j["rhand_pose"] = {std::vector<double>(45, 0.0)};
  j["jaw_pose"] = {{0.0, 0.0, 0.0}};
  j["shape"] = {std::vector<double>(10, 0.1)};
  j["expr"] = {std::vector<double>(10, 0.0)};
  j["cam_trans"] = {-0.01, 0.3, 28.5};
  j["focal"] = {5000.0, 5000.0};
  j["princpt"] = {24.0, 15.5};
  return j;
}

inline cv::Mat RectMask(int w, int h, int x0, int y0, int x1, int y1) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
  m(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(255);
  return m;
}

// The filter's last two steps (store::FilterStepsDone) of a sample whose human and object
// passed, as `annotator`: an object mask version (a rectangle inside the sample's image) and
// the contact parts `parts`.
inline void SaveMaskAndContacts(AnnotationStore& st, const std::string& sample, const std::string& annotator,
                                const std::vector<int>& parts = {3}) {
  const SampleAssets a = st.GetAssets(sample);
  std::vector<std::uint8_t> png;
  HOI_CHECK(
      cv::imencode(".png", RectMask(a.image_width, a.image_height, 1, 1, a.image_width / 2, a.image_height / 2), png),
      "cannot encode the test mask of {}", sample);
  st.AddMaskVersion(sample, "object", png, annotator);
  st.SetContactParts(sample, parts, "test/1", Author::Annotator(annotator));
}

// Writes one sample folder; returns it.
inline fs::path WriteSample(const fs::path& dir, int index = 0) {
  fs::create_directories(dir);
  cv::Mat rgb(kHeight, kWidth, CV_8UC3);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 5, y * 7, (x + y + index * 31) % 256);
  }
  image::WriteImage(dir / "image.jpg", rgb);
  image::WriteImage(dir / "person_mask.png", RectMask(kWidth, kHeight, 5, 2, 20, 30));
  image::WriteImage(dir / "object_mask.png", RectMask(kWidth, kHeight, 18, 10, 40, 28));
  WriteJsonFile(dir / "smplx_parameters.json", SmplxJson());
  WriteJsonFile(dir / "box_annotation.json", nlohmann::json{{"obj", {18, 10, 40, 28}}, {"human", {5, 2, 20, 30}}}, -1);
  WriteJsonFile(dir / "calibration.json",
                nlohmann::json{{"K", {{5000.0, 0.0, 24.0}, {0.0, 5000.0, 15.5}, {0.0, 0.0, 1.0}}}}, -1);
  WriteJsonFile(dir / "extrinsic.json",
                nlohmann::json{{"rotation", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}, {"translation", {0, 0, 0}}}, -1);
  mesh::TriangleMesh human = MakeObjectMesh(5, 6, 0.8, 3);
  human.colors.resize(0, 3);
  mesh::WriteMesh(dir / "h_mesh.obj", human);
  const mesh::TriangleMesh coarse = MakeObjectMesh(8, 12, 0.2, 7 + index);
  mesh::WriteMesh(dir / "obj_pcd_h_align.obj", coarse);
  mesh::WriteMesh(dir / "obj_annot1.obj", Permuted(coarse.Transformed(TruePose(index)), 11 + index));
  return dir;
}

// <root>/<category>/<name_i> for i < count.
// A template library under `root`/templates (hoi-filter's re-reconstruction templates):
// chair.obj, chair2.obj, cat/a.obj, cat/b.obj, four different small meshes.
inline void WriteTemplateLibrary(const fs::path& root) {
  int seed = 21;
  for (const char* name : {"chair.obj", "chair2.obj", "cat/a.obj", "cat/b.obj"}) {
    mesh::WriteMesh(root / "templates" / name, MakeObjectMesh(6, 8, 0.3, seed++));
  }
}

inline void WriteDataset(const fs::path& root, const std::string& category, int count) {
  for (int i = 0; i < count; ++i) WriteSample(root / category / fmt::format("s{:02}", i), i);
}

}  // namespace hoi::store::testing
