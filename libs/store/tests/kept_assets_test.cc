// The store keeps what it needs (schema 11): meshes as packed OBJ columns that give the file back
// byte for byte, templates and mask files read once and kept, and heartbeats that let a process
// of another host be seen gone. Both backends (KeptAssetsTest.X/sqlite, …/postgres).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "../src/db.h"
#include "../src/store_internal.h"
#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/sha256.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/embedded_migrations.h"
#include "hoi/store/runs.h"
#include "hoi/store/store_copy.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/present.h"
#include "hoi/testing/test_data.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

namespace fs = std::filesystem;
using hoi::testing::Present;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using testing::TempDir;

class KeptAssetsTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
    testing::WriteDataset(dir_.path() / "data", "chair", 2);
    location_ = StoreLocation(GetParam(), dir_.path(), "s.hoidb");
    store_.emplace(AnnotationStore::Open(location_.path(), {.create = true}));
    ASSERT_EQ(ImportDataset(*store_, dir_.path() / "data").imported, 2);
  }
  void TearDown() override {
    unsetenv("HOI_BLOB_CACHE");
    unsetenv("HOI_RUN_STALE_SECONDS");
  }
  AnnotationStore& store() { return *store_; }
  // A connection of its own for what no API does (tampering, another host's rows).
  std::unique_ptr<internal::Connection> Raw() const {
    return GetParam() == Backend::kSqlite ? internal::OpenSqlite(location_.path(), {})
                                          : internal::OpenPostgres(location_.location(), {});
  }
  std::string Scalar(const std::string& sql, const std::string& bind = "") const {
    auto c = Raw();
    internal::Stmt s(*c, sql);
    if (!bind.empty()) s.Bind(1, bind);
    return s.Step() ? s.Text(0) : "(no row)";
  }
  void Exec(const std::string& sql, const std::vector<std::string>& binds) const {
    auto c = Raw();
    internal::Stmt s(*c, sql);
    for (std::size_t i = 0; i < binds.size(); ++i) s.Bind(static_cast<int>(i + 1), binds[i]);
    s.Run();
  }
  // Changes one byte in the middle of the blob `sha` (as damage on disk would).
  void DamageBlob(const std::string& sha) const {
    auto c = Raw();
    std::vector<std::uint8_t> data;
    {
      internal::Stmt s(*c, "SELECT data FROM blobs WHERE sha256 = ?");
      s.Bind(1, sha);
      ASSERT_TRUE(s.Step());
      data = s.Blob(0);
    }
    data[data.size() / 2] ^= 0x10;
    internal::Stmt u(*c, "UPDATE blobs SET data = ? WHERE sha256 = ?");
    u.Bind(1, data).Bind(2, sha).Run();
  }

  TempDir dir_;
  StoreLocation location_;
  std::optional<AnnotationStore> store_;
};

INSTANTIATE_TEST_SUITE_P(Backends, KeptAssetsTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         BackendName);

// --- meshes kept compactly ---

TEST_P(KeptAssetsTest, KeptMeshesArePackedWhereThatIsSmallerAndGiveTheFileBackByteForByte) {
  const fs::path src = dir_.path() / "data" / "chair" / "s00";
  // hoikit's writer (shortest round-trip doubles, kept as IEEE doubles) and a mesh of 6
  // significant digits (as Open3D writes them, kept as digits) both pack.
  const mesh::TriangleMesh m = mesh::ReadMesh(src / "h_mesh.obj");
  std::string six = "# six digits\n";
  for (int i = 0; i < m.NumVertices(); ++i) {
    six += fmt::format("v {:g} {:g} {:g}\n", m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2));
  }
  for (int f = 0; f < m.NumFaces(); ++f)
    six += fmt::format("f {} {} {}\n", m.faces(f, 0) + 1, m.faces(f, 1) + 1, m.faces(f, 2) + 1);
  WriteFileAtomic(src / "six.obj", six);
  store().AddSampleFile("chair/s00", "chair/s00/six.obj", six);
  EXPECT_EQ(
      Scalar("SELECT transform FROM blobs WHERE sha256 = ?", store().SampleFiles("chair/s00").at("chair/s00/six.obj")),
      "obj-columns");
  for (const char* name : {"h_mesh.obj", "obj_pcd_h_align.obj", "obj_annot1.obj", "six.obj"}) {
    const std::string rel = std::string("chair/s00/") + name;
    EXPECT_EQ(Scalar("SELECT transform FROM blobs WHERE sha256 = ?", store().SampleFiles("chair/s00").at(rel)),
              "obj-columns")
        << name;
    EXPECT_EQ(*store().ReadSampleFile(rel), ReadFileToString(src / name)) << name;
  }
  // Not OBJ: kept as before (deflated bytes).
  const std::string json_sha = store().SampleFiles("chair/s00").at("chair/s00/smplx_parameters.json");
  EXPECT_EQ(Scalar("SELECT coalesce(transform, 'none') FROM blobs WHERE sha256 = ?", json_sha), "none");
  // The dataset folder gone, the tools read the same mesh.
  const std::string before = ReadFileToString(store().Resolve("chair/s00/obj_pcd_h_align.obj"));
  fs::remove_all(dir_.path() / "data");
  fs::remove_all(dir_.path() / "blob_cache");
  EXPECT_EQ(ReadFileToString(store().Resolve("chair/s00/obj_pcd_h_align.obj")), before);
  EXPECT_THAT(store().VerifyFiles(), IsEmpty());
}

TEST_P(KeptAssetsTest, PackedMeshIsSmallerThanTheDeflatedText) {
  const auto sheep = hoi::testing::TestData("open3dhoi/sheep");
  HOI_SKIP_WITHOUT_TEST_DATA(sheep / "obj_annot1.obj");
  const std::string text = ReadFileToString(sheep / "obj_annot1.obj");
  // The same bytes under a name that is not .obj are only deflated: the packed form is what
  // makes the difference (about two thirds on Open3D's text; measured 0.66).
  store().AddSampleFile("chair/s00", "chair/s00/sheep.obj", text);
  store().AddSampleFile("chair/s01", "chair/s01/sheep.txt", text + " ");
  const auto blob_bytes = [&](const std::string& rel, const std::string& sample) {
    return std::stoll(Scalar("SELECT length(data) FROM blobs WHERE sha256 = ?", store().SampleFiles(sample).at(rel)));
  };
  const double ratio = static_cast<double>(blob_bytes("chair/s00/sheep.obj", "chair/s00")) /
                       static_cast<double>(blob_bytes("chair/s01/sheep.txt", "chair/s01"));
  EXPECT_LT(ratio, 0.75);
  EXPECT_GT(ratio, 0.4);  // a packed form that small would have dropped something
  EXPECT_EQ(*store().ReadSampleFile("chair/s00/sheep.obj"), text);
}

TEST_P(KeptAssetsTest, DamagedPackedMeshIsAnErrorNamingSampleAndAsset) {
  const std::string rel = "chair/s01/obj_pcd_h_align.obj";
  DamageBlob(store().SampleFiles("chair/s01").at(rel));
  EXPECT_THAT(hoi::testing::ErrorOf([&] { store().ReadSampleFile(rel); }),
              HasSubstr("sample 'chair/s01' asset chair/s01/obj_pcd_h_align.obj"));
  const auto problems = store().VerifyFiles();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].sample, "chair/s01");
  EXPECT_EQ(problems[0].path, rel);
  EXPECT_EQ(*store().ReadSampleFile("chair/s00/obj_pcd_h_align.obj"),
            ReadFileToString(dir_.path() / "data/chair/s00/obj_pcd_h_align.obj"));  // the sibling is sound
}

// --- templates and mask files read once and kept ---

TEST_P(KeptAssetsTest, AssignedTemplateIsKeptAndSurvivesItsFile) {
  const fs::path file = dir_.path() / "templates" / "chair_template.obj";
  mesh::WriteMesh(file, testing::MakeObjectMesh(6, 9, 0.4, 99));  // no sample's mesh
  const std::string bytes = ReadFileToString(file);
  store().AssignTemplate("chair/s00", file.string(), "alice");
  fs::remove(file);
  const auto t = store().LatestTemplate("chair/s00");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->template_sha256, Sha256Hex(bytes));
  EXPECT_EQ(store().ReadTemplate("chair/s00", *t), bytes);
  EXPECT_THAT(store().VerifyFiles(), IsEmpty());

  // A damaged template blob: verify names the sample and the template.
  DamageBlob(t->template_sha256);
  const auto problems = store().VerifyFiles();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].sample, "chair/s00");
  EXPECT_EQ(problems[0].path, "template " + file.string());
  EXPECT_THAT(hoi::testing::ErrorOf([&] { store().ReadTemplate("chair/s00", *t); }),
              HasSubstr("sample 'chair/s00' template " + file.string()));
}

TEST_P(KeptAssetsTest, TemplateThatIsNoFileIsRefusedAndNothingIsWritten) {
  const std::string before = store().ContentDump();
  const fs::path missing = dir_.path() / "templates" / "none.obj";
  EXPECT_THAT(hoi::testing::ErrorOf([&] { store().AssignTemplate("chair/s00", missing.string(), "alice"); }),
              HasSubstr("template " + missing.string() + " for sample 'chair/s00' is not a file"));
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(KeptAssetsTest, MaskFileIsReadOnceAndKept) {
  const SampleAssets a = store().GetAssets("chair/s00");
  const fs::path file = dir_.path() / "edited_mask.png";
  image::WriteImage(file, testing::RectMask(a.image_width, a.image_height, 2, 2, 10, 10));
  const std::string bytes = ReadFileToString(file);
  store().AddMaskVersionFile("chair/s00", "object", file.string(), "alice");
  fs::remove(file);
  const auto m = store().LatestMask("chair/s00", "object");
  ASSERT_TRUE(m);
  EXPECT_EQ(std::string(m->png.begin(), m->png.end()), bytes);
  EXPECT_EQ(m->path, "");
}

TEST_P(KeptAssetsTest, MaskWhoseHeaderClaimsAHugeCanvasIsRefusedBeforeDecoding) {
  // A PNG header claiming 20000×20000 (no pixel data follows): refused from the header alone.
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(255)), png));
  const auto be32 = [&](std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) png[at + i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
  };
  be32(16, 20000);  // IHDR width
  be32(20, 20000);  // IHDR height
  const std::string before = store().ContentDump();
  EXPECT_THAT(hoi::testing::ErrorOf([&] { store().AddMaskVersion("chair/s00", "object", png, "alice"); }),
              HasSubstr("20000"));
  EXPECT_EQ(store().ContentDump(), before);
}

// A store of schema 10 whose template and edited mask still point at files: migrated, it keeps
// them; a template file gone by then flags its sample (verify names it), the rest is kept.
TEST_P(KeptAssetsTest, SchemaTenStoreKeepsItsTemplatesAndMaskFilesWhenMigrated) {
  StoreLocation old(GetParam(), dir_.path(), "v10.hoidb");
  const fs::path root = dir_.path() / "v10data";
  mesh::WriteMesh(root / "templates" / "t.obj", testing::MakeObjectMesh(5, 7, 0.3, 5));
  const fs::path mask = dir_.path() / "outside" / "edited.png";  // absolute, not under the root
  image::WriteImage(mask, testing::RectMask(10, 20, 1, 1, 5, 5));
  {
    const internal::ConnectOptions create{.create = true};
    auto c = GetParam() == Backend::kSqlite ? internal::OpenSqlite(old.path(), create)
                                            : internal::OpenPostgres(old.location(), create);
    c->Begin(true);
    for (const auto& m : internal::kEmbeddedMigrations) {
      if (m.version <= 10) c->ExecScript(c->TranslateMigration(m.sql));
    }
    c->SetSchemaVersion(10);
    c->ExecScript(
        "INSERT INTO annotators(name, created_at) VALUES ('ann', '2026-01-01T00:00:00.000Z');"
        "INSERT INTO samples(name, category, sample_id, created_at) VALUES ('c/x', 'c', 'x', "
        "'2026-01-01T00:00:00.000Z');"
        "INSERT INTO sample_assets(sample_id, image_width, image_height, content_hash) "
        "  SELECT id, 10, 20, 'h' FROM samples WHERE name = 'c/x';"
        "INSERT INTO template_assignments(sample_id, template_path, annotator_id, created_at) "
        "  SELECT s.id, 'templates/t.obj', a.id, '2026-01-02T00:00:00.000Z' FROM samples s, annotators a;"
        "INSERT INTO template_assignments(sample_id, template_path, annotator_id, created_at) "
        "  SELECT s.id, 'templates/gone.obj', a.id, '2026-01-03T00:00:00.000Z' FROM samples s, annotators a;");
    internal::Stmt(*c, "INSERT INTO meta(key, value) VALUES ('dataset_root', ?)").Bind(1, root.string()).Run();
    internal::Stmt(*c,
                   "INSERT INTO mask_versions(sample_id, kind, version, path, annotator_id, created_at) "
                   "SELECT s.id, 'object', 1, ?, a.id, '2026-01-04T00:00:00.000Z' FROM samples s, annotators a")
        .Bind(1, mask.string())
        .Run();
    c->Commit();
  }
  const std::string template_bytes = ReadFileToString(root / "templates" / "t.obj");
  const std::string mask_bytes = ReadFileToString(mask);
  auto st = AnnotationStore::Open(old.path());
  EXPECT_EQ(st.schema_version(), SchemaVersion());
  fs::remove_all(root);
  fs::remove(mask);
  const auto templates = internal::AllTemplates(st, "c/x");
  ASSERT_EQ(templates.size(), 2u);
  EXPECT_EQ(templates[0].template_sha256, Sha256Hex(template_bytes));
  EXPECT_EQ(st.ReadTemplate("c/x", templates[0]), template_bytes);
  EXPECT_EQ(templates[1].template_sha256, "");
  EXPECT_THAT(hoi::testing::ErrorOf([&] { st.ReadTemplate("c/x", templates[1]); }),
              HasSubstr("template templates/gone.obj: not kept in the store"));
  const MaskVersion m = Present(st.LatestMask("c/x", "object"));
  EXPECT_EQ(std::string(m.png.begin(), m.png.end()), mask_bytes);
  EXPECT_EQ(m.path, "");
  const auto problems = st.VerifyFiles();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].sample, "c/x");
  EXPECT_EQ(problems[0].path, "templates/gone.obj");
  EXPECT_THAT(problems[0].reason, HasSubstr("missing from the dataset root when the store was migrated"));
}

// --- heartbeats: processes of another host ---

std::string BeatAgo(std::chrono::seconds ago) { return Iso8601(std::chrono::system_clock::now() - ago); }

TEST_P(KeptAssetsTest, RunOfAnotherHostReadsInterruptedOnlyWhenItsBeatIsStale) {
  const nlohmann::json config{{"preset", "full"}};
  const std::string run = store().BeginRun("hoi-optimize", config, "0.1");
  // As if process 4242 of host "elsewhere" had begun it (this test cannot start one there).
  Exec("UPDATE runs SET owner_host = 'elsewhere', owner_pid = 4242 WHERE id = ?", {run});
  EXPECT_EQ(store().GetRun(run)->status, "running");  // no beat from it: cannot tell
  Exec("INSERT INTO run_heartbeats(run_id, owner_host, owner_pid, beat_at) VALUES (?, 'elsewhere', 4242, ?)",
       {run, BeatAgo(std::chrono::seconds(30))});
  EXPECT_EQ(store().GetRun(run)->status, "running");
  Exec("UPDATE run_heartbeats SET beat_at = ? WHERE owner_host = 'elsewhere'", {BeatAgo(std::chrono::seconds(601))});
  EXPECT_EQ(store().GetRun(run)->status, "interrupted");  // older than the default 600 s
  setenv("HOI_RUN_STALE_SECONDS", "3600", 1);
  EXPECT_EQ(store().GetRun(run)->status, "running");
  setenv("HOI_RUN_STALE_SECONDS", "soon", 1);
  EXPECT_THAT(hoi::testing::ErrorOf([&] { store().GetRun(run); }),
              HasSubstr("HOI_RUN_STALE_SECONDS is 'soon'; it must be a number of seconds > 0"));
  unsetenv("HOI_RUN_STALE_SECONDS");
  // Continued, it is taken over by this process.
  const RunStart again = ContinueRun(store(), "hoi-optimize", config, "0.1");
  EXPECT_EQ(again.id, run);
  EXPECT_TRUE(again.taken_over);
  EXPECT_EQ(store().GetRun(run)->owner_pid, ::getpid());
  EXPECT_EQ(store().GetRun(run)->status, "running");
}

TEST_P(KeptAssetsTest, ClaimOfAProcessOfAnotherHostIsTakenOverOnlyWhenItsBeatIsStale) {
  const std::string run = store().BeginRun("hoi-optimize", {{"preset", "full"}}, "0.1");
  const std::string sample_id = Scalar("SELECT id FROM samples WHERE name = ?", "chair/s00");
  auto c = Raw();
  internal::Stmt(*c,
                 "INSERT INTO run_claims(run_id, sample_id, owner_host, owner_pid, claimed_at) "
                 "VALUES (?, ?, 'elsewhere', 4242, ?)")
      .Bind(1, run)
      .Bind(2, static_cast<std::int64_t>(std::stoll(sample_id)))
      .Bind(3, NowIso8601())
      .Run();
  EXPECT_FALSE(store().ClaimSampleForRun(run, "chair/s00"));  // no beat: counts as alive
  Exec("INSERT INTO run_heartbeats(run_id, owner_host, owner_pid, beat_at) VALUES (?, 'elsewhere', 4242, ?)",
       {run, BeatAgo(std::chrono::seconds(5))});
  EXPECT_FALSE(store().ClaimSampleForRun(run, "chair/s00"));
  Exec("UPDATE run_heartbeats SET beat_at = ? WHERE owner_host = 'elsewhere'", {BeatAgo(std::chrono::seconds(700))});
  EXPECT_TRUE(store().ClaimSampleForRun(run, "chair/s00"));
  EXPECT_EQ(Scalar("SELECT owner_host FROM run_claims WHERE run_id = ?", run), internal::ThisHost());
  EXPECT_TRUE(store().ClaimSampleForRun(run, "chair/s01"));
}

TEST_P(KeptAssetsTest, HeartbeatThreadKeepsTheBeatFreshAndStopsWithIt) {
  const std::string run = store().BeginRun("hoi-eval", {{"methods", "coarse"}}, "0.1");
  const std::string mine =
      fmt::format("SELECT beat_at FROM run_heartbeats WHERE run_id = ? AND owner_pid = {} AND owner_host = '{}'",
                  ::getpid(), internal::ThisHost());
  const std::string first = Scalar(mine, run);
  ASSERT_NE(first, "(no row)");  // BeginRun beats
  std::string last;
  {
    RunHeartbeat beat(store(), run, std::chrono::milliseconds(20));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (beat.beats() < 3 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_GE(beat.beats(), 3);
  }
  last = Scalar(mine, run);
  EXPECT_GT(last, first);  // three beats 20 ms apart: a later millisecond
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(Scalar(mine, run), last);  // the thread is gone with the object
  store().FinishRun(run, "ok");
  EXPECT_EQ(Scalar("SELECT count(*) FROM run_heartbeats WHERE run_id = ?", run), "0");
}

// Two stores of the same files, one holding a mesh packed and one not: merged, the blob is one
// content (its SHA-256), not a conflict.
TEST_P(KeptAssetsTest, MergeSeesAPackedAndAnUnpackedBlobOfOneFileAsTheSame) {
  StoreLocation other_location(GetParam(), dir_.path(), "other.hoidb");
  auto other = AnnotationStore::Open(other_location.path(), {.create = true});
  CopyStore(store(), other);
  const std::string sha = store().SampleFiles("chair/s00").at("chair/s00/h_mesh.obj");
  {
    auto c = GetParam() == Backend::kSqlite ? internal::OpenSqlite(other_location.path(), {})
                                            : internal::OpenPostgres(other_location.location(), {});
    const std::string text = ReadFileToString(dir_.path() / "data/chair/s00/h_mesh.obj");
    internal::Stmt(*c, "UPDATE blobs SET codec = 'none', transform = NULL, data = ? WHERE sha256 = ?")
        .Bind(1, std::vector<std::uint8_t>(text.begin(), text.end()))
        .Bind(2, sha)
        .Run();
  }
  const MergeReport report = MergeStore(store(), other);
  EXPECT_THAT(report.conflicts, IsEmpty());
  EXPECT_EQ(*store().ReadSampleFile("chair/s00/h_mesh.obj"), *other.ReadSampleFile("chair/s00/h_mesh.obj"));
}

}  // namespace
}  // namespace hoi::store
