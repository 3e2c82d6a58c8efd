// Summaries of batch evaluations (docs/metrics.md, "Summaries"): mean, median of an even
// and an odd count, non-finite values skipped, per-category filtering.
#include "hoi/metrics/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hoi::metrics {
namespace {

EvalRecord Record(const std::string& sample, const std::string& category, const std::string& method,
                  std::map<std::string, double> values) {
  return EvalRecord{sample, category, method, std::move(values), {}, {}};
}

TEST(Summarize, MeanAndMedianOfEvenAndOddCountsSkippingNonFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<EvalRecord> records = {
      Record("a/1", "a", "coarse", {{"translation_cm", 4.0}, {"co2", 5.0}}),
      Record("a/2", "a", "coarse", {{"translation_cm", 1.0}, {"co2", nan}}),
      Record("b/3", "b", "coarse", {{"translation_cm", 3.0}, {"co2", 1.0}}),
      Record("b/4", "b", "coarse", {{"translation_cm", 2.0}, {"co2", 3.0}}),
      Record("b/5", "b", "coarse", {{"translation_cm", inf}}),
      Record("a/1", "a", "optimized", {{"translation_cm", 10.0}}),
  };
  const auto all = Summarize(records);
  ASSERT_EQ(all.size(), 2u);
  ASSERT_TRUE(all.count("coarse") && all.at("coarse").count("translation_cm") && all.at("coarse").count("co2"));
  const MetricSummary t = all.at("coarse").at("translation_cm");
  EXPECT_EQ(t.count, 4);  // the infinite value is not counted
  EXPECT_DOUBLE_EQ(t.mean, 2.5);
  EXPECT_DOUBLE_EQ(t.median, 2.5);  // even count: mean of 2 and 3
  const MetricSummary c = all.at("coarse").at("co2");
  EXPECT_EQ(c.count, 3);
  EXPECT_DOUBLE_EQ(c.mean, 3.0);
  EXPECT_DOUBLE_EQ(c.median, 3.0);  // odd count: the middle of {1, 3, 5}, not the mean of two
  EXPECT_EQ(all.at("optimized").at("translation_cm").count, 1);

  const auto only_b = Summarize(records, "b");
  ASSERT_EQ(only_b.size(), 1u);
  ASSERT_TRUE(only_b.count("coarse"));
  const MetricSummary tb = only_b.at("coarse").at("translation_cm");
  EXPECT_EQ(tb.count, 2);
  EXPECT_DOUBLE_EQ(tb.mean, 2.5);
  EXPECT_DOUBLE_EQ(tb.median, 2.5);
  const MetricSummary cb = only_b.at("coarse").at("co2");
  EXPECT_DOUBLE_EQ(cb.median, 2.0);
}

TEST(Summarize, SummaryJsonCountsSamplesRecordsAndFailedGroups) {
  std::vector<EvalRecord> records = {Record("a/1", "a", "coarse", {{"scale", 0.1}}),
                                     Record("a/1", "a", "optimized", {{"scale", 0.3}}),
                                     Record("b/2", "b", "coarse", {{"scale", 0.2}})};
  records[2].errors = {"iou: no masks", "contact: no part map"};
  const nlohmann::json j = SummaryToJson(records, {{"reference", "ground_truth"}});
  EXPECT_EQ(j.at("samples"), 2);
  EXPECT_EQ(j.at("records"), 3);
  EXPECT_EQ(j.at("failed_groups"), 2);
  EXPECT_EQ(j.at("reference"), "ground_truth");
  EXPECT_DOUBLE_EQ(j.at("methods").at("coarse").at("scale").at("mean").get<double>(), 0.15);
  EXPECT_DOUBLE_EQ(j.at("categories").at("b").at("coarse").at("scale").at("median").get<double>(), 0.2);
  EXPECT_FALSE(j.at("categories").at("b").contains("optimized"));
}

}  // namespace
}  // namespace hoi::metrics
