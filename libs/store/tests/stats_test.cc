#include "hoi/store/stats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/store/team.h"
#include "hoi/testing/headless_chromium.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;

AuditEntry Row(std::int64_t id, const std::string& time, const std::string& actor, const std::string& action,
               const std::string& sample) {
  AuditEntry e;
  e.id = id;
  e.time = "2026-12-17T" + time + ".000Z";
  e.actor = actor;
  e.action = action;
  e.sample = sample;
  return e;
}

// alice: 40 s + 50 s on s1 and 10 s before she moves on (s1 = 100 s); the lease renewal is no
// activity; after the release 80 s on s2; the 57 min gap before her last row is idle.
TEST(StatsTest, ActiveSecondsAddsGapsUpToTheIdleLimitToTheOpenSample) {
  const std::vector<AuditEntry> log = {
      Row(1, "10:00:00", "alice", "claim_lease", "c/s1"),  Row(2, "10:00:20", "bob", "claim_lease", "c/s9"),
      Row(3, "10:00:40", "alice", "set_decision", "c/s1"), Row(4, "10:00:45", "import", "add_sample", "c/s3"),
      Row(5, "10:01:00", "alice", "renew_lease", "c/s1"),  Row(6, "10:01:30", "alice", "set_decision", "c/s1"),
      Row(7, "10:01:40", "alice", "claim_lease", "c/s2"),  Row(8, "10:01:40", "alice", "release_lease", "c/s1"),
      Row(9, "10:03:00", "alice", "set_decision", "c/s2"), Row(10, "11:00:00", "alice", "set_decision", "c/s2"),
      Row(11, "10:00:50", "bob", "set_decision", "c/s9")};
  const auto active = ActiveSeconds(log, {"alice", "bob"}, 300);
  EXPECT_DOUBLE_EQ(active.at("alice").at("c/s1"), 100);
  EXPECT_DOUBLE_EQ(active.at("alice").at("c/s2"), 80);
  EXPECT_DOUBLE_EQ(active.at("bob").at("c/s9"), 30);
  EXPECT_FALSE(active.count("import"));
  std::vector<AuditEntry> bad = {Row(1, "10:00:00", "alice", "claim_lease", "c/s1")};
  bad.push_back(bad[0]);
  bad[1].time = "yesterday";
  bad[1].id = 2;
  try {
    ActiveSeconds(bad, {"alice"}, 300);
    FAIL() << "an unreadable time went through";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("audit row 2"));
  }
}

class StatsStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_.emplace(AnnotationStore::Open(dir_.path() / "s.hoidb", {.create = true}));
    AnnotationStore& st = *store_;
    for (const char* s : {"s0", "s1", "s2"}) st.AddSample("cat", s, testing::RecordOnlyAssets());
    st.AddSample("dog", "d0", testing::RecordOnlyAssets());
    geometry::Sim3 pose;
    pose.translation = Eigen::Vector3d(0, 0, 2);
    st.AddPose("cat/s0", kStageFine, pose, Author::Annotator("alice"));
    st.AddPose("cat/s1", kStageFine, pose, Author::Annotator("alice"));
    st.AddPose("cat/s1", kStageFine, pose, Author::Annotator("alice"));  // the same sample again
    st.SetDecision("dog/d0", DecisionTarget::kHuman, Decision::kPass, "bob");
    st.SetDecision("dog/d0", DecisionTarget::kObject, Decision::kPass, "bob");
    AddReview(st, "cat/s0", kTaskAlign, Verdict::kRejected, "too deep", "rita");
    AddReview(st, "cat/s1", kTaskAlign, Verdict::kApproved, "", "rita");
  }
  TempDir dir_;
  std::optional<AnnotationStore> store_;
};

TEST_F(StatsStoreTest, CountsSamplesDoneRejectionsAndCategories) {
  const nlohmann::json st = ComputeStats(*store_);
  std::map<std::string, nlohmann::json> by;
  for (const auto& a : st["annotators"]) by[a["name"]] = a;
  ASSERT_EQ(by.size(), 3u);
  EXPECT_EQ(by["alice"]["samples_done"], 2);
  EXPECT_EQ(by["alice"]["reviews_received"], 2);
  EXPECT_DOUBLE_EQ(by["alice"]["rejection_rate"].get<double>(), 0.5);
  // bob decided dog/d0 (human and object passed) but saved neither its mask nor its contacts:
  // not done by the one done rule (FilterStepsDone), listed with 0.
  EXPECT_EQ(by["bob"]["samples_done"], 0);
  EXPECT_TRUE(by["bob"]["rejection_rate"].is_null());
  EXPECT_EQ(by["rita"]["reviews_given"], 2);
  EXPECT_EQ(by["rita"]["samples_done"], 0);
  ASSERT_EQ(st["categories"].size(), 2u);
  EXPECT_EQ(st["categories"][0],
            (nlohmann::json{{"category", "cat"}, {"samples", 3}, {"filtered", 0}, {"aligned", 2}, {"approved", 1}}));
  // dog/d0 has both decisions but neither its mask nor its contacts: not filtered yet.
  EXPECT_EQ(st["categories"][1]["filtered"], 0);
  EXPECT_EQ(st["progress"].size(), 1u);  // alice only: bob has done nothing yet
  EXPECT_EQ(st["progress"][0]["points"].back()[1], 2);
  testing::SaveMaskAndContacts(*store_, "dog/d0", "bob");
  const nlohmann::json after = ComputeStats(*store_);
  EXPECT_EQ(after["categories"][1]["filtered"], 1);
  for (const auto& a : after["annotators"]) by[a["name"]] = a;
  EXPECT_EQ(by["bob"]["samples_done"], 1);
  EXPECT_EQ(after["progress"].size(), 2u);  // alice and bob
  // Another annotator's mask and contacts do not finish bob's decisions for him.
  store_->AddSample("dog", "d1", testing::RecordOnlyAssets());
  store_->SetDecision("dog/d1", DecisionTarget::kHuman, Decision::kPass, "bob");
  store_->SetDecision("dog/d1", DecisionTarget::kObject, Decision::kPass, "bob");
  testing::SaveMaskAndContacts(*store_, "dog/d1", "carol");
  const nlohmann::json later = ComputeStats(*store_);
  for (const auto& a : later["annotators"]) by[a["name"]] = a;
  EXPECT_EQ(by["bob"]["samples_done"], 1);
  EXPECT_EQ(by["carol"]["samples_done"], 0);
  EXPECT_THAT(StatsMarkdown(st), HasSubstr("| cat | 3 | 0 | 2 | 1 |"));
}

TEST_F(StatsStoreTest, HtmlPageRendersInHeadlessChromium) {
  const std::string chromium = hoi::testing::FindChromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup.sh installs it)";
  const std::filesystem::path html = dir_.path() / "stats.html";
  const std::string page = StatsHtml(ComputeStats(*store_));
  EXPECT_EQ(page.find("http"), page.find("http://www.w3.org/2000/svg"));  // no external resource
  WriteFileAtomic(html, page);
  const auto rendered = hoi::testing::RenderInChromium(chromium, html, dir_.path() / "profile");
  ASSERT_EQ(rendered.run.status, 0) << rendered.run.output;
  ASSERT_TRUE(rendered.facts.is_object()) << rendered.run.output.substr(0, 2000);
  std::map<std::string, nlohmann::json> plots, tables;
  for (const auto& p : rendered.facts["plots"]) plots[p["id"]] = p;
  for (const auto& t : rendered.facts["tables"]) tables[t["id"]] = t;
  EXPECT_EQ(tables["annotators-table"]["rows"], 3);
  EXPECT_GT(tables["annotators-table"]["w"].get<int>(), 200);
  EXPECT_EQ(tables["categories-table"]["rows"], 2);
  for (const char* id : {"progress", "time-per-sample", "categories"}) {
    SCOPED_TRACE(id);
    ASSERT_TRUE(plots.count(id)) << rendered.facts.dump();
    EXPECT_GT(plots[id]["w"].get<int>(), 300);
    EXPECT_GT(plots[id]["h"].get<int>(), 50);
  }
  // One line per annotator with samples done: alice (bob decided dog/d0 but saved neither its
  // mask nor its contacts).
  EXPECT_EQ(plots["progress"]["marks"], 1);
  EXPECT_EQ(plots["progress"]["drawn"], 1);
  EXPECT_EQ(plots["time-per-sample"]["marks"], 3);
  EXPECT_EQ(plots["categories"]["marks"], 3);  // per category its total, and cat's 2 aligned (dog has none)
  EXPECT_EQ(plots["categories"]["drawn"], 3);
}

}  // namespace
}  // namespace hoi::store
