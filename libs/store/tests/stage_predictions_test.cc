#include "hoi/store/stage_predictions.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/testing/present.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using hoi::testing::Present;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

// Every StagePredictionTest runs on both backends (…/sqlite, …/postgres).
class StagePredictionTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    location_ = StoreLocation(GetParam(), dir_.path());
    store_.emplace(AnnotationStore::Open(location_.path(), {.create = true}));
    store_->AddSample("cat", "s1", testing::RecordOnlyAssets());
    store_->AddSample("cat", "s2", testing::RecordOnlyAssets());
    run_ = store_->BeginRun("hoi-store", {{"command", "import-predictions"}}, "test");
  }
  AnnotationStore& store() { return *store_; }
  static StagePrediction Human(double x) {
    StagePrediction p;
    p.stage = "phosa";
    p.smplx = nlohmann::json{{"root_pose", {x, 0.2, 0.1 + 0.2}}, {"shape", {-1.0 / 3, 1e-300}}};
    p.human_frame = "camera";
    return p;
  }
  testing::TempDir dir_;
  StoreLocation location_;
  std::optional<AnnotationStore> store_;
  std::string run_;
};

INSTANTIATE_TEST_SUITE_P(Backends, StagePredictionTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         BackendName);

TEST_P(StagePredictionTest, KeptAsGivenLatestPerStageWithAnAuditRow) {
  StagePrediction first = Human(0.5);
  first.contact_parts = {7, 3, 3};
  first.contact_vertices = {9, 2, 4};
  first.contact_vertex_count = 10;
  const std::int64_t id1 = AddStagePrediction(store(), "cat/s1", first, Author::Run(run_));
  StagePrediction other;
  other.stage = "deco";
  other.contact_vertices = std::vector<int>{};  // labels, none of them contact
  other.contact_vertex_count = 10;
  AddStagePrediction(store(), "cat/s1", other, Author::Run(run_));
  const StagePrediction got = Present(LatestStagePrediction(store(), "cat/s1", "phosa"));
  EXPECT_EQ(got.id, id1);
  EXPECT_EQ(got.smplx, first.smplx);  // the numbers to the last bit
  EXPECT_EQ(got.smplx->at("shape")[1].get<double>(), 1e-300);
  EXPECT_EQ(got.human_frame, "camera");
  EXPECT_EQ(got.contact_parts, (std::vector<int>{3, 7}));        // sorted, unique
  EXPECT_EQ(got.contact_vertices, (std::vector<int>{2, 4, 9}));  // sorted
  EXPECT_EQ(got.contact_vertex_count, 10);
  EXPECT_EQ(got.author.run_id, run_);
  EXPECT_TRUE(got.author.annotator.empty());
  const StagePrediction deco = Present(LatestStagePrediction(store(), "cat/s1", "deco"));
  EXPECT_EQ(deco.contact_vertices, std::vector<int>{});
  EXPECT_FALSE(deco.smplx.has_value());
  EXPECT_FALSE(deco.contact_parts.has_value());
  EXPECT_FALSE(LatestStagePrediction(store(), "cat/s2", "phosa").has_value());
  // A second import of the stage is the latest; the first stays in the history.
  const std::int64_t id2 = AddStagePrediction(store(), "cat/s1", Human(0.25), Author::Run(run_));
  EXPECT_EQ(Present(LatestStagePrediction(store(), "cat/s1", "phosa")).id, id2);
  EXPECT_EQ(Present(LatestStagePrediction(store(), "cat/s1", "phosa")).smplx->at("root_pose")[0], 0.25);
  EXPECT_EQ(StagePredictionHistory(store(), "cat/s1").size(), 3u);
  EXPECT_TRUE(StageHasHumanPredictions(store(), "phosa"));
  EXPECT_FALSE(StageHasHumanPredictions(store(), "deco"));
  const auto log = store().AuditLog("cat/s1");
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.back().action, "add_stage_prediction");
  EXPECT_EQ(log.back().actor, "run:" + run_);
  EXPECT_EQ(log.back().details["stage"], "phosa");
  // The manifest form reads back as the same record.
  const StagePrediction back = StagePredictionFromJson(StagePredictionToJson(got), "manifest.json");
  EXPECT_EQ(back.smplx, got.smplx);
  EXPECT_EQ(back.contact_vertices, got.contact_vertices);
  EXPECT_EQ(back.author.run_id, run_);
  EXPECT_THROW(StagePredictionFromJson(nlohmann::json{{"stage", "x"}}, "manifest.json"), Error);
}

TEST_P(StagePredictionTest, InvalidWritesAreRefusedNamingTheProblemAndLeaveTheStoreUnchanged) {
  const std::string before = store().ContentDump();
  auto refused = [&](const StagePrediction& p, const Author& author, const std::string& message,
                     const std::string& sample = "cat/s1") {
    try {
      AddStagePrediction(store(), sample, p, author);
      ADD_FAILURE() << "accepted: " << message;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
    }
  };
  refused(Human(0.1), Author::Annotator("alice"), "written by a run only");
  refused(Human(0.1), Author::Run("no-such-run"), "unknown run id 'no-such-run'");
  refused(Human(0.1), Author::Run(run_), "unknown sample 'cat/none'", "cat/none");
  StagePrediction p = Human(0.1);
  p.stage = "";
  refused(p, Author::Run(run_), "the stage name is empty");
  StagePrediction nothing;
  nothing.stage = "x";
  refused(nothing, Author::Run(run_), "predicts nothing");
  p = Human(0.1);
  (*p.smplx)["root_pose"][1] = std::numeric_limits<double>::quiet_NaN();
  refused(p, Author::Run(run_), "not finite (NaN/Inf)");
  p = Human(0.1);
  p.smplx = nlohmann::json::array({1, 2});
  refused(p, Author::Run(run_), "smplx must be an object");
  p = Human(0.1);
  p.human_frame = "world";
  refused(p, Author::Run(run_), "human frame 'world'");
  p = Human(0.1);
  p.human_frame = "";
  refused(p, Author::Run(run_), "a human needs its frame");
  p = nothing;
  p.contact_parts = std::vector<int>{3, 34};
  refused(p, Author::Run(run_), "contact part id 34 is outside [0, 34)");
  p = nothing;
  p.contact_vertices = std::vector<int>{0, 10};
  p.contact_vertex_count = 10;
  refused(p, Author::Run(run_), "contact vertex 10 is outside [0, 10)");
  p.contact_vertices = std::vector<int>{0};
  p.contact_vertex_count = 0;
  refused(p, Author::Run(run_), "need the human mesh's vertex count");
  EXPECT_EQ(store().ContentDump(), before);
}

}  // namespace
}  // namespace hoi::store
