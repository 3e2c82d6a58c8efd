#include "hoi/store/annotation_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "fake_dataset.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/ids.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/embedded_migrations.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/part_maps.h"
#include "hoi/testing/present.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using hoi::testing::Present;
using ::testing::HasSubstr;
using testing::TempDir;
namespace fs = std::filesystem;

SampleAssets TinyAssets() {
  SampleAssets a;
  a.image = "cat/s1/image.jpg";
  a.object_mesh = "cat/s1/obj_pcd_h_align.obj";
  a.image_width = 48;
  a.image_height = 32;
  a.camera = nlohmann::json{{"fx", 1.0}};
  a.object_box = std::array<double, 4>{1, 2, 3, 4};
  a.content_hash = "h1";
  return a;
}

geometry::Sim3 SomePose(double x) {
  geometry::Sim3 s;
  s.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0.1, 0.2, x));
  s.translation = Eigen::Vector3d(x, 2 * x, 3);
  s.scale = 1.0 + x;
  return s;
}

// Every StoreTest runs on both backends (StoreTest.X/sqlite, StoreTest.X/postgres).
class StoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    location_ = StoreLocation(GetParam(), dir_.path());
    path_ = location_.path();
    store_.emplace(AnnotationStore::Open(path_, {.create = true}));
    store_->AddSample("cat", "s1", TinyAssets());
    store_->AddSample("cat", "s2", TinyAssets());
    store_->AddSample("dog", "d1", TinyAssets());
  }
  AnnotationStore& store() { return *store_; }
  TempDir dir_;
  StoreLocation location_;
  fs::path path_;
  std::optional<AnnotationStore> store_;
};

INSTANTIATE_TEST_SUITE_P(Backends, StoreTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres), BackendName);

std::string QueryText(sqlite3* db, const char* sql) {
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK) << sql;
  std::string out;
  if (sqlite3_step(s) == SQLITE_ROW && sqlite3_column_text(s, 0)) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
  }
  sqlite3_finalize(s);
  return out;
}

TEST(StoreOpenTest, CreatesWithCurrentSchemaWalAndForeignKeys) {
  TempDir dir;
  auto store = AnnotationStore::Open(dir.path() / "a.hoidb", {.create = true});
  EXPECT_EQ(store.schema_version(), SchemaVersion());
  EXPECT_GE(SchemaVersion(), 2);
  EXPECT_EQ(QueryText(store.raw_handle(), "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(QueryText(store.raw_handle(), "PRAGMA foreign_keys"), "1");
  EXPECT_EQ(store.CountSamples(), 0);
  EXPECT_EQ(store.dataset_root(), "");
}

TEST(StoreOpenTest, MissingFileWithoutCreateNamesTheFile) {
  TempDir dir;
  const fs::path p = dir.path() / "nope.hoidb";
  try {
    AnnotationStore::Open(p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("no such file"));
  }
  EXPECT_FALSE(fs::exists(p));
}

TEST(StoreOpenTest, NotADatabaseIsRefused) {
  TempDir dir;
  const fs::path p = dir.path() / "garbage.hoidb";
  WriteFileAtomic(p, std::string(4096, 'x'));
  try {
    AnnotationStore::Open(p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("not a hoikit store"));
  }
}

TEST(StoreOpenTest, NewerSchemaIsRefused) {
  TempDir dir;
  const fs::path p = dir.path() / "new.hoidb";
  { AnnotationStore::Open(p, {.create = true}); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  try {
    AnnotationStore::Open(p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("schema version 99 is newer"));
  }
}

TEST(StoreOpenTest, OldVersionIsMigratedKeepingData) {
  TempDir dir;
  const fs::path p = dir.path() / "old.hoidb";
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(std::string(internal::kEmbeddedMigrations[0].name), "0001_init.sql");
  ASSERT_EQ(sqlite3_exec(db, internal::kEmbeddedMigrations[0].sql, nullptr, nullptr, nullptr), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(
          db,
          "PRAGMA user_version = 1;"
          "INSERT INTO samples(name, category, sample_id, created_at) VALUES ('c/x', 'c', 'x', 't');"
          "INSERT INTO sample_assets(sample_id, image_width, image_height, content_hash) "
          "VALUES (1, 10, 20, 'h');"
          "INSERT INTO runs(id, tool, config_json, version, started_at, status) "
          "VALUES ('r1', 'hoi-eval', '{}', '0.1', 't', 'ok');"
          "INSERT INTO metrics(run_id, sample_id, method, metric, value) VALUES ('r1', 1, 'coarse', 'co2', 0.25);",
          nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(db);

  auto store = AnnotationStore::Open(p);
  // Migration 7 rebuilt the metrics table keyed by run (WITHOUT ROWID), keeping the values.
  const auto kept = store.Metrics("r1");
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].sample, "c/x");
  EXPECT_DOUBLE_EQ(kept[0].value, 0.25);
  EXPECT_THAT(QueryText(store.raw_handle(), "SELECT sql FROM sqlite_master WHERE name = 'metrics'"),
              HasSubstr("WITHOUT ROWID"));
  EXPECT_EQ(QueryText(store.raw_handle(), "SELECT count(*) FROM sqlite_master WHERE name = 'metrics_sample'"), "0");
  EXPECT_EQ(store.schema_version(), SchemaVersion());
  EXPECT_EQ(store.CountSamples(), 1);
  EXPECT_EQ(store.GetAssets("c/x").image_height, 20);
  // Migration 2 added the index and the view.
  EXPECT_EQ(QueryText(store.raw_handle(), "SELECT name FROM sqlite_master WHERE name = 'decisions_sample_target'"),
            "decisions_sample_target");
  store.AddPose("c/x", "coarse", SomePose(0.1), Author::Annotator("ann"));
  store.AddPose("c/x", "coarse", SomePose(0.2), Author::Annotator("ann"));
  EXPECT_EQ(QueryText(store.raw_handle(), "SELECT count(*) FROM latest_poses"), "1");
  const auto log = store.AuditLog();
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.front().action, "migrate");
  EXPECT_EQ(log.front().details["from"], 1);
}

TEST(StoreOpenTest, ReadonlyRefusesWrites) {
  TempDir dir;
  const fs::path p = dir.path() / "ro.hoidb";
  { AnnotationStore::Open(p, {.create = true}).AddSample("c", "a", TinyAssets()); }
  auto ro = AnnotationStore::Open(p, {.readonly = true});
  EXPECT_EQ(ro.CountSamples(), 1);
  EXPECT_THROW(ro.AddSample("c", "b", TinyAssets()), Error);
}

TEST_P(StoreTest, SamplesAndFilters) {
  EXPECT_EQ(store().CountSamples(), 3);
  EXPECT_THROW(store().AddSample("cat", "s1", TinyAssets()), Error);
  EXPECT_THROW(store().AddSample("c/a", "s1", TinyAssets()), Error);
  const auto s = store().GetSample("cat/s2");
  EXPECT_EQ(s.category, "cat");
  EXPECT_EQ(s.sample_id, "s2");
  EXPECT_THROW(store().GetSample("cat/zz"), Error);
  const auto a = store().GetAssets("cat/s1");
  EXPECT_EQ(a.image, "cat/s1/image.jpg");
  EXPECT_EQ(a.camera["fx"], 1.0);
  ASSERT_TRUE(a.object_box.has_value());
  EXPECT_EQ((*a.object_box)[3], 4);
  EXPECT_FALSE(a.human_box.has_value());

  SampleFilter by_cat;
  by_cat.category = "cat";
  EXPECT_EQ(store().ListSamples(by_cat).size(), 2u);
  store().AddPose("dog/d1", kStageFine, SomePose(0.1), Author::Annotator("ann"));
  SampleFilter fine;
  fine.stage_present = kStageFine;
  const auto with_fine = store().ListSamples(fine);
  ASSERT_EQ(with_fine.size(), 1u);
  EXPECT_EQ(with_fine[0].name, "dog/d1");
  SampleFilter no_fine;
  no_fine.stage_absent = kStageFine;
  EXPECT_EQ(store().ListSamples(no_fine).size(), 2u);
  SampleFilter prefix;
  prefix.name_prefix = "cat/s";
  prefix.limit = 1;
  ASSERT_EQ(store().ListSamples(prefix).size(), 1u);
  EXPECT_EQ(store().ListSamples(prefix)[0].name, "cat/s1");
}

TEST_P(StoreTest, PassedFilteringNeedsBothLatestDecisionsToPass) {
  SampleFilter passed;
  passed.passed_filtering = true;
  EXPECT_TRUE(store().ListSamples(passed).empty());
  store().SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "ann");
  store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kPass, "ann");
  store().SetDecision("cat/s2", DecisionTarget::kObject, Decision::kPass, "ann");  // human undecided
  store().SetDecision("dog/d1", DecisionTarget::kHuman, Decision::kPass, "ann");
  store().SetDecision("dog/d1", DecisionTarget::kObject, Decision::kPass, "ann");
  store().SetDecision("dog/d1", DecisionTarget::kHuman, Decision::kDelete, "bob");  // latest: delete
  ASSERT_EQ(store().ListSamples(passed).size(), 1u);
  EXPECT_EQ(store().ListSamples(passed)[0].name, "cat/s1");
  // An undone (revoked) human pass no longer counts.
  ASSERT_TRUE(store().RevokeLastDecision("cat/s1", DecisionTarget::kHuman, "ann"));
  EXPECT_TRUE(store().ListSamples(passed).empty());
}

// The bulk "latest of every sample" reads return exactly what the per-sample calls return,
// revocations and later records included, and nothing for samples without such a record.
TEST_P(StoreTest, LatestOfEverySampleMatchesThePerSampleCalls) {
  store().SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "ann");
  store().SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kDelete, "bob");
  store().SetDecision("cat/s2", DecisionTarget::kHuman, Decision::kPass, "ann");
  store().SetDecision("cat/s2", DecisionTarget::kHuman, Decision::kDelete, "bob");
  ASSERT_TRUE(store().RevokeLastDecision("cat/s2", DecisionTarget::kHuman, "bob"));  // back to ann's pass
  store().SetDecision("dog/d1", DecisionTarget::kObject, Decision::kPass, "ann");
  const auto human = store().LatestDecisions(DecisionTarget::kHuman);
  ASSERT_EQ(human.size(), 2u);
  for (const char* n : {"cat/s1", "cat/s2"}) {
    const auto one = Present(store().LatestDecision(n, DecisionTarget::kHuman));
    EXPECT_EQ(human.at(n).id, one.id) << n;
    EXPECT_EQ(human.at(n).decision, one.decision) << n;
    EXPECT_EQ(human.at(n).annotator, one.annotator) << n;
  }
  EXPECT_EQ(human.at("cat/s1").decision, Decision::kDelete);
  EXPECT_EQ(human.at("cat/s2").decision, Decision::kPass);
  EXPECT_EQ(store().LatestDecisions(DecisionTarget::kObject).size(), 1u);

  store().AddPose("cat/s1", kStageFine, SomePose(0.1), Author::Annotator("ann"));
  store().AddPose("cat/s1", kStageFine, SomePose(0.2), Author::Annotator("bob"));
  store().AddPose("cat/s2", kStageCoarse, SomePose(0.3), Author::Annotator("ann"));
  const auto fine = store().LatestPosesOfStage(kStageFine);
  ASSERT_EQ(fine.size(), 1u);
  EXPECT_EQ(fine.at("cat/s1").id, Present(store().LatestPose("cat/s1", kStageFine)).id);
  EXPECT_EQ(fine.at("cat/s1").author.annotator, "bob");
  EXPECT_DOUBLE_EQ(fine.at("cat/s1").object_from_canonical.scale, 1.2);

  store().SetCannotAnnotate("cat/s2", "cut off", "ann");
  store().SetCannotAnnotate("dog/d1", "blurred", "ann");
  ASSERT_TRUE(store().ClearCannotAnnotate("dog/d1", "bob"));
  const auto flags = store().CurrentCannotAnnotateFlags();
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_EQ(flags.at("cat/s2").reason, "cut off");

  const auto versions = store().LatestMeshVersions();
  for (const auto& [name, v] : versions) EXPECT_EQ(v, LatestMeshVersion(store(), name)) << name;
}

// Undo revokes, never deletes: the history with revoked rows shows what was taken back, by
// whom, when and (RevokeDecisions) why; the plain history and the latest skip them.
TEST_P(StoreTest, DecisionHistoryWithRevokedShowsWhatAnUndoTookBack) {
  store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kPass, "ann");
  const std::int64_t deleted = store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kDelete, "bob");
  ASSERT_TRUE(store().RevokeLastDecision("cat/s1", DecisionTarget::kObject, "carl", deleted));
  store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kNeedsReconstruction, "ann");
  ASSERT_EQ(store().DecisionHistory("cat/s1", DecisionTarget::kObject).size(), 2u);
  const auto all = store().DecisionHistory("cat/s1", DecisionTarget::kObject, /*with_revoked=*/true);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[1].id, deleted);
  EXPECT_EQ(all[1].decision, Decision::kDelete);
  EXPECT_EQ(all[1].annotator, "bob");
  EXPECT_EQ(all[1].revoked_by, "carl");
  EXPECT_FALSE(all[1].revoked_at.empty());
  EXPECT_GE(all[1].revoked_at, all[1].created_at);
  EXPECT_EQ(all[1].revoke_reason, "");
  EXPECT_EQ(all[0].revoked_at, "");
  EXPECT_EQ(all[2].revoked_by, "");
  EXPECT_EQ(Present(store().LatestDecision("cat/s1", DecisionTarget::kObject)).decision,
            Decision::kNeedsReconstruction);
  // A revocation with a reason (a new reconstruction) carries it.
  EXPECT_EQ(store().RevokeDecisions("cat/s1", DecisionTarget::kObject, kReasonNewReconstruction, "dora"), 2);
  const auto after = store().DecisionHistory("cat/s1", DecisionTarget::kObject, true);
  ASSERT_EQ(after.size(), 3u);
  EXPECT_EQ(after[0].revoke_reason, kReasonNewReconstruction);
  EXPECT_EQ(after[0].revoked_by, "dora");
  EXPECT_EQ(after[1].revoked_by, "carl");  // the undo stays the undo
  EXPECT_TRUE(store().DecisionHistory("cat/s1", DecisionTarget::kObject).empty());
  EXPECT_EQ(store().AuditLog("cat/s1").back().action, "revoke_decisions");
}

// The queue's bulk reads of the mask and contact steps match the per-sample calls.
TEST_P(StoreTest, SamplesWithMaskAndAnnotatedContactsMatchThePerSampleCalls) {
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(48, 32, 1, 1, 10, 10), png));
  store().AddMaskVersion("cat/s1", "object", png, "alice");
  store().AddMaskVersion("cat/s2", "person", png, "alice");
  store().AddMaskVersion("dog/d1", "object", png, "alice");
  ASSERT_TRUE(store().RevokeLastMaskVersion("dog/d1", "object", "alice"));
  EXPECT_EQ(store().SamplesWithMask("object"), std::set<std::string>{"cat/s1"});
  EXPECT_EQ(store().SamplesWithMask("person"), std::set<std::string>{"cat/s2"});
  const std::string run = store().BeginRun("hoi-optimize", {}, "0.1.0");
  store().SetContactParts("cat/s1", {1, 2}, "v1", Author::Run(run));
  store().SetContactParts("cat/s2", {}, "v1", Author::Annotator("bob"));
  EXPECT_EQ(store().SamplesWithAnnotatedContacts(), std::set<std::string>{"cat/s2"});
  for (const char* n : {"cat/s1", "cat/s2", "dog/d1"}) {
    EXPECT_EQ(store().SamplesWithAnnotatedContacts().count(n) > 0, store().LatestAnnotatedContactParts(n).has_value())
        << n;
    EXPECT_EQ(store().SamplesWithMask("object").count(n) > 0, store().LatestMask(n, "object").has_value()) << n;
  }
}

// A model's part map is derived once and kept in the store by the model's fingerprint: another
// connection (another machine of the team) reads it; an older hoikit's folder cache is imported
// instead of derived; a kept map that is not the model's is derived again and replaced; a
// read-only store leaves the map in memory and says why. No audit row (derived data).
TEST_P(StoreTest, PartMapsOfAModelAreDerivedOnceAndKeptByFingerprint) {
  const body::SmplxModel model = body::SmplxModel::Load(fs::path(HOI_TESTDATA_DIR) / "smplx" / "model_stored.npz");
  const body::PartMap built = body::BuildPartMap(model);
  const std::size_t audit_rows = store().AuditLog().size();
  EXPECT_FALSE(StoredPartMap(store(), model.Fingerprint()).has_value());
  const ModelPartMap first = PartMapOfModel(store(), model, dir_.path() / "no_cache_here");
  EXPECT_EQ(first.source, ModelPartMap::Source::kDerived);
  EXPECT_TRUE(first.kept) << first.problem;
  EXPECT_EQ(first.map.part_of_vertex, built.part_of_vertex);
  EXPECT_EQ(store().AuditLog().size(), audit_rows);
  {
    auto other = AnnotationStore::Open(path_);
    const ModelPartMap again = PartMapOfModel(other, model, {});
    EXPECT_EQ(again.source, ModelPartMap::Source::kStore);
    EXPECT_EQ(again.map.version, built.version);
    EXPECT_EQ(again.map.part_of_vertex, built.part_of_vertex);
  }
  EXPECT_THAT(store().ContentDump(), HasSubstr("== part_maps\nfingerprint=" + model.Fingerprint()));

  // A row that is not this model's map (another version under its fingerprint): replaced.
  body::PartMap wrong = built;
  wrong.version = "hoikit-partmap/1:0123456789abcdef";
  PutPartMap(store(), model.Fingerprint(), wrong);
  EXPECT_EQ(Present(StoredPartMap(store(), model.Fingerprint())).version, wrong.version);
  EXPECT_EQ(PartMapOfModel(store(), model, {}).source, ModelPartMap::Source::kDerived);
  EXPECT_EQ(Present(StoredPartMap(store(), model.Fingerprint())).version, built.version);

  // Refused: a part id outside [0, 34), no fingerprint; nothing written.
  body::PartMap bad = built;
  bad.part_of_vertex[3] = 34;
  try {
    PutPartMap(store(), "other", bad);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("part id 34 at vertex 3"));
  }
  EXPECT_THROW(PutPartMap(store(), "", built), Error);
  EXPECT_FALSE(StoredPartMap(store(), "other").has_value());
}

TEST_P(StoreTest, AFolderCachedPartMapIsImportedOnceAndAReadOnlyStoreKeepsItInMemory) {
  const body::SmplxModel model = body::SmplxModel::Load(fs::path(HOI_TESTDATA_DIR) / "smplx" / "model_stored.npz");
  const fs::path folder = dir_.path() / "old_cache" / "part_maps";
  fs::create_directories(folder);
  const body::PartMap built = body::BuildPartMap(model);
  body::WritePartMap(folder / (model.Fingerprint() + ".json"), built);
  {
    auto readonly = AnnotationStore::Open(path_, {.readonly = true});
    const ModelPartMap m = PartMapOfModel(readonly, model, folder);
    EXPECT_EQ(m.source, ModelPartMap::Source::kFolderCache);
    EXPECT_FALSE(m.kept);
    EXPECT_FALSE(m.problem.empty());
    EXPECT_EQ(m.map.part_of_vertex, built.part_of_vertex);
  }
  EXPECT_FALSE(StoredPartMap(store(), model.Fingerprint()).has_value());
  const ModelPartMap imported = PartMapOfModel(store(), model, folder);
  EXPECT_EQ(imported.source, ModelPartMap::Source::kFolderCache);
  EXPECT_TRUE(imported.kept) << imported.problem;
  fs::remove_all(folder);
  EXPECT_EQ(PartMapOfModel(store(), model, folder).source, ModelPartMap::Source::kStore);
}

TEST_P(StoreTest, QueueScoresAreReplacedInPlaceWithoutAuditRows) {
  EXPECT_TRUE(store().QueueScores("align").empty());
  const std::size_t audit_before = store().AuditLog().size();
  store().PutQueueScores("align", {{"cat/s1", {"basis-a", 0.25, {}}}, {"dog/d1", {"basis-b", -1, {}}}});
  store().PutQueueScores("align", {{"cat/s1", {"basis-c", 0.75, {}}}});
  store().PutQueueScores("other", {{"cat/s1", {"x", 1, {}}}});
  const auto scores = store().QueueScores("align");
  ASSERT_EQ(scores.size(), 2u);
  EXPECT_EQ(scores.at("cat/s1").basis, "basis-c");
  EXPECT_DOUBLE_EQ(scores.at("cat/s1").value, 0.75);
  EXPECT_FALSE(scores.at("cat/s1").computed_at.empty());
  EXPECT_DOUBLE_EQ(scores.at("dog/d1").value, -1);
  EXPECT_EQ(store().QueueScores("other").size(), 1u);
  EXPECT_EQ(store().AuditLog().size(), audit_before);
  // A bad batch writes nothing of itself.
  EXPECT_THROW(store().PutQueueScores("align", {{"cat/s2", {"b", 0.5, {}}}, {"cat/none", {"b", 0.5, {}}}}), Error);
  EXPECT_THROW(store().PutQueueScores("align", {{"cat/s2", {"b", std::nan(""), {}}}}), Error);
  EXPECT_THROW(store().PutQueueScores("", {{"cat/s2", {"b", 0.5, {}}}}), Error);
  EXPECT_EQ(store().QueueScores("align").size(), 2u);
}

TEST_P(StoreTest, PosesAreAppendOnlyWithLatestPerStage) {
  EXPECT_FALSE(store().LatestPose("cat/s1", kStageCoarse).has_value());
  const std::string run = store().BeginRun("hoi-optimize", {{"iters", 160}}, "0.1.0");
  store().AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Annotator("alice"));
  store().AddPose("cat/s1", kStageFine, SomePose(0.2), Author::Annotator("bob"));
  store().AddPose("cat/s1", kStageCoarse, SomePose(0.3), Author::Run(run));
  const auto latest = store().LatestPose("cat/s1", kStageCoarse);
  ASSERT_TRUE(latest.has_value());
  EXPECT_TRUE(latest->object_from_canonical.rotation.isApprox(SomePose(0.3).rotation, 1e-15));
  EXPECT_DOUBLE_EQ(latest->object_from_canonical.scale, 1.3);
  EXPECT_DOUBLE_EQ(latest->object_from_canonical.translation.y(), 0.6);
  EXPECT_EQ(latest->author.run_id, run);
  EXPECT_EQ(latest->author.annotator, "");
  const auto history = store().PoseHistory("cat/s1", kStageCoarse);
  ASSERT_EQ(history.size(), 2u);
  EXPECT_EQ(history[0].author.annotator, "alice");
  EXPECT_LT(history[0].id, history[1].id);
  EXPECT_EQ(store().Stages("cat/s1"), (std::vector<std::string>{"coarse", "fine"}));
  EXPECT_EQ(store().LatestPoses("cat/s1").at("fine").author.annotator, "bob");
  EXPECT_THROW(store().LatestPose("cat/none", kStageCoarse), Error);
}

TEST_P(StoreTest, InvalidWritesLeaveTheStoreUnchanged) {
  const std::string before = store().ContentDump();
  geometry::Sim3 bad = SomePose(0.1);
  bad.scale = -1;
  EXPECT_THROW(store().AddPose("cat/s1", kStageCoarse, bad, Author::Annotator("a")), Error);
  bad = SomePose(0.1);
  bad.translation.x() = std::nan("");
  EXPECT_THROW(store().AddPose("cat/s1", kStageCoarse, bad, Author::Annotator("a")), Error);
  EXPECT_THROW(store().AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author{}), Error);
  EXPECT_THROW(store().AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Run("no-such-run")), Error);
  EXPECT_THROW(store().AddPose("nope/x", kStageCoarse, SomePose(0.1), Author::Annotator("a")), Error);
  EXPECT_THROW(store().SetContactParts("cat/s1", {3, 40}, "v1", Author::Annotator("a")), Error);
  EXPECT_THROW(store().AddMetric("r", "cat/s1", "m", "x", 1.0), Error);
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(StoreTest, WriteTransactionCommitsAllOrNothing) {
  const std::string before = store().ContentDump();
  EXPECT_THROW(store().WriteTransaction([&] {
    store().AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Annotator("a"));
    store().SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "a");
    throw Error("stop");
  }),
               Error);
  EXPECT_EQ(store().ContentDump(), before);
  store().WriteTransaction([&] {
    store().AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Annotator("a"));
    // A failing nested write rolls back only itself.
    EXPECT_THROW(store().AddPose("cat/s1", "", SomePose(0.1), Author::Annotator("a")), Error);
    store().SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "a");
  });
  EXPECT_EQ(store().PoseHistory("cat/s1", kStageCoarse).size(), 1u);
  EXPECT_TRUE(store().LatestDecision("cat/s1", DecisionTarget::kHuman).has_value());
}

TEST_P(StoreTest, AuditLogRecordsEveryChange) {
  const auto n0 = store().AuditLog().size();
  store().AddPose("cat/s1", kStageFine, SomePose(0.1), Author::Annotator("alice"));
  store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kDelete, "alice");
  const auto log = store().AuditLog("cat/s1");
  ASSERT_GE(log.size(), 3u);
  EXPECT_EQ(log[log.size() - 2].action, "add_pose");
  EXPECT_EQ(log[log.size() - 2].details["stage"], "fine");
  EXPECT_EQ(log.back().action, "set_decision");
  EXPECT_EQ(log.back().actor, "alice");
  EXPECT_EQ(log.back().sample, "cat/s1");
  EXPECT_EQ(log.back().details["decision"], "delete");
  // add_annotator (alice) + add_pose + set_decision.
  EXPECT_EQ(store().AuditLog().size(), n0 + 3);
}

TEST_P(StoreTest, DecisionsUndoAndStatus) {
  store().SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "alice");
  const std::int64_t alices =
      store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kNeedsReconstruction, "alice");
  store().SetDecision("cat/s1", DecisionTarget::kObject, Decision::kDelete, "bob");
  store().SetDecision("cat/s2", DecisionTarget::kObject, Decision::kPass, "bob");
  // alice's undo of her decision must not take back bob's later one.
  EXPECT_FALSE(store().RevokeLastDecision("cat/s1", DecisionTarget::kObject, "alice", alices));
  EXPECT_EQ(Present(store().LatestDecision("cat/s1", DecisionTarget::kObject)).decision, Decision::kDelete);
  EXPECT_EQ(Present(store().LatestDecision("cat/s1", DecisionTarget::kObject)).annotator, "bob");
  EXPECT_TRUE(store().RevokeLastDecision("cat/s1", DecisionTarget::kObject, "bob"));
  EXPECT_EQ(Present(store().LatestDecision("cat/s1", DecisionTarget::kObject)).decision,
            Decision::kNeedsReconstruction);
  EXPECT_EQ(store().DecisionHistory("cat/s1", DecisionTarget::kObject).size(), 1u);
  EXPECT_FALSE(store().RevokeLastDecision("dog/d1", DecisionTarget::kHuman, "bob"));

  SampleFilter f;
  f.decision_target = DecisionTarget::kObject;
  f.decision = Decision::kNeedsReconstruction;
  ASSERT_EQ(store().ListSamples(f).size(), 1u);
  SampleFilter undecided;
  undecided.undecided = true;
  ASSERT_EQ(store().ListSamples(undecided).size(), 1u);
  EXPECT_EQ(store().ListSamples(undecided)[0].name, "dog/d1");
  SampleFilter any_pass;
  any_pass.decision = Decision::kPass;
  EXPECT_EQ(store().ListSamples(any_pass).size(), 2u);

  store().SetDatasetRoot(dir_.path());
  testing::WriteTemplateLibrary(dir_.path());
  store().AssignTemplate("cat/s1", "templates/chair.obj", "alice");
  EXPECT_EQ(Present(store().LatestTemplate("cat/s1")).template_path, "templates/chair.obj");
  EXPECT_FALSE(store().LatestTemplate("cat/s2").has_value());

  store().AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Annotator("a"));
  store().AddPose("cat/s1", kStageCoarse, SomePose(0.2), Author::Annotator("a"));
  store().AddPose("cat/s2", kStageCoarse, SomePose(0.1), Author::Annotator("a"));
  const StoreStatus st = store().Status();
  EXPECT_EQ(st.samples, 3);
  EXPECT_EQ(st.samples_per_stage.at("coarse"), 2);
  EXPECT_EQ(st.poses_per_stage.at("coarse"), 3);
  EXPECT_EQ(st.decisions.at("human:pass"), 1);
  EXPECT_EQ(st.decisions.at("human:undecided"), 2);
  EXPECT_EQ(st.decisions.at("object:needs_reconstruction"), 1);
  EXPECT_EQ(st.decisions.at("object:pass"), 1);
  EXPECT_EQ(st.decisions.at("object:undecided"), 1);
  EXPECT_EQ(st.decisions.count("object:delete"), 0u);
  EXPECT_EQ(st.samples_per_category.at("cat"), 2);
  EXPECT_EQ(st.annotators, 3);
}

TEST_P(StoreTest, MaskVersionsAreNumberedAndSizeChecked) {
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(48, 32, 1, 1, 10, 10), png));
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "object", png, "alice"), 1);
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "object", png, "bob"), 2);
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "person", png, "bob"), 1);
  const auto latest = store().LatestMask("cat/s1", "object");
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->version, 2);
  EXPECT_EQ(latest->annotator, "bob");
  EXPECT_EQ(latest->png, png);
  EXPECT_EQ(store().MaskHistory("cat/s1", "object").size(), 2u);

  const std::string before = store().ContentDump();
  std::vector<std::uint8_t> wrong;
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(40, 32, 1, 1, 10, 10), wrong));
  try {
    store().AddMaskVersion("cat/s1", "object", wrong, "alice");
    FAIL() << "expected a size error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("40x32"));
    EXPECT_THAT(e.what(), HasSubstr("48x32"));
  }
  EXPECT_THROW(store().AddMaskVersion("cat/s1", "object", {1, 2, 3}, "alice"), Error);
  EXPECT_THROW(store().AddMaskVersion("cat/s1", "hand", png, "alice"), Error);
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(StoreTest, MaskCanvasBeyondThePhotoIsStoredWithItsOffsetAndChecked) {
  // A 48x32 photo; the canvas extends 6 px left, 4 px up and 10 px right of it.
  cv::Mat canvas = testing::RectMask(64, 36, 0, 0, 8, 8);  // a stroke entirely left/up of the photo
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", canvas, png));
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "object", png, "alice", -6, -4), 1);
  const auto latest = store().LatestMask("cat/s1", "object");
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->offset_x, -6);
  EXPECT_EQ(latest->offset_y, -4);

  const std::string before = store().ContentDump();
  // Does not cover the photo on the right (−6 + 50 < 48 is false: 44 < 48).
  std::vector<std::uint8_t> narrow;
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(50, 36, 1, 1, 4, 4), narrow));
  try {
    store().AddMaskVersion("cat/s1", "object", narrow, "alice", -6, -4);
    FAIL() << "expected a coverage error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not cover the 48x32 image"));
    EXPECT_THAT(e.what(), HasSubstr("offset (-6, -4)"));
  }
  EXPECT_THROW(store().AddMaskVersion("cat/s1", "object", png, "alice", 2, 0), Error);  // positive offset
  std::vector<std::uint8_t> huge;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(32 * 3 + 2, 48, CV_8UC1, cv::Scalar(0)), huge));
  EXPECT_THROW(store().AddMaskVersion("cat/s1", "object", huge, "alice", 0, -40), Error);  // > one image beyond
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(StoreTest, MaskVersionAndTemplateUndoRevokeTheLatest) {
  std::vector<std::uint8_t> v1, v2;
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(48, 32, 1, 1, 10, 10), v1));
  ASSERT_TRUE(cv::imencode(".png", testing::RectMask(48, 32, 5, 5, 20, 20), v2));
  EXPECT_FALSE(store().RevokeLastMaskVersion("cat/s1", "object", "alice"));
  store().AddMaskVersion("cat/s1", "object", v1, "alice");
  store().AddMaskVersion("cat/s1", "object", v2, "alice");
  store().AddMaskVersion("cat/s1", "person", v2, "alice");
  EXPECT_TRUE(store().RevokeLastMaskVersion("cat/s1", "object", "bob"));
  EXPECT_EQ(Present(store().LatestMask("cat/s1", "object")).png, v1);
  EXPECT_EQ(Present(store().LatestMask("cat/s1", "person")).png, v2);  // other kind untouched
  EXPECT_EQ(store().MaskHistory("cat/s1", "object").size(), 1u);
  // Version numbers are never reused.
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "object", v2, "alice"), 3);
  EXPECT_TRUE(store().RevokeLastMaskVersion("cat/s1", "object", "bob"));
  EXPECT_TRUE(store().RevokeLastMaskVersion("cat/s1", "object", "bob"));
  EXPECT_FALSE(store().LatestMask("cat/s1", "object").has_value());
  EXPECT_FALSE(store().RevokeLastMaskVersion("cat/s1", "object", "bob"));
  EXPECT_THROW(store().RevokeLastMaskVersion("cat/s1", "hand", "bob"), Error);

  // An undo of version 4 while bob's version 5 is the latest does nothing.
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "object", v1, "alice"), 4);
  EXPECT_EQ(store().AddMaskVersion("cat/s1", "object", v2, "bob"), 5);
  EXPECT_FALSE(store().RevokeLastMaskVersion("cat/s1", "object", "alice", 4));
  EXPECT_EQ(Present(store().LatestMask("cat/s1", "object")).version, 5);
  EXPECT_TRUE(store().RevokeLastMaskVersion("cat/s1", "object", "bob", 5));
  EXPECT_EQ(Present(store().LatestMask("cat/s1", "object")).version, 4);

  EXPECT_FALSE(store().RevokeLastTemplate("cat/s1", "alice"));
  store().SetDatasetRoot(dir_.path());
  testing::WriteTemplateLibrary(dir_.path());
  const std::int64_t ta = store().AssignTemplate("cat/s1", "templates/cat/a.obj", "alice");
  store().AssignTemplate("cat/s1", "templates/cat/b.obj", "alice");
  EXPECT_FALSE(store().RevokeLastTemplate("cat/s1", "alice", ta));  // b is the latest
  EXPECT_EQ(Present(store().LatestTemplate("cat/s1")).template_path, "templates/cat/b.obj");
  EXPECT_TRUE(store().RevokeLastTemplate("cat/s1", "alice"));
  EXPECT_EQ(Present(store().LatestTemplate("cat/s1")).template_path, "templates/cat/a.obj");
  EXPECT_TRUE(store().RevokeLastTemplate("cat/s1", "alice"));
  EXPECT_FALSE(store().LatestTemplate("cat/s1").has_value());
  int revokes = 0;
  for (const auto& e : store().AuditLog("cat/s1")) {
    revokes += e.action == "revoke_mask_version" || e.action == "revoke_template";
  }
  EXPECT_EQ(revokes, 6);
}

TEST_P(StoreTest, CannotAnnotateFlagNeedsAReasonAndFiltersTheQueue) {
  EXPECT_FALSE(store().CannotAnnotate("cat/s1").has_value());
  const std::string before = store().ContentDump();
  EXPECT_THROW(store().SetCannotAnnotate("cat/s1", "  ", "alice"), Error);
  EXPECT_EQ(store().ContentDump(), before);

  store().SetCannotAnnotate("cat/s1", "object mesh unusable", "alice");
  store().SetCannotAnnotate("cat/s1", "object is occluded everywhere", "bob");  // replaces
  const auto flag = store().CannotAnnotate("cat/s1");
  ASSERT_TRUE(flag.has_value());
  EXPECT_EQ(flag->reason, "object is occluded everywhere");
  EXPECT_EQ(flag->annotator, "bob");
  EXPECT_EQ(store().Status().samples_cannot_annotate, 1);

  SampleFilter flagged;
  flagged.cannot_annotate = true;
  SampleFilter unflagged;
  unflagged.cannot_annotate = false;
  ASSERT_EQ(store().ListSamples(flagged).size(), 1u);
  EXPECT_EQ(store().ListSamples(flagged)[0].name, "cat/s1");
  EXPECT_EQ(store().ListSamples(unflagged).size(), 2u);

  EXPECT_TRUE(store().ClearCannotAnnotate("cat/s1", "carol"));
  EXPECT_FALSE(store().CannotAnnotate("cat/s1").has_value());
  EXPECT_FALSE(store().ClearCannotAnnotate("cat/s1", "carol"));
  EXPECT_EQ(store().ListSamples(unflagged).size(), 3u);
  EXPECT_EQ(store().Status().samples_cannot_annotate, 0);
}

TEST_P(StoreTest, ContactsAndTriplets) {
  store().SetContactParts("cat/s1", {12, 3, 3, 7}, "hoikit-partmap/1:test", Author::Annotator("alice"));
  auto c = store().LatestContactParts("cat/s1");
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->part_ids, (std::vector<int>{3, 7, 12}));
  EXPECT_EQ(c->part_map_version, "hoikit-partmap/1:test");
  store().SetContactParts("cat/s1", {}, "hoikit-partmap/1:test", Author::Annotator("bob"));
  EXPECT_TRUE(Present(store().LatestContactParts("cat/s1")).part_ids.empty());
  EXPECT_EQ(store().ContactHistory("cat/s1").size(), 2u);
  EXPECT_FALSE(store().LatestContactParts("cat/s2").has_value());
  // A run's predicted parts become the latest, but never the annotated reference.
  store().SetContactParts("cat/s1", {5, 6}, "hoikit-partmap/1:test", Author::Annotator("carol"));
  const std::string run = store().BeginRun("hoi-optimize", {{"preset", "full"}}, "0.1.0");
  store().SetContactParts("cat/s1", {20}, "hoikit-partmap/1:test", Author::Run(run));
  EXPECT_EQ(Present(store().LatestContactParts("cat/s1")).part_ids, (std::vector<int>{20}));
  ASSERT_TRUE(store().LatestAnnotatedContactParts("cat/s1").has_value());
  EXPECT_EQ(Present(store().LatestAnnotatedContactParts("cat/s1")).part_ids, (std::vector<int>{5, 6}));
  EXPECT_EQ(Present(store().LatestAnnotatedContactParts("cat/s1")).author.annotator, "carol");
  EXPECT_FALSE(store().LatestAnnotatedContactParts("cat/s2").has_value());

  EXPECT_TRUE(store().AddTriplet("cat/s1", "ride", "bicycle", "alice"));
  EXPECT_FALSE(store().AddTriplet("cat/s1", "ride", "bicycle", "bob"));
  EXPECT_TRUE(store().AddTriplet("cat/s1", "hold", "bicycle", "bob"));
  const auto t = store().Triplets("cat/s1");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].verb, "hold");
  EXPECT_TRUE(store().RemoveTriplet("cat/s1", "hold", "bicycle", "bob"));
  EXPECT_FALSE(store().RemoveTriplet("cat/s1", "hold", "bicycle", "bob"));
  EXPECT_EQ(store().Triplets("cat/s1").size(), 1u);
}

TEST_P(StoreTest, LeasesKeepOthersOffUntilExpiry) {
  using std::chrono::milliseconds;
  EXPECT_TRUE(store().TryClaim("cat/s1", "filter", "alice", milliseconds(60000)));
  EXPECT_FALSE(store().TryClaim("cat/s1", "filter", "bob", milliseconds(60000)));
  EXPECT_TRUE(store().TryClaim("cat/s1", "align", "bob", milliseconds(60000)));     // other task
  EXPECT_TRUE(store().TryClaim("cat/s1", "filter", "alice", milliseconds(60000)));  // holder re-claims
  EXPECT_EQ(Present(store().ActiveLease("cat/s1", "filter")).annotator, "alice");
  EXPECT_FALSE(store().Renew("cat/s1", "filter", "bob", milliseconds(1000)));
  EXPECT_TRUE(store().Renew("cat/s1", "filter", "alice", milliseconds(30)));
  std::this_thread::sleep_for(milliseconds(60));
  EXPECT_FALSE(store().ActiveLease("cat/s1", "filter").has_value());
  EXPECT_FALSE(store().Renew("cat/s1", "filter", "alice", milliseconds(1000)));   // expired
  EXPECT_TRUE(store().TryClaim("cat/s1", "filter", "bob", milliseconds(60000)));  // reclaim expired
  EXPECT_EQ(Present(store().ActiveLease("cat/s1", "filter")).annotator, "bob");
  EXPECT_FALSE(store().Release("cat/s1", "filter", "alice"));
  EXPECT_TRUE(store().Release("cat/s1", "filter", "bob"));
  EXPECT_FALSE(store().ActiveLease("cat/s1", "filter").has_value());

  // Queue: each annotator gets a different sample.
  const auto a = store().ClaimNext("filter", "alice", milliseconds(60000));
  const auto b = store().ClaimNext("filter", "bob", milliseconds(60000));
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->name, "cat/s1");
  EXPECT_EQ(b->name, "cat/s2");
  EXPECT_EQ(store().Status().active_leases, 3);  // + bob's align lease
  EXPECT_THROW(store().TryClaim("cat/s1", "filter", "x", milliseconds(0)), Error);
}

TEST_P(StoreTest, StatusCountsRunsPerToolAndVersion) {
  EXPECT_TRUE(store().Status().runs_per_version.empty());
  store().BeginRun("hoi-eval", {{"a", 1}}, "0.1.0 (git abc1234)");
  store().BeginRun("hoi-eval", {{"a", 2}}, "0.1.0 (git abc1234)");
  const std::string last = store().BeginRun("hoi-eval", {{"a", 3}}, "0.2.0");
  store().BeginRun("hoi-coarse", {{"a", 4}}, Version());
  const StoreStatus st = store().Status();
  EXPECT_EQ(st.runs, 4);
  ASSERT_EQ(st.runs_per_version.size(), 3u);  // sorted by tool, then version
  EXPECT_EQ(st.runs_per_version[0].tool, "hoi-coarse");
  EXPECT_EQ(st.runs_per_version[0].version, Version());
  EXPECT_EQ(st.runs_per_version[1].tool, "hoi-eval");
  EXPECT_EQ(st.runs_per_version[1].version, "0.1.0 (git abc1234)");
  EXPECT_EQ(st.runs_per_version[1].runs, 2);
  EXPECT_EQ(st.runs_per_version[2].version, "0.2.0");
  EXPECT_EQ(st.runs_per_version[2].runs, 1);
  EXPECT_EQ(st.runs_per_version[2].last_started_at, store().GetRun(last)->started_at);
  const nlohmann::json j = StatusToJson(st);
  EXPECT_EQ(j["runs_per_version"][1]["runs"], 2);
  EXPECT_EQ(j["runs_per_version"][0]["version"], Version());
}

TEST_P(StoreTest, RunsAndMetrics) {
  const std::string run = store().BeginRun("hoi-eval", {{"squash", "sigmoid"}}, "0.1.0");
  EXPECT_EQ(Present(store().GetRun(run)).status, "running");
  store().AddMetric(run, "cat/s1", "coarse", "co2", 0.25);
  store().AddMetric(run, "cat/s1", "coarse", "co2", 0.5);  // replaces
  store().AddMetric(run, "cat/s2", "optimized", "chamfer_cm", 1.5);
  EXPECT_THROW(store().AddMetric(run, "cat/s2", "optimized", "chamfer_cm", std::nan("")), Error);
  store().FinishRun(run, "ok");
  const auto r = store().GetRun(run);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status, "ok");
  EXPECT_FALSE(r->finished_at.empty());
  EXPECT_EQ(r->config["squash"], "sigmoid");
  const auto m = store().Metrics(run);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].sample, "cat/s1");
  EXPECT_DOUBLE_EQ(m[0].value, 0.5);
  EXPECT_THROW(store().FinishRun("nope"), Error);
  EXPECT_EQ(store().Runs().size(), 1u);
}

TEST_P(StoreTest, AddMetricsBatchesWithOneAuditRowAndChecksEverythingFirst) {
  const std::string run = store().BeginRun("hoi-eval", {}, "0.1.0");
  // 2,400 values in transactions of 1,000: three bounded transactions.
  std::vector<MetricValue> values;
  for (const char* sample : {"cat/s1", "cat/s2"})
    for (const char* method : {"coarse", "optimized"})
      for (int k = 0; k < 600; ++k) values.push_back({run, sample, method, fmt::format("m{:05d}", k), 0.5 * k});
  const std::size_t audit_before = store().AuditLog().size();
  store().AddMetrics(run, values, 1000);
  const auto stored = store().Metrics(run);
  ASSERT_EQ(stored.size(), values.size());
  EXPECT_EQ(stored[600 + 7].method, "optimized");  // ordered by sample, method, metric
  EXPECT_EQ(stored[600 + 7].metric, "m00007");
  EXPECT_DOUBLE_EQ(stored[600 + 7].value, 3.5);
  EXPECT_EQ(stored[1200 + 599].sample, "cat/s2");
  EXPECT_DOUBLE_EQ(stored[1200 + 599].value, 299.5);
  const auto audit = store().AuditLog();
  ASSERT_EQ(audit.size(), audit_before + 1);  // one row for the whole batch, not one per value
  EXPECT_EQ(audit.back().action, "record_metrics");
  EXPECT_EQ(audit.back().actor, "run:" + run);
  EXPECT_EQ(audit.back().details["values"], 2400);
  EXPECT_EQ(audit.back().details["samples"], 2);
  EXPECT_EQ(audit.back().details["transactions"], 3);
  EXPECT_EQ(audit.back().details["methods"], nlohmann::json({"coarse", "optimized"}));

  // A bad value anywhere (here the last) or an unknown sample: nothing is written at all.
  const std::string run2 = store().BeginRun("hoi-eval", {}, "0.1.0");
  const std::string before = store().ContentDump();
  auto bad = values;
  for (auto& v : bad) v.run_id = run2;
  bad.back().value = std::nan("");
  EXPECT_THROW(store().AddMetrics(run2, bad, 1000), Error);
  bad.back().value = 1;
  bad.back().sample = "cat/nope";
  try {
    store().AddMetrics(run2, bad, 1000);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("unknown sample 'cat/nope'"));
  }
  bad.back().sample = "cat/s1";
  EXPECT_THROW(store().AddMetrics(run, bad), Error);  // values of run2 given for run
  EXPECT_EQ(store().ContentDump(), before);
}

TEST_P(StoreTest, LockedDatabaseGivesAClearErrorAndLosesNothing) {
  auto other = AnnotationStore::Open(path_, {.busy_timeout_ms = 50});
  const std::string before = store().ContentDump();
  // The first connection holds a write transaction while the second one tries to write.
  store().WriteTransaction([&] {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      other.AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Annotator("a"));
      FAIL() << "expected a lock error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(GetParam() == Backend::kSqlite ? "database is locked" : "lock timeout"));
      EXPECT_THAT(e.what(), HasSubstr("another connection holds a write transaction longer than the busy timeout"));
      EXPECT_THAT(e.what(), HasSubstr(GetParam() == Backend::kSqlite ? path_.filename().string()
                                                                     : std::string("postgresql:///")));
    }
    EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(40));  // waited for the timeout
  });
  EXPECT_EQ(store().ContentDump(), before);
  EXPECT_EQ(other.ContentDump(), before);
  // Once released, the write goes through.
  other.AddPose("cat/s1", kStageCoarse, SomePose(0.1), Author::Annotator("a"));
  EXPECT_EQ(store().PoseHistory("cat/s1", kStageCoarse).size(), 1u);
}

TEST_P(StoreTest, TwoProcessesWritingAtOnceLoseNothing) {
  constexpr int kPerChild = 150;
  store_.reset();  // no connection across fork()
  InChildren(2, [&](int c) {
    auto s = AnnotationStore::Open(path_, {.busy_timeout_ms = 20000});
    for (int i = 0; i < kPerChild; ++i) {
      s.AddPose(c == 0 ? "cat/s1" : "cat/s2", kStageOptimized, SomePose(0.001 * i),
                Author::Annotator(fmt::format("worker{}", c)));
      if (i % 10 == 0) s.SetDecision("dog/d1", DecisionTarget::kHuman, Decision::kPass, fmt::format("worker{}", c));
    }
  });
  auto s = AnnotationStore::Open(path_);
  EXPECT_EQ(s.PoseHistory("cat/s1", kStageOptimized).size(), static_cast<size_t>(kPerChild));
  EXPECT_EQ(s.PoseHistory("cat/s2", kStageOptimized).size(), static_cast<size_t>(kPerChild));
  EXPECT_EQ(s.DecisionHistory("dog/d1", DecisionTarget::kHuman).size(), 2u * (kPerChild / 10));
  EXPECT_EQ(s.Status().poses_per_stage.at("optimized"), 2 * kPerChild);
}

TEST_P(StoreTest, TwoThreadsWithOwnConnections) {
  auto work = [&](int c) {
    auto s = AnnotationStore::Open(path_, {.busy_timeout_ms = 20000});
    for (int i = 0; i < 100; ++i) s.AddPose("cat/s1", kStageBlender, SomePose(0.001 * i), Author::Annotator("t"));
  };
  std::thread a(work, 0), b(work, 1);
  a.join();
  b.join();
  EXPECT_EQ(store().PoseHistory("cat/s1", kStageBlender).size(), 200u);
}

TEST(StoreSim3JsonTest, RoundTripAndErrors) {
  const geometry::Sim3 p = SomePose(0.3);
  const auto j = Sim3ToJson(p);
  const auto q = Sim3FromJson(j, "x");
  EXPECT_TRUE(q.rotation.isApprox(p.rotation, 1e-15));
  EXPECT_DOUBLE_EQ(q.scale, p.scale);
  EXPECT_DOUBLE_EQ(q.translation.z(), 3.0);
  auto bad = j;
  bad["s"] = -2.0;
  EXPECT_THROW(Sim3FromJson(bad, "x"), Error);
  bad = j;
  bad["R"][0] = {1, 0};
  EXPECT_THAT([&] { Sim3FromJson(bad, "pose.json"); }, ::testing::ThrowsMessage<Error>(HasSubstr("pose.json")));
}

TEST(StoreEnumsTest, ParseAndPrint) {
  EXPECT_EQ(ParseDecision("needs_reconstruction"), Decision::kNeedsReconstruction);
  EXPECT_EQ(ToString(Decision::kDelete), "delete");
  EXPECT_EQ(ParseDecisionTarget("object"), DecisionTarget::kObject);
  EXPECT_THROW(ParseDecision("maybe"), Error);
  EXPECT_EQ(Author::Annotator("a").ToString(), "a");
  EXPECT_EQ((Author{"a", "r1"}.ToString()), "a (run:r1)");
}

}  // namespace
}  // namespace hoi::store
