// Runs the hoi-store binary as a user would: exit codes, stdout JSON, errors naming files.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "fake_dataset.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/team.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

Result RunCli(const std::vector<std::string>& args, const fs::path& tmp) {
  std::string cmd = Quote(HOI_STORE_EXE);
  for (const auto& a : args) cmd.append(" ").append(Quote(a));
  const fs::path out = tmp / "stdout.txt", err = tmp / "stderr.txt";
  cmd.append(" >").append(Quote(out.string())).append(" 2>").append(Quote(err.string()));
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileToString(out);
  r.err = ReadFileToString(err);
  return r;
}

class StoreCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    data_ = dir_.path() / "data";
    testing::WriteDataset(data_, "bike", 2);
    store_ = (dir_.path() / "x.hoidb").string();
  }
  Result Cli(const std::vector<std::string>& args) { return RunCli(args, dir_.path()); }
  testing::TempDir dir_;
  fs::path data_;
  std::string store_;
};

TEST_F(StoreCliTest, HelpAndUsageErrors) {
  const Result help = Cli({"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_THAT(help.out, HasSubstr("import"));
  for (const char* sub : {"init", "import", "export", "list", "status", "show"}) {
    const Result r = Cli({sub, "--help"});
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_THAT(r.out, HasSubstr("STORE")) << sub;
  }
  EXPECT_EQ(Cli({}).code, 2);
  EXPECT_EQ(Cli({"frobnicate"}).code, 2);
  EXPECT_EQ(Cli({"import", store_}).code, 2);  // DATASET_DIR missing
  EXPECT_EQ(Cli({"list", store_, "--decision", "maybe"}).code, 2);
}

TEST_F(StoreCliTest, VersionAndRunsInStatus) {
  const Result v = Cli({"--version"});
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_EQ(v.out.substr(0, v.out.find('\n')), "hoi-store " + Version());
  // The build tree's staged resources, found from the executable (never the source tree).
  EXPECT_THAT(v.out, HasSubstr("\nresources: " + (fs::path(HOI_BINARY_DIR) / "share" / "hoikit").string() + "\n"));

  ASSERT_EQ(Cli({"init", store_}).code, 0);
  {
    auto store = AnnotationStore::Open(store_);
    store.BeginRun("hoi-eval", {{"x", 1}}, "0.0.9 (git 1234567)");
    store.BeginRun("hoi-eval", {{"x", 2}}, "0.0.9 (git 1234567)");
  }
  const Result text = Cli({"status", store_});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("hoi-store    " + Version() + "\n"));
  EXPECT_THAT(text.out, HasSubstr("runs 2 (per tool and hoikit version"));
  EXPECT_THAT(text.out, ::testing::ContainsRegex("\n  hoi-eval +0\\.0\\.9 \\(git 1234567\\) +2 "));
  const auto j = nlohmann::json::parse(Cli({"status", store_, "--json"}).out);
  EXPECT_EQ(j["hoikit_version"], Version());
  ASSERT_EQ(j["runs_per_version"].size(), 1u);
  EXPECT_EQ(j["runs_per_version"][0]["version"], "0.0.9 (git 1234567)");
  EXPECT_EQ(j["runs_per_version"][0]["runs"], 2);
}

TEST_F(StoreCliTest, InitImportListStatusShowExport) {
  const Result init = Cli({"init", store_});
  ASSERT_EQ(init.code, 0) << init.err;
  EXPECT_EQ(nlohmann::json::parse(init.out)["schema_version"], SchemaVersion());

  const Result imp = Cli({"import", store_, data_.string()});
  ASSERT_EQ(imp.code, 0) << imp.err;
  const auto report = nlohmann::json::parse(imp.out);
  EXPECT_EQ(report["imported"], 2);
  EXPECT_EQ(Cli({"import", store_, data_.string()}).code, 0);
  EXPECT_EQ(nlohmann::json::parse(Cli({"import", store_, data_.string()}).out)["skipped"], 2);

  {
    auto store = AnnotationStore::Open(store_);
    store.SetDecision("bike/s01", DecisionTarget::kObject, Decision::kDelete, "alice");
  }
  EXPECT_EQ(Cli({"list", store_}).out, "bike/s00\nbike/s01\n");
  EXPECT_EQ(Cli({"list", store_, "--decision", "delete"}).out, "bike/s01\n");
  EXPECT_EQ(Cli({"list", store_, "--undecided", "--target", "object"}).out, "bike/s00\n");
  EXPECT_EQ(Cli({"list", store_, "--stage", "optimized"}).out, "");
  EXPECT_EQ(Cli({"list", store_, "--category", "bike", "--limit", "1"}).out, "bike/s00\n");

  const Result st = Cli({"status", store_, "--json"});
  ASSERT_EQ(st.code, 0) << st.err;
  const auto status = nlohmann::json::parse(st.out);
  EXPECT_EQ(status["samples"], 2);
  EXPECT_EQ(status["samples_per_stage"]["ground_truth"], 2);
  EXPECT_EQ(status["decisions"]["object:delete"], 1);
  EXPECT_EQ(status["decisions"]["object:undecided"], 1);
  EXPECT_THAT(Cli({"status", store_}).out, HasSubstr("ground_truth"));

  const Result show = Cli({"show", store_, "bike/s01"});
  ASSERT_EQ(show.code, 0) << show.err;
  const auto j = nlohmann::json::parse(show.out);
  const auto& gt = j["poses"]["ground_truth"]["latest"];
  EXPECT_NEAR(gt["s"].get<double>(), testing::TruePose(1).scale, 1e-9);
  EXPECT_NEAR(gt["t"][0].get<double>(), testing::TruePose(1).translation.x(), 1e-8);
  EXPECT_EQ(j["decisions"]["object"]["latest"], "delete");

  const fs::path out = dir_.path() / "out";
  const Result exp = Cli({"export", store_, out.string()});
  ASSERT_EQ(exp.code, 0) << exp.err;
  EXPECT_TRUE(fs::is_regular_file(out / "manifest.json"));
  EXPECT_TRUE(fs::is_regular_file(out / "bike" / "s01" / "object_mesh.obj"));
  const auto manifest = ReadJsonFile(out / "manifest.json");
  EXPECT_EQ(manifest["samples"][1]["latest_decisions"]["object"], "delete");
}

TEST_F(StoreCliTest, ErrorsNameTheFileAndUseExitCodes) {
  const Result missing = Cli({"status", store_});
  EXPECT_EQ(missing.code, 1);
  EXPECT_THAT(missing.err, HasSubstr(store_));
  EXPECT_THAT(missing.err, HasSubstr("no such file"));

  ASSERT_EQ(Cli({"init", store_}).code, 0);
  fs::remove(data_ / "bike" / "s01" / "person_mask.png");
  const Result imp = Cli({"import", store_, data_.string()});
  EXPECT_EQ(imp.code, 3);
  EXPECT_THAT(imp.err, HasSubstr((data_ / "bike" / "s01" / "person_mask.png").string() + ": missing file"));
  EXPECT_EQ(nlohmann::json::parse(imp.out)["imported"], 1);

  const Result show = Cli({"show", store_, "bike/nope"});
  EXPECT_EQ(show.code, 1);
  EXPECT_THAT(show.err, HasSubstr("unknown sample 'bike/nope'"));

  const fs::path garbage = dir_.path() / "garbage.hoidb";
  WriteFileAtomic(garbage, std::string(2048, 'g'));
  const Result bad = Cli({"list", garbage.string()});
  EXPECT_EQ(bad.code, 1);
  EXPECT_THAT(bad.err, HasSubstr(garbage.string()));
}

TEST_F(StoreCliTest, LockedStoreFailsAfterTheBusyTimeout) {
  ASSERT_EQ(Cli({"init", store_}).code, 0);
  auto holder = AnnotationStore::Open(store_);
  holder.SetDatasetRoot(data_);
  const std::string before = holder.ContentDump();
  ASSERT_EQ(sqlite3_exec(holder.raw_handle(), "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), 0);
  const Result imp = Cli({"--busy-timeout-ms", "100", "import", store_, data_.string()});
  EXPECT_EQ(imp.code, 1);
  EXPECT_THAT(imp.err, HasSubstr("database is locked"));
  EXPECT_THAT(imp.err, HasSubstr(store_));
  ASSERT_EQ(sqlite3_exec(holder.raw_handle(), "ROLLBACK", nullptr, nullptr, nullptr), 0);
  EXPECT_EQ(holder.ContentDump(), before);
}

TEST_F(StoreCliTest, TwoImportProcessesAtOnceImportEverySampleOnce) {
  testing::WriteDataset(data_, "lamp", 3);
  ASSERT_EQ(Cli({"init", store_, "--dataset-root", data_.string()}).code, 0);
  const std::string cmd = Quote(HOI_STORE_EXE) + " import " + Quote(store_) + " " + Quote(data_.string());
  const std::string both = "(" + cmd + " >" + Quote((dir_.path() / "a.txt").string()) + " & " + cmd + " >" +
                           Quote((dir_.path() / "b.txt").string()) + " & wait)";
  ASSERT_EQ(std::system(both.c_str()), 0);
  const auto a = nlohmann::json::parse(ReadFileToString(dir_.path() / "a.txt"));
  const auto b = nlohmann::json::parse(ReadFileToString(dir_.path() / "b.txt"));
  // Each sample is imported by exactly one process; the other sees it present (or fails the
  // duplicate insert inside its own transaction, losing nothing).
  EXPECT_EQ(a["imported"].get<int>() + b["imported"].get<int>(), 5);
  auto store = AnnotationStore::Open(store_);
  EXPECT_EQ(store.CountSamples(), 5);
  EXPECT_EQ(store.Status().poses_per_stage.at("coarse"), 5);
  EXPECT_EQ(store.Status().poses_per_stage.at("ground_truth"), 5);
}

TEST_F(StoreCliTest, ReadOnlyCommandsRefuseAForeignSqliteFileAndLeaveItUnchanged) {
  const fs::path foreign = dir_.path() / "foreign.db";
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE photos(id INTEGER PRIMARY KEY)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  const fs::path empty = dir_.path() / "empty.hoidb";
  WriteFileAtomic(empty, "");
  const std::string foreign_bytes = ReadFileToString(foreign);
  for (const char* cmd : {"status", "list", "verify"}) {
    const Result r = Cli({cmd, foreign.string()});
    EXPECT_EQ(r.code, 1) << cmd;
    EXPECT_THAT(r.err, HasSubstr(foreign.string() + ": not a hoikit store")) << cmd;
    const Result e = Cli({cmd, empty.string()});
    EXPECT_EQ(e.code, 1) << cmd;
    EXPECT_THAT(e.err, HasSubstr("not a hoikit store (an empty SQLite file)")) << cmd;
  }
  EXPECT_EQ(ReadFileToString(foreign), foreign_bytes);
  EXPECT_EQ(fs::file_size(empty), 0u);
  EXPECT_FALSE(fs::exists(empty.string() + "-wal"));
}

TEST_F(StoreCliTest, ImportReportStaysValidJsonWithHostileNamesAndLimits) {
  ASSERT_EQ(Cli({"init", store_}).code, 0);
  testing::WriteSample(data_ / "bike" / "aa_\xff\x01", 4);
  const fs::path big = testing::WriteSample(data_ / "bike" / "ab_big", 5);
  nlohmann::json params = testing::SmplxJson();
  params["padding"] = std::string(80'000, ' ');
  WriteJsonFile(big / "smplx_parameters.json", params);
  const Result r = Cli({"import", store_, data_.string(), "--max-file-mb", "0.05"});
  EXPECT_EQ(r.code, 3);
  const auto report = nlohmann::json::parse(r.out);  // valid UTF-8 JSON although a name is not
  EXPECT_EQ(report["imported"], 2);
  ASSERT_EQ(report["failed"].size(), 2u);
  EXPECT_EQ(report["failed"][0]["sample"], "bike/aa_\\xff\\x01");
  EXPECT_THAT(report["failed"][0]["reason"].get<std::string>(), HasSubstr("is not valid UTF-8"));
  EXPECT_EQ(report["failed"][1]["file"], (big / "smplx_parameters.json").string());
  EXPECT_THAT(report["failed"][1]["reason"].get<std::string>(), HasSubstr("over the limit of 0.05 MB (--max-file-mb)"));
  const Result help = Cli({"import", "--help"});
  EXPECT_THAT(help.out, HasSubstr("--max-image-pixels"));
  EXPECT_THAT(help.out, HasSubstr("deeper than 64 levels"));
}

TEST_F(StoreCliTest, ExportRefusesTheDatasetFolderAndNonEmptyFoldersAndVerifyFindsADamagedBlob) {
  ASSERT_EQ(Cli({"init", store_}).code, 0);
  ASSERT_EQ(Cli({"import", store_, data_.string()}).code, 0);
  const fs::path coarse = data_ / "bike" / "s00" / "obj_pcd_h_align.obj";
  const std::string bytes = ReadFileToString(coarse);
  const Result into_root = Cli({"export", store_, data_.string()});
  EXPECT_EQ(into_root.code, 1);
  EXPECT_THAT(into_root.err, HasSubstr("the dataset folder"));
  EXPECT_EQ(ReadFileToString(coarse), bytes);
  const fs::path out = dir_.path() / "out";
  ASSERT_EQ(Cli({"export", store_, out.string()}).code, 0);
  const Result again = Cli({"export", store_, out.string()});
  EXPECT_EQ(again.code, 1);
  EXPECT_THAT(again.err, HasSubstr("is not empty"));
  EXPECT_EQ(Cli({"export", store_, out.string(), "--force"}).code, 0);

  const Result ok = Cli({"verify", store_});
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(nlohmann::json::parse(ok.out)["ok"], true);
  // The store keeps its own copies: an edit of the dataset changes nothing; a damaged blob does.
  WriteFileAtomic(data_ / "bike" / "s01" / "box_annotation.json", "{\"obj\": [1, 1, 2, 2]}");
  EXPECT_EQ(Cli({"verify", store_}).code, 0);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(store_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(db,
                   "UPDATE blobs SET data = substr(data, 1, 20) || X'00FF00FF' || substr(data, 25) WHERE sha256 = "
                   "(SELECT sha256 FROM sample_files WHERE path = 'bike/s01/obj_pcd_h_align.obj')",
                   nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(db);
  const Result bad = Cli({"verify", store_});
  EXPECT_EQ(bad.code, 4);
  EXPECT_THAT(bad.err, HasSubstr("bike/s01/obj_pcd_h_align.obj: "));
  EXPECT_THAT(bad.err, HasSubstr("(sample bike/s01)"));
  EXPECT_EQ(nlohmann::json::parse(bad.out)["problems"][0]["file"], "bike/s01/obj_pcd_h_align.obj");
}

TEST_F(StoreCliTest, EvalGivesTheSameOutputAfterTheDatasetIsEditedAndDeleted) {
  setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
  ASSERT_EQ(Cli({"init", store_}).code, 0);
  ASSERT_EQ(Cli({"import", store_, data_.string()}).code, 0);
  const auto eval = [&](const std::string& store, const std::string& out) {
    const std::string cmd = Quote(HOI_EVAL_EXE) + " " + Quote(store) + " --no-record --methods coarse --out " +
                            Quote((dir_.path() / out).string()) + " >/dev/null 2>&1";
    const int rc = WEXITSTATUS(std::system(cmd.c_str()));
    EXPECT_TRUE(rc == 0 || rc == 2) << out << ": exit " << rc;  // 2: Co² not computed (no part map)
    return ReadFileToString(dir_.path() / out / "samples.csv");
  };
  const std::string plain = eval(store_, "e0");
  // A dataset whose current masks are manifest masks[].file entries (edited versions, as an
  // export writes them), besides the sample's own files.
  {
    auto st = AnnotationStore::Open(store_);
    for (const char* kind : {"object", "person"}) {
      std::vector<std::uint8_t> png;
      ASSERT_TRUE(cv::imencode(".png", testing::RectMask(testing::kWidth, testing::kHeight, 3, 2, 30, 25), png));
      st.AddMaskVersion("bike/s00", kind, png, "alice");
    }
  }
  const fs::path exported = dir_.path() / "exported";
  ASSERT_EQ(Cli({"export", store_, exported.string()}).code, 0);
  const std::string second = (dir_.path() / "second.hoidb").string();
  ASSERT_EQ(Cli({"init", second}).code, 0);
  ASSERT_EQ(Cli({"import", second, exported.string()}).code, 0);
  const std::string before = eval(second, "e1");
  EXPECT_THAT(before, HasSubstr("bike/s01"));
  EXPECT_NE(before, plain);  // the manifest's masks are the ones evaluated (projection IoUs)
  // Every file rewritten with other content, the manifest's mask files included, one deleted.
  testing::WriteSample(exported / "bike" / "s00", 9);
  std::size_t mask_files = 0;
  for (const auto& e : fs::recursive_directory_iterator(exported / "bike" / "s00")) {
    if (e.path().parent_path().filename() == "masks") {
      cv::imwrite(e.path().string(), testing::RectMask(testing::kWidth, testing::kHeight, 0, 0, 5, 5));
      ++mask_files;
    }
  }
  EXPECT_EQ(mask_files, 2u);
  fs::remove(exported / "bike" / "s01" / "obj_pcd_h_align.obj");
  EXPECT_EQ(eval(second, "e2"), before);
  fs::remove_all(exported);
  fs::remove_all(data_);
  EXPECT_EQ(eval(second, "e3"), before);
  unsetenv("HOI_BLOB_CACHE");
}

// The same CLI on a PostgreSQL store: init and import by URL, then `copy` to a file and back
// into a new database, with the same content everywhere.
TEST_F(StoreCliTest, PostgresStoreByUrlAndCopyRoundTrip) {
  HOI_SKIP_WITHOUT_POSTGRES();
  setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
  StoreLocation pg(Backend::kPostgres, dir_.path()), pg2(Backend::kPostgres, dir_.path());
  ASSERT_EQ(Cli({"init", pg.location(), "--dataset-root", data_.string()}).code, 0);
  const Result imp = Cli({"import", pg.location(), data_.string()});
  ASSERT_EQ(imp.code, 0) << imp.err;
  EXPECT_EQ(nlohmann::json::parse(imp.out)["imported"], 2);
  const Result list = Cli({"list", pg.location()});
  EXPECT_EQ(list.out, "bike/s00\nbike/s01\n");
  {
    auto st = AnnotationStore::Open(pg.path());
    st.SetDecision("bike/s00", DecisionTarget::kObject, Decision::kDelete, "ann");
    st.RevokeLastDecision("bike/s00", DecisionTarget::kObject, "ann");
  }
  const fs::path file = dir_.path() / "copy.hoidb";
  const Result out = Cli({"copy", pg.location(), file.string()});
  ASSERT_EQ(out.code, 0) << out.err;
  EXPECT_EQ(nlohmann::json::parse(out.out)["tables"]["samples"], 2);
  const Result back = Cli({"copy", file.string(), pg2.location()});
  ASSERT_EQ(back.code, 0) << back.err;
  const std::string dump = AnnotationStore::Open(pg.path()).ContentDump();
  EXPECT_EQ(AnnotationStore::Open(file).ContentDump(), dump);
  EXPECT_EQ(AnnotationStore::Open(pg2.path()).ContentDump(), dump);
  // A second copy into the same (now full) destination is refused.
  const Result again = Cli({"copy", file.string(), pg2.location()});
  EXPECT_EQ(again.code, 1);
  EXPECT_THAT(again.err, HasSubstr("the destination is not empty"));
  const Result verify = Cli({"verify", pg2.location()});
  EXPECT_EQ(verify.code, 0) << verify.err;
  unsetenv("HOI_BLOB_CACHE");
}

}  // namespace
}  // namespace hoi::store

namespace hoi::store {
namespace {

// assign, agreement and stats as a team lead runs them: the split, both reports in --out,
// review states in status; bad input exits 1 with the problem named and writes nothing.
TEST_F(StoreCliTest, AssignAgreementStatsAndReviewStates) {
  ASSERT_EQ(Cli({"init", store_}).code, 0);
  ASSERT_EQ(Cli({"import", store_, data_.string()}).code, 0);
  const Result bad = Cli({"assign", store_, "--annotators", "a,a"});
  EXPECT_EQ(bad.code, 1);
  EXPECT_THAT(bad.err, HasSubstr("named twice"));
  EXPECT_EQ(Cli({"assign", store_, "--annotators", "a", "--overlap", "0.5"}).code, 1);
  const Result assign = Cli({"assign", store_, "--annotators", "alice,bob", "--overlap", "1", "--seed", "3"});
  ASSERT_EQ(assign.code, 0) << assign.err;
  const auto split = nlohmann::json::parse(assign.out);
  EXPECT_EQ(split["samples"], 2);
  EXPECT_EQ(split["doubly"], 2);
  EXPECT_EQ(split["per_annotator"]["alice"], 2);
  {
    auto st = AnnotationStore::Open(store_);
    for (const std::string& s : {std::string("bike/s00"), std::string("bike/s01")}) {
      st.SetDecision(s, DecisionTarget::kHuman, Decision::kPass, "alice");
      st.SetDecision(s, DecisionTarget::kObject, Decision::kPass, "alice");
    }
    st.SetDecision("bike/s00", DecisionTarget::kHuman, Decision::kPass, "bob");
    st.SetDecision("bike/s01", DecisionTarget::kHuman, Decision::kDelete, "bob");
    testing::SaveMaskAndContacts(st, "bike/s00", "alice");  // every step done
    AddReview(st, "bike/s00", kTaskFilter, Verdict::kRejected, "contacts missing", "rita");
  }
  const fs::path out = dir_.path() / "reports";
  const Result agreement = Cli({"agreement", store_, "--out", out.string()});
  ASSERT_EQ(agreement.code, 0) << agreement.err;
  const auto a = nlohmann::json::parse(ReadFileToString(out / "agreement.json"));
  EXPECT_EQ(a["decisions"]["human"]["items"], 2);
  EXPECT_NEAR(a["decisions"]["human"]["pairs"][0]["observed_agreement"].get<double>(), 0.5, 1e-12);
  EXPECT_THAT(ReadFileToString(out / "agreement.md"), HasSubstr("| alice · bob | 2 | 0.500 |"));
  const Result stats = Cli({"stats", store_, "--out", out.string()});
  ASSERT_EQ(stats.code, 0) << stats.err;
  EXPECT_TRUE(fs::exists(out / "stats.html"));
  EXPECT_THAT(ReadFileToString(out / "stats.md"), HasSubstr("| bike | 2 | 2 | 0 | 0 |"));
  const auto status = nlohmann::json::parse(Cli({"status", store_, "--json"}).out);
  EXPECT_EQ(status["review_states"]["filter"]["rejected"], 1);
  EXPECT_EQ(status["review_states"]["filter"]["pending"], 1);
  EXPECT_EQ(status["review_states"]["align"]["unfinished"], 2);
  // --out onto a file: refused, naming it.
  const fs::path file = dir_.path() / "a-file";
  WriteFileAtomic(file, "x");
  const Result onto = Cli({"stats", store_, "--out", file.string()});
  EXPECT_EQ(onto.code, 1);
  EXPECT_THAT(onto.err, HasSubstr(file.string()));
}

}  // namespace
}  // namespace hoi::store
