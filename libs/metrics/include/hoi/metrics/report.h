#pragma once
// Report writers for batch evaluations: per-sample JSON/CSV rows, per-method (and
// per-category) mean/median summaries, Markdown tables in the form of the paper's Table 1
// (object pose) and Table 2 (Co², collision, contact), and an SVG of the error distributions.

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hoi::metrics {

// One evaluated (sample, method).
struct EvalRecord {
  std::string sample;    // "<category>/<sample_id>"
  std::string category;
  std::string method;    // stage evaluated, e.g. "coarse"
  std::map<std::string, double> values;  // metric → value (MetricNames())
  std::vector<std::string> errors;       // groups that could not be computed
};

struct MetricSummary {
  int count = 0;      // records that have the metric
  double mean = 0;
  double median = 0;  // of an even count: mean of the two middle values
};
using MethodSummary = std::map<std::string, MetricSummary>;  // metric → summary

// method → metric → summary over `records` (only those of `category` when non-empty).
std::map<std::string, MethodSummary> Summarize(const std::vector<EvalRecord>& records,
                                               const std::string& category = {});

nlohmann::json RecordToJson(const EvalRecord& record);
// {"methods": {m: {metric: {count, mean, median}}}, "categories": {c: {m: {...}}},
//  "samples": n, "records": n, "failed_groups": n} plus whatever `extra` holds.
nlohmann::json SummaryToJson(const std::vector<EvalRecord>& records, const nlohmann::json& extra = {});
// Header: sample,category,method,<MetricNames()...>,errors. Empty cell = not computed.
std::string RecordsToCsv(const std::vector<EvalRecord>& records);
// Markdown: Table 1 (Scale, Translation cm, Rotation ‖·‖_F, Rotation °, Cf distance cm),
// Table 2 (Co², Collision, Contact), IoUs, medians, and a per-category breakdown; one row per
// method in `methods` order. `note` is printed under the title.
std::string MarkdownReport(const std::vector<EvalRecord>& records,
                           const std::vector<std::string>& methods, const std::string& note);
// Box plots (min, quartiles, median, max, mean marker) of `metrics` per method, as SVG 1.1.
std::string ErrorDistributionSvg(const std::vector<EvalRecord>& records,
                                 const std::vector<std::string>& methods,
                                 const std::vector<std::string>& metrics);

}  // namespace hoi::metrics
