#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <tuple>
#include <vector>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/store/store_copy.h"
#include "hoi/store/team.h"
#include "rich_store.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;

// Two shard stores copied from one base store grow apart and are merged back into the base
// (an SQLite file or a PostgreSQL database).
class StoreMergeTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
    auto seed = AnnotationStore::Open(dir_.path() / "seed.hoidb", {.create = true});
    testing::FillRichStore(seed, dir_.path() / "data");
    location_ = StoreLocation(GetParam(), dir_.path(), "base.hoidb");
    base_.emplace(AnnotationStore::Open(location_.path(), {.create = true}));
    CopyStore(seed, *base_);
    for (const char* name : {"shard0.hoidb", "shard1.hoidb"}) {
      shards_.push_back(AnnotationStore::Open(dir_.path() / name, {.create = true}));
      CopyStore(*base_, shards_.back());
    }
  }
  void TearDown() override { unsetenv("HOI_BLOB_CACHE"); }
  std::vector<std::uint8_t> Mask(int x0) {
    std::vector<std::uint8_t> png;
    cv::imencode(".png", testing::RectMask(testing::kWidth, testing::kHeight, x0, 4, 20, 30), png);
    return png;
  }
  testing::TempDir dir_;
  StoreLocation location_;
  std::optional<AnnotationStore> base_;
  std::vector<AnnotationStore> shards_;
};

INSTANTIATE_TEST_SUITE_P(Backends, StoreMergeTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         BackendName);

TEST_P(StoreMergeTest, ShardsMergeByWhatRowsAreIdempotentlyAndReportConflicts) {
  AnnotationStore& s0 = shards_[0];
  AnnotationStore& s1 = shards_[1];
  const std::string r0 = s0.BeginRun("hoi-optimize", {{"shard", "0/2"}}, "t");
  s0.AddPose("chair/s00", kStageOptimized, geometry::Sim3::Identity(), Author::Run(r0));
  s0.AddMetrics(r0, {{r0, "chair/s00", "optimized", "iou", 0.75}});
  s0.FinishRun(r0);
  ASSERT_TRUE(s0.RevokeLastDecision("chair/s01", DecisionTarget::kObject, "bob"));  // an undo
  s0.AddMaskVersion("chair/s00", "object", Mask(5), "ann");
  const std::string r1 = s1.BeginRun("hoi-optimize", {{"shard", "1/2"}}, "t");
  s1.AddPose("chair/s01", kStageOptimized, geometry::Sim3::Identity(), Author::Run(r1));
  s1.FinishRun(r1);
  s1.AddMaskVersion("chair/s00", "object", Mask(7), "carol");  // the same version number, other content
  s1.AddTriplet("chair/s01", "push", "chair", "carol");

  AnnotationStore& base = *base_;
  const std::size_t poses_before = base.Status().poses_per_stage.size();
  const MergeReport m0 = MergeStore(base, s0);
  EXPECT_TRUE(m0.conflicts.empty());
  EXPECT_EQ(m0.added.at("object_poses"), 1);
  EXPECT_EQ(m0.added.at("runs"), 1);
  EXPECT_EQ(m0.added.at("metrics"), 1);
  EXPECT_EQ(m0.added.at("mask_versions"), 1);
  EXPECT_EQ(m0.revoked, 1);
  EXPECT_GT(m0.unchanged, 50);
  const MergeReport m1 = MergeStore(base, s1);
  ASSERT_EQ(m1.conflicts.size(), 1u);
  EXPECT_EQ(m1.conflicts[0].table, "mask_versions");
  EXPECT_THAT(m1.conflicts[0].key, HasSubstr("sample_id=chair/s00 kind=object version=2"));
  EXPECT_THAT(m1.conflicts[0].reason, HasSubstr("png: <"));
  EXPECT_EQ(m1.added.at("annotators"), 1) << ::testing::PrintToString(base.Annotators());  // carol
  EXPECT_EQ(m1.added.at("hoi_triplets"), 1);

  EXPECT_GE(base.Status().poses_per_stage.size(), poses_before);
  EXPECT_EQ(base.Status().poses_per_stage.at(kStageOptimized), 3);  // the seed's, one per shard
  EXPECT_EQ(base.Runs().size(), 3u);
  EXPECT_EQ(base.Metrics(r0).at(0).value, 0.75);
  EXPECT_FALSE(base.LatestDecision("chair/s01", DecisionTarget::kObject).has_value());
  EXPECT_EQ(base.LatestMask("chair/s00", "object")->annotator, "ann");  // the conflict kept the first
  EXPECT_EQ(base.Triplets("chair/s01").size(), 1u);

  // Again: nothing new, the same conflict reported again.
  const std::string dump = base.ContentDump();
  const MergeReport again0 = MergeStore(base, s0);
  const MergeReport again1 = MergeStore(base, s1);
  EXPECT_TRUE(again0.added.empty());
  EXPECT_EQ(again0.revoked, 0);
  EXPECT_TRUE(again1.added.empty());
  EXPECT_EQ(again1.conflicts.size(), 1u);
  EXPECT_EQ(base.ContentDump(), dump);
}

TEST_P(StoreMergeTest, SampleMissingFromTheDestinationIsAdded) {
  testing::WriteDataset(dir_.path() / "data", "lamp", 1);
  ASSERT_EQ(ImportDataset(shards_[0], dir_.path() / "data").imported, 1);
  shards_[0].AddPose("lamp/s00", "fine", geometry::Sim3::Identity(), Author::Annotator("ann"));
  const MergeReport m = MergeStore(*base_, shards_[0]);
  EXPECT_TRUE(m.conflicts.empty());
  EXPECT_EQ(m.added.at("samples"), 1);
  ASSERT_TRUE(base_->FindSample("lamp/s00").has_value());
  EXPECT_EQ(base_->ReadSampleFile("lamp/s00/image.jpg"), shards_[0].ReadSampleFile("lamp/s00/image.jpg"));
  EXPECT_EQ(base_->LatestPose("lamp/s00", "fine")->author.annotator, "ann");
  EXPECT_TRUE(base_->VerifyFiles().empty());
}

geometry::Sim3 Shifted(double x) {
  geometry::Sim3 p = geometry::Sim3::Identity();
  p.translation.x() = x;
  return p;
}

// What "latest" is after a merge: the record the destination received last, as everywhere in
// the store (the highest id). A merge appends each source's new records in the source's own
// order, their times (created_at) and authors as they were, the sources in the order given:
// the same shards merged in the same order into two copies of the base give the same history,
// merging again adds nothing, and the other order makes the other source's record the latest.
TEST_P(StoreMergeTest, LatestAfterMergingIsTheLastRecordReceivedWithItsTimeKept) {
  AnnotationStore& s0 = shards_[0];
  AnnotationStore& s1 = shards_[1];
  s0.AddPose("chair/s00", kStageFine, Shifted(0.1), Author::Annotator("ann"));
  s0.AddPose("chair/s00", kStageFine, Shifted(0.2), Author::Annotator("ann"));
  s1.AddPose("chair/s00", kStageFine, Shifted(0.3), Author::Annotator("bob"));
  s1.AddPose("chair/s01", kStageFine, Shifted(0.4), Author::Annotator("bob"));
  const auto shard_times = [&](AnnotationStore& s, const std::string& sample) {
    std::vector<std::string> out;
    for (const ObjectPose& p : s.PoseHistory(sample, kStageFine)) out.push_back(p.created_at);
    return out;
  };
  // History of one sample's fine poses as (x, annotator, time), oldest first.
  using Entry = std::tuple<double, std::string, std::string>;
  const auto history = [](const AnnotationStore& s, const std::string& sample) {
    std::vector<Entry> out;
    for (const ObjectPose& p : s.PoseHistory(sample, kStageFine)) {
      out.emplace_back(p.object_from_canonical.translation.x(), p.author.annotator, p.created_at);
    }
    return out;
  };
  const std::size_t before = base_->PoseHistory("chair/s00", kStageFine).size();
  auto copy = [&](const char* name) {
    auto st = AnnotationStore::Open(dir_.path() / name, {.create = true});
    CopyStore(*base_, st);
    return st;
  };
  auto same_order = copy("same_order.hoidb");
  auto other_order = copy("other_order.hoidb");

  for (AnnotationStore* dst : {&*base_, &same_order}) {
    EXPECT_TRUE(MergeStore(*dst, s0).conflicts.empty());
    EXPECT_TRUE(MergeStore(*dst, s1).conflicts.empty());
  }
  const auto merged = history(*base_, "chair/s00");
  ASSERT_EQ(merged.size(), before + 3);
  // s0's two poses, then s1's, each with its own time and author.
  const auto t0 = shard_times(s0, "chair/s00"), t1 = shard_times(s1, "chair/s00");
  EXPECT_EQ(merged[before], Entry(0.1, "ann", t0[before]));
  EXPECT_EQ(merged[before + 1], Entry(0.2, "ann", t0[before + 1]));
  EXPECT_EQ(merged[before + 2], Entry(0.3, "bob", t1[before]));
  EXPECT_DOUBLE_EQ(base_->LatestPose("chair/s00", kStageFine)->object_from_canonical.translation.x(), 0.3);
  EXPECT_DOUBLE_EQ(base_->LatestPose("chair/s01", kStageFine)->object_from_canonical.translation.x(), 0.4);
  // Deterministic: the same merges into another copy give the same history.
  EXPECT_EQ(history(same_order, "chair/s00"), merged);
  EXPECT_EQ(history(same_order, "chair/s01"), history(*base_, "chair/s01"));
  // Idempotent: again, nothing is added and the latest stays.
  const std::string dump = base_->ContentDump();
  EXPECT_TRUE(MergeStore(*base_, s1).added.empty());
  EXPECT_TRUE(MergeStore(*base_, s0).added.empty());
  EXPECT_EQ(base_->ContentDump(), dump);
  // The other order: s0's pose was received last, so it is the latest.
  MergeStore(other_order, s1);
  MergeStore(other_order, s0);
  EXPECT_DOUBLE_EQ(other_order.LatestPose("chair/s00", kStageFine)->object_from_canonical.translation.x(), 0.2);
  EXPECT_EQ(history(other_order, "chair/s00").size(), merged.size());
}

}  // namespace
}  // namespace hoi::store

namespace hoi::store {
namespace {

// A review merged from a shard names the records it reviewed by their ids in the destination
// (result_ref translated: the destination gave the same records other ids), so the sample
// reads approved there rather than "changed since its review"; merging again adds nothing.
// A review of a record that conflicted is itself reported as a conflict, not kept pointing
// at another record.
TEST_P(StoreMergeTest, ReviewsNameTheirRecordsByTheDestinationsIds) {
  AnnotationStore& s0 = shards_[0];
  AnnotationStore& base = *base_;
  // Records of the base's own first, so the shard's new records get other ids here.
  base.AddPose("chair/s01", kStageFine, Shifted(0.5), Author::Annotator("bob"));
  base.AddPose("chair/s01", kStageFine, Shifted(0.6), Author::Annotator("bob"));
  base.SetContactParts("chair/s01", {4}, "v1", Author::Annotator("bob"));
  s0.AddPose("chair/s00", kStageFine, Shifted(0.1), Author::Annotator("ann"));
  AddReview(s0, "chair/s00", kTaskAlign, Verdict::kApproved, "", "rev");
  // chair/s01's filter result by ann (contacts and a mask version), approved by rev.
  s0.SetDecision("chair/s01", DecisionTarget::kHuman, Decision::kPass, "ann");
  s0.SetDecision("chair/s01", DecisionTarget::kObject, Decision::kPass, "ann");
  s0.AddMaskVersion("chair/s01", "object", Mask(6), "ann");
  s0.SetContactParts("chair/s01", {2, 5}, "v1", Author::Annotator("ann"));
  AddReview(s0, "chair/s01", kTaskFilter, Verdict::kApproved, "", "rev");
  const std::string align_ref = ResultRef(s0, "chair/s00", kTaskAlign);
  const std::string filter_ref = ResultRef(s0, "chair/s01", kTaskFilter);
  ASSERT_EQ(ReviewStatusOf(s0, "chair/s01", kTaskFilter).state, ReviewState::kApproved);

  const MergeReport m = MergeStore(base, s0);
  EXPECT_TRUE(m.conflicts.empty()) << m.conflicts[0].table << " " << m.conflicts[0].reason;
  EXPECT_EQ(m.added.at("reviews"), 2);
  for (const auto& [sample, task, shard_ref] :
       {std::tuple{"chair/s00", kTaskAlign, align_ref}, std::tuple{"chair/s01", kTaskFilter, filter_ref}}) {
    const auto review = LatestReview(base, sample, task);
    ASSERT_TRUE(review.has_value()) << sample;
    EXPECT_EQ(review->result_ref, ResultRef(base, sample, task)) << sample;
    EXPECT_NE(review->result_ref, shard_ref) << sample;  // the ids did differ
    EXPECT_EQ(ReviewStatusOf(base, sample, task).state, ReviewState::kApproved) << sample;
  }
  const std::string dump = base.ContentDump();
  EXPECT_TRUE(MergeStore(base, s0).added.empty());
  EXPECT_EQ(base.ContentDump(), dump);

  // The second shard's mask version 2 of chair/s01 conflicts with the first's: its review of
  // that result is reported, and nothing of it is kept.
  AnnotationStore& s1 = shards_[1];
  s1.SetDecision("chair/s01", DecisionTarget::kHuman, Decision::kPass, "carol");
  s1.SetDecision("chair/s01", DecisionTarget::kObject, Decision::kPass, "carol");
  s1.AddMaskVersion("chair/s01", "object", Mask(9), "carol");
  s1.SetContactParts("chair/s01", {2}, "v1", Author::Annotator("carol"));
  AddReview(s1, "chair/s01", kTaskFilter, Verdict::kRejected, "mask misses the legs", "rev");
  const MergeReport m1 = MergeStore(base, s1);
  std::vector<std::string> tables;
  for (const auto& c : m1.conflicts) tables.push_back(c.table);
  EXPECT_EQ(tables, (std::vector<std::string>{"mask_versions", "reviews"}));
  ASSERT_EQ(m1.conflicts.size(), 2u);
  EXPECT_THAT(m1.conflicts[1].reason, HasSubstr("is not in the destination (the reviewed record was not merged)"));
  EXPECT_EQ(LatestReview(base, "chair/s01", kTaskFilter)->verdict, Verdict::kApproved);
}

}  // namespace
}  // namespace hoi::store
