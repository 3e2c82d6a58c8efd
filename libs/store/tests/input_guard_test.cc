// The store guards its data: every bad input is refused per sample (the good siblings of the
// same batch import), paths stay inside the dataset folder, export cannot destroy, read-only
// opens never turn a foreign file into a store, verify finds outside edits.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <opencv2/imgcodecs.hpp>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/sha256.h"
#include "hoi/core/text.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/embedded_migrations.h"
#include "hoi/store/object_meshes.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;
namespace fs = std::filesystem;

class InputGuardTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
    data_ = dir_.path() / "data";
    testing::WriteDataset(data_, "chair", 2);
    store_path_ = dir_.path() / "s.hoidb";
    store_.emplace(AnnotationStore::Open(store_path_, {.create = true, .busy_timeout_ms = 100}));
  }
  void TearDown() override { unsetenv("HOI_BLOB_CACHE"); }
  AnnotationStore& store() { return *store_; }

  // One batch: chair/aa_bad (sorted before the good samples) broken by `spoil`, chair/s00 and
  // chair/s01 good. Expects aa_bad refused for file(bad folder) with `reason`, both good
  // samples imported, and a second import to change nothing.
  void ExpectRefusedInBatch(const std::function<void(const fs::path&)>& spoil,
                            const std::function<fs::path(const fs::path&)>& file, const std::string& reason,
                            const ImportOptions& options = {}, const std::string& bad_name = "aa_bad") {
    const fs::path bad = testing::WriteSample(data_ / "chair" / bad_name, 5);
    spoil(bad);
    const ImportReport r = ImportDataset(store(), data_, options);
    EXPECT_EQ(r.imported, 2);
    EXPECT_EQ(r.imported_names, (std::vector<std::string>{"chair/s00", "chair/s01"}));
    ASSERT_EQ(r.failed.size(), 1u);
    EXPECT_EQ(r.failed[0].sample, EscapeBytes("chair/" + bad_name));
    EXPECT_EQ(r.failed[0].file, EscapeBytes(file(bad).string()));
    EXPECT_THAT(r.failed[0].reason, HasSubstr(reason));
    EXPECT_TRUE(IsValidUtf8(r.failed[0].sample + r.failed[0].file + r.failed[0].reason));
    EXPECT_FALSE(store().FindSample("chair/" + bad_name).has_value());
    const std::string before = store().ContentDump();
    const ImportReport again = ImportDataset(store(), data_, options);
    EXPECT_EQ(again.skipped, 2);
    EXPECT_EQ(again.failed.size(), 1u);
    EXPECT_EQ(store().ContentDump(), before);
  }

  TempDir dir_;
  fs::path data_, store_path_;
  std::optional<AnnotationStore> store_;
};

fs::path BlobCacheForTest() {
  const char* env = std::getenv("HOI_BLOB_CACHE");
  return env ? fs::path(env) : fs::path();
}

TEST_F(InputGuardTest, DeepJsonIsRefusedWithoutParsing) {
  ExpectRefusedInBatch(
      [](const fs::path& d) {  // 100 KB of nesting: overflowed the stack before
        WriteFileAtomic(d / "calibration.json", std::string(50000, '[') + std::string(50000, ']'));
      },
      [](const fs::path& d) { return d / "calibration.json"; }, "JSON nested deeper than 64 levels");
}

TEST_F(InputGuardTest, JsonAtTheDepthLimitIsNotRefusedForDepth) {
  // 64 levels inside the parameters' object: parsed (then refused for its content, not its depth).
  ExpectRefusedInBatch(
      [](const fs::path& d) {
        nlohmann::json j = testing::SmplxJson();
        std::string deep = std::string(63, '[') + "1" + std::string(63, ']');
        j["jaw_pose"] = nlohmann::json::parse(deep);
        WriteFileAtomic(d / "smplx_parameters.json", j.dump());
      },
      [](const fs::path& d) { return d / "smplx_parameters.json"; }, "/jaw_pose: has 1 values, expected 3");
  EXPECT_EQ(JsonNestingDepth(std::string(64, '[') + std::string(64, ']')), 64);
  EXPECT_EQ(JsonNestingDepth(R"({"a": "[[[[", "b": [1, {"c": "\"]]"}]})"), 3);
}

TEST_F(InputGuardTest, SymlinkLeadingOutsideTheDatasetIsRefused) {
  const fs::path outside = dir_.path() / "outside";
  testing::WriteSample(outside, 9);
  ExpectRefusedInBatch(
      [&](const fs::path& d) {
        fs::remove(d / "object_mask.png");
        fs::create_symlink(outside / "object_mask.png", d / "object_mask.png");
      },
      [](const fs::path& d) { return d / "object_mask.png"; }, "symbolic link leads outside the dataset folder");
}

TEST_F(InputGuardTest, SampleFolderLinkedFromOutsideIsRefused) {
  const fs::path outside = dir_.path() / "outside_sample";
  testing::WriteSample(outside, 9);
  ExpectRefusedInBatch(
      [&](const fs::path& d) {
        fs::remove_all(d);
        fs::create_directory_symlink(outside, d);
      },
      [](const fs::path& d) { return d; }, "symbolic link leads outside the dataset folder");
}

TEST_F(InputGuardTest, SymlinkInsideTheDatasetIsAccepted) {
  const fs::path bad = testing::WriteSample(data_ / "chair" / "aa_linked", 5);
  fs::remove(bad / "person_mask.png");
  fs::create_symlink(data_ / "chair" / "s00" / "person_mask.png", bad / "person_mask.png");
  const ImportReport r = ImportDataset(store(), data_);
  EXPECT_EQ(r.imported, 3);
  EXPECT_TRUE(r.failed.empty());
}

TEST_F(InputGuardTest, NonUtf8AndControlCharacterFolderNamesAreRefusedAndReportedEscaped) {
  ExpectRefusedInBatch([](const fs::path&) {}, [](const fs::path& d) { return d; }, "is not valid UTF-8", {},
                       "aa_\xff\xfe");
  EXPECT_EQ(EscapeBytes("aa_\xff\xfe"), "aa_\\xff\\xfe");
  EXPECT_EQ(EscapeBytes("a\tb\x7f"
                        "c\xc3\xa9"),
            "a\\x09b\\x7fc\xc3\xa9");
  EXPECT_EQ(EscapeBytes("\xc0\xaf"), "\\xc0\\xaf");           // overlong '/'
  EXPECT_EQ(EscapeBytes("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
}

TEST_F(InputGuardTest, ControlCharacterInAFolderNameIsRefused) {
  ExpectRefusedInBatch([](const fs::path&) {}, [](const fs::path& d) { return d; }, "control characters", {},
                       "aa_\nbad");
}

TEST_F(InputGuardTest, FileOverTheSizeLimitIsRefusedBeforeReading) {
  ImportOptions options;
  options.max_file_bytes = 60'000;  // the 200 MB case, scaled down: a 100 KB parameter file
  ExpectRefusedInBatch(
      [](const fs::path& d) {
        nlohmann::json j = testing::SmplxJson();
        j["padding"] = std::string(100'000, 'x');
        WriteJsonFile(d / "smplx_parameters.json", j);
      },
      [](const fs::path& d) { return d / "smplx_parameters.json"; }, "over the limit of 0.06 MB (--max-file-mb)",
      options);
}

// A PNG whose IHDR declares width×height (no pixel data follows).
std::string PngHeader(std::uint32_t w, std::uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (std::uint32_t v : {w, h}) {
    for (int shift = 24; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xff));
  }
  s += std::string("\x08\x00\x00\x00\x00\0\0\0\0", 9);
  return s;
}

TEST_F(InputGuardTest, ImageDeclaringTooManyPixelsIsRefusedBeforeDecoding) {
  ExpectRefusedInBatch([](const fs::path& d) { WriteFileAtomic(d / "object_mask.png", PngHeader(20000, 20000)); },
                       [](const fs::path& d) { return d / "object_mask.png"; },
                       "image of 20000x20000 pixels is over the limit of 100000000 pixels");
}

TEST_F(InputGuardTest, PixelLimitIsOverridable) {
  ImportOptions options;
  options.max_image_pixels = testing::kWidth * testing::kHeight - 1;  // every photo is one pixel too big
  const ImportReport r = ImportDataset(store(), data_, options);
  EXPECT_EQ(r.imported, 0);
  ASSERT_EQ(r.failed.size(), 2u);
  EXPECT_THAT(r.failed[0].reason, HasSubstr(fmt::format("image of {}x{} pixels is over the limit of {} pixels",
                                                        testing::kWidth, testing::kHeight, options.max_image_pixels)));
}

// An export of the two samples with an edited mask on s00, for manifest tests.
class ManifestPathTest : public InputGuardTest {
 protected:
  void SetUp() override {
    InputGuardTest::SetUp();
    ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
    std::vector<std::uint8_t> png;
    ASSERT_TRUE(cv::imencode(".png", testing::RectMask(testing::kWidth, testing::kHeight, 2, 3, 9, 9), png));
    store().AddMaskVersion("chair/s00", "object", png, "alice");
    store().AddMaskVersion("chair/s01", "object", png, "alice");
    out_ = dir_.path() / "export";
    ExportDataset(store(), out_);
    manifest_ = ReadJsonFile(out_ / "manifest.json");
    fs::create_directories(dir_.path() / "outside");
    cv::imwrite((dir_.path() / "outside" / "x.png").string(),
                testing::RectMask(testing::kWidth, testing::kHeight, 1, 1, 4, 4));
  }
  nlohmann::json& Entry(const std::string& name) {
    for (auto& e : manifest_["samples"]) {
      if (e["name"] == name) return e;
    }
    throw Error("no entry " + name);
  }
  // Imports the edited export into a fresh store: chair/s00 refused for manifest.json with
  // `reason`, chair/s01 imported.
  void ExpectS00Refused(const std::string& reason) {
    WriteJsonFile(out_ / "manifest.json", manifest_);
    auto fresh = AnnotationStore::Open(dir_.path() / "fresh.hoidb", {.create = true});
    const ImportReport r = ImportDataset(fresh, out_);
    EXPECT_EQ(r.imported_names, std::vector<std::string>{"chair/s01"});
    ASSERT_EQ(r.failed.size(), 1u);
    EXPECT_EQ(r.failed[0].sample, "chair/s00");
    EXPECT_EQ(r.failed[0].file, (out_ / "manifest.json").string());
    EXPECT_THAT(r.failed[0].reason, HasSubstr(reason));
    EXPECT_FALSE(fresh.FindSample("chair/s00").has_value());
    EXPECT_EQ(fresh.MaskHistory("chair/s01", "object").size(), 1u);
  }
  fs::path out_;
  nlohmann::json manifest_;
};

TEST_F(ManifestPathTest, MaskFileWithDotDotIsRefused) {
  Entry("chair/s00")["masks"][0]["file"] = "../../../outside/x.png";
  ExpectS00Refused("masks[0].file '../../../outside/x.png' has a '..' component");
}

TEST_F(ManifestPathTest, AbsoluteMaskFileIsRefused) {
  Entry("chair/s00")["masks"][0]["file"] = (dir_.path() / "outside" / "x.png").string();
  ExpectS00Refused("is an absolute path");
}

TEST_F(ManifestPathTest, CanonicalMeshWithDotDotIsRefused) {
  Entry("chair/s00")["canonical_mesh"] = "../s01/object_canonical.obj";
  ExpectS00Refused("canonical_mesh '../s01/object_canonical.obj' has a '..' component");
}

TEST_F(ManifestPathTest, RecordThatDoesNotConvertRefusesOnlyItsSample) {
  Entry("chair/s00")["decisions"] = nlohmann::json::array({{{"target", "elbow"}, {"decision", "pass"}}});
  ExpectS00Refused("elbow");
}

// --- export ---

class ExportGuardTest : public InputGuardTest {
 protected:
  void SetUp() override {
    InputGuardTest::SetUp();
    ASSERT_EQ(ImportDataset(store(), data_).imported, 2);
  }
};

TEST_F(ExportGuardTest, ExportIntoTheDatasetFolderIsRefusedAndChangesNothing) {
  const fs::path coarse = data_ / "chair" / "s00" / "obj_pcd_h_align.obj";
  const std::string bytes = ReadFileToString(coarse);
  for (const fs::path& target : {data_, data_ / "chair", data_ / "new_sub", dir_.path()}) {
    EXPECT_THAT([&] { ExportDataset(store(), target); },
                ::testing::ThrowsMessage<Error>(HasSubstr("the dataset folder")))
        << target;
  }
  EXPECT_EQ(ReadFileToString(coarse), bytes);
  EXPECT_FALSE(fs::exists(data_ / "new_sub"));
  EXPECT_FALSE(fs::exists(data_ / "manifest.json"));
}

TEST_F(ExportGuardTest, NonEmptyFolderIsRefusedUnlessForceReplacesAPreviousExport) {
  const fs::path out = dir_.path() / "out";
  fs::create_directories(out);
  WriteFileAtomic(out / "notes.txt", "mine");
  EXPECT_THAT([&] { ExportDataset(store(), out); }, ::testing::ThrowsMessage<Error>(HasSubstr("is not empty")));
  EXPECT_THAT([&] { ExportDataset(store(), out, {}, {}, {.force = true}); },
              ::testing::ThrowsMessage<Error>(HasSubstr("holds no manifest.json of a previous export")));
  EXPECT_EQ(ReadFileToString(out / "notes.txt"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);

  const fs::path out2 = dir_.path() / "out2";
  EXPECT_EQ(ExportDataset(store(), out2).exported, 2);
  WriteFileAtomic(out2 / "notes.txt", "mine");
  // Only chair/s01 now: the stale chair/s00 of the previous export goes, the user's file stays.
  SampleFilter only_s01;
  only_s01.name_prefix = "chair/s01";
  EXPECT_EQ(ExportDataset(store(), out2, only_s01, {}, {.force = true}).exported, 1);
  EXPECT_FALSE(fs::exists(out2 / "chair" / "s00"));
  EXPECT_TRUE(fs::is_regular_file(out2 / "chair" / "s01" / "image.jpg"));
  EXPECT_EQ(ReadFileToString(out2 / "notes.txt"), "mine");
  const auto manifest = ReadJsonFile(out2 / "manifest.json");
  EXPECT_EQ(manifest["samples"].size(), 1u);
  // No temporary folders left beside it.
  for (const auto& e : fs::directory_iterator(dir_.path())) {
    EXPECT_THAT(e.path().filename().string(), ::testing::Not(HasSubstr("export-")));
  }
  // A later import of the replaced export sees only what it holds.
  auto fresh = AnnotationStore::Open(dir_.path() / "fresh.hoidb", {.create = true});
  EXPECT_EQ(ImportDataset(fresh, out2).imported_names, std::vector<std::string>{"chair/s01"});
}

// --- opening ---

TEST(StoreOpenTest, ForeignOrEmptySqliteFileIsRefusedAndLeftUnchanged) {
  TempDir dir;
  const fs::path foreign = dir.path() / "foreign.db";
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "CREATE TABLE photos(id INTEGER PRIMARY KEY, name TEXT); INSERT INTO photos(name) "
                         "VALUES ('a')",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  const std::string bytes = ReadFileToString(foreign);
  for (const OpenOptions& o : {OpenOptions{.readonly = true}, OpenOptions{}, OpenOptions{.create = true}}) {
    EXPECT_THAT([&] { AnnotationStore::Open(foreign, o); },
                ::testing::ThrowsMessage<Error>(HasSubstr("not a hoikit store (an SQLite database of schema version 0 "
                                                          "with other tables: photos)")));
  }
  EXPECT_EQ(ReadFileToString(foreign), bytes);

  const fs::path empty = dir.path() / "empty.hoidb";
  WriteFileAtomic(empty, "");
  for (const OpenOptions& o : {OpenOptions{.readonly = true}, OpenOptions{}}) {
    EXPECT_THAT([&] { AnnotationStore::Open(empty, o); },
                ::testing::ThrowsMessage<Error>(HasSubstr("not a hoikit store (an empty SQLite file)")));
  }
  EXPECT_EQ(fs::file_size(empty), 0u);
  // init (create) makes an empty file a store.
  EXPECT_EQ(AnnotationStore::Open(empty, {.create = true}).schema_version(), SchemaVersion());
}

TEST(StoreOpenTest, ReadOnlyOpenWritesNothing) {
  TempDir dir;
  const fs::path path = dir.path() / "s.hoidb";
  { AnnotationStore::Open(path, {.create = true}); }
  const std::string before = AnnotationStore::Open(path, {.readonly = true}).ContentDump();
  auto ro = AnnotationStore::Open(path, {.readonly = true});
  EXPECT_THAT([&] { ro.EnsureAnnotator("alice"); }, ::testing::ThrowsMessage<Error>(HasSubstr("readonly")));
  EXPECT_EQ(ro.ContentDump(), before);
}

// --- the store keeps its files (schema 5) ---

// Flips one bit in the middle of the blob that keeps `path`.
void FlipBlobBit(AnnotationStore& store, const std::string& path) {
  sqlite3* db = store.raw_handle();
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(
                db, "SELECT blobs.sha256, blobs.data FROM blobs JOIN sample_files USING (sha256) WHERE path = ?", -1,
                &s, nullptr),
            SQLITE_OK);
  sqlite3_bind_text(s, 1, path.c_str(), -1, SQLITE_TRANSIENT);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  const std::string sha = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
  std::string data(static_cast<const char*>(sqlite3_column_blob(s, 1)), sqlite3_column_bytes(s, 1));
  sqlite3_finalize(s);
  data[data.size() / 2] ^= 0x04;
  ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE blobs SET data = ? WHERE sha256 = ?", -1, &s, nullptr), SQLITE_OK);
  sqlite3_bind_blob(s, 1, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 2, sha.c_str(), -1, SQLITE_TRANSIENT);
  ASSERT_EQ(sqlite3_step(s), SQLITE_DONE);
  sqlite3_finalize(s);
}

// What the tools read of a sample, through the store.
std::string ToolView(const AnnotationStore& store, const std::string& name) {
  const SampleAssets a = store.GetAssets(name);
  std::string out;
  for (const std::string* rel :
       {&a.image, &a.person_mask, &a.object_mask, &a.human_mesh, &a.object_mesh, &a.smplx_parameters_file}) {
    out += *rel + "=" + ReadFileToString(store.Resolve(*rel)) + "\n";
  }
  const cv::Mat photo = image::ReadRgb(store.Resolve(a.image));
  out += fmt::format("photo {}x{} sum {}\n", photo.cols, photo.rows, cv::sum(photo)[0]);
  out += fmt::format("mesh {}\n", mesh::ReadMesh(store.Resolve(a.object_mesh)).vertices.sum());
  return out;
}

TEST_F(ExportGuardTest, ImportKeepsEveryFileSoTheDatasetCanBeEditedOrDeleted) {
  const auto files = store().SampleFiles("chair/s00");
  for (const char* f :
       {"image.jpg", "person_mask.png", "object_mask.png", "smplx_parameters.json", "box_annotation.json",
        "calibration.json", "extrinsic.json", "h_mesh.obj", "obj_pcd_h_align.obj", "obj_annot1.obj"}) {
    EXPECT_EQ(files.count(std::string("chair/s00/") + f), 1u) << f;
  }
  EXPECT_EQ(files.at("chair/s00/image.jpg"), Sha256Hex(ReadFileToString(data_ / "chair/s00/image.jpg")));
  const std::string before = ToolView(store(), "chair/s00");
  // Edited, then deleted: the tools see the same bytes.
  WriteFileAtomic(data_ / "chair/s00/h_mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  testing::WriteSample(data_ / "chair" / "s00", 7);
  EXPECT_EQ(ToolView(store(), "chair/s00"), before);
  fs::remove_all(data_);
  EXPECT_EQ(ToolView(store(), "chair/s00"), before);
  EXPECT_TRUE(VerifyStore(store()).empty());
  const fs::path out = dir_.path() / "out";
  EXPECT_EQ(ExportDataset(store(), out).exported, 2);
  EXPECT_EQ(Sha256Hex(ReadFileToString(out / "chair/s00/image.jpg")), files.at("chair/s00/image.jpg"));
}

TEST_F(ExportGuardTest, FlippedBlobBitFailsVerifyAndEveryReadNamingTheAsset) {
  EXPECT_TRUE(store().CheckDatabase().empty());
  EXPECT_TRUE(VerifyStore(store()).empty());
  // (h_mesh.obj is the same file in both samples: one blob; the coarse mesh differs.)
  EXPECT_EQ(store().SampleFiles("chair/s00").at("chair/s00/h_mesh.obj"),
            store().SampleFiles("chair/s01").at("chair/s01/h_mesh.obj"));
  FlipBlobBit(store(), "chair/s01/obj_pcd_h_align.obj");
  const auto problems = VerifyStore(store());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].sample, "chair/s01");
  EXPECT_EQ(problems[0].file, "chair/s01/obj_pcd_h_align.obj");
  EXPECT_THAT(problems[0].reason, ::testing::AnyOf(HasSubstr("SHA-256"), HasSubstr("does not decompress")));
  fs::remove_all(BlobCacheForTest());
  EXPECT_THAT([&] { store().Resolve("chair/s01/obj_pcd_h_align.obj"); },
              ::testing::ThrowsMessage<Error>(HasSubstr("sample 'chair/s01' asset chair/s01/obj_pcd_h_align.obj")));
  EXPECT_THAT([&] { LoadObjectMesh(store(), "chair/s01"); },
              ::testing::ThrowsMessage<Error>(HasSubstr("chair/s01/obj_pcd_h_align.obj")));
}

TEST_F(ExportGuardTest, TamperedCacheCopyIsReplacedByTheVerifiedBlob) {
  const fs::path copy = store().Resolve("chair/s00/calibration.json");
  const std::string good = ReadFileToString(copy);
  fs::permissions(copy, fs::perms::owner_write, fs::perm_options::add);
  WriteFileAtomic(copy, "{\"K\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}");
  EXPECT_EQ(ReadFileToString(store().Resolve("chair/s00/calibration.json")), good);
}

TEST_F(ExportGuardTest, VerifyFindsABrokenForeignKey) {
  ASSERT_EQ(sqlite3_exec(store().raw_handle(),
                         "PRAGMA foreign_keys = OFF; UPDATE object_poses SET sample_id = 999 WHERE id = "
                         "(SELECT min(id) FROM object_poses)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  const auto problems = VerifyStore(store());
  ASSERT_FALSE(problems.empty());
  EXPECT_THAT(problems[0].reason, HasSubstr("foreign_key_check: table object_poses"));
}

TEST(StoreMigrationTest, SchemaFourStorePullsItsFilesInAndFlagsAMissingOne) {
  TempDir dir;
  setenv("HOI_BLOB_CACHE", (dir.path() / "blob_cache").c_str(), 1);
  const fs::path data = dir.path() / "data";
  testing::WriteDataset(data, "chair", 2);
  const fs::path p = dir.path() / "old.hoidb";
  {
    // A schema-4 store: migrations 1..4 only, then the rows an import of that time wrote.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(sqlite3_exec(db, internal::kEmbeddedMigrations[i].sql, nullptr, nullptr, nullptr), SQLITE_OK);
    }
    const std::string sql = fmt::format(
        "PRAGMA user_version = 4;"
        "INSERT INTO meta(key, value) VALUES ('dataset_root', '{}');"
        "INSERT INTO samples(name, category, sample_id, created_at) VALUES ('chair/s00', 'chair', 's00', 't0');"
        "INSERT INTO samples(name, category, sample_id, created_at) VALUES ('chair/s01', 'chair', 's01', 't0');"
        "INSERT INTO sample_assets(sample_id, image, human_mesh, object_mesh, image_width, image_height, "
        "content_hash) VALUES (1, 'chair/s00/image.jpg', 'chair/s00/h_mesh.obj', 'chair/s00/obj_pcd_h_align.obj', "
        "48, 32, 'h');"
        "INSERT INTO sample_assets(sample_id, image, human_mesh, object_mesh, image_width, image_height, "
        "content_hash) VALUES (2, 'chair/s01/image.jpg', 'chair/s01/h_mesh.obj', 'chair/s01/obj_pcd_h_align.obj', "
        "48, 32, 'h');",
        data.string());
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  fs::remove(data / "chair/s01/h_mesh.obj");
  const std::string mesh = ReadFileToString(data / "chair/s00/h_mesh.obj");
  auto store = AnnotationStore::Open(p);
  EXPECT_EQ(store.schema_version(), SchemaVersion());
  EXPECT_EQ(store.CountSamples(), 2);  // the sample with a missing file is not dropped
  EXPECT_EQ(store.SampleFiles("chair/s00").count("chair/s00/obj_annot1.obj"), 1u);
  fs::remove_all(data);
  EXPECT_EQ(ReadFileToString(store.Resolve("chair/s00/h_mesh.obj")), mesh);
  const auto problems = VerifyStore(store);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].sample, "chair/s01");
  EXPECT_EQ(problems[0].file, "chair/s01/h_mesh.obj");
  EXPECT_THAT(problems[0].reason, HasSubstr("missing from the dataset root when the store was migrated"));
  unsetenv("HOI_BLOB_CACHE");
}

}  // namespace
}  // namespace hoi::store
