#include "hoi/metrics/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/html.h"
#include "hoi/core/thread_pool.h"
#include "hoi/metrics/bop.h"
#include "hoi/metrics/sample_evaluator.h"

namespace hoi::metrics {

namespace {

double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::nan("");
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(sorted.size() - 1, lo + 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

std::string CsvEscape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string MdEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string Cell(const MethodSummary& s, const std::string& metric, bool median, int digits) {
  auto it = s.find(metric);
  if (it == s.end() || it->second.count == 0) return "–";
  return fmt::format("{:.{}f}", median ? it->second.median : it->second.mean, digits);
}

int Count(const MethodSummary& s) {
  int n = 0;
  for (const auto& [k, v] : s) n = std::max(n, v.count);
  return n;
}

struct Column {
  const char* title;
  const char* metric;
  int digits;
};

void Table(std::string& out, const std::map<std::string, MethodSummary>& summary,
           const std::vector<std::string>& methods, const std::vector<Column>& cols, bool median) {
  out += "| Method | N |";
  for (const auto& c : cols) out += fmt::format(" {} |", c.title);
  out += "\n|---|---:|";
  for (std::size_t i = 0; i < cols.size(); ++i) out += "---:|";
  out += "\n";
  for (const auto& m : methods) {
    auto it = summary.find(m);
    static const MethodSummary kEmpty;
    const MethodSummary& s = it == summary.end() ? kEmpty : it->second;
    out += fmt::format("| {} | {} |", MdEscape(m), Count(s));
    for (const auto& c : cols) out += fmt::format(" {} |", Cell(s, c.metric, median, c.digits));
    out += "\n";
  }
  out += "\n";
}

const std::vector<Column>& PoseColumns() {
  static const std::vector<Column> c = {{"Scale↓", "scale", 3},
                                        {"Translation (cm)↓", "translation_cm", 2},
                                        {"along ray (cm)↓", "translation_ray_cm", 2},
                                        {"across (cm)↓", "translation_image_cm", 2},
                                        {"Rotation↓", "rotation_frobenius", 3},
                                        {"Rotation (°)↓", "rotation_deg", 2},
                                        {"Cf Distance (cm)↓", "chamfer_cm", 2}};
  return c;
}
const std::vector<Column>& InteractionColumns() {
  static const std::vector<Column> c = {{"Co²↓", "co2", 3}, {"Collision↓", "collision", 3}, {"Contact↓", "contact", 3}};
  return c;
}
const std::vector<Column>& IouColumns() {
  static const std::vector<Column> c = {
      {"IoU human↑", "iou_human", 4}, {"IoU object↑", "iou_object", 4}, {"IoU human+object↑", "iou_human_object", 4}};
  return c;
}

// One series' summary; `seed` 0 with resamples > 0 still draws (the seed is mixed by the caller).
MetricSummary Finish(std::vector<double>& v, const SummaryOptions& o, std::uint64_t seed, bool intervals) {
  MetricSummary ms;
  ms.count = static_cast<int>(v.size());
  double sum = 0;
  for (double x : v) sum += x;
  ms.mean = sum / static_cast<double>(v.size());
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  const double upper = v[n / 2];
  if (n % 2 == 1) {
    ms.median = upper;
  } else {
    ms.median = 0.5 * (*std::max_element(v.begin(), v.begin() + n / 2) + upper);
  }
  if (intervals && o.bootstrap_resamples > 0) {
    const BootstrapResult b = Bootstrap(v, o.bootstrap_resamples, seed, o.level);
    ms.mean_ci = b.mean;
    ms.median_ci = b.median;
  }
  return ms;
}

using Series = std::map<std::string, std::map<std::string, std::vector<double>>>;  // method → metric → values

std::map<std::string, MethodSummary> FinishGroup(Series& series, const SummaryOptions& o, const std::string& group,
                                                 bool intervals) {
  struct Task {
    const std::string* method;
    const std::string* metric;
    std::vector<double>* values;
    MetricSummary result;
  };
  std::vector<Task> tasks;
  for (auto& [method, metrics] : series) {
    for (auto& [metric, v] : metrics) tasks.push_back({&method, &metric, &v, {}});
  }
  const auto body = [&](std::size_t i) {
    Task& t = tasks[i];
    t.result = Finish(*t.values, o, SeriesSeed(o.bootstrap_seed, group + "\x1f" + *t.method, *t.metric), intervals);
  };
  const bool parallel = o.pool != nullptr && intervals && o.bootstrap_resamples > 0 && tasks.size() > 1;
  if (parallel) {
    o.pool->ParallelFor(0, tasks.size(), body);
  } else {
    for (std::size_t i = 0; i < tasks.size(); ++i) body(i);
  }
  std::map<std::string, MethodSummary> out;
  for (auto& t : tasks) out[*t.method][*t.metric] = t.result;
  return out;
}

std::string Fixed(double v, int digits) { return fmt::format("{:.{}f}", v, digits); }

std::string CiCell(const MethodSummary& s, const std::string& metric, int digits) {
  auto it = s.find(metric);
  if (it == s.end() || it->second.count == 0) return "–";
  const MetricSummary& m = it->second;
  if (!m.mean_ci) return Fixed(m.mean, digits);
  return fmt::format("{} [{}, {}]", Fixed(m.mean, digits), Fixed(m.mean_ci->low, digits),
                     Fixed(m.mean_ci->high, digits));
}

// The leaderboard's ranking metric: Co² when any method has it, else translation.
std::string RankingMetric(const std::map<std::string, MethodSummary>& methods) {
  for (const char* k : {"co2", "translation_cm", "chamfer_cm"}) {
    for (const auto& [m, s] : methods) {
      if (s.count(k)) return k;
    }
  }
  return {};
}

std::vector<std::string> Leaderboard(const std::map<std::string, MethodSummary>& summary,
                                     const std::vector<std::string>& methods, const std::string& metric) {
  std::vector<std::string> order = methods;
  auto value = [&](const std::string& m) -> double {
    auto it = summary.find(m);
    if (it == summary.end() || !it->second.count(metric)) return INFINITY;
    const double v = it->second.at(metric).mean;
    return LowerIsBetter(metric) ? v : -v;
  };
  std::stable_sort(order.begin(), order.end(), [&](const auto& a, const auto& b) { return value(a) < value(b); });
  return order;
}

const std::vector<Column>& LeaderboardColumns() {
  static const std::vector<Column> c = {{"Co²↓", "co2", 3},
                                        {"Translation (cm)↓", "translation_cm", 2},
                                        {"Rotation (°)↓", "rotation_deg", 2},
                                        {"Cf Distance (cm)↓", "chamfer_cm", 2},
                                        {"IoU object↑", "iou_object", 4},
                                        {"Contact F1↑", "contact_f1", 3}};
  return c;
}

const std::vector<Column>& BopColumns() {
  static const std::vector<Column> c = {{"ADD (cm)↓", "add_cm", 2},
                                        {"ADD-S (cm)↓", "adds_cm", 2},
                                        {"MSSD (cm)↓", "mssd_cm", 2},
                                        {"MSPD (px)↓", "mspd_px", 1}};
  return c;
}

const std::vector<Column>& ContactPredictionColumns() {
  static const std::vector<Column> c = {{"Contact precision↑", "contact_precision", 3},
                                        {"Contact recall↑", "contact_recall", 3},
                                        {"Contact F1↑", "contact_f1", 3}};
  return c;
}

const std::vector<Column>& VertexContactColumns() {
  static const std::vector<Column> c = {{"Vertex precision↑", "contact_vertex_precision", 3},
                                        {"Vertex recall↑", "contact_vertex_recall", 3},
                                        {"Vertex F1↑", "contact_vertex_f1", 3},
                                        {"Geodesic (cm)↓", "contact_vertex_geodesic_cm", 2},
                                        {"Geodesic, missed (cm)↓", "contact_vertex_geodesic_missed_cm", 2}};
  return c;
}

const std::vector<Column>& HumanColumns() {
  static const std::vector<Column> c = {{"MPJPE (mm)↓", "human_mpjpe_mm", 1},
                                        {"PA-MPJPE (mm)↓", "human_pa_mpjpe_mm", 1},
                                        {"MPVPE (mm)↓", "human_mpvpe_mm", 1},
                                        {"PA-MPVPE (mm)↓", "human_pa_mpvpe_mm", 1},
                                        {"IoU human (predicted)↑", "iou_human_pred", 4}};
  return c;
}

bool AnyHas(const std::map<std::string, MethodSummary>& s, const std::vector<Column>& cols) {
  for (const auto& [m, ms] : s)
    for (const auto& c : cols)
      if (ms.count(c.metric)) return true;
  return false;
}

nlohmann::json SummaryMapToJson(const std::map<std::string, MethodSummary>& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [method, metrics] : s) {
    for (const auto& [metric, ms] : metrics) {
      nlohmann::json e = {{"count", ms.count}, {"mean", ms.mean}, {"median", ms.median}};
      if (ms.mean_ci) {
        e["mean_ci_low"] = ms.mean_ci->low;
        e["mean_ci_high"] = ms.mean_ci->high;
      }
      if (ms.median_ci) {
        e["median_ci_low"] = ms.median_ci->low;
        e["median_ci_high"] = ms.median_ci->high;
      }
      j[method][metric] = e;
    }
  }
  return j;
}

}  // namespace

namespace {
std::vector<double> Recall(const std::vector<int>& hits, int records) {
  std::vector<double> out;
  for (int h : hits) out.push_back(records > 0 ? static_cast<double>(h) / records : 0.0);
  return out;
}
double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}
}  // namespace

std::vector<double> BopRecall::MssdRecall() const { return Recall(mssd_hits, records); }
std::vector<double> BopRecall::MspdRecall() const { return Recall(mspd_hits, records); }
double BopRecall::MssdAuc() const { return Mean(MssdRecall()); }
double BopRecall::MspdAuc() const { return Mean(MspdRecall()); }

double ContactCounts::precision() const {
  if (tp + fp > 0) return tp / (tp + fp);
  return fn > 0 ? 0.0 : 1.0;  // nothing predicted: right only when nothing was in contact
}
double ContactCounts::recall() const {
  if (tp + fn > 0) return tp / (tp + fn);
  return fp > 0 ? 0.0 : 1.0;  // nothing in contact: right only when nothing was predicted
}
double ContactCounts::f1() const {
  const double d = 2 * tp + fp + fn;
  return d > 0 ? 2 * tp / d : 1.0;
}

Summaries SummarizeAll(const std::vector<EvalRecord>& records, const SummaryOptions& options) {
  Summaries out;
  Series methods;
  std::map<std::string, Series> categories, verbs;
  for (const auto& r : records) {
    out.samples.insert(r.sample);
    out.failed_groups += static_cast<int>(r.errors.size());
    auto& m = methods[r.method];
    auto& c = categories[r.category][r.method];
    std::vector<std::map<std::string, std::vector<double>>*> per_verb;
    for (const auto& v : r.verbs) per_verb.push_back(&verbs[v][r.method]);
    for (const auto& [k, v] : r.values) {
      if (!std::isfinite(v)) continue;
      m[k].push_back(v);
      c[k].push_back(v);
      for (auto* pv : per_verb) (*pv)[k].push_back(v);
    }
    BopRecall& bop = out.bop[r.method];
    if (bop.mssd_hits.empty()) {
      bop.mssd_hits.assign(MssdThresholds().size(), 0);
      bop.mspd_hits.assign(MspdThresholds().size(), 0);
    }
    ++bop.records;
    if (const auto it = r.values.find("mssd_rel"); it != r.values.end() && std::isfinite(it->second)) {
      for (std::size_t k = 0; k < MssdThresholds().size(); ++k) bop.mssd_hits[k] += it->second < MssdThresholds()[k];
    }
    if (const auto it = r.values.find("mspd_px"); it != r.values.end() && std::isfinite(it->second)) {
      bop.any_mspd = true;
      for (std::size_t k = 0; k < MspdThresholds().size(); ++k) bop.mspd_hits[k] += it->second < MspdThresholds()[k];
    }
    for (const auto& [prefix, micro] :
         {std::pair{"contact_", &out.contact_micro}, std::pair{"contact_vertex_", &out.contact_vertex_micro}}) {
      const std::string p = prefix;
      const auto tp = r.values.find(p + "tp");
      if (tp == r.values.end()) continue;
      ContactCounts& cc = (*micro)[r.method];
      cc.tp += tp->second;
      cc.fp += r.values.count(p + "fp") ? r.values.at(p + "fp") : 0;
      cc.fn += r.values.count(p + "fn") ? r.values.at(p + "fn") : 0;
    }
  }
  for (const auto& [a, b] : options.compare) {
    // Paired by sample: one pass over the records per comparison.
    std::map<std::string, std::map<std::string, std::pair<double, double>>> pairs;  // metric → sample → (a, b)
    for (const auto& r : records) {
      if (r.method != a && r.method != b) continue;
      for (const auto& [k, v] : r.values) {
        auto [it, fresh] = pairs[k].try_emplace(r.sample, NAN, NAN);
        (r.method == a ? it->second.first : it->second.second) = v;
      }
    }
    auto& cmp = out.comparisons[a + " vs " + b];
    for (const auto& [metric, by_sample] : pairs) {
      std::vector<double> va, vb;
      for (const auto& [sample, ab] : by_sample) {
        va.push_back(ab.first);
        vb.push_back(ab.second);
      }
      const PairedComparison pc = ComparePaired(va, vb, LowerIsBetter(metric));
      if (pc.pairs > 0) cmp[metric] = pc;
    }
  }
  out.methods = FinishGroup(methods, options, "", true);
  for (auto& [c, series] : categories)
    out.categories[c] = FinishGroup(series, options, "c:" + c, options.category_intervals);
  for (auto& [v, series] : verbs) out.verbs[v] = FinishGroup(series, options, "v:" + v, options.category_intervals);
  return out;
}

std::map<std::string, MethodSummary> Summarize(const std::vector<EvalRecord>& records, const std::string& category) {
  Series values;
  for (const auto& r : records) {
    if (!category.empty() && r.category != category) continue;
    auto& per_method = values[r.method];
    for (const auto& [k, v] : r.values) {
      if (std::isfinite(v)) per_method[k].push_back(v);
    }
  }
  SummaryOptions none;
  none.bootstrap_resamples = 0;
  return FinishGroup(values, none, "", false);
}

nlohmann::json RecordToJson(const EvalRecord& r) {
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [k, v] : r.values) values[k] = v;
  nlohmann::json j = {
      {"sample", r.sample}, {"category", r.category}, {"method", r.method}, {"values", values}, {"errors", r.errors}};
  if (!r.verbs.empty()) j["verbs"] = r.verbs;
  return j;
}

nlohmann::json SummaryToJson(const Summaries& s, const std::vector<EvalRecord>& records, const nlohmann::json& extra,
                             const std::map<std::string, Coverage>& coverage, const SummaryOptions& options) {
  nlohmann::json j = extra.is_object() ? extra : nlohmann::json::object();
  j["methods"] = SummaryMapToJson(s.methods);
  j["categories"] = nlohmann::json::object();
  for (const auto& [c, m] : s.categories) j["categories"][c] = SummaryMapToJson(m);
  j["verbs"] = nlohmann::json::object();
  for (const auto& [v, m] : s.verbs) j["verbs"][v] = SummaryMapToJson(m);
  if (options.bootstrap_resamples > 0) {
    j["bootstrap"] = {{"resamples", options.bootstrap_resamples},
                      {"seed", options.bootstrap_seed},
                      {"level", options.level},
                      {"method", "percentile"}};
  }
  if (!s.comparisons.empty()) {
    j["comparisons"] = nlohmann::json::object();
    for (const auto& [name, metrics] : s.comparisons) {
      for (const auto& [metric, pc] : metrics) {
        j["comparisons"][name][metric] = {{"pairs", pc.pairs},
                                          {"wins", pc.wins},
                                          {"losses", pc.losses},
                                          {"ties", pc.ties},
                                          {"mean_difference", pc.mean_difference},
                                          {"median_difference", pc.median_difference},
                                          {"wilcoxon_p", pc.p_value},
                                          {"lower_is_better", LowerIsBetter(metric)}};
      }
    }
  }
  for (const auto& [key, micro] :
       {std::pair{"contact_micro", &s.contact_micro}, std::pair{"contact_vertex_micro", &s.contact_vertex_micro}}) {
    for (const auto& [m, c] : *micro) {
      j[key][m] = {{"tp", c.tp},           {"fp", c.fp},  {"fn", c.fn}, {"precision", c.precision()},
                   {"recall", c.recall()}, {"f1", c.f1()}};
    }
  }
  for (const auto& [m, b] : s.bop) {
    if (!(s.methods.count(m) && s.methods.at(m).count("mssd_rel"))) continue;  // no BOP errors (no reference)
    j["bop"][m] = {{"records", b.records},
                   {"mssd_thresholds", MssdThresholds()},
                   {"mssd_recall", b.MssdRecall()},
                   {"mssd_auc", b.MssdAuc()}};
    if (b.any_mspd) {
      j["bop"][m]["mspd_thresholds_px"] = MspdThresholds();
      j["bop"][m]["mspd_recall"] = b.MspdRecall();
      j["bop"][m]["mspd_auc"] = b.MspdAuc();
    }
  }
  if (!coverage.empty()) {
    for (const auto& [m, c] : coverage) {
      j["coverage"][m] = {{"covered", c.covered}, {"samples", c.samples}, {"fraction", c.fraction()}};
    }
  }
  j["samples"] = s.samples.size();
  j["records"] = records.size();
  j["failed_groups"] = s.failed_groups;
  return j;
}

nlohmann::json SummaryToJson(const std::vector<EvalRecord>& records, const nlohmann::json& extra) {
  SummaryOptions o;
  o.bootstrap_resamples = 0;
  return SummaryToJson(SummarizeAll(records, o), records, extra, {}, o);
}

std::string RecordsToCsv(const std::vector<EvalRecord>& records) {
  std::string out = "sample,category,method";
  for (const auto& n : MetricNames()) out.append(",").append(n);
  out += ",errors\n";
  for (const auto& r : records) {
    out.append(CsvEscape(r.sample)).append(",").append(CsvEscape(r.category)).append(",").append(CsvEscape(r.method));
    for (const auto& n : MetricNames()) {
      auto it = r.values.find(n);
      out += ",";
      if (it != r.values.end()) out += fmt::format("{:.9g}", it->second);
    }
    std::string errors;
    for (const auto& e : r.errors) {
      if (!errors.empty()) errors += "; ";
      errors += e;
    }
    out.append(",").append(CsvEscape(errors)).append("\n");
  }
  return out;
}

std::string MarkdownReport(const Summaries& all, const std::vector<EvalRecord>& records,
                           const std::vector<std::string>& methods, const std::string& note) {
  std::string out = "# hoi-eval report\n\n";
  if (!note.empty()) out += note + "\n\n";
  const auto& summary = all.methods;
  const std::string rank = RankingMetric(summary);
  if (!rank.empty() && methods.size() > 1) {
    out += fmt::format("## Leaderboard (by mean {}, {})\n\n", rank,
                       LowerIsBetter(rank) ? "lower is better" : "higher is better");
    Table(out, summary, Leaderboard(summary, methods, rank), LeaderboardColumns(), false);
  }
  out += "## Object pose (Table 1 form, means)\n\n";
  Table(out, summary, methods, PoseColumns(), false);
  out += "## Collision and contact (Table 2 form, means)\n\n";
  Table(out, summary, methods, InteractionColumns(), false);
  out += "## Projection IoU (means)\n\n";
  Table(out, summary, methods, IouColumns(), false);
  if (AnyHas(summary, ContactPredictionColumns())) {
    out += "## Contact prediction (per-sample means = macro; micro in summary.json)\n\n";
    Table(out, summary, methods, ContactPredictionColumns(), false);
  }
  if (AnyHas(summary, VertexContactColumns())) {
    out += "## Per-vertex contact prediction (per-sample means = macro; micro in summary.json)\n\n";
    Table(out, summary, methods, VertexContactColumns(), false);
  }
  if (AnyHas(summary, HumanColumns())) {
    out += "## Human (predicted SMPL-X against the sample's, means)\n\n";
    Table(out, summary, methods, HumanColumns(), false);
  }
  if (AnyHas(summary, BopColumns())) {
    out +=
        "## BOP-style errors (means) and recall areas (AR: mean recall over MSSD 0.05–0.5 × diameter, MSPD 5–50 "
        "px)\n\n";
    out +=
        "| Method | ADD (cm)↓ | ADD-S (cm)↓ | MSSD (cm)↓ | MSPD (px)↓ | AR MSSD↑ | AR MSPD↑ "
        "|\n|---|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& m : methods) {
      static const MethodSummary kEmpty;
      auto it = summary.find(m);
      const MethodSummary& s = it == summary.end() ? kEmpty : it->second;
      auto b = all.bop.find(m);
      const bool has = b != all.bop.end() && s.count("mssd_rel");
      out += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", MdEscape(m), Cell(s, "add_cm", false, 2),
                         Cell(s, "adds_cm", false, 2), Cell(s, "mssd_cm", false, 2), Cell(s, "mspd_px", false, 1),
                         has ? Fixed(b->second.MssdAuc(), 3) : "–",
                         has && b->second.any_mspd ? Fixed(b->second.MspdAuc(), 3) : "–");
    }
    out += "\n";
  }
  out += "## Medians\n\n";
  Table(out, summary, methods, PoseColumns(), true);
  Table(out, summary, methods, InteractionColumns(), true);
  bool has_ci = false;
  for (const auto& [m, s] : summary)
    for (const auto& [k, v] : s) has_ci |= v.mean_ci.has_value();
  if (has_ci) {
    out += "## 95 % confidence intervals of the means (bootstrap; medians' in summary.json)\n\n";
    std::vector<Column> cols = {{"Translation (cm)", "translation_cm", 2},
                                {"Rotation (°)", "rotation_deg", 2},
                                {"Cf Distance (cm)", "chamfer_cm", 2},
                                {"Co²", "co2", 3},
                                {"Collision", "collision", 3},
                                {"Contact", "contact", 3}};
    out += "| Method |";
    for (const auto& c : cols) out += fmt::format(" {} |", c.title);
    out += "\n|---|";
    for (std::size_t i = 0; i < cols.size(); ++i) out += "---:|";
    out += "\n";
    for (const auto& m : methods) {
      static const MethodSummary kEmpty;
      auto it = summary.find(m);
      out += fmt::format("| {} |", MdEscape(m));
      for (const auto& c : cols) {
        out += ' ';
        out += CiCell(it == summary.end() ? kEmpty : it->second, c.metric, c.digits);
        out += " |";
      }
      out += "\n";
    }
    out += "\n";
  }
  for (const auto& [name, metrics] : all.comparisons) {
    out += fmt::format("## Paired comparison: {}\n\n", MdEscape(name));
    out +=
        "Differences are first − second; a win is the first method better (lower, or higher for IoUs and "
        "contact scores). p: two-sided Wilcoxon signed-rank.\n\n";
    out +=
        "| Metric | Pairs | Mean diff | Median diff | Wins | Losses | Ties | p "
        "|\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& [metric, pc] : metrics) {
      out += fmt::format("| {} | {} | {:.4g} | {:.4g} | {} | {} | {} | {:.3g} |\n", MdEscape(metric), pc.pairs,
                         pc.mean_difference, pc.median_difference, pc.wins, pc.losses, pc.ties, pc.p_value);
    }
    out += "\n";
  }
  std::vector<Column> narrow = PoseColumns();
  narrow.erase(narrow.begin() + 3);  // keep the table narrow: drop degrees
  for (const auto& col : InteractionColumns()) narrow.push_back(col);
  out += "## Per category (means)\n\n";
  for (const auto& [c, cs] : all.categories) {
    out += fmt::format("### {}\n\n", MdEscape(c));
    Table(out, cs, methods, narrow, false);
  }
  if (!all.verbs.empty()) {
    out += "## Per interaction verb (means; a sample counts under each of its verbs)\n\n";
    for (const auto& [v, vs] : all.verbs) {
      out += fmt::format("### {}\n\n", MdEscape(v));
      Table(out, vs, methods, narrow, false);
    }
  }
  if (all.failed_groups > 0) {
    out += fmt::format("## Not computed ({} metric groups)\n\n", all.failed_groups);
    for (const auto& r : records) {
      for (const auto& e : r.errors)
        out += fmt::format("- {} / {}: {}\n", MdEscape(r.sample), MdEscape(r.method), MdEscape(e));
    }
    out += "\n";
  }
  return out;
}

std::string MarkdownReport(const std::vector<EvalRecord>& records, const std::vector<std::string>& methods,
                           const std::string& note) {
  SummaryOptions o;
  o.bootstrap_resamples = 0;
  return MarkdownReport(SummarizeAll(records, o), records, methods, note);
}

std::string ErrorDistributionSvg(const std::vector<EvalRecord>& records, const std::vector<std::string>& methods,
                                 const std::vector<std::string>& metrics) {
  const double panel_w = 260, panel_h = 220, margin_l = 60, margin_t = 36, margin_b = 50;
  const int cols = std::min<int>(3, std::max<int>(1, static_cast<int>(metrics.size())));
  const int rows = (static_cast<int>(metrics.size()) + cols - 1) / cols;
  const double width = cols * (panel_w + margin_l) + 20;
  const double height = rows * (panel_h + margin_t + margin_b) + 20;
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  std::string out = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{:.0f}\" height=\"{:.0f}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      width, height);
  for (std::size_t mi = 0; mi < metrics.size(); ++mi) {
    const std::string& metric = metrics[mi];
    const double x0 = 10 + static_cast<double>(mi % cols) * (panel_w + margin_l) + margin_l;
    const double y0 = 10 + static_cast<double>(mi / cols) * (panel_h + margin_t + margin_b) + margin_t;
    std::vector<std::vector<double>> data(methods.size());
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& r : records) {
      auto m = std::find(methods.begin(), methods.end(), r.method);
      auto v = r.values.find(metric);
      if (m == methods.end() || v == r.values.end() || !std::isfinite(v->second)) continue;
      data[m - methods.begin()].push_back(v->second);
      lo = std::min(lo, v->second);
      hi = std::max(hi, v->second);
    }
    out += fmt::format("<g class=\"panel\" id=\"{}\">\n", XmlEscape(metric));
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"13\" font-weight=\"bold\">{}</text>\n", x0, y0 - 14,
                       XmlEscape(metric));
    out += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#888\"/>\n", x0, y0,
        panel_w, panel_h);
    if (!std::isfinite(lo)) {
      out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">no values</text>\n</g>\n", x0 + 10, y0 + 20);
      continue;
    }
    if (hi - lo < 1e-12) {
      hi = lo + 1;
      lo -= 1e-9;
    }
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    auto ypos = [&](double v) { return y0 + panel_h - (v - lo) / (hi - lo) * panel_h; };
    for (int t = 0; t <= 4; ++t) {
      const double v = lo + (hi - lo) * t / 4.0;
      out += fmt::format(
          "<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>"
          "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:.3g}</text>\n",
          x0, x0 + panel_w, ypos(v), ypos(v), x0 - 4, ypos(v) + 4, v);
    }
    const double slot = panel_w / static_cast<double>(std::max<std::size_t>(1, methods.size()));
    for (std::size_t k = 0; k < methods.size(); ++k) {
      const double cx = x0 + slot * (static_cast<double>(k) + 0.5);
      const char* colour = kColours[k % 6];
      out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{} (n={})</text>\n", cx,
                         y0 + panel_h + 16, XmlEscape(methods[k]), data[k].size());
      if (data[k].empty()) continue;
      std::vector<double> s = data[k];
      std::sort(s.begin(), s.end());
      const double q1 = Quantile(s, 0.25), q2 = Quantile(s, 0.5), q3 = Quantile(s, 0.75);
      double mean = 0;
      for (double v : s) mean += v;
      mean /= static_cast<double>(s.size());
      const double bw = std::min(40.0, slot * 0.5);
      out += fmt::format("<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\"/>\n", cx,
                         ypos(s.front()), ypos(s.back()), colour);
      out += fmt::format(
          "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\" fill-opacity=\"0.35\" "
          "stroke=\"{}\"/>\n",
          cx - bw / 2, ypos(q3), bw, std::max(0.5, ypos(q1) - ypos(q3)), colour, colour);
      out += fmt::format(
          "<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"black\" stroke-width=\"2\"/>\n",
          cx - bw / 2, cx + bw / 2, ypos(q2), ypos(q2));
      out += fmt::format(
          "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"white\" stroke=\"black\"><title>mean "
          "{:.4g}</title></circle>\n",
          cx, ypos(mean), mean);
    }
    out += "</g>\n";
  }
  out += "</svg>\n";
  return out;
}

namespace {

const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

std::string HtmlTable(const std::string& id, const std::map<std::string, MethodSummary>& summary,
                      const std::vector<std::string>& methods, const std::vector<Column>& cols, bool rank) {
  std::string out =
      fmt::format("<table id=\"{}\"><thead><tr>{}<th>Method</th><th>N</th>", XmlEscape(id), rank ? "<th>#</th>" : "");
  for (const auto& c : cols) out += fmt::format("<th>{}</th>", XmlEscape(c.title));
  out += "</tr></thead><tbody>\n";
  int place = 0;
  for (const auto& m : methods) {
    static const MethodSummary kEmpty;
    auto it = summary.find(m);
    const MethodSummary& s = it == summary.end() ? kEmpty : it->second;
    out += fmt::format("<tr data-method=\"{}\">{}<td>{}</td><td>{}</td>", XmlEscape(m),
                       rank ? fmt::format("<td>{}</td>", ++place) : "", XmlEscape(m), Count(s));
    for (const auto& c : cols) {
      auto v = s.find(c.metric);
      if (v == s.end() || v->second.count == 0) {
        out += "<td>–</td>";
        continue;
      }
      out += fmt::format("<td data-metric=\"{}\" data-value=\"{:.9g}\">{}", XmlEscape(c.metric), v->second.mean,
                         Fixed(v->second.mean, c.digits));
      if (v->second.mean_ci) {
        out += fmt::format("<span class=\"ci\"> [{}, {}]</span>", Fixed(v->second.mean_ci->low, c.digits),
                           Fixed(v->second.mean_ci->high, c.digits));
      }
      out += "</td>";
    }
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

// Empirical CDF of `metric` per method: at most 400 points per line (evenly spaced ranks).
std::string CdfSvg(const std::vector<EvalRecord>& records, const std::vector<std::string>& methods,
                   const std::string& metric) {
  std::vector<std::vector<double>> data(methods.size());
  for (const auto& r : records) {
    auto m = std::find(methods.begin(), methods.end(), r.method);
    auto v = r.values.find(metric);
    if (m == methods.end() || v == r.values.end() || !std::isfinite(v->second)) continue;
    data[m - methods.begin()].push_back(v->second);
  }
  double lo = INFINITY, hi = -INFINITY;
  for (auto& d : data) {
    std::sort(d.begin(), d.end());
    if (!d.empty()) {
      lo = std::min(lo, d.front());
      hi = std::max(hi, d.back());
    }
  }
  const double w = 360, h = 220, ml = 50, mt = 24, mb = 36;
  std::string out = fmt::format(
      "<figure><svg class=\"plot cdf\" id=\"cdf-{0}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{1:.0f}\" "
      "height=\"{2:.0f}\" viewBox=\"0 0 {1:.0f} {2:.0f}\"><text x=\"{3:.0f}\" y=\"16\" font-weight=\"bold\">{0}</text>"
      "<rect x=\"{3:.0f}\" y=\"{4:.0f}\" width=\"{5:.0f}\" height=\"{6:.0f}\" fill=\"none\" stroke=\"#888\"/>",
      XmlEscape(metric), w + ml + 10, h + mt + mb, ml, mt, w, h);
  if (!std::isfinite(lo)) return out + "<text x=\"60\" y=\"60\">no values</text></svg></figure>\n";
  if (hi - lo < 1e-12) hi = lo + 1;
  auto xpos = [&](double v) { return ml + (v - lo) / (hi - lo) * w; };
  auto ypos = [&](double p) { return mt + h - p * h; };
  for (int t = 0; t <= 4; ++t) {
    const double v = lo + (hi - lo) * t / 4.0;
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" font-size=\"10\">{:.3g}</text>", xpos(v),
                       mt + h + 14, v);
  }
  for (std::size_t k = 0; k < methods.size(); ++k) {
    const auto& d = data[k];
    if (d.empty()) continue;
    std::string pts;
    const std::size_t steps = std::min<std::size_t>(d.size(), 400);
    for (std::size_t i = 0; i < steps; ++i) {
      const std::size_t idx = steps == d.size() ? i : i * (d.size() - 1) / (steps - 1);
      pts += fmt::format("{:.1f},{:.1f} ", xpos(d[idx]), ypos(static_cast<double>(idx + 1) / d.size()));
    }
    out += fmt::format(
        "<polyline class=\"mark cdf-line\" data-method=\"{}\" fill=\"none\" stroke=\"{}\" "
        "stroke-width=\"1.5\" points=\"{}\"/>",
        XmlEscape(methods[k]), kPalette[k % 8], pts);
    out += fmt::format("<text x=\"{:.0f}\" y=\"{:.0f}\" fill=\"{}\" font-size=\"10\">{} (n={})</text>", ml + w - 110,
                       mt + h - 10 - 12 * static_cast<double>(k), kPalette[k % 8], XmlEscape(methods[k]), d.size());
  }
  return out + "</svg></figure>\n";
}

// Horizontal bars: mean of `metric` per category and method.
std::string CategoryBarsSvg(const Summaries& s, const std::vector<std::string>& methods, const std::string& metric) {
  double hi = 0;
  for (const auto& [c, per] : s.categories)
    for (const auto& [m, ms] : per)
      if (ms.count(metric)) hi = std::max(hi, ms.at(metric).mean);
  if (!(hi > 0)) hi = 1;
  const double row = 6.0 * std::max<std::size_t>(1, methods.size()) + 6, ml = 140, w = 420;
  const double height = 30 + row * static_cast<double>(s.categories.size()) + 20;
  std::string out = fmt::format(
      "<figure><svg class=\"plot bars\" id=\"category-bars\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" "
      "height=\"{:.0f}\"><text x=\"4\" y=\"16\" font-weight=\"bold\">mean {} per category</text>",
      ml + w + 80, height, XmlEscape(metric));
  double y = 30;
  for (const auto& [c, per] : s.categories) {
    out += fmt::format("<text x=\"{:.0f}\" y=\"{:.1f}\" text-anchor=\"end\" font-size=\"10\">{}</text>", ml - 6,
                       y + row / 2, XmlEscape(c));
    for (std::size_t k = 0; k < methods.size(); ++k) {
      auto it = per.find(methods[k]);
      if (it == per.end() || !it->second.count(metric)) continue;
      const double v = it->second.at(metric).mean;
      out += fmt::format(
          "<rect class=\"mark bar\" data-category=\"{}\" data-method=\"{}\" x=\"{:.0f}\" y=\"{:.1f}\" "
          "width=\"{:.1f}\" height=\"5\" fill=\"{}\"><title>{} / {}: {:.4g}</title></rect>",
          XmlEscape(c), XmlEscape(methods[k]), ml, y + 6.0 * static_cast<double>(k), v / hi * w, kPalette[k % 8],
          XmlEscape(c), XmlEscape(methods[k]), v);
    }
    y += row;
  }
  return out + "</svg></figure>\n";
}

// Co² against translation, one point per record (at most 1,500 per method, every k-th).
std::string ScatterSvg(const std::vector<EvalRecord>& records, const std::vector<std::string>& methods) {
  std::vector<std::vector<std::pair<double, double>>> pts(methods.size());
  double xh = 0, yh = 0;
  for (const auto& r : records) {
    auto m = std::find(methods.begin(), methods.end(), r.method);
    auto x = r.values.find("translation_cm");
    auto y = r.values.find("co2");
    if (m == methods.end() || x == r.values.end() || y == r.values.end()) continue;
    if (!std::isfinite(x->second) || !std::isfinite(y->second)) continue;
    pts[m - methods.begin()].push_back({x->second, y->second});
    xh = std::max(xh, x->second);
    yh = std::max(yh, y->second);
  }
  if (!(xh > 0)) xh = 1;
  if (!(yh > 0)) yh = 1;
  const double w = 420, h = 260, ml = 50, mt = 24;
  std::string out = fmt::format(
      "<figure><svg class=\"plot scatter\" id=\"co2-vs-translation\" xmlns=\"http://www.w3.org/2000/svg\" "
      "width=\"{:.0f}\" height=\"{:.0f}\"><text x=\"{:.0f}\" y=\"16\" font-weight=\"bold\">Co² against translation "
      "(cm)</text><rect x=\"{:.0f}\" y=\"{:.0f}\" width=\"{:.0f}\" height=\"{:.0f}\" fill=\"none\" stroke=\"#888\"/>"
      "<text x=\"{:.0f}\" y=\"{:.0f}\" font-size=\"10\">{:.3g}</text><text x=\"4\" y=\"{:.0f}\" "
      "font-size=\"10\">{:.3g}</text>",
      ml + w + 20, h + mt + 30, ml, ml, mt, w, h, ml + w - 20, mt + h + 14, xh, mt + 8, yh);
  for (std::size_t k = 0; k < methods.size(); ++k) {
    const auto& p = pts[k];
    const std::size_t stride = std::max<std::size_t>(1, (p.size() + 1499) / 1500);
    for (std::size_t i = 0; i < p.size(); i += stride) {
      out += fmt::format(
          "<circle class=\"mark point\" data-method=\"{}\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" "
          "fill=\"{}\" fill-opacity=\"0.6\"/>",
          XmlEscape(methods[k]), ml + p[i].first / xh * w, mt + h - p[i].second / yh * h, kPalette[k % 8]);
    }
  }
  return out + "</svg></figure>\n";
}

}  // namespace

std::string HtmlReport(const Summaries& all, const std::vector<EvalRecord>& records,
                       const std::vector<std::string>& methods, const std::string& note) {
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hoi-eval report</title>\n<style>"
      "body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:0.5em 0 1.5em}"
      "th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}th:first-child,td:first-child{text-align:left}"
      ".ci{color:#666;font-size:85%}figure{display:inline-block;margin:0 1em 1em 0}.note{color:#444}"
      "</style></head><body>\n<h1>hoi-eval report</h1>\n";
  if (!note.empty()) out += fmt::format("<p class=\"note\">{}</p>\n", XmlEscape(note));
  const auto& summary = all.methods;
  const std::string rank = RankingMetric(summary);
  if (!rank.empty()) {
    out += fmt::format("<h2 id=\"leaderboard\">Leaderboard (by mean {}, {})</h2>\n", XmlEscape(rank),
                       LowerIsBetter(rank) ? "lower is better" : "higher is better");
    out += HtmlTable("leaderboard-table", summary, Leaderboard(summary, methods, rank), LeaderboardColumns(), true);
  }
  out += "<p>Cells: mean, with its 95 % bootstrap interval in brackets when computed.</p>\n";
  out += "<h2>Object pose (Table 1 form)</h2>\n" + HtmlTable("pose-table", summary, methods, PoseColumns(), false);
  out += "<h2>Collision and contact (Table 2 form)</h2>\n" +
         HtmlTable("interaction-table", summary, methods, InteractionColumns(), false);
  out += "<h2>Projection IoU</h2>\n" + HtmlTable("iou-table", summary, methods, IouColumns(), false);
  if (AnyHas(summary, BopColumns())) {
    out += "<h2>BOP-style errors</h2>\n" + HtmlTable("bop-table", summary, methods, BopColumns(), false);
  }
  if (AnyHas(summary, ContactPredictionColumns())) {
    out += "<h2>Contact prediction</h2>\n" +
           HtmlTable("contact-table", summary, methods, ContactPredictionColumns(), false);
  }
  if (AnyHas(summary, VertexContactColumns())) {
    out += "<h2>Per-vertex contact prediction</h2>\n" +
           HtmlTable("vertex-contact-table", summary, methods, VertexContactColumns(), false);
  }
  if (AnyHas(summary, HumanColumns())) {
    out += "<h2>Human (predicted SMPL-X)</h2>\n" + HtmlTable("human-table", summary, methods, HumanColumns(), false);
  }
  out += "<h2>Error CDFs</h2>\n";
  for (const char* m : {"translation_cm", "rotation_deg", "chamfer_cm", "co2"}) out += CdfSvg(records, methods, m);
  out += "<h2>Co² against translation</h2>\n" + ScatterSvg(records, methods);
  out += "<h2>Per category</h2>\n" + CategoryBarsSvg(all, methods, "translation_cm");
  std::vector<Column> narrow = {{"Translation (cm)↓", "translation_cm", 2},
                                {"Rotation (°)↓", "rotation_deg", 2},
                                {"Cf Distance (cm)↓", "chamfer_cm", 2},
                                {"Co²↓", "co2", 3}};
  for (const auto& [c, cs] : all.categories) {
    out += fmt::format("<h3>{}</h3>\n", XmlEscape(c)) + HtmlTable("category-" + c, cs, methods, narrow, false);
  }
  if (!all.verbs.empty()) {
    out += "<h2>Per interaction verb</h2>\n";
    for (const auto& [v, vs] : all.verbs) {
      out += fmt::format("<h3>{}</h3>\n", XmlEscape(v)) + HtmlTable("verb-" + v, vs, methods, narrow, false);
    }
  }
  for (const auto& [name, metrics] : all.comparisons) {
    out += fmt::format(
        "<h2>Paired comparison: {}</h2>\n<table class=\"comparison\"><thead><tr><th>Metric</th>"
        "<th>Pairs</th><th>Mean diff</th><th>Median diff</th><th>Wins</th><th>Losses</th><th>Ties</th>"
        "<th>Wilcoxon p</th></tr></thead><tbody>\n",
        XmlEscape(name));
    for (const auto& [metric, pc] : metrics) {
      out += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{:.4g}</td><td>{:.4g}</td><td>{}</td><td>{}</td><td>{}</td>"
          "<td>{:.3g}</td></tr>\n",
          XmlEscape(metric), pc.pairs, pc.mean_difference, pc.median_difference, pc.wins, pc.losses, pc.ties,
          pc.p_value);
    }
    out += "</tbody></table>\n";
  }
  if (all.failed_groups > 0) {
    out += fmt::format("<h2>Not computed ({} metric groups)</h2>\n<ul id=\"not-computed\">\n", all.failed_groups);
    for (const auto& r : records) {
      for (const auto& e : r.errors) {
        out += fmt::format("<li>{} / {}: {}</li>\n", XmlEscape(r.sample), XmlEscape(r.method), XmlEscape(e));
      }
    }
    out += "</ul>\n";
  }
  out += HtmlRenderCheck();  // layout facts measured by the browser
  return out + "</body></html>\n";
}

nlohmann::json WriteReportFolder(const std::filesystem::path& out, const std::vector<EvalRecord>& records,
                                 const ReportInputs& in) {
  namespace fs = std::filesystem;
  const fs::path samples_dir = out / "samples";
  fs::create_directories(samples_dir);
  const AtomicWriteOptions no_sync{.sync = false};
  // Per-sample files, grouped in one pass (records of a sample are adjacent or not).
  std::map<std::string, nlohmann::json> per_sample;
  nlohmann::json all = nlohmann::json::array();
  for (const auto& r : records) {
    nlohmann::json j = RecordToJson(r);
    per_sample[r.sample].push_back(j);
    all.push_back(std::move(j));
  }
  std::vector<const std::pair<const std::string, nlohmann::json>*> files;
  for (const auto& entry : per_sample) files.push_back(&entry);
  const auto write_sample = [&](std::size_t i) {
    const auto& [name, j] = *files[i];
    std::string file;
    for (char c : name)
      file += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
    WriteFileAtomic(samples_dir / (file + ".json"), nlohmann::json{{"sample", name}, {"records", j}}.dump(2) + "\n",
                    no_sync);
  };
  if (in.summary.pool != nullptr) {
    in.summary.pool->ParallelFor(0, files.size(), write_sample);
  } else {
    for (std::size_t i = 0; i < files.size(); ++i) write_sample(i);
  }
  SyncFolder(samples_dir);
  const Summaries summaries = SummarizeAll(records, in.summary);
  const nlohmann::json summary = SummaryToJson(summaries, records, in.summary_extra, in.coverage, in.summary);
  WriteFileAtomic(out / "samples.json", all.dump(2) + "\n", no_sync);
  WriteFileAtomic(out / "samples.csv", RecordsToCsv(records), no_sync);
  WriteFileAtomic(out / "summary.json", summary.dump(2) + "\n", no_sync);
  WriteFileAtomic(out / "report.md", MarkdownReport(summaries, records, in.methods, in.note), no_sync);
  WriteFileAtomic(out / "report.html", HtmlReport(summaries, records, in.methods, in.note), no_sync);
  WriteFileAtomic(out / "errors.svg",
                  ErrorDistributionSvg(records, in.methods,
                                       {"translation_cm", "rotation_deg", "chamfer_cm", "scale", "co2", "collision",
                                        "contact", "iou_object"}),
                  no_sync);
  SyncFolder(out);
  return summary;
}

}  // namespace hoi::metrics
