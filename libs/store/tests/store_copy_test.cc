#include "hoi/store/store_copy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/store/stage_predictions.h"
#include "hoi/testing/present.h"
#include "rich_store.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using hoi::testing::Present;
using ::testing::HasSubstr;

class StoreCopyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    HOI_SKIP_WITHOUT_POSTGRES();
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
  }
  void TearDown() override { unsetenv("HOI_BLOB_CACHE"); }
  testing::TempDir dir_;
};

TEST_F(StoreCopyTest, SqliteToPostgresToSqliteKeepsEveryRecord) {
  auto a = AnnotationStore::Open(dir_.path() / "a.hoidb", {.create = true});
  testing::FillRichStore(a, dir_.path() / "data");
  StoreLocation pg(Backend::kPostgres, dir_.path());
  auto p = AnnotationStore::Open(pg.path(), {.create = true});
  const CopyReport to_pg = CopyStore(a, p);
  EXPECT_EQ(to_pg.rows.at("samples"), 2);
  EXPECT_EQ(to_pg.rows.at("decisions"), 3);
  EXPECT_GT(to_pg.rows.at("blobs"), 10);
  EXPECT_GT(to_pg.rows.at("audit_log"), 20);
  auto b = AnnotationStore::Open(dir_.path() / "b.hoidb", {.create = true});
  const CopyReport back = CopyStore(p, b);
  EXPECT_EQ(back.total, to_pg.total);

  const std::string dump = a.ContentDump();
  EXPECT_THAT(dump, HasSubstr("revoked_at="));
  EXPECT_EQ(b.ContentDump(), dump);
  EXPECT_EQ(p.ContentDump(), dump);  // the dump is canonical across backends
  // What the tools read is the same, down to the bits of the numbers and the kept files.
  EXPECT_EQ(p.LatestPose("chair/s00", "fine")->object_from_canonical.translation,
            a.LatestPose("chair/s00", "fine")->object_from_canonical.translation);
  EXPECT_EQ(p.Metrics(a.Runs()[0].id)[1].value, 0.1 + 0.2);
  EXPECT_EQ(p.ReadSampleFile("chair/s00/image.jpg"), a.ReadSampleFile("chair/s00/image.jpg"));
  EXPECT_EQ(p.LatestMask("chair/s00", "object")->png, a.LatestMask("chair/s00", "object")->png);
  EXPECT_EQ(p.ObjectMeshText("chair/s01", 2), a.ObjectMeshText("chair/s01", 2));
  EXPECT_TRUE(p.VerifyFiles().empty());
  EXPECT_THAT(dump, HasSubstr("== stage_predictions\n"));
  const StagePrediction kept = Present(LatestStagePrediction(p, "chair/s01", "phosa"));
  EXPECT_EQ(kept.smplx, Present(LatestStagePrediction(a, "chair/s01", "phosa")).smplx);
  EXPECT_EQ(kept.smplx->at("shape")[0].get<double>(), -1.0 / 3);
  EXPECT_EQ(kept.contact_vertices, (std::vector<int>{1, 2}));
  EXPECT_EQ(to_pg.rows.at("part_maps"), 1);
  EXPECT_EQ(hoi::testing::Present(StoredPartMap(p, "feedface")).part_of_vertex, testing::RichPartMap().part_of_vertex);
  EXPECT_EQ(hoi::testing::Present(StoredPartMap(b, "feedface")).version, "hoikit-partmap/1:feedface");
  // New rows continue after the copied ids on both backends.
  const std::int64_t next_a = a.AddPose("chair/s01", "fine", geometry::Sim3::Identity(), Author::Annotator("c"));
  const std::int64_t next_p = p.AddPose("chair/s01", "fine", geometry::Sim3::Identity(), Author::Annotator("c"));
  EXPECT_EQ(next_p, next_a);
}

TEST_F(StoreCopyTest, NonEmptyDestinationIsRefusedAndLeftUnchanged) {
  auto a = AnnotationStore::Open(dir_.path() / "a.hoidb", {.create = true});
  testing::FillRichStore(a, dir_.path() / "data");
  StoreLocation pg(Backend::kPostgres, dir_.path());
  auto p = AnnotationStore::Open(pg.path(), {.create = true});
  p.EnsureAnnotator("someone");
  const std::string before = p.ContentDump();
  try {
    CopyStore(a, p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("the destination is not empty (1 rows in annotators)"));
    EXPECT_THAT(e.what(), HasSubstr("a.hoidb → postgresql:///"));
  }
  EXPECT_EQ(p.ContentDump(), before);
  EXPECT_THROW(CopyStore(a, a), Error);
}

}  // namespace
}  // namespace hoi::store
