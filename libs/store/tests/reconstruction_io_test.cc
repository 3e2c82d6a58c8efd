// Object mesh versions, export-recon and import-object (hoi/store/reconstruction_io.h).
#include "hoi/store/reconstruction_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <opencv2/imgcodecs.hpp>

#include "../src/store_internal.h"
#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/embedded_migrations.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;
namespace fs = std::filesystem;

std::string Fnv(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

// The coarse mesh of a generated sample as an image-to-3D tool would return it: another
// tessellation, orientation, scale and origin.
mesh::TriangleMesh Remeshed(const mesh::TriangleMesh& m, geometry::Sim3* tool_from_canonical) {
  *tool_from_canonical = geometry::Sim3{geometry::RotationFromAxisAngle(Eigen::Vector3d(0.9, -0.6, 1.1)),
                                        Eigen::Vector3d(1.0, 2.0, -3.0), 4.0};
  return mesh::Decimate(m, m.NumVertices() * 2 / 3).Transformed(*tool_from_canonical);
}

// Both backends (ReconTest.X/sqlite, ReconTest.X/postgres).
class ReconTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    data_ = dir_.path() / "data";
    testing::WriteDataset(data_, "chair", 3);
    location_ = StoreLocation(GetParam(), dir_.path(), "s.hoidb");
    store_.emplace(AnnotationStore::Open(location_.path(), {.create = true}));
    ASSERT_EQ(ImportDataset(store(), data_).imported, 3);
  }
  AnnotationStore& store() { return *store_; }
  void NeedsRecon(const std::string& s) {
    store().SetDecision(s, DecisionTarget::kObject, Decision::kNeedsReconstruction, "ann");
  }
  // A canvas 10 px wider on the left and 6 px taller at the top than the photo, with the
  // imported object mask in the photo's part and a 4×5 block beyond the left border.
  void PaintBeyondBorder(const std::string& s) {
    cv::Mat canvas = cv::Mat::zeros(testing::kHeight + 6, testing::kWidth + 10, CV_8UC1);
    testing::RectMask(testing::kWidth, testing::kHeight, 18, 10, 40, 28)
        .copyTo(canvas(cv::Rect(10, 6, testing::kWidth, testing::kHeight)));
    canvas(cv::Rect(3, 12, 4, 5)).setTo(255);
    canvas(cv::Rect(10, 0, 6, 3)).setTo(255);  // above the top border
    std::vector<std::uint8_t> png;
    cv::imencode(".png", canvas, png);
    store().AddMaskVersion(s, "object", png, "ann", -10, -6);
  }
  fs::path WriteNewMesh(const fs::path& dir, const std::string& sample, const mesh::TriangleMesh& m) {
    const fs::path f = dir / sample / "object_mesh.obj";
    mesh::WriteMesh(f, m);
    return f;
  }

  TempDir dir_;
  StoreLocation location_;
  fs::path data_;
  std::optional<AnnotationStore> store_;
};

INSTANTIATE_TEST_SUITE_P(Backends, ReconTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres), BackendName);
// Tests of an SQLite file written by hand.
class ReconSqliteTest : public ReconTest {};
INSTANTIATE_TEST_SUITE_P(Sqlite, ReconSqliteTest, ::testing::Values(Backend::kSqlite), BackendName);

TEST_P(ReconTest, ImportRecordsVersionOneWithTheFileHash) {
  const auto versions = store().ObjectMeshVersions("chair/s00");
  ASSERT_EQ(versions.size(), 1u);
  EXPECT_EQ(versions[0].version, 1);
  EXPECT_EQ(versions[0].source, "import");
  EXPECT_EQ(versions[0].path, "chair/s00/obj_pcd_h_align.obj");
  EXPECT_EQ(versions[0].content_hash, Fnv(ReadFileToString(data_ / "chair/s00/obj_pcd_h_align.obj")));
  for (const char* stage : {"coarse", "ground_truth"})
    EXPECT_EQ(store().LatestPose("chair/s00", stage)->mesh_version, 1);
  EXPECT_EQ(LatestMeshVersion(store(), "chair/s00"), 1);
  EXPECT_THROW(store().AddPose("chair/s00", "fine", geometry::Sim3::Identity(), Author::Annotator("a"), 2), Error);
}

TEST_P(ReconSqliteTest, SchemaThreeStoreMigratesWithEverythingOnVersionOne) {
  const fs::path p = dir_.path() / "old.hoidb";
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(sqlite3_exec(db, internal::kEmbeddedMigrations[i].sql, nullptr, nullptr, nullptr), SQLITE_OK);
  }
  const std::string sql = fmt::format(
      "PRAGMA user_version = 3;"
      "INSERT INTO meta(key, value) VALUES ('dataset_root', '{}');"
      "INSERT INTO samples(name, category, sample_id, created_at) VALUES ('chair/s00', 'chair', 's00', 't0');"
      "INSERT INTO sample_assets(sample_id, object_mesh, image_width, image_height, content_hash) "
      "VALUES (1, 'chair/s00/obj_pcd_h_align.obj', 48, 32, 'h');"
      "INSERT INTO object_poses(sample_id, stage, r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz, scale, "
      "created_at) VALUES (1, 'coarse', 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5, 0, 0, 2, 't1');",
      data_.string());
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);

  auto old = AnnotationStore::Open(p);
  EXPECT_EQ(old.schema_version(), SchemaVersion());
  const auto versions = old.ObjectMeshVersions("chair/s00");
  ASSERT_EQ(versions.size(), 1u);
  EXPECT_EQ(versions[0].version, 1);
  EXPECT_EQ(versions[0].created_at, "t0");
  EXPECT_EQ(versions[0].content_hash, Fnv(ReadFileToString(data_ / "chair/s00/obj_pcd_h_align.obj")));
  const auto pose = old.LatestPose("chair/s00", "coarse");
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->mesh_version, 1);
  EXPECT_EQ(pose->object_from_canonical.scale, 2);
  EXPECT_EQ(LoadObjectMesh(old, "chair/s00").NumVertices(), testing::MakeObjectMesh().NumVertices());
}

TEST_P(ReconTest, ExportReconCutOutMatchesTheMaskPixelByPixel) {
  NeedsRecon("chair/s01");
  PaintBeyondBorder("chair/s01");
  NeedsRecon("chair/s02");
  store().AssignTemplate("chair/s02", (data_ / "chair/s00/obj_pcd_h_align.obj").string(), "ann");
  store().AddTriplet("chair/s01", "sit on", "chair", "ann");
  const fs::path out = dir_.path() / "recon";
  const ReconExportReport r = ExportForReconstruction(store(), out);
  EXPECT_EQ(r.samples, (std::vector<std::string>{"chair/s01", "chair/s02"}));
  const nlohmann::json m = ReadJsonFile(out / "recon_manifest.json");
  ASSERT_EQ(m["samples"].size(), 2u);
  const auto& e = m["samples"][0];
  EXPECT_EQ(e["expected_mesh"], "chair/s01/object_mesh.obj");
  EXPECT_EQ(e["mask_canvas"]["offset"], nlohmann::json({-10, -6}));
  EXPECT_EQ(e["mask_canvas"]["size"], nlohmann::json({testing::kWidth + 10, testing::kHeight + 6}));
  EXPECT_EQ(e["mask_canvas"]["pixels_beyond_photo"], 4 * 5 + 6 * 3);
  EXPECT_EQ(e["object_box"], nlohmann::json({18, 10, 40, 28}));
  EXPECT_EQ(e["object_box_in_canvas"], nlohmann::json({28, 16, 50, 34}));
  EXPECT_EQ(e["triplets"], nlohmann::json::parse(R"([{"verb": "sit on", "object": "chair"}])"));
  EXPECT_EQ(e["object_decision"]["decision"], "needs_reconstruction");
  EXPECT_EQ(e["template"], nullptr);
  EXPECT_EQ(m["samples"][1]["template"]["file"], "chair/s02/template.obj");
  EXPECT_TRUE(fs::is_regular_file(out / "chair/s02/template.obj"));

  const fs::path d = out / "chair/s01";
  const cv::Mat photo = image::ReadRgb(d / "image.jpg");
  EXPECT_EQ(ReadFileToString(d / "image.jpg"), ReadFileToString(data_ / "chair/s01/image.jpg"));
  const cv::Mat canvas = image::ReadMask(d / "object_mask_canvas.png");
  const cv::Mat crop = image::ReadMask(d / "object_mask.png");
  const cv::Mat rgba = cv::imread((d / "object_rgba.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat beyond = image::ReadMask(d / "object_out_of_frame.png");
  ASSERT_EQ(rgba.type(), CV_8UC4);
  ASSERT_EQ(rgba.size(), canvas.size());
  ASSERT_EQ(crop.size(), photo.size());
  EXPECT_EQ(cv::countNonZero(crop != LoadCurrentMask(store(), "chair/s01", store().GetAssets("chair/s01"), "object")),
            0);
  int object = 0, outside = 0;
  for (int cy = 0; cy < canvas.rows; ++cy) {
    for (int cx = 0; cx < canvas.cols; ++cx) {
      const int x = cx - 10, y = cy - 6;
      const bool in_photo = x >= 0 && y >= 0 && x < photo.cols && y < photo.rows;
      const bool on = canvas.at<std::uint8_t>(cy, cx) > 0;
      const cv::Vec4b p = rgba.at<cv::Vec4b>(cy, cx);  // B G R A
      SCOPED_TRACE(fmt::format("canvas pixel ({}, {})", cx, cy));
      if (in_photo) {
        ASSERT_EQ(crop.at<std::uint8_t>(y, x) > 0, on);
      }
      ASSERT_EQ(beyond.at<std::uint8_t>(cy, cx) > 0, on && !in_photo);
      if (on && in_photo) {
        const cv::Vec3b rgb = photo.at<cv::Vec3b>(y, x);
        ASSERT_EQ(p, cv::Vec4b(rgb[2], rgb[1], rgb[0], 255));
        ++object;
      } else if (on) {
        ASSERT_EQ(p, cv::Vec4b(255, 0, 255, 128));
        ++outside;
      } else {
        ASSERT_EQ(p, cv::Vec4b(0, 0, 0, 0));
      }
    }
  }
  EXPECT_EQ(object, 22 * 18);
  EXPECT_EQ(outside, 4 * 5 + 6 * 3);
}

TEST_P(ReconTest, ExportReconRefusesToOverwriteAndNeedsSamples) {
  const fs::path out = dir_.path() / "recon";
  EXPECT_THAT([&] { ExportForReconstruction(store(), out); },
              ::testing::ThrowsMessage<Error>(HasSubstr("no sample's latest object decision is needs_reconstruction")));
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);
  WriteFileAtomic(out / "keep.txt", "mine");
  NeedsRecon("chair/s00");
  EXPECT_THAT([&] { ExportForReconstruction(store(), out); },
              ::testing::ThrowsMessage<Error>(HasSubstr("refusing to overwrite")));
  EXPECT_EQ(ReadFileToString(out / "keep.txt"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
  // Explicit samples and an empty existing folder are fine; no temporary folder is left.
  const fs::path empty = dir_.path() / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(ExportForReconstruction(store(), empty, {"chair/s02"}).samples, std::vector<std::string>{"chair/s02"});
  for (const auto& e : fs::directory_iterator(dir_.path()))
    EXPECT_THAT(e.path().string(), ::testing::Not(HasSubstr("partial")));
  EXPECT_THROW(ExportForReconstruction(store(), dir_.path() / "x", {"chair/nope"}), Error);
}

TEST_P(ReconTest, ImportObjectAddsAVersionPlacedOnTheOldOne) {
  NeedsRecon("chair/s01");
  store().SetDecision("chair/s01", DecisionTarget::kHuman, Decision::kPass, "ann");
  const fs::path dir = dir_.path() / "new";
  const mesh::TriangleMesh v1 = LoadObjectMesh(store(), "chair/s01", 1);
  geometry::Sim3 tool_from_v1;
  WriteNewMesh(dir, "chair/s01", Remeshed(v1, &tool_from_v1));
  const std::string before_v1 = ReadFileToString(data_ / "chair/s01/obj_pcd_h_align.obj");

  const ObjectImportReport r = ImportObjectMeshes(store(), dir, {.actor = "tool", .samples = {}});
  ASSERT_EQ(r.imported.size(), 1u);
  EXPECT_TRUE(r.failed.empty());
  EXPECT_EQ(r.imported[0].version, 2);
  EXPECT_EQ(r.imported[0].previous_stage, "coarse");
  const auto versions = store().ObjectMeshVersions("chair/s01");
  ASSERT_EQ(versions.size(), 2u);
  EXPECT_EQ(versions[1].source, "reconstruction");
  EXPECT_EQ(versions[1].author.annotator, "tool");
  EXPECT_EQ(versions[1].content_hash, Fnv(ReadFileToString(dir / "chair/s01/object_mesh.obj")));
  EXPECT_TRUE(versions[1].path.empty());
  EXPECT_EQ(ReadFileToString(data_ / "chair/s01/obj_pcd_h_align.obj"), before_v1);
  // The stored mesh is the file's mesh, bit for bit.
  const mesh::TriangleMesh v2 = LoadObjectMesh(store(), "chair/s01");
  EXPECT_EQ(v2.vertices, mesh::ReadMesh(dir / "chair/s01/object_mesh.obj").vertices);
  // Placed where version 1's coarse pose (identity) had the object: the inverse of the tool's map.
  const auto input = store().LatestPose("chair/s01", kStageInput, 2);
  ASSERT_TRUE(input.has_value());
  // (The test shape has a 180° symmetry about z, so the surfaces are compared, not vertices.)
  const geometry::Points placed = input->object_from_canonical.Apply(v2.vertices);
  const Eigen::VectorXd dist = geometry::MeshQuery(v1.vertices, v1.faces).Distances(placed);
  EXPECT_LT(dist.maxCoeff(), 0.02);  // metres, on an object 0.5 m across
  EXPECT_LT(dist.mean(), 0.005);
  EXPECT_NEAR(input->object_from_canonical.scale, 0.25, 0.005);
  EXPECT_LT((input->object_from_canonical * v2.VertexCentroid() - v1.VertexCentroid()).norm(), 0.01);
  // Version 1's poses are untouched; the object decision is undecided again, the human's kept.
  EXPECT_EQ(store().LatestPose("chair/s01", "coarse")->mesh_version, 1);
  EXPECT_EQ(store().PoseHistory("chair/s01", "coarse", 2).size(), 0u);
  EXPECT_FALSE(store().LatestDecision("chair/s01", DecisionTarget::kObject).has_value());
  EXPECT_EQ(store().LatestDecision("chair/s01", DecisionTarget::kHuman)->decision, Decision::kPass);
  const auto all = internal::AllDecisions(store(), "chair/s01");
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].revoke_reason, "new reconstruction");
  EXPECT_EQ(all[0].revoked_by, "tool");
  EXPECT_EQ(all[1].revoke_reason, "");
  // The queue filters.
  SampleFilter f;
  f.new_reconstruction = true;
  ASSERT_EQ(store().ListSamples(f).size(), 1u);
  EXPECT_EQ(store().ListSamples(f)[0].name, "chair/s01");
  SampleFilter stale;
  stale.stage_absent_for_latest_mesh = "coarse";
  EXPECT_EQ(store().ListSamples(stale).size(), 1u);
  store().AddPose("chair/s01", "coarse", input->object_from_canonical, Author::Annotator("x"));  // latest version
  EXPECT_EQ(store().ListSamples(stale).size(), 0u);
  store().SetDecision("chair/s01", DecisionTarget::kObject, Decision::kPass, "ann");
  EXPECT_EQ(store().ListSamples(f).size(), 0u);
  // The same file again is skipped.
  const std::string dump = store().ContentDump();
  const ObjectImportReport again = ImportObjectMeshes(store(), dir);
  EXPECT_EQ(again.skipped, std::vector<std::string>{"chair/s01"});
  EXPECT_EQ(store().ContentDump(), dump);
}

TEST_P(ReconTest, ImportObjectRefusesBadMeshesPerSample) {
  const fs::path dir = dir_.path() / "new";
  const mesh::TriangleMesh v1 = LoadObjectMesh(store(), "chair/s00", 1);
  geometry::Sim3 t;
  WriteNewMesh(dir, "chair/s00", Remeshed(v1, &t));  // good
  fs::create_directories(dir / "chair/s01");
  WriteFileAtomic(dir / "chair/s01/object_mesh.obj", "# nothing\n");
  fs::create_directories(dir / "chair/s02");
  WriteFileAtomic(dir / "chair/s02/object_mesh.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
  fs::create_directories(dir / "chair/zz");
  mesh::WriteMesh(dir / "chair/zz/object_mesh.obj", v1);
  const std::string before = store().ContentDump();
  const ObjectImportReport r = ImportObjectMeshes(store(), dir, {.samples = {"chair/s01", "chair/s02", "chair/zz"}});
  EXPECT_TRUE(r.imported.empty());
  ASSERT_EQ(r.failed.size(), 3u);
  EXPECT_EQ(r.failed[0].file, (dir / "chair/s01/object_mesh.obj").string());
  EXPECT_THAT(r.failed[0].reason, HasSubstr("empty mesh"));
  EXPECT_EQ(r.failed[1].file, (dir / "chair/s02/object_mesh.obj").string());
  EXPECT_THAT(r.failed[1].reason, HasSubstr("vertex 2 is not finite"));
  EXPECT_THAT(r.failed[2].reason, HasSubstr("no such sample"));
  EXPECT_EQ(store().ContentDump(), before);

  // Over the size limits; a missing file; the good one goes on.
  fs::remove(dir / "chair/s01/object_mesh.obj");
  const ObjectImportReport small =
      ImportObjectMeshes(store(), dir, {.samples = {"chair/s00", "chair/s01"}, .max_vertices = 10});
  ASSERT_EQ(small.failed.size(), 2u);
  EXPECT_THAT(small.failed[0].reason, HasSubstr("over the limits of 10"));
  EXPECT_THAT(small.failed[1].reason, HasSubstr("missing file"));
  EXPECT_EQ(store().ContentDump(), before);
  const ObjectImportReport bytes = ImportObjectMeshes(store(), dir, {.samples = {"chair/s00"}, .max_file_bytes = 100});
  ASSERT_EQ(bytes.failed.size(), 1u);
  EXPECT_THAT(bytes.failed[0].reason, HasSubstr("over the limit of 100"));
  const ObjectImportReport ok = ImportObjectMeshes(store(), dir, {.samples = {"chair/s00", "chair/s02"}});
  EXPECT_EQ(ok.imported.size(), 1u);
  EXPECT_EQ(ok.failed.size(), 1u);
  EXPECT_EQ(store().ObjectMeshVersions("chair/s00").size(), 2u);
  EXPECT_EQ(store().ObjectMeshVersions("chair/s02").size(), 1u);
}

TEST_P(ReconTest, ExportListsEveryVersionAndImportRestoresThem) {
  const fs::path dir = dir_.path() / "new";
  geometry::Sim3 t;
  WriteNewMesh(dir, "chair/s00", Remeshed(LoadObjectMesh(store(), "chair/s00", 1), &t));
  NeedsRecon("chair/s00");
  ASSERT_EQ(ImportObjectMeshes(store(), dir).imported.size(), 1u);
  store().AddPose("chair/s00", "coarse", geometry::Sim3{Eigen::Matrix3d::Identity(), {0, 0, 1}, 0.3},
                  Author::Annotator("ann"));
  const fs::path out = dir_.path() / "export";
  ExportDataset(store(), out);
  const nlohmann::json m = ReadJsonFile(out / "manifest.json");
  const auto& e = m["samples"][0];
  ASSERT_EQ(e["mesh_versions"].size(), 2u);
  EXPECT_EQ(e["mesh_versions"][1]["file"], "object_meshes/object_mesh_v2.obj");
  EXPECT_EQ(e["poses"]["coarse"].back()["mesh_version"], 2);
  EXPECT_EQ(e["decisions"][0]["revoke_reason"], "new reconstruction");
  // The latest version's meshes: canonical = version 2, the coarse copy its coarse pose.
  const mesh::TriangleMesh v2 = LoadObjectMesh(store(), "chair/s00", 2);
  EXPECT_EQ(mesh::ReadMesh(out / "chair/s00/object_canonical.obj").vertices, v2.vertices);
  EXPECT_LT((mesh::ReadMesh(out / "chair/s00/obj_pcd_h_align.obj").vertices -
             v2.Transformed(store().LatestPose("chair/s00", "coarse")->object_from_canonical).vertices)
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_FALSE(fs::exists(out / "chair/s00/object_mesh.obj"));  // no ground truth of version 2
  EXPECT_TRUE(fs::exists(out / "chair/s01/object_mesh.obj"));

  auto copy = AnnotationStore::Open(dir_.path() / "copy.hoidb", {.create = true});
  const ImportReport r = ImportDataset(copy, out);
  ASSERT_EQ(r.imported, 3) << (r.failed.empty() ? "" : r.failed[0].file + ": " + r.failed[0].reason);
  const auto versions = copy.ObjectMeshVersions("chair/s00");
  ASSERT_EQ(versions.size(), 2u);
  EXPECT_EQ(versions[1].content_hash, store().ObjectMeshVersions("chair/s00")[1].content_hash);
  EXPECT_EQ(versions[1].author.annotator, "import-object");
  EXPECT_EQ(LoadObjectMesh(copy, "chair/s00", 2).vertices, v2.vertices);
  EXPECT_EQ(LoadObjectMesh(copy, "chair/s00", 1).vertices, LoadObjectMesh(store(), "chair/s00", 1).vertices);
  EXPECT_EQ(copy.LatestPose("chair/s00", "coarse")->mesh_version, 2);
  EXPECT_EQ(copy.LatestPose("chair/s00", "ground_truth")->mesh_version, 1);
  EXPECT_EQ(internal::AllDecisions(copy, "chair/s00")[0].revoke_reason, "new reconstruction");
}

}  // namespace
}  // namespace hoi::store
