// CI gates over summary.json (docs/metrics.md §13): the expression language (and/or,
// method-qualified keys, absent keys, malformed input) and the baseline comparison.
#include "hoi/metrics/gates.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "hoi/core/error.h"

namespace hoi::metrics {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

nlohmann::json Summary(double co2_a, double co2_b, double iou_b) {
  return {{"methods",
           {{"coarse", {{"co2", {{"mean", co2_a}, {"median", co2_a}, {"count", 10}}}}},
            {"gs+depth",
             {{"co2", {{"mean", co2_b}, {"median", co2_b}, {"count", 10}}},
              {"iou_object", {{"mean", iou_b}, {"count", 10}}}}}}},
          {"coverage", {{"coarse", {{"fraction", 1.0}}}, {"gs+depth", {{"fraction", 0.97}}}}}};
}

TEST(Gates, FailIfHoldsForAnyMethodAndNamesTheFigures) {
  const auto s = Summary(0.3, 0.1, 0.8);
  const GateOutcome a = EvaluateFailIf("co2.mean > 0.2", s);
  EXPECT_TRUE(a.failed);
  EXPECT_THAT(a.lines, ElementsAre("coarse: co2.mean = 0.3 > 0.2"));
  EXPECT_FALSE(EvaluateFailIf("co2.mean>0.5", s).failed);
  // A qualified key pins the method ("gs+depth" contains no dot but a '+').
  EXPECT_FALSE(EvaluateFailIf("gs+depth.co2.mean > 0.2", s).failed);
  EXPECT_TRUE(EvaluateFailIf("gs+depth.coverage < 0.98", s).failed);
  // and binds tighter than or.
  // coarse has no IoU: an absent figure counts as holding, so the gate fails (loudly) for coarse.
  EXPECT_TRUE(EvaluateFailIf("co2.mean > 0.2 and iou_object.mean < 0.5", s).failed);
  EXPECT_FALSE(EvaluateFailIf("gs+depth.co2.mean > 0.2 and gs+depth.iou_object.mean < 0.5", s).failed);
  EXPECT_TRUE(EvaluateFailIf("co2.mean > 0.5 or gs+depth.iou_object.mean < 0.9", s).failed);
  EXPECT_FALSE(EvaluateFailIf("co2.mean > 0.5 or gs+depth.iou_object.mean < 0.5 and co2.count == 10", s).failed);
}

TEST(Gates, AbsentKeysFailAndMalformedExpressionsThrow) {
  const auto s = Summary(0.3, 0.1, 0.8);
  const GateOutcome g = EvaluateFailIf("chamfer_cm.mean > 5", s);
  EXPECT_TRUE(g.failed);
  EXPECT_THAT(g.lines[0], HasSubstr("chamfer_cm.mean is not in the summary"));
  EXPECT_THROW(EvaluateFailIf("co2.mean >> 1", s), Error);
  EXPECT_THROW(EvaluateFailIf("co2.mean > abc", s), Error);
  EXPECT_THROW(EvaluateFailIf("co2.mean > 1 xor co2.mean < 0", s), Error);
  EXPECT_THROW(EvaluateFailIf("", s), Error);
}

TEST(Gates, BaselineRegressionsRespectTheDirectionAndTheTolerance) {
  const auto base = Summary(0.2, 0.1, 0.8);
  EXPECT_FALSE(CompareToBaseline(base, base, 0).failed);
  // Co² up 4 % with a 5 % tolerance: fine; IoU up (better): fine.
  EXPECT_FALSE(CompareToBaseline(Summary(0.208, 0.1, 0.9), base, 0.05).failed);
  const GateOutcome worse = CompareToBaseline(Summary(0.25, 0.1, 0.7), base, 0.05);
  EXPECT_TRUE(worse.failed);
  ASSERT_EQ(worse.lines.size(), 2u);
  EXPECT_THAT(worse.lines[0], HasSubstr("coarse: co2.mean = 0.25, baseline 0.2 (+25%"));
  EXPECT_THAT(worse.lines[1], HasSubstr("gs+depth: iou_object.mean = 0.7, baseline 0.8"));
  nlohmann::json fewer = base;
  fewer["methods"].erase("coarse");
  fewer["coverage"]["gs+depth"]["fraction"] = 0.9;
  const GateOutcome gone = CompareToBaseline(fewer, base, 0.05);
  EXPECT_TRUE(gone.failed);
  EXPECT_THAT(gone.lines[0], HasSubstr("coarse: in the baseline, not evaluated now"));
  EXPECT_THAT(gone.lines.back(), HasSubstr("gs+depth: coverage = 0.9000, baseline 0.9700"));
}

}  // namespace
}  // namespace hoi::metrics
