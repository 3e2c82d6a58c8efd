#pragma once
// Report writers for batch evaluations: per-sample JSON/CSV rows, per-method, per-category and
// per-verb mean/median summaries with bootstrap confidence intervals, paired comparisons of
// methods, Markdown tables in the form of the paper's Table 1 (object pose) and Table 2 (Co²,
// collision, contact), a self-contained HTML report with SVG plots, and an SVG of the error
// distributions. Every summary groups the records in one pass (O(records)).

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "hoi/metrics/statistics.h"

namespace hoi {
class ThreadPool;
}

namespace hoi::metrics {

// One evaluated (sample, method).
struct EvalRecord {
  std::string sample;  // "<category>/<sample_id>"
  std::string category;
  std::string method;                    // stage evaluated, e.g. "coarse"
  std::map<std::string, double> values;  // metric → value (MetricNames())
  std::vector<std::string> errors;       // groups that could not be computed
  std::vector<std::string> verbs;        // interaction verbs of the sample (HOI triplets); may be empty
};

struct MetricSummary {
  int count = 0;  // records that have the metric
  double mean = 0;
  double median = 0;                           // of an even count: mean of the two middle values
  std::optional<Interval> mean_ci, median_ci;  // bootstrap intervals (SummaryOptions)
};
using MethodSummary = std::map<std::string, MetricSummary>;  // metric → summary

// How many of the samples a method has a record without a "pose:" error for.
struct Coverage {
  int covered = 0, samples = 0;
  double fraction() const { return samples > 0 ? static_cast<double>(covered) / samples : 0.0; }
};

struct SummaryOptions {
  int bootstrap_resamples = 1000;  // 0: no confidence intervals
  std::uint64_t bootstrap_seed = 20250603;
  double level = 0.95;
  // Also for the per-category and per-verb summaries (as many resamples again as the
  // methods' own, spread over small series: off by default; hoi-eval --bootstrap-groups).
  bool category_intervals = false;
  std::vector<std::pair<std::string, std::string>> compare;  // (A, B): paired comparisons
  // Execution only, not part of any result: the series' intervals (and WriteReportFolder's
  // per-sample files) are computed on this pool when set, on the calling thread otherwise. Each
  // series draws from its own seed, so every number is the same for any pool size.
  ThreadPool* pool = nullptr;
};

struct ContactCounts {
  double tp = 0, fp = 0, fn = 0;
  double precision() const;  // the rules of docs/metrics.md §8 for empty sets
  double recall() const;
  double f1() const;
};

// BOP-style recall of one method over MssdThresholds() / MspdThresholds(): the fraction of its
// records (a record without the value — no pose, no camera — counts as a miss) below each.
struct BopRecall {
  int records = 0;
  std::vector<int> mssd_hits, mspd_hits;  // per threshold
  bool any_mspd = false;
  std::vector<double> MssdRecall() const;
  std::vector<double> MspdRecall() const;
  double MssdAuc() const;  // mean of the recalls (BOP's AR_MSSD)
  double MspdAuc() const;
};

struct Summaries {
  std::map<std::string, MethodSummary> methods;                                // method → metric → summary
  std::map<std::string, std::map<std::string, MethodSummary>> categories;      // category → method → …
  std::map<std::string, std::map<std::string, MethodSummary>> verbs;           // verb → method → …
  std::map<std::string, std::map<std::string, PairedComparison>> comparisons;  // "A vs B" → metric → …
  std::map<std::string, ContactCounts> contact_micro;                          // method → summed contact_tp/fp/fn
  std::map<std::string, ContactCounts> contact_vertex_micro;  // method → summed contact_vertex_tp/fp/fn
  std::map<std::string, BopRecall> bop;                       // method → recall over thresholds
  std::set<std::string> samples;
  int failed_groups = 0;
};

// Everything above in one pass over the records (plus the bootstrap per series).
Summaries SummarizeAll(const std::vector<EvalRecord>& records, const SummaryOptions& options = {});

// method → metric → summary over `records` (only those of `category` when non-empty); no
// intervals. One pass; for every category at once use SummarizeAll.
std::map<std::string, MethodSummary> Summarize(const std::vector<EvalRecord>& records,
                                               const std::string& category = {});

nlohmann::json RecordToJson(const EvalRecord& record);
// {"methods": {m: {metric: {count, mean, median[, mean_ci, median_ci]}}}, "categories": {c: {m: {...}}},
//  "verbs": {v: {m: {...}}}, "comparisons": {...}, "contact_micro": {...}, "coverage": {...},
//  "samples": n, "records": n, "failed_groups": n} plus whatever `extra` holds.
nlohmann::json SummaryToJson(const Summaries& summaries, const std::vector<EvalRecord>& records,
                             const nlohmann::json& extra = {}, const std::map<std::string, Coverage>& coverage = {},
                             const SummaryOptions& options = {});
nlohmann::json SummaryToJson(const std::vector<EvalRecord>& records, const nlohmann::json& extra = {});
// Header: sample,category,method,<MetricNames()...>,errors. Empty cell = not computed.
std::string RecordsToCsv(const std::vector<EvalRecord>& records);
// Markdown: Table 1 (Scale, Translation cm, Rotation ‖·‖_F, Rotation °, Cf distance cm),
// Table 2 (Co², Collision, Contact), IoUs, medians, confidence intervals, comparisons, and the
// per-category and per-verb breakdowns; one row per method in `methods` order. `note` is
// printed under the title.
std::string MarkdownReport(const Summaries& summaries, const std::vector<EvalRecord>& records,
                           const std::vector<std::string>& methods, const std::string& note);
std::string MarkdownReport(const std::vector<EvalRecord>& records, const std::vector<std::string>& methods,
                           const std::string& note);
// A self-contained HTML page (no external resources): a leaderboard over `methods`, the
// Table 1/2 figures with confidence intervals, per-category and per-verb tables, comparisons,
// and inline SVG plots — error CDFs per method (translation, rotation, Chamfer, Co²), per-
// category bars of the mean translation, Co² against translation per sample.
std::string HtmlReport(const Summaries& summaries, const std::vector<EvalRecord>& records,
                       const std::vector<std::string>& methods, const std::string& note);
// Box plots (min, quartiles, median, max, mean marker) of `metrics` per method, as SVG 1.1.
std::string ErrorDistributionSvg(const std::vector<EvalRecord>& records, const std::vector<std::string>& methods,
                                 const std::vector<std::string>& metrics);

struct ReportInputs {
  std::vector<std::string> methods;  // report order
  nlohmann::json summary_extra;      // merged into summary.json (tool, config, …)
  std::string note;                  // under the reports' titles
  std::map<std::string, Coverage> coverage;
  SummaryOptions summary;
};

// Writes OUT/samples/<sample>.json, samples.json, samples.csv, summary.json, report.md,
// report.html and errors.svg. Every file is written to a temporary name and renamed into place
// (a killed run never leaves half a file); the per-sample files are not fsync'd one by one —
// the folder is fsync'd once at the end. Returns summary.json's content.
nlohmann::json WriteReportFolder(const std::filesystem::path& out, const std::vector<EvalRecord>& records,
                                 const ReportInputs& inputs);

}  // namespace hoi::metrics
