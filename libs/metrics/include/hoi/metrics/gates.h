#pragma once
// CI gates over an evaluation's summary.json (docs/metrics.md §13): `--fail-if`
// expressions and the comparison with a baseline summary.
//
// Expression language: clauses `KEY OP NUMBER` joined by `and` / `or` (`and` binds tighter;
// no parentheses), OP one of < <= > >= == !=. KEY is `[METHOD.]METRIC.FIELD`, FIELD a field of
// a metric's summary (mean, median, count, mean_ci_low, mean_ci_high, median_ci_low,
// median_ci_high), `[METHOD.]coverage` (the method's covered fraction of the samples), or
// `[METHOD.]mssd_auc` / `[METHOD.]mspd_auc` (BOP-style recall areas).
// Without METHOD the expression is evaluated for every method of the summary and fails when it
// holds for any of them; a KEY absent from the summary makes the gate fail (it says so).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace hoi::metrics {

struct GateOutcome {
  bool failed = false;
  std::vector<std::string> lines;  // the offending figures, one per line
};

// Throws hoi::Error on a malformed expression (naming the token).
GateOutcome EvaluateFailIf(const std::string& expression, const nlohmann::json& summary);

// Regression against `baseline` (an earlier summary.json): for every method and metric with a
// mean in both, the mean got worse (by LowerIsBetter) by more than tolerance · |baseline mean|
// (+1e-12). A method of the baseline missing now, or a coverage that fell, is a regression too.
GateOutcome CompareToBaseline(const nlohmann::json& summary, const nlohmann::json& baseline, double tolerance);

}  // namespace hoi::metrics
