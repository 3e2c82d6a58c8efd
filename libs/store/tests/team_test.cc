#include "hoi/store/team.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/core/ids.h"
#include "hoi/store/dataset_io.h"
#include "hoi/testing/present.h"

namespace hoi::store {
namespace {

using hoi::testing::Present;
using ::testing::HasSubstr;
using testing::TempDir;
namespace fs = std::filesystem;

geometry::Sim3 PoseAt(double x) {
  geometry::Sim3 s;
  s.translation = Eigen::Vector3d(x, 0, 2);
  return s;
}

class TeamTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.path() / "team.hoidb";
    auto st = AnnotationStore::Open(path_, {.create = true});
    for (int i = 0; i < 10; ++i) st.AddSample("cat", fmt::format("s{}", i), testing::RecordOnlyAssets());
  }
  AnnotationStore Open() const { return AnnotationStore::Open(path_); }
  TempDir dir_;
  fs::path path_;
};

std::int64_t SavePose(AnnotationStore& st, const std::string& who, std::int64_t seen, bool confirmed, double x) {
  return CheckedWrite(st, "cat/s0", ResultKind::kPose, {who, seen, confirmed},
                      [&] { return st.AddPose("cat/s0", kStageFine, PoseAt(x), Author::Annotator(who)); });
}

TEST_F(TeamTest, TwoConnectionsThatOpenedTheSameSampleCannotBothWinWithoutConfirmation) {
  AnnotationStore alice = Open(), bob = Open();
  // Both windows opened cat/s0 with no fine pose (seen 0); alice saves first.
  const std::int64_t first = SavePose(alice, "alice", 0, false, 0.1);
  try {
    SavePose(bob, "bob", 0, false, 0.2);
    FAIL() << "bob's save over alice's pose went through";
  } catch (const OverwriteConflict& c) {
    EXPECT_EQ(c.theirs.id, first);
    EXPECT_EQ(c.theirs.annotator, "alice");
    EXPECT_TRUE(c.newer_than_seen);
    EXPECT_THAT(c.what(), HasSubstr("saved meanwhile by alice"));
  }
  EXPECT_EQ(bob.PoseHistory("cat/s0", kStageFine).size(), 1u);  // nothing written
  const std::int64_t second = SavePose(bob, "bob", 0, true, 0.2);
  const auto history = bob.PoseHistory("cat/s0", kStageFine);
  ASSERT_EQ(history.size(), 2u);  // both results kept
  EXPECT_EQ(history[0].author.annotator, "alice");
  EXPECT_EQ(history[1].author.annotator, "bob");
  const auto log = bob.AuditLog("cat/s0");
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.back().action, "confirm_overwrite");
  EXPECT_EQ(log.back().actor, "bob");
  EXPECT_EQ(log.back().details["replaced_id"], first);
  EXPECT_EQ(log.back().details["new_id"], second);
  EXPECT_EQ(log.back().details["replaced_annotator"], "alice");
  // Alice's own later save over bob's (which she had not seen) needs hers too.
  EXPECT_THROW(SavePose(alice, "alice", first, false, 0.3), OverwriteConflict);
  // A save over one's own record, and over a run's, needs none.
  EXPECT_NO_THROW(SavePose(bob, "bob", second, false, 0.4));
}

TEST_F(TeamTest, OpenedOverAnotherAnnotatorsSavedResultIsAConflictNotNewerThanSeen) {
  AnnotationStore st = Open();
  const std::int64_t d = st.SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "alice");
  const auto c = FindConflict(st, "cat/s1", ResultKind::kHumanDecision, {"bob", d, false});
  ASSERT_TRUE(c.has_value());
  EXPECT_FALSE(c->newer_than_seen);
  EXPECT_FALSE(FindConflict(st, "cat/s1", ResultKind::kObjectDecision, {"bob", 0, false}));
  // Both assigned the sample: independent double annotation, no conflict.
  AssignSamples(st, {{"alice", "bob"}, 1.0, 7}, "lead");
  EXPECT_FALSE(FindConflict(st, "cat/s1", ResultKind::kHumanDecision, {"bob", d, false}));
  EXPECT_TRUE(FindConflict(st, "cat/s1", ResultKind::kHumanDecision, {"carol", d, false}));
}

// Results that came in through an import are no one's work in this store: hoi-synth's
// synthetic contacts (author "hoi-synth", written by the import) are replaced without a
// confirmation; once another annotator saves contacts here, theirs need one again.
TEST_F(TeamTest, ImportedResultsAreNotAnotherAnnotatorsWork) {
  AnnotationStore st = Open();
  const fs::path data = dir_.path() / "synthetic";
  testing::WriteDataset(data, "chair", 1);
  {
    std::ofstream(data / "manifest.json") << nlohmann::json{{"format", "hoikit-manifest/1"},
                                                            {"samples",
                                                             {{{"name", "chair/s00"},
                                                               {"canonical_mesh", "obj_pcd_h_align.obj"},
                                                               {"contacts",
                                                                {{{"parts", {3, 5}},
                                                                  {"part_map_version", "v1"},
                                                                  {"author", {{"annotator", "hoi-synth"}}}}}}}}}}
                                                 .dump();
  }
  ASSERT_EQ(ImportDataset(st, data).imported, 1);
  const auto imported = st.LatestAnnotatedContactParts("chair/s00");
  ASSERT_TRUE(imported.has_value());
  EXPECT_EQ(imported->author.annotator, "hoi-synth");
  EXPECT_FALSE(FindConflict(st, "chair/s00", ResultKind::kContacts, {"alice", 0, false}).has_value());
  const std::int64_t mine = CheckedWrite(st, "chair/s00", ResultKind::kContacts, {"alice", 0, false}, [&] {
    return st.SetContactParts("chair/s00", {3}, "v1", Author::Annotator("alice"));
  });
  EXPECT_GT(mine, imported->id);
  // alice's contacts were saved here: bob's write over them asks.
  EXPECT_TRUE(FindConflict(st, "chair/s00", ResultKind::kContacts, {"bob", mine, false}).has_value());
}

TEST_F(TeamTest, RejectionAppliesUntilTheResultChangesAndIsAudited) {
  AnnotationStore st = Open();
  EXPECT_THROW(AddReview(st, "cat/s2", kTaskAlign, Verdict::kApproved, "", "rita"), Error);  // not finished
  const std::int64_t p = st.AddPose("cat/s2", kStageFine, PoseAt(1), Author::Annotator("alice"));
  EXPECT_EQ(ResultRef(st, "cat/s2", kTaskAlign), "pose:" + std::to_string(p));
  EXPECT_EQ(ReviewStatusOf(st, "cat/s2", kTaskAlign).state, ReviewState::kPending);
  EXPECT_THROW(AddReview(st, "cat/s2", kTaskAlign, Verdict::kRejected, "", "rita"), Error);   // no reason
  EXPECT_THROW(AddReview(st, "cat/s2", kTaskAlign, Verdict::kApproved, "", "alice"), Error);  // own result
  const std::int64_t r =
      AddReview(st, "cat/s2", kTaskAlign, Verdict::kRejected, "object too far from the hand", "rita");
  ReviewStatus status = ReviewStatusOf(st, "cat/s2", kTaskAlign);
  EXPECT_EQ(status.state, ReviewState::kRejected);
  EXPECT_EQ(Present(status.review).reason, "object too far from the hand");
  EXPECT_EQ(status.review->annotator, "alice");
  EXPECT_EQ(status.review->reviewer, "rita");
  EXPECT_EQ(st.AuditLog("cat/s2").back().action, "add_review");
  EXPECT_EQ(ReviewCounts(st, kTaskAlign)["rejected"], 1);
  EXPECT_EQ(ReviewCounts(st, kTaskAlign)["unfinished"], 9);
  // The annotator re-does it: pending again (resubmitted), the old review kept.
  st.AddPose("cat/s2", kStageFine, PoseAt(1.1), Author::Annotator("alice"));
  status = ReviewStatusOf(st, "cat/s2", kTaskAlign);
  EXPECT_EQ(status.state, ReviewState::kPending);
  EXPECT_TRUE(status.resubmitted);
  AddReview(st, "cat/s2", kTaskAlign, Verdict::kApproved, "", "rita");
  EXPECT_EQ(ReviewStatusOf(st, "cat/s2", kTaskAlign).state, ReviewState::kApproved);
  // Undo of a review: only the latest, and only when it is the one named.
  EXPECT_FALSE(RevokeLastReview(st, "cat/s2", kTaskAlign, "rita", r));
  EXPECT_TRUE(RevokeLastReview(st, "cat/s2", kTaskAlign, "rita"));
  // The rejection is the latest review again, but of the earlier pose: pending.
  EXPECT_EQ(ReviewStatusOf(st, "cat/s2", kTaskAlign).state, ReviewState::kPending);
}

TEST_F(TeamTest, FilterResultRefNamesEveryRecordAndFinishedFollowsTheAppsRule) {
  AnnotationStore st = Open();
  EXPECT_EQ(ResultRef(st, "cat/s3", kTaskFilter), "");
  const std::int64_t h = st.SetDecision("cat/s3", DecisionTarget::kHuman, Decision::kPass, "alice");
  EXPECT_FALSE(TaskFinished(st, "cat/s3", kTaskFilter));
  const std::int64_t o = st.SetDecision("cat/s3", DecisionTarget::kObject, Decision::kPass, "bob");
  // Both passed, but neither the mask nor the contact step done: not done.
  EXPECT_FALSE(TaskFinished(st, "cat/s3", kTaskFilter));
  testing::SaveMaskAndContacts(st, "cat/s3", "bob", {3, 5});
  const std::int64_t c = Present(st.LatestContactParts("cat/s3")).id;
  const std::int64_t m = Present(st.LatestMask("cat/s3", "object")).id;
  EXPECT_TRUE(TaskFinished(st, "cat/s3", kTaskFilter));
  EXPECT_EQ(ResultRef(st, "cat/s3", kTaskFilter), fmt::format("human:{},object:{},contacts:{},mask:{}", h, o, c, m));
  EXPECT_EQ(ResultAuthor(st, "cat/s3", kTaskFilter), "bob");
  st.SetDecision("cat/s4", DecisionTarget::kObject, Decision::kDelete, "alice");
  EXPECT_TRUE(TaskFinished(st, "cat/s4", kTaskFilter));
  // Per annotator: alice decided only the human of s3, bob its object, mask and contacts.
  EXPECT_FALSE(TaskFinishedBy(st, "cat/s3", kTaskFilter, "alice"));
  EXPECT_FALSE(TaskFinishedBy(st, "cat/s3", kTaskFilter, "bob"));
  EXPECT_TRUE(TaskFinishedBy(st, "cat/s4", kTaskFilter, "alice"));
  st.AddPose("cat/s4", kStageFine, PoseAt(0.5), Author::Annotator("bob"));
  EXPECT_TRUE(TaskFinishedBy(st, "cat/s4", kTaskAlign, "bob"));
  EXPECT_FALSE(TaskFinishedBy(st, "cat/s4", kTaskAlign, "alice"));
  EXPECT_THROW(ResultRef(st, "cat/s3", "paint"), Error);
}

TEST_F(TeamTest, FilterIsDoneOnlyWhenEveryStepOfAKeptSampleIsDone) {
  using D = std::optional<Decision>;
  const D pass = Decision::kPass, del = Decision::kDelete, recon = Decision::kNeedsReconstruction, none;
  EXPECT_FALSE(FilterStepsDone(pass, pass, false, false));
  EXPECT_FALSE(FilterStepsDone(pass, pass, true, false));
  EXPECT_FALSE(FilterStepsDone(pass, pass, false, true));
  EXPECT_TRUE(FilterStepsDone(pass, pass, true, true));
  EXPECT_FALSE(FilterStepsDone(pass, none, true, true));  // the object not checked
  // Nothing of a deleted human/object, or of an object to reconstruct, is annotated further.
  EXPECT_TRUE(FilterStepsDone(del, none, false, false));
  EXPECT_TRUE(FilterStepsDone(none, del, false, false));
  EXPECT_TRUE(FilterStepsDone(pass, recon, false, false));
  EXPECT_FALSE(FilterStepsDone(none, recon, false, false));

  AnnotationStore st = Open();
  for (const char* who : {"alice", "bob"}) {
    st.SetDecision("cat/s5", DecisionTarget::kHuman, Decision::kPass, who);
    st.SetDecision("cat/s5", DecisionTarget::kObject, Decision::kPass, who);
  }
  // An optimizer run's contacts are a prediction, not the contact step.
  const std::string run = st.BeginRun("hoi-optimize", {}, "test");
  st.SetContactParts("cat/s5", {1}, "pm/1", Author::Run(run));
  EXPECT_FALSE(TaskFinished(st, "cat/s5", kTaskFilter));
  testing::SaveMaskAndContacts(st, "cat/s5", "alice", {});  // "no contact" is a result
  EXPECT_TRUE(TaskFinished(st, "cat/s5", kTaskFilter));
  EXPECT_TRUE(TaskFinishedBy(st, "cat/s5", kTaskFilter, "alice"));
  EXPECT_FALSE(TaskFinishedBy(st, "cat/s5", kTaskFilter, "bob"));  // bob saved no mask, no contacts
  testing::SaveMaskAndContacts(st, "cat/s5", "bob");
  EXPECT_TRUE(TaskFinishedBy(st, "cat/s5", kTaskFilter, "bob"));
  // Undoing the only mask version makes the sample not done again.
  EXPECT_FALSE(st.RevokeLastMaskVersion("cat/s6", "object", "alice"));  // none yet
  st.SetDecision("cat/s6", DecisionTarget::kHuman, Decision::kPass, "alice");
  st.SetDecision("cat/s6", DecisionTarget::kObject, Decision::kPass, "alice");
  testing::SaveMaskAndContacts(st, "cat/s6", "alice");
  EXPECT_TRUE(TaskFinished(st, "cat/s6", kTaskFilter));
  ASSERT_TRUE(st.RevokeLastMaskVersion("cat/s6", "object", "alice"));
  EXPECT_FALSE(TaskFinished(st, "cat/s6", kTaskFilter));
}

TEST_F(TeamTest, AssignSplitsDeterministicallyWithTheRequestedOverlap) {
  AnnotationStore st = Open();
  EXPECT_THROW(AssignSamples(st, {{"a", "a"}, 0, 1}, "lead"), Error);
  EXPECT_THROW(AssignSamples(st, {{"a"}, 0.2, 1}, "lead"), Error);
  EXPECT_THROW(AssignSamples(st, {{"a", "b"}, 1.5, 1}, "lead"), Error);
  EXPECT_TRUE(Assignments(st).empty());  // nothing written by the refused calls
  const AssignResult r = AssignSamples(st, {{"a", "b", "c"}, 0.2, 42}, "lead");
  EXPECT_EQ(r.samples, 10);
  EXPECT_EQ(r.doubly, 2);  // round(0.2 · 10)
  int total = 0;
  for (const auto& [who, n] : r.per_annotator) total += n;
  EXPECT_EQ(total, 12);
  const auto by_sample = Assignments(st);
  ASSERT_EQ(by_sample.size(), 10u);
  int two = 0;
  for (const auto& [s, who] : by_sample) two += who.size() == 2;
  EXPECT_EQ(two, 2);
  EXPECT_EQ(static_cast<int>(AssignedSamples(st, "a").size()), r.per_annotator.at("a"));
  // The same seed on a copy gives the same split; a second call assigns nothing new.
  TempDir other;
  auto copy = AnnotationStore::Open(other.path() / "c.hoidb", {.create = true});
  for (int i = 0; i < 10; ++i) copy.AddSample("cat", fmt::format("s{}", i), testing::RecordOnlyAssets());
  AssignSamples(copy, {{"a", "b", "c"}, 0.2, 42}, "lead");
  EXPECT_EQ(Assignments(copy), by_sample);
  EXPECT_EQ(AssignSamples(st, {{"a", "b"}, 0, 1}, "lead").samples, 0);
}

TEST_F(TeamTest, ActiveLeasesListsUnexpiredLeasesOfTheTask) {
  AnnotationStore st = Open();
  ASSERT_TRUE(st.TryClaim("cat/s1", "align", "alice", std::chrono::minutes(5)));
  ASSERT_TRUE(st.TryClaim("cat/s2", "filter", "bob", std::chrono::minutes(5)));
  ASSERT_TRUE(st.TryClaim("cat/s3", "align", "bob", std::chrono::milliseconds(1)));
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto leases = ActiveLeases(st, "align");
  ASSERT_EQ(leases.size(), 1u);
  EXPECT_EQ(leases.at("cat/s1").annotator, "alice");
}

}  // namespace
}  // namespace hoi::store
