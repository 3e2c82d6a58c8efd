// A store made at an older schema version migrates to the current one with its data, on both
// backends: the old store is built here from the same numbered migrations (translated for
// PostgreSQL as the store translates them) up to that version only.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <tuple>

#include "../src/db.h"
#include "fake_dataset.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/embedded_migrations.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

// One sample with assets, an annotator's coarse pose, a run with a metric value, all written
// with the columns of schema version 1 (every later version keeps them).
constexpr const char* kOldRecords =
    "INSERT INTO annotators(name, created_at) VALUES ('ann', '2024-01-01T00:00:00Z');"
    "INSERT INTO samples(name, category, sample_id, created_at) VALUES ('c/x', 'c', 'x', '2024-01-01T00:00:00Z');"
    "INSERT INTO sample_assets(sample_id, image_width, image_height, content_hash) "
    "  SELECT id, 10, 20, 'h' FROM samples WHERE name = 'c/x';"
    "INSERT INTO runs(id, tool, config_json, version, started_at, status) "
    "  VALUES ('r1', 'hoi-eval', '{}', '0.1', '2024-01-01T00:00:00Z', 'ok');"
    "INSERT INTO metrics(run_id, sample_id, method, metric, value) "
    "  SELECT 'r1', id, 'coarse', 'co2', 0.25 FROM samples WHERE name = 'c/x';"
    "INSERT INTO object_poses(sample_id, stage, r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz, scale, "
    "                         annotator_id, created_at) "
    "  SELECT s.id, 'coarse', 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5, -0.25, 2, 1.5, a.id, '2024-01-02T00:00:00Z' "
    "  FROM samples s, annotators a WHERE s.name = 'c/x' AND a.name = 'ann'";

// The store's tables and each one's columns, sorted (what a migrated store and a new one must
// share).
std::map<std::string, std::vector<std::string>> Columns(const AnnotationStore& store) {
  internal::Connection& c = store.connection();
  std::map<std::string, std::vector<std::string>> out;
  for (const std::string& table : c.Tables()) {
    internal::Stmt s(c, "SELECT * FROM \"" + table + "\" WHERE 1 = 0");
    s.Step();
    auto& cols = out[table];
    for (int i = 0; i < s.ColumnCount(); ++i) cols.push_back(s.ColumnName(i));
    std::sort(cols.begin(), cols.end());
  }
  return out;
}

class MigrationTest : public ::testing::TestWithParam<std::tuple<Backend, int>> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(backend());
    old_ = StoreLocation(backend(), dir_.path(), "old.hoidb");
    fresh_ = StoreLocation(backend(), dir_.path(), "fresh.hoidb");
  }
  Backend backend() const { return std::get<0>(GetParam()); }
  int from() const { return std::get<1>(GetParam()); }

  // The old store: migrations 1 … from() in one transaction, then kOldRecords.
  void MakeOldStore() {
    const internal::ConnectOptions create{.create = true};
    auto c = backend() == Backend::kSqlite ? internal::OpenSqlite(old_.path(), create)
                                           : internal::OpenPostgres(old_.location(), create);
    c->Begin(true);
    for (const auto& m : internal::kEmbeddedMigrations) {
      if (m.version <= from()) c->ExecScript(c->TranslateMigration(m.sql));
    }
    c->SetSchemaVersion(from());
    c->ExecScript(kOldRecords);
    c->Commit();
  }

  testing::TempDir dir_;
  StoreLocation old_, fresh_;
};

std::string MigrationName(const ::testing::TestParamInfo<std::tuple<Backend, int>>& info) {
  return fmt::format("{}_from_{}", std::get<0>(info.param) == Backend::kSqlite ? "sqlite" : "postgres",
                     std::get<1>(info.param));
}

INSTANTIATE_TEST_SUITE_P(Backends, MigrationTest,
                         ::testing::Combine(::testing::Values(Backend::kSqlite, Backend::kPostgres),
                                            ::testing::Values(1, 7)),
                         MigrationName);

TEST_P(MigrationTest, OldSchemaMigratesToTheCurrentOneKeepingItsData) {
  ASSERT_LT(from(), SchemaVersion());
  MakeOldStore();
  auto store = AnnotationStore::Open(old_.path());
  EXPECT_EQ(store.schema_version(), SchemaVersion());
  // The same tables and columns as a store made at the current version.
  EXPECT_EQ(Columns(store), Columns(AnnotationStore::Open(fresh_.path(), {.create = true})));

  // The records, as they were.
  ASSERT_EQ(store.CountSamples(), 1);
  EXPECT_EQ(store.GetAssets("c/x").image_height, 20);
  const auto metrics = store.Metrics("r1");
  ASSERT_EQ(metrics.size(), 1u);
  EXPECT_EQ(metrics[0].sample, "c/x");
  EXPECT_DOUBLE_EQ(metrics[0].value, 0.25);
  const auto poses = store.PoseHistory("c/x", "coarse");
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_EQ(poses[0].author.annotator, "ann");
  EXPECT_EQ(poses[0].created_at, "2024-01-02T00:00:00Z");
  EXPECT_EQ(poses[0].mesh_version, 1);  // migration 4's default for the poses before it
  EXPECT_DOUBLE_EQ(poses[0].object_from_canonical.scale, 1.5);
  EXPECT_DOUBLE_EQ(poses[0].object_from_canonical.translation.y(), -0.25);

  // The migration is audited once, from the old version.
  int migrations = 0;
  for (const AuditEntry& e : store.AuditLog()) {
    if (e.action != "migrate") continue;
    ++migrations;
    EXPECT_EQ(e.details["from"], from());
    EXPECT_EQ(e.details["to"], SchemaVersion());
  }
  EXPECT_EQ(migrations, 1);

  // The migrated store takes new records next to the old (ids continue after the old rows).
  const std::int64_t id = store.AddPose("c/x", "coarse", geometry::Sim3::Identity(), Author::Annotator("ann"));
  EXPECT_GT(id, poses[0].id);
  EXPECT_EQ(store.LatestPose("c/x", "coarse")->id, id);
  store.SetDecision("c/x", DecisionTarget::kHuman, Decision::kPass, "ann");
  EXPECT_EQ(store.Status().decisions.at("human:pass"), 1);

  // Opening again migrates nothing more.
  auto again = AnnotationStore::Open(old_.path());
  int after = 0;
  for (const AuditEntry& e : again.AuditLog()) after += e.action == "migrate" ? 1 : 0;
  EXPECT_EQ(after, 1);
  EXPECT_EQ(again.PoseHistory("c/x", "coarse").size(), 2u);
}

}  // namespace
}  // namespace hoi::store
