#include "hoi/store/agreement.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fake_dataset.h"
#include "hoi/body/part_map.h"
#include "hoi/core/error.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;

// Hand computation: p_o = 4/6; marginals a (p 3, d 2, n 1)/6, b (p 3, d 3)/6;
// p_e = 9/36 + 6/36 = 15/36; κ = (24/36 − 15/36) / (21/36) = 3/7.
TEST(AgreementTest, CohensKappaMatchesAHandComputation) {
  EXPECT_NEAR(CohensKappa({"p", "p", "d", "d", "p", "n"}, {"p", "d", "d", "d", "p", "p"}), 3.0 / 7.0, 1e-12);
  EXPECT_NEAR(CohensKappa({"p", "d"}, {"p", "d"}), 1.0, 1e-12);
  EXPECT_NEAR(CohensKappa({"p", "d"}, {"d", "p"}), -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(CohensKappa({"p", "p"}, {"p", "p"})));  // p_e = 1: undefined
  EXPECT_THROW(CohensKappa({"p"}, {"p", "d"}), Error);
  EXPECT_THROW(CohensKappa({}, {}), Error);
}

// Three items, three raters: P = (1, 1/3, 1), P̄ = 7/9; p_x = 5/9, p_y = 4/9, P_e = 41/81;
// κ = (63/81 − 41/81) / (40/81) = 22/40.
TEST(AgreementTest, FleissKappaMatchesAHandComputation) {
  EXPECT_NEAR(FleissKappa({{{"x", 3}}, {{"x", 2}, {"y", 1}}, {{"y", 3}}}), 0.55, 1e-12);
  EXPECT_THROW(FleissKappa({{{"x", 1}}}), Error);
  EXPECT_THROW(FleissKappa({}), Error);
}

TEST(AgreementTest, JaccardAndF1OfPartSets) {
  EXPECT_NEAR(Jaccard({1, 2}, {2, 3}), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(F1({1, 2}, {2, 3}), 0.5, 1e-12);
  EXPECT_EQ(Jaccard({}, {}), 1.0);
  EXPECT_EQ(F1({}, {}), 1.0);
  EXPECT_EQ(Jaccard({1}, {}), 0.0);
}

TEST(AgreementTest, StoreReportComparesEachAnnotatorsOwnLatestRecords) {
  TempDir dir;
  auto st = AnnotationStore::Open(dir.path() / "a.hoidb", {.create = true});
  for (int i = 0; i < 5; ++i) st.AddSample("c", "s" + std::to_string(i), testing::RecordOnlyAssets());
  const char* h[4][2] = {{"pass", "pass"}, {"pass", "delete"}, {"delete", "delete"}, {"pass", "pass"}};
  for (int i = 0; i < 4; ++i) {
    const std::string s = "c/s" + std::to_string(i);
    st.SetDecision(s, DecisionTarget::kHuman, Decision::kDelete, "alice");  // replaced by her later one
    st.SetDecision(s, DecisionTarget::kHuman, ParseDecision(h[i][0]), "alice");
    st.SetDecision(s, DecisionTarget::kHuman, ParseDecision(h[i][1]), "bob");
  }
  st.SetDecision("c/s4", DecisionTarget::kHuman, Decision::kPass, "alice");  // single: not compared
  st.SetContactParts("c/s0", {1, 2}, "pm", Author::Annotator("alice"));
  st.SetContactParts("c/s0", {2, 3}, "pm", Author::Annotator("bob"));
  st.SetContactParts("c/s1", {}, "pm", Author::Annotator("alice"));
  st.SetContactParts("c/s1", {}, "pm", Author::Annotator("bob"));
  const std::string run = st.BeginRun("hoi-optimize", {}, "test");
  st.SetContactParts("c/s0", {9}, "pm", Author::Run(run));  // a run's prediction: not an annotator
  geometry::Sim3 a, b;
  a.translation = Eigen::Vector3d(0, 0, 2);
  b.translation = Eigen::Vector3d(0.03, 0.04, 2);
  b.rotation = geometry::RotationFromAxisAngle(Eigen::Vector3d(0, 0, 10 * M_PI / 180));
  b.scale = 1.1;
  st.AddPose("c/s0", kStageFine, a, Author::Annotator("alice"));
  st.AddPose("c/s0", kStageFine, b, Author::Annotator("bob"));

  const nlohmann::json r = ComputeAgreement(st);
  const auto& human = r["decisions"]["human"];
  EXPECT_EQ(human["items"], 4);
  // Pairs (p,p) (p,d) (d,d) (p,p): p_o = 3/4, p_e = 1/2 → κ = 1/2. Fleiss: P̄ = 3/4,
  // p_pass = 5/8, P_e = 17/32 → κ = 7/15.
  ASSERT_EQ(human["pairs"].size(), 1u);
  EXPECT_NEAR(human["pairs"][0]["cohen_kappa"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(human["pairs"][0]["observed_agreement"].get<double>(), 0.75, 1e-12);
  EXPECT_NEAR(human["fleiss_kappa"].get<double>(), 7.0 / 15.0, 1e-12);
  EXPECT_EQ(r["decisions"]["object"]["items"], 0);
  EXPECT_TRUE(r["decisions"]["object"]["fleiss_kappa"].is_null());

  const auto& c = r["contacts"];
  EXPECT_EQ(c["items"], 2);
  EXPECT_NEAR(c["pairs"][0]["mean_jaccard"].get<double>(), (1.0 / 3.0 + 1.0) / 2, 1e-12);
  EXPECT_NEAR(c["pairs"][0]["mean_f1"].get<double>(), 0.75, 1e-12);
  std::map<std::string, nlohmann::json> parts;
  for (const auto& p : c["parts"]) parts[p["part"]] = p;
  ASSERT_EQ(parts.size(), 3u);  // parts 1, 2, 3; the run's part 9 is not there
  EXPECT_NEAR(parts[body::PartNames()[2]]["fleiss_kappa"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(parts[body::PartNames()[1]]["fleiss_kappa"].get<double>(), -1.0 / 3.0, 1e-12);

  const auto& p = r["poses"];
  EXPECT_EQ(p["items"], 1);
  const auto& row = p["pairs"][0];
  EXPECT_NEAR(row["translation_cm"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(row["rotation_deg"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(row["scale_ratio"].get<double>(), 1.1, 1e-12);
  EXPECT_TRUE(row["object_iou_difference"].is_null());
  EXPECT_EQ(row["iou_unavailable"], "no camera");

  const std::string md = AgreementMarkdown(r);
  EXPECT_THAT(md, HasSubstr("| alice · bob | 4 | 0.750 | 0.500 |"));
  EXPECT_THAT(md, HasSubstr("Fleiss' κ 0.467"));
  EXPECT_THAT(md, HasSubstr("| c/s0 | alice · bob | 5.00 | 10.00 | 1.1000 |"));
}

}  // namespace
}  // namespace hoi::store
