#include "hoi/store/dataset_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <opencv2/imgcodecs.hpp>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/sample_masks.h"
#include "hoi/store/stage_predictions.h"
#include "hoi/testing/present.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using hoi::testing::Present;
using ::testing::HasSubstr;
using testing::TempDir;
namespace fs = std::filesystem;

double MaxVertexDistance(const mesh::TriangleMesh& a, const mesh::TriangleMesh& b) {
  EXPECT_EQ(a.NumVertices(), b.NumVertices());
  if (a.NumVertices() != b.NumVertices()) return 1e9;
  return (a.vertices - b.vertices).rowwise().norm().maxCoeff();
}

// Every DatasetIoTest runs on both backends (DatasetIoTest.X/sqlite, DatasetIoTest.X/postgres).
class DatasetIoTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    data_ = dir_.path() / "data";
    testing::WriteDataset(data_, "chair", 2);
    location_ = StoreLocation(GetParam(), dir_.path(), "s.hoidb");
    store_path_ = location_.path();
    store_.emplace(AnnotationStore::Open(store_path_, {.create = true, .busy_timeout_ms = 100}));
  }
  AnnotationStore& store() { return *store_; }

  // Imports the good data, then adds one more sample to the dataset and lets `spoil` break it.
  // Expects the bad sample to be reported for `file` and the store content to stay the same.
  void ExpectBadSampleRejected(const std::function<void(const fs::path&)>& spoil, const std::string& file,
                               const std::string& reason) {
    ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
    const fs::path bad = testing::WriteSample(data_ / "chair" / "zz_bad", 5);
    spoil(bad);
    const std::string before = store().ContentDump();
    const ImportReport r = ImportDataset(store(), data_);
    EXPECT_EQ(r.imported, 0);
    EXPECT_EQ(r.skipped, 2);
    ASSERT_EQ(r.failed.size(), 1u);
    EXPECT_EQ(r.failed[0].sample, "chair/zz_bad");
    EXPECT_EQ(r.failed[0].file, (bad / file).string());
    EXPECT_THAT(r.failed[0].reason, HasSubstr(reason));
    EXPECT_EQ(store().ContentDump(), before);
    EXPECT_FALSE(store().FindSample("chair/zz_bad").has_value());
  }

  TempDir dir_;
  StoreLocation location_;
  fs::path data_, store_path_;
  std::optional<AnnotationStore> store_;
};

INSTANTIATE_TEST_SUITE_P(Backends, DatasetIoTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres), BackendName);

TEST_P(DatasetIoTest, ImportsCanonicalMeshWithCoarseAndRecoveredGroundTruth) {
  std::vector<std::string> seen;
  const ImportReport r = ImportDataset(store(), data_, {}, [&](size_t, size_t, const std::string& what) {
    if (!what.empty()) seen.push_back(what);
  });
  EXPECT_EQ(r.imported, 2);
  EXPECT_TRUE(r.failed.empty());
  EXPECT_EQ(seen, (std::vector<std::string>{"chair/s00", "chair/s01"}));
  EXPECT_EQ(store().dataset_root(), fs::absolute(data_).lexically_normal().generic_string());
  const SampleAssets a = store().GetAssets("chair/s01");
  EXPECT_EQ(a.object_mesh, "chair/s01/obj_pcd_h_align.obj");
  EXPECT_EQ(a.image, "chair/s01/image.jpg");
  EXPECT_EQ(a.human_mesh, "chair/s01/h_mesh.obj");
  EXPECT_EQ(a.image_width, testing::kWidth);
  EXPECT_EQ(a.image_height, testing::kHeight);
  EXPECT_DOUBLE_EQ(a.camera["fx"].get<double>(), 5000.0);
  EXPECT_EQ((*a.human_box)[2], 20);
  EXPECT_EQ(a.smplx_params["cam_trans"][2], 28.5);
  EXPECT_TRUE(fs::exists(store().Resolve(a.person_mask)));

  const auto coarse = store().LatestPose("chair/s01", kStageCoarse);
  ASSERT_TRUE(coarse.has_value());
  EXPECT_TRUE(coarse->object_from_canonical.ToMatrix().isIdentity(0));
  const auto gt = store().LatestPose("chair/s01", kStageGroundTruth);
  ASSERT_TRUE(gt.has_value());
  const geometry::Sim3 truth = testing::TruePose(1);
  EXPECT_NEAR(gt->object_from_canonical.scale, truth.scale, 1e-9);
  EXPECT_LT(geometry::RotationAngle(gt->object_from_canonical.rotation, truth.rotation), 1e-8);
  EXPECT_LT((gt->object_from_canonical.translation - truth.translation).norm(), 1e-8);
}

TEST_P(DatasetIoTest, ReimportIsIdempotent) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  const std::string before = store().ContentDump();
  const ImportReport r = ImportDataset(store(), data_);
  EXPECT_EQ(r.imported, 0);
  EXPECT_EQ(r.skipped, 2);
  EXPECT_TRUE(r.failed.empty());
  EXPECT_EQ(store().ContentDump(), before);
}

// Re-import's quick check: an unchanged dataset is recognised by path, size and modification
// time alone. An edit that keeps a file's size and time is therefore not seen (nothing is
// read) until --rehash, which reads, finds it and leaves the store as it was; a file whose time
// changed but whose bytes did not is hashed once, found equal, and quick again afterwards.
TEST_P(DatasetIoTest, ReimportSkipsUnchangedSamplesByStatAndRehashReadsEverything) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  const std::string before = store().ContentDump();
  ImportReport r = ImportDataset(store(), data_);
  EXPECT_EQ(r.skipped, 2);
  EXPECT_EQ(r.skipped_by_stat, 2);
  // Same size, same time, other bytes.
  const fs::path box = data_ / "chair" / "s00" / "box_annotation.json";
  const auto time = fs::last_write_time(box);
  std::string text = ReadFileToString(box);
  const auto digit = text.find_first_of("123456789");
  ASSERT_NE(digit, std::string::npos);
  text[digit] = text[digit] == '9' ? '8' : static_cast<char>(text[digit] + 1);
  WriteFileAtomic(box, text);
  fs::last_write_time(box, time);
  r = ImportDataset(store(), data_);
  EXPECT_EQ(r.skipped_by_stat, 2);
  EXPECT_TRUE(r.failed.empty());
  ImportOptions rehash;
  rehash.rehash = true;
  r = ImportDataset(store(), data_, rehash);
  EXPECT_EQ(r.skipped_by_stat, 0);
  EXPECT_EQ(r.skipped, 1);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].sample, "chair/s00");
  EXPECT_THAT(r.failed[0].reason, HasSubstr("different file content"));
  EXPECT_EQ(store().ContentDump(), before);
  // A touched but unchanged file: hashed once (equal), then quick again.
  const fs::path params = data_ / "chair" / "s01" / "smplx_parameters.json";
  fs::last_write_time(params, fs::last_write_time(params) + std::chrono::seconds(5));
  r = ImportDataset(store(), data_);
  EXPECT_EQ(r.skipped, 2);
  EXPECT_EQ(r.skipped_by_stat, 1);  // s00 (its stat still matches); s01 by its hash
  r = ImportDataset(store(), data_);
  EXPECT_EQ(r.skipped_by_stat, 2);  // s01 recognised by stat now
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(DatasetIoTest, ChangedFilesOfAnImportedSampleAreReportedNotApplied) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  const std::string before = store().ContentDump();
  WriteJsonFile(data_ / "chair" / "s00" / "box_annotation.json", nlohmann::json{{"obj", {1, 1, 2, 2}}});
  const ImportReport r = ImportDataset(store(), data_);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].sample, "chair/s00");
  EXPECT_THAT(r.failed[0].reason, HasSubstr("different file content"));
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(DatasetIoTest, MissingFileIsReportedAndLeavesStoreUnchanged) {
  ExpectBadSampleRejected([](const fs::path& d) { fs::remove(d / "object_mask.png"); }, "object_mask.png",
                          "missing file");
}

TEST_P(DatasetIoTest, MalformedJsonIsReportedAndLeavesStoreUnchanged) {
  ExpectBadSampleRejected(
      [](const fs::path& d) { WriteFileAtomic(d / "smplx_parameters.json", "{\"root_pose\": [[1, 2, 3]], "); },
      "smplx_parameters.json", "malformed JSON");
}

TEST_P(DatasetIoTest, MaskOfWrongSizeIsReportedAndLeavesStoreUnchanged) {
  ExpectBadSampleRejected(
      [](const fs::path& d) {
        image::WriteImage(d / "person_mask.png", testing::RectMask(testing::kWidth + 2, testing::kHeight, 1, 1, 5, 5));
      },
      "person_mask.png", fmt::format("{}x{}", testing::kWidth + 2, testing::kHeight));
}

TEST_P(DatasetIoTest, NanInParametersIsReportedAndLeavesStoreUnchanged) {
  ExpectBadSampleRejected(
      [](const fs::path& d) {
        std::string text = ReadFileToString(d / "smplx_parameters.json");
        const auto pos = text.find("28.5");
        ASSERT_NE(pos, std::string::npos);
        text.replace(pos, 4, "NaN");
        WriteFileAtomic(d / "smplx_parameters.json", text);
      },
      "smplx_parameters.json", "NaN");
}

TEST_P(DatasetIoTest, OverflowingNumberInCalibrationIsReported) {
  ExpectBadSampleRejected(
      [](const fs::path& d) {
        WriteFileAtomic(d / "calibration.json", R"({"K": [[1e999, 0, 24], [0, 5000, 15.5], [0, 0, 1]]})");
      },
      "calibration.json", "non-finite");
}

TEST_P(DatasetIoTest, TruncatedMeshIsReportedAndLeavesStoreUnchanged) {
  // Cut inside the 40th vertex line, after its z coordinate (before its colour): the error
  // names the file and that line (43: the writer's 3 header lines come first).
  ExpectBadSampleRejected(
      [](const fs::path& d) {
        const std::string text = ReadFileToString(d / "obj_annot1.obj");
        std::size_t pos = 0;
        int line = 1, vertices = 0;
        for (; pos < text.size(); pos = text.find('\n', pos) + 1, ++line) {
          if (text.compare(pos, 2, "v ") == 0 && ++vertices == 40) break;
        }
        ASSERT_EQ(vertices, 40);
        std::size_t end = pos;
        for (int field = 0; field < 4; ++field) end = text.find_first_of(" \n", end + 1);
        ASSERT_NE(end, std::string::npos);
        ASSERT_EQ(line, 43);
        WriteFileAtomic(d / "obj_annot1.obj", text.substr(0, end));
      },
      "obj_annot1.obj", "obj_annot1.obj:43: vertex without colour");
}

TEST_P(DatasetIoTest, LockedDatabaseAbortsImportWithClearError) {
  auto holder = AnnotationStore::Open(store_path_);
  store().SetDatasetRoot(data_);
  const std::string before = holder.ContentDump();
  holder.WriteTransaction([&] {  // another connection's write transaction, open throughout the import
    try {
      ImportDataset(store(), data_);
      FAIL() << "expected a lock error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(GetParam() == Backend::kSqlite ? "database is locked" : "lock timeout"));
      EXPECT_THAT(e.what(), HasSubstr(store_path_.string()));
    }
  });
  EXPECT_EQ(holder.ContentDump(), before);
  EXPECT_EQ(ImportDataset(store(), data_).imported, 2);
}

TEST_P(DatasetIoTest, DatasetOutsideTheStoreRootIsRefused) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  const fs::path other = dir_.path() / "other";
  testing::WriteDataset(other, "cup", 1);
  EXPECT_THAT([&] { ImportDataset(store(), other); },
              ::testing::ThrowsMessage<Error>(HasSubstr("outside the dataset root")));
}

TEST_P(DatasetIoTest, SampleFolderGivenDirectlyGetsDefaultCategory) {
  const fs::path single = dir_.path() / "solo" / "bear";
  testing::WriteSample(single, 0);
  const ImportReport r = ImportDataset(store(), single);
  ASSERT_EQ(r.imported, 1);
  EXPECT_EQ(r.imported_names[0], "unknown/bear");
  EXPECT_EQ(store().GetAssets("unknown/bear").image, "bear/image.jpg");
}

TEST_P(DatasetIoTest, OnlyAnnotatedMeshGivesIdentityGroundTruth) {
  const fs::path d = data_ / "chair" / "s00";
  fs::rename(d / "obj_annot1.obj", d / "object_mesh.obj");
  fs::remove(d / "obj_pcd_h_align.obj");
  fs::remove_all(data_ / "chair" / "s01");
  ASSERT_EQ(ImportDataset(store(), data_).imported, 1);
  EXPECT_EQ(store().GetAssets("chair/s00").object_mesh, "chair/s00/object_mesh.obj");
  EXPECT_EQ(store().Stages("chair/s00"), (std::vector<std::string>{"ground_truth"}));
}

TEST_P(DatasetIoTest, MismatchedObjectCopiesAreReported) {
  const fs::path d = data_ / "chair" / "s01";
  mesh::WriteMesh(d / "obj_annot1.obj", testing::MakeObjectMesh(9, 12, 0.2, 8));
  const ImportReport r = ImportDataset(store(), data_);
  EXPECT_EQ(r.imported, 1);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].file, (d / "obj_annot1.obj").string());
  EXPECT_THAT(r.failed[0].reason, HasSubstr("not two poses of one mesh"));
}

// The annotated copy of sample s01 replaced by `edit` applied to the true posed copy (before
// the vertex permutation). Returns the import report.
ImportReport ImportWithEditedAnnotatedCopy(AnnotationStore& store, const fs::path& data,
                                           const std::function<void(mesh::TriangleMesh&)>& edit) {
  const fs::path d = data / "chair" / "s01";
  mesh::TriangleMesh posed = testing::MakeObjectMesh(8, 12, 0.2, 7 + 1).Transformed(testing::TruePose(1));
  edit(posed);
  mesh::WriteMesh(d / "obj_annot1.obj", testing::Permuted(posed, 12));
  return ImportDataset(store, data);
}

TEST_P(DatasetIoTest, NonRigidlyDeformedCopyWithTheSameVertexCountIsRefused) {
  // Stretched by 4 % along x about its centroid: same vertices, same colours, not a
  // similarity copy (mean residual ≈ 2 mm; the bound is 1e-3 of the 0.78 m box diagonal).
  const ImportReport r = ImportWithEditedAnnotatedCopy(store(), data_, [](mesh::TriangleMesh& m) {
    const double cx = m.vertices.col(0).mean();
    m.vertices.col(0) = ((m.vertices.col(0).array() - cx) * 1.04 + cx).matrix();
  });
  EXPECT_EQ(r.imported, 1);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].sample, "chair/s01");
  EXPECT_EQ(r.failed[0].file, (data_ / "chair" / "s01" / "obj_annot1.obj").string());
  EXPECT_THAT(r.failed[0].reason, HasSubstr("is not a similarity copy of obj_pcd_h_align.obj"));
  EXPECT_FALSE(store().FindSample("chair/s01").has_value());
}

TEST_P(DatasetIoTest, CopyWithinTheResidualBoundIsImportedWithItsPose) {
  // 0.1 mm of vertex noise (OBJ writers round, tools re-save) stays far below the bound.
  const ImportReport r = ImportWithEditedAnnotatedCopy(store(), data_, [](mesh::TriangleMesh& m) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1e-4, 1e-4);
    for (Eigen::Index i = 0; i < m.vertices.size(); ++i) m.vertices.data()[i] += u(rng);
  });
  EXPECT_EQ(r.imported, 2);
  EXPECT_TRUE(r.failed.empty()) << (r.failed.empty() ? "" : r.failed[0].reason);
  const auto gt = store().LatestPose("chair/s01", kStageGroundTruth);
  ASSERT_TRUE(gt.has_value());
  const geometry::Sim3 truth = testing::TruePose(1);
  EXPECT_NEAR(gt->object_from_canonical.scale, truth.scale, 1e-3);
  EXPECT_LT((gt->object_from_canonical.translation - truth.translation).norm(), 1e-3);
}

// Compares two manifests after dropping what legitimately differs (export time, store path).
nlohmann::json Comparable(nlohmann::json m) {
  m.erase("exported_at");
  m.erase("store");
  return m;
}

TEST_P(DatasetIoTest, RoundTripRestoresContentAndGeometry) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  // Annotations of every kind.
  const std::string run = store().BeginRun("hoi-optimize", {{"preset", "full"}}, "0.1.0");
  geometry::Sim3 opt = testing::TruePose(0);
  opt.translation.z() += 0.01;
  store().AddPose("chair/s00", kStageOptimized, opt, Author::Run(run));
  store().AddPose("chair/s00", kStageFine, testing::TruePose(3), Author::Annotator("alice"));
  store().AddMetric(run, "chair/s00", "optimized", "co2", 0.125);
  StagePrediction kept;
  kept.stage = "phosa";
  kept.smplx = nlohmann::json{{"body_pose", std::vector<double>(63, 0.1 + 0.2)}, {"transl", {0.5, -1.0 / 3, 2.0}}};
  kept.human_frame = "camera";
  kept.contact_parts = {5, 2};
  kept.contact_vertices = {7, 0, 3};
  kept.contact_vertex_count = 12;
  AddStagePrediction(store(), "chair/s00", kept, Author::Run(run));
  store().FinishRun(run);
  store().SetDecision("chair/s00", DecisionTarget::kHuman, Decision::kPass, "alice");
  store().SetDecision("chair/s00", DecisionTarget::kObject, Decision::kDelete, "alice");
  store().RevokeLastDecision("chair/s00", DecisionTarget::kObject, "alice");
  store().SetDecision("chair/s00", DecisionTarget::kObject, Decision::kNeedsReconstruction, "bob");
  testing::WriteTemplateLibrary(data_);
  store().AssignTemplate("chair/s00", "templates/chair.obj", "bob");
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(testing::kWidth, testing::kHeight, 2, 3, 9, 9), png));
  store().AddMaskVersion("chair/s00", "object", png, "alice");
  // A canvas 3 px beyond the photo on the left and top, then an undone version and template.
  std::vector<std::uint8_t> canvas_png;
  ASSERT_TRUE(
      cv::imencode(".png", testing::RectMask(testing::kWidth + 3, testing::kHeight + 3, 0, 0, 6, 6), canvas_png));
  store().AddMaskVersion("chair/s00", "object", canvas_png, "alice", -3, -3);
  store().AddMaskVersion("chair/s00", "object", png, "alice");
  store().RevokeLastMaskVersion("chair/s00", "object", "bob");
  store().AssignTemplate("chair/s00", "templates/chair2.obj", "bob");
  store().RevokeLastTemplate("chair/s00", "bob");
  store().SetCannotAnnotate("chair/s01", "object unrecognisable", "carol");
  store().SetContactParts("chair/s01", {4, 9}, "hoikit-partmap/1:x", Author::Annotator("carol"));
  store().AddTriplet("chair/s01", "sit_on", "chair", "carol");

  const fs::path out1 = dir_.path() / "export1";
  const ExportReport e1 = ExportDataset(store(), out1);
  EXPECT_EQ(e1.exported, 2);
  for (const char* f :
       {"image.jpg", "person_mask.png", "object_mask.png", "smplx_parameters.json", "box_annotation.json",
        "calibration.json", "extrinsic.json", "h_mesh.obj", "object_canonical.obj", "obj_pcd_h_align.obj",
        "object_mesh.obj", "object_mask_refine.png", "masks/object_mask_v1.png"}) {
    EXPECT_TRUE(fs::is_regular_file(out1 / "chair" / "s00" / f)) << f;
  }
  // Posed exports match the store's poses applied to the canonical mesh.
  const mesh::TriangleMesh canonical = mesh::ReadMesh(store().Resolve(store().GetAssets("chair/s00").object_mesh));
  EXPECT_LT(MaxVertexDistance(mesh::ReadMesh(out1 / "chair" / "s00" / "object_mesh.obj"),
                              canonical.Transformed(
                                  Present(store().LatestPose("chair/s00", kStageGroundTruth)).object_from_canonical)),
            1e-12);
  const nlohmann::json m1 = ReadJsonFile(e1.manifest);
  EXPECT_EQ(m1["samples"][0]["latest_decisions"]["object"], "needs_reconstruction");

  auto store2 = AnnotationStore::Open(dir_.path() / "s2.hoidb", {.create = true});
  const ImportReport r2 = ImportDataset(store2, out1);
  EXPECT_EQ(r2.imported, 2);
  EXPECT_TRUE(r2.failed.empty()) << r2.failed[0].file << ": " << r2.failed[0].reason;
  EXPECT_EQ(Present(store2.LatestDecision("chair/s00", DecisionTarget::kObject)).annotator, "bob");
  EXPECT_EQ(Present(store2.LatestPose("chair/s00", kStageOptimized)).author.run_id, run);
  EXPECT_EQ(store2.Metrics(run).size(), 1u);
  const auto mask2 = store2.LatestMask("chair/s00", "object");
  ASSERT_TRUE(mask2.has_value());
  EXPECT_EQ(mask2->png, canvas_png);
  EXPECT_EQ(mask2->version, 2);
  EXPECT_EQ(mask2->offset_x, -3);
  EXPECT_EQ(mask2->offset_y, -3);
  EXPECT_EQ(store2.MaskHistory("chair/s00", "object").size(), 2u);  // v3 stays revoked
  // The exported refined mask is the current canvas cropped to the photo.
  const cv::Mat refine = image::ReadMask(out1 / "chair" / "s00" / "object_mask_refine.png");
  ASSERT_EQ(refine.cols, testing::kWidth);
  EXPECT_EQ(cv::countNonZero(refine), 9);  // the 6x6 square at (0,0) of the canvas → 3x3 in the photo
  EXPECT_EQ(Present(store2.CannotAnnotate("chair/s01")).reason, "object unrecognisable");
  EXPECT_EQ(Present(store2.CannotAnnotate("chair/s01")).annotator, "carol");
  EXPECT_EQ(Present(store2.LatestContactParts("chair/s01")).part_ids, (std::vector<int>{4, 9}));
  // The template's bytes came along in the export (schema 11), not its path only.
  const TemplateAssignment t2 = Present(store2.LatestTemplate("chair/s00"));
  EXPECT_EQ(t2.template_path, "templates/chair.obj");
  EXPECT_EQ(t2.template_sha256, Present(store().LatestTemplate("chair/s00")).template_sha256);
  EXPECT_EQ(store2.ReadTemplate("chair/s00", t2), ReadFileToString(data_ / "templates/chair.obj"));
  // The stage prediction, down to the bits of its numbers.
  const nlohmann::json shown = SampleToJson(store2, "chair/s00")["stage_predictions"];
  ASSERT_EQ(shown.size(), 1u);
  EXPECT_EQ(shown[0]["human_frame"], "camera");
  EXPECT_EQ(shown[0]["contact_vertices"], 3);
  EXPECT_EQ(shown[0]["contact_vertex_count"], 12);
  EXPECT_EQ(shown[0]["run_id"], run);
  const StagePrediction kept2 = Present(LatestStagePrediction(store2, "chair/s00", "phosa"));
  EXPECT_EQ(kept2.smplx, kept.smplx);
  EXPECT_EQ(kept2.smplx->at("transl")[1].get<double>(), -1.0 / 3);
  EXPECT_EQ(kept2.human_frame, "camera");
  EXPECT_EQ(kept2.contact_parts, (std::vector<int>{2, 5}));
  EXPECT_EQ(kept2.contact_vertices, (std::vector<int>{0, 3, 7}));
  EXPECT_EQ(kept2.contact_vertex_count, 12);
  EXPECT_EQ(kept2.author.run_id, run);
  EXPECT_EQ(kept2.created_at, Present(LatestStagePrediction(store(), "chair/s00", "phosa")).created_at);
  EXPECT_EQ(Present(store2.LatestTemplate("chair/s00")).template_path, "templates/chair.obj");
  EXPECT_TRUE(store2.GetAssets("chair/s00").object_mask_refine.empty());  // came from the edit, not a file

  const fs::path out2 = dir_.path() / "export2";
  const ExportReport e2 = ExportDataset(store2, out2);
  EXPECT_EQ(Comparable(ReadJsonFile(e2.manifest)), Comparable(m1));
  // Geometry per stage agrees to 1e-6 m.
  for (const char* name : {"chair/s00", "chair/s01"}) {
    const mesh::TriangleMesh c1 = mesh::ReadMesh(store().Resolve(store().GetAssets(name).object_mesh));
    const mesh::TriangleMesh c2 = mesh::ReadMesh(store2.Resolve(store2.GetAssets(name).object_mesh));
    for (const auto& [stage, pose] : store().LatestPoses(name)) {
      const auto pose2 = store2.LatestPose(name, stage);
      ASSERT_TRUE(pose2.has_value()) << name << " " << stage;
      EXPECT_LT(
          MaxVertexDistance(c1.Transformed(pose.object_from_canonical), c2.Transformed(pose2->object_from_canonical)),
          1e-6)
          << name << " " << stage;
    }
    EXPECT_EQ(store().Stages(name), store2.Stages(name));
  }
  // And importing the export again is a no-op.
  const std::string dump2 = store2.ContentDump();
  EXPECT_EQ(ImportDataset(store2, out1).skipped, 2);
  EXPECT_EQ(store2.ContentDump(), dump2);
}

TEST_P(DatasetIoTest, ShowJsonHasPosesAsRts) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  const nlohmann::json j = SampleToJson(store(), "chair/s00");
  EXPECT_EQ(j["name"], "chair/s00");
  const auto& gt = j["poses"]["ground_truth"]["latest"];
  EXPECT_NEAR(gt["s"].get<double>(), 1.02, 1e-9);
  EXPECT_EQ(gt["R"].size(), 3u);
  EXPECT_NEAR(gt["t"][2].get<double>(), 0.2, 1e-8);
  EXPECT_EQ(j["decisions"]["human"]["latest"], nullptr);
  EXPECT_EQ(j["files"]["object_mesh"]["path"], "chair/s00/obj_pcd_h_align.obj");
  const nlohmann::json st = StatusToJson(store().Status());
  EXPECT_EQ(st["samples"], 2);
  EXPECT_EQ(st["samples_per_stage"]["coarse"], 2);
}

// The real sample: figures of ../shared/testdata/open3dhoi/README.md.
TEST(SheepImportTest, RecoversTheAnnotatedSimilarity) {
  const fs::path sheep = fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep";
  if (!fs::is_directory(sheep)) GTEST_SKIP() << "shared test data absent: " << sheep;
  TempDir dir;
  auto store = AnnotationStore::Open(dir.path() / "sheep.hoidb", {.create = true});
  const ImportReport r = ImportDataset(store, sheep);
  ASSERT_EQ(r.imported, 1) << (r.failed.empty() ? "" : r.failed[0].file + ": " + r.failed[0].reason);
  EXPECT_EQ(r.imported_names[0], "unknown/sheep");
  const SampleAssets a = store.GetAssets("unknown/sheep");
  EXPECT_EQ(a.image_width, 800);
  EXPECT_EQ(a.image_height, 426);
  EXPECT_NEAR(a.camera["fx"].get<double>(), 9838.867, 1e-3);
  EXPECT_EQ(a.object_mesh, "sheep/obj_pcd_h_align.obj");
  const auto gt = store.LatestPose("unknown/sheep", kStageGroundTruth);
  ASSERT_TRUE(gt.has_value());
  const geometry::Sim3& s = gt->object_from_canonical;
  EXPECT_NEAR(s.scale, 1.000188, 1e-6);
  const double angle_deg = geometry::RotationAngle(s.rotation, Eigen::Matrix3d::Identity()) * 180.0 / M_PI;
  EXPECT_NEAR(angle_deg, 0.0294, 0.0005);
  EXPECT_NEAR((s.rotation - Eigen::Matrix3d::Identity()).norm(), 7.26e-4, 0.01e-4);
  const mesh::TriangleMesh coarse = mesh::ReadMesh(store.Resolve(a.object_mesh));
  const Eigen::Vector3d c = coarse.VertexCentroid();
  const Eigen::Vector3d shift = s * c - c;
  EXPECT_NEAR(shift.norm() * 100, 23.553, 0.001);
  // The README lists the shift as (0.1752, 0.1178, 0.1044); the files give annotated − coarse
  // centroids = −(0.1752, 0.1178, 0.1044) (checked independently), so compare magnitudes.
  EXPECT_NEAR(std::abs(shift.x()), 0.1752, 1e-4);
  EXPECT_NEAR(std::abs(shift.y()), 0.1178, 1e-4);
  EXPECT_NEAR(std::abs(shift.z()), 0.1044, 1e-4);
  // Idempotent on the real sample too.
  const std::string dump = store.ContentDump();
  EXPECT_EQ(ImportDataset(store, sheep).skipped, 1);
  EXPECT_EQ(store.ContentDump(), dump);
}

TEST_P(DatasetIoTest, CurrentMaskPrefersTheLatestEditedVersionOverTheDatasetFile) {
  ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  const SampleAssets a = store().GetAssets("chair/s00");
  // Before any edit: the dataset's object_mask.png (rectangle x 18..39, y 10..27).
  cv::Mat m = LoadCurrentMask(store(), "chair/s00", a, "object");
  ASSERT_EQ(m.size(), cv::Size(testing::kWidth, testing::kHeight));
  EXPECT_EQ(image::CountForeground(m), 22 * 18);
  // An edited version wins, and the latest of several.
  std::vector<std::uint8_t> png;
  cv::imencode(".png", testing::RectMask(testing::kWidth, testing::kHeight, 0, 0, 4, 4), png);
  store().AddMaskVersion("chair/s00", "object", png, "alice");
  cv::imencode(".png", testing::RectMask(testing::kWidth, testing::kHeight, 0, 0, 6, 5), png);
  store().AddMaskVersion("chair/s00", "object", png, "bob");
  EXPECT_EQ(image::CountForeground(LoadCurrentMask(store(), "chair/s00", a, "object")), 30);
  // The person mask is untouched by object edits; another sample keeps its file.
  EXPECT_EQ(image::CountForeground(LoadCurrentMask(store(), "chair/s00", a, "person")), 15 * 28);
  EXPECT_EQ(image::CountForeground(LoadCurrentMask(store(), "chair/s01", store().GetAssets("chair/s01"), "object")),
            22 * 18);
  // A canvas beyond the photo: the tools get the photo's part, the editor the whole canvas.
  cv::Mat canvas = testing::RectMask(testing::kWidth + 10, testing::kHeight + 2, 0, 0, 12, 4);  // x −8..3, y −2..1
  cv::imencode(".png", canvas, png);
  store().AddMaskVersion("chair/s00", "object", png, "carol", -8, -2);
  const MaskCanvas full = LoadCurrentMaskCanvas(store(), "chair/s00", a, "object");
  EXPECT_EQ(full.version, 3);
  EXPECT_EQ(full.offset_x, -8);
  EXPECT_EQ(full.mask.size(), canvas.size());
  EXPECT_EQ(image::CountForeground(full.mask), 48);
  const cv::Mat cropped = LoadCurrentMask(store(), "chair/s00", a, "object");
  ASSERT_EQ(cropped.size(), cv::Size(testing::kWidth, testing::kHeight));
  EXPECT_EQ(image::CountForeground(cropped), 4 * 2);  // x 0..3, y 0..1
  EXPECT_EQ(cropped.at<std::uint8_t>(1, 3), 255);
  EXPECT_EQ(cropped.at<std::uint8_t>(2, 3), 0);
  // Undo brings the previous version back.
  ASSERT_TRUE(store().RevokeLastMaskVersion("chair/s00", "object", "carol"));
  EXPECT_EQ(image::CountForeground(LoadCurrentMask(store(), "chair/s00", a, "object")), 30);
  EXPECT_EQ(LoadCurrentMaskCanvas(store(), "chair/s00", a, "object").version, 2);
  // No mask at all: empty for LoadCurrentMask, an error naming the sample for RequireCurrentMask.
  SampleAssets none = a;
  none.person_mask.clear();
  EXPECT_TRUE(LoadCurrentMask(store(), "chair/s00", none, "person").empty());
  try {
    RequireCurrentMask(store(), "chair/s00", none, "person");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("sample chair/s00: no person mask"));
  }
}

}  // namespace
}  // namespace hoi::store
