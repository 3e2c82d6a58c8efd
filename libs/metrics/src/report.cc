#include "hoi/metrics/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "hoi/metrics/sample_evaluator.h"

namespace hoi::metrics {

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n == 0) return std::nan("");
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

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

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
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
  static const std::vector<Column> c = {
      {"Co²↓", "co2", 3}, {"Collision↓", "collision", 3}, {"Contact↓", "contact", 3}};
  return c;
}
const std::vector<Column>& IouColumns() {
  static const std::vector<Column> c = {{"IoU human↑", "iou_human", 4},
                                        {"IoU object↑", "iou_object", 4},
                                        {"IoU human+object↑", "iou_human_object", 4}};
  return c;
}

}  // namespace

std::map<std::string, MethodSummary> Summarize(const std::vector<EvalRecord>& records,
                                               const std::string& category) {
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  for (const auto& r : records) {
    if (!category.empty() && r.category != category) continue;
    auto& per_method = values[r.method];
    for (const auto& [k, v] : r.values) {
      if (std::isfinite(v)) per_method[k].push_back(v);
    }
  }
  std::map<std::string, MethodSummary> out;
  for (auto& [method, metrics] : values) {
    auto& s = out[method];
    for (auto& [metric, v] : metrics) {
      MetricSummary ms;
      ms.count = static_cast<int>(v.size());
      double sum = 0;
      for (double x : v) sum += x;
      ms.mean = sum / static_cast<double>(v.size());
      ms.median = Median(v);
      s[metric] = ms;
    }
  }
  return out;
}

nlohmann::json RecordToJson(const EvalRecord& r) {
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [k, v] : r.values) values[k] = v;
  return {{"sample", r.sample}, {"category", r.category}, {"method", r.method},
          {"values", values},   {"errors", r.errors}};
}

static nlohmann::json SummaryMapToJson(const std::map<std::string, MethodSummary>& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [method, metrics] : s) {
    for (const auto& [metric, ms] : metrics) {
      j[method][metric] = {{"count", ms.count}, {"mean", ms.mean}, {"median", ms.median}};
    }
  }
  return j;
}

nlohmann::json SummaryToJson(const std::vector<EvalRecord>& records, const nlohmann::json& extra) {
  nlohmann::json j = extra.is_object() ? extra : nlohmann::json::object();
  j["methods"] = SummaryMapToJson(Summarize(records));
  std::set<std::string> categories, samples;
  int failed = 0;
  for (const auto& r : records) {
    categories.insert(r.category);
    samples.insert(r.sample);
    failed += static_cast<int>(r.errors.size());
  }
  j["categories"] = nlohmann::json::object();
  for (const auto& c : categories) j["categories"][c] = SummaryMapToJson(Summarize(records, c));
  j["samples"] = samples.size();
  j["records"] = records.size();
  j["failed_groups"] = failed;
  return j;
}

std::string RecordsToCsv(const std::vector<EvalRecord>& records) {
  std::string out = "sample,category,method";
  for (const auto& n : MetricNames()) out += "," + n;
  out += ",errors\n";
  for (const auto& r : records) {
    out += CsvEscape(r.sample) + "," + CsvEscape(r.category) + "," + CsvEscape(r.method);
    for (const auto& n : MetricNames()) {
      auto it = r.values.find(n);
      out += ",";
      if (it != r.values.end()) out += fmt::format("{:.9g}", it->second);
    }
    std::string errors;
    for (const auto& e : r.errors) errors += (errors.empty() ? "" : "; ") + e;
    out += "," + CsvEscape(errors) + "\n";
  }
  return out;
}

std::string MarkdownReport(const std::vector<EvalRecord>& records,
                           const std::vector<std::string>& methods, const std::string& note) {
  std::string out = "# hoi-eval report\n\n";
  if (!note.empty()) out += note + "\n\n";
  const auto summary = Summarize(records);
  out += "## Object pose (Table 1 form, means)\n\n";
  Table(out, summary, methods, PoseColumns(), false);
  out += "## Collision and contact (Table 2 form, means)\n\n";
  Table(out, summary, methods, InteractionColumns(), false);
  out += "## Projection IoU (means)\n\n";
  Table(out, summary, methods, IouColumns(), false);
  out += "## Medians\n\n";
  Table(out, summary, methods, PoseColumns(), true);
  Table(out, summary, methods, InteractionColumns(), true);
  std::set<std::string> categories;
  for (const auto& r : records) categories.insert(r.category);
  out += "## Per category (means)\n\n";
  for (const auto& c : categories) {
    out += fmt::format("### {}\n\n", MdEscape(c));
    const auto cs = Summarize(records, c);
    std::vector<Column> cols = PoseColumns();
    cols.erase(cols.begin() + 3);  // keep the table narrow: drop degrees
    for (const auto& col : InteractionColumns()) cols.push_back(col);
    Table(out, cs, methods, cols, false);
  }
  int failed = 0;
  for (const auto& r : records) failed += static_cast<int>(r.errors.size());
  if (failed > 0) {
    out += fmt::format("## Not computed ({} metric groups)\n\n", failed);
    for (const auto& r : records) {
      for (const auto& e : r.errors) out += fmt::format("- {} / {}: {}\n", MdEscape(r.sample), MdEscape(r.method), MdEscape(e));
    }
    out += "\n";
  }
  return out;
}

std::string ErrorDistributionSvg(const std::vector<EvalRecord>& records,
                                 const std::vector<std::string>& methods,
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
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
                       x0, y0 - 14, XmlEscape(metric));
    out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#888\"/>\n",
                       x0, y0, panel_w, panel_h);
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
      out += fmt::format("<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>"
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
      out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\" fill-opacity=\"0.35\" stroke=\"{}\"/>\n",
                         cx - bw / 2, ypos(q3), bw, std::max(0.5, ypos(q1) - ypos(q3)), colour, colour);
      out += fmt::format("<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"black\" stroke-width=\"2\"/>\n",
                         cx - bw / 2, cx + bw / 2, ypos(q2), ypos(q2));
      out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"white\" stroke=\"black\"><title>mean {:.4g}</title></circle>\n",
                         cx, ypos(mean), mean);
    }
    out += "</g>\n";
  }
  out += "</svg>\n";
  return out;
}

}  // namespace hoi::metrics
