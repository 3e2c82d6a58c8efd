#include "hoi/store/stats.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <set>

#include "hoi/core/error.h"
#include "hoi/core/html.h"
#include "hoi/store/team.h"

namespace hoi::store {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Seconds since the epoch of "YYYY-MM-DDTHH:MM:SS[.mmm]Z".
double ParseIsoSeconds(const std::string& t, std::int64_t row) {
  std::tm tm{};
  int ms = 0;
  const int n = std::sscanf(t.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                            &tm.tm_min, &tm.tm_sec, &ms);
  HOI_CHECK(n >= 6, "audit row {}: unreadable time '{}'", row, t);
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<double>(timegm(&tm)) + ms / 1000.0;
}

bool IsResult(const AuditEntry& e) {
  if (e.action == "add_pose") return e.details.value("stage", "") == kStageFine;
  return e.action == "set_decision" || e.action == "set_contact_parts" || e.action == "add_mask_version" ||
         e.action == "set_cannot_annotate" || e.action == "assign_template";
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Fmt(const nlohmann::json& v, int digits) {
  if (v.is_null()) return "—";
  if (v.is_number_float()) return fmt::format("{:.{}f}", v.get<double>(), digits);
  return v.dump();
}

}  // namespace

std::map<std::string, std::map<std::string, double>> ActiveSeconds(const std::vector<AuditEntry>& log,
                                                                   const std::vector<std::string>& annotators,
                                                                   double idle_gap_s) {
  const std::set<std::string> who(annotators.begin(), annotators.end());
  std::map<std::string, const AuditEntry*> previous;
  std::map<std::string, std::map<std::string, double>> out;
  for (const AuditEntry& e : log) {
    if (!who.count(e.actor) || e.action == "renew_lease") continue;
    const AuditEntry*& prev = previous[e.actor];
    if (prev) {
      const double gap = ParseIsoSeconds(e.time, e.id) - ParseIsoSeconds(prev->time, prev->id);
      const std::string& sample = (prev->action == "release_lease" || prev->sample.empty()) ? e.sample : prev->sample;
      if (gap >= 0 && gap <= idle_gap_s && !sample.empty()) out[e.actor][sample] += gap;
    }
    prev = &e;
  }
  return out;
}

nlohmann::json ComputeStats(const AnnotationStore& store, const StatsOptions& options) {
  const std::vector<std::string> annotators = store.Annotators();
  const std::vector<AuditEntry> log = store.AuditLog();
  const auto active = ActiveSeconds(log, annotators, options.idle_gap_s);
  const std::set<std::string> known(annotators.begin(), annotators.end());
  // The latest result row per (annotator, sample); the samples each annotator has done by the
  // one done rule (TaskFinishedBy), at that row's time; activity per (annotator, day).
  std::map<std::string, std::map<std::string, std::string>> last_result;  // annotator → sample → time
  std::map<std::string, int> reviews_given;
  for (const AuditEntry& e : log) {
    if (!known.count(e.actor) || e.sample.empty()) continue;
    if (e.action == "add_review") ++reviews_given[e.actor];
    if (IsResult(e)) last_result[e.actor][e.sample] = e.time;
  }
  std::map<std::string, std::map<std::string, std::string>> done_at;  // annotator → sample → time
  for (const auto& [a, samples] : last_result) {
    for (const auto& [s, t] : samples) {
      if (!store.FindSample(s)) continue;  // removed since
      if (TaskFinishedBy(store, s, kTaskFilter, a) || TaskFinishedBy(store, s, kTaskAlign, a)) done_at[a][s] = t;
    }
  }
  // Active seconds per day: the day of the sample's rows is approximated by its done day.
  std::map<std::pair<std::string, std::string>, std::pair<int, double>> days;  // (day, annotator)
  for (const auto& [a, samples] : done_at)
    for (const auto& [s, t] : samples) ++days[{t.substr(0, 10), a}].first;
  for (const auto& [a, per] : active) {
    for (const auto& [s, secs] : per) {
      const auto d = done_at[a].find(s);
      if (d != done_at[a].end()) days[{d->second.substr(0, 10), a}].second += secs;
    }
  }
  // Reviews received.
  std::map<std::string, std::pair<int, int>> received;  // annotator → (reviews, rejected)
  std::vector<nlohmann::json> categories;
  std::map<std::string, std::array<int, 4>> per_category;
  for (const Sample& s : store.ListSamples()) {
    auto& c = per_category[s.category];
    ++c[0];
    c[1] += TaskFinished(store, s.name, kTaskFilter);
    c[2] += TaskFinished(store, s.name, kTaskAlign);
    c[3] += ReviewStatusOf(store, s.name, kTaskAlign).state == ReviewState::kApproved;
    for (const char* task : {kTaskFilter, kTaskAlign}) {
      if (auto r = LatestReview(store, s.name, task); r && !r->annotator.empty()) {
        ++received[r->annotator].first;
        received[r->annotator].second += r->verdict == Verdict::kRejected;
      }
    }
  }
  nlohmann::json out{{"store", store.path().string()}, {"idle_gap_s", options.idle_gap_s}};
  out["annotators"] = nlohmann::json::array();
  out["progress"] = nlohmann::json::array();
  for (const std::string& a : annotators) {
    const auto& done = done_at[a];
    const int given = reviews_given.count(a) ? reviews_given.at(a) : 0;
    if (!last_result.count(a) && !given && !received.count(a)) continue;
    std::vector<double> per_sample;
    double total = 0;
    if (const auto it = active.find(a); it != active.end()) {
      for (const auto& [s, secs] : it->second) {
        total += secs;
        if (done.count(s)) per_sample.push_back(secs);
      }
    }
    double mean = kNaN;
    if (!per_sample.empty()) {
      mean = 0;
      for (double x : per_sample) mean += x / static_cast<double>(per_sample.size());
    }
    const auto [reviews, rejected] = received.count(a) ? received.at(a) : std::pair<int, int>{0, 0};
    out["annotators"].push_back(
        {{"name", a},
         {"samples_done", done.size()},
         {"active_s", total},
         {"median_active_s_per_sample", Number(Median(per_sample))},
         {"mean_active_s_per_sample", Number(mean)},
         {"reviews_received", reviews},
         {"rejected", rejected},
         {"rejection_rate", reviews ? nlohmann::json(double(rejected) / reviews) : nlohmann::json()},
         {"reviews_given", given}});
    std::vector<std::string> times;
    for (const auto& [s, t] : done) times.push_back(t);
    std::sort(times.begin(), times.end());
    nlohmann::json points = nlohmann::json::array();
    for (size_t i = 0; i < times.size(); ++i) points.push_back({times[i], i + 1});
    if (!times.empty()) out["progress"].push_back({{"annotator", a}, {"points", points}});
  }
  out["days"] = nlohmann::json::array();
  for (const auto& [key, v] : days)
    out["days"].push_back(
        {{"day", key.first}, {"annotator", key.second}, {"samples_done", v.first}, {"active_s", v.second}});
  out["categories"] = nlohmann::json::array();
  for (const auto& [c, n] : per_category)
    out["categories"].push_back(
        {{"category", c}, {"samples", n[0]}, {"filtered", n[1]}, {"aligned", n[2]}, {"approved", n[3]}});
  return out;
}

std::string StatsMarkdown(const nlohmann::json& st) {
  std::string md = fmt::format("# Annotation statistics\n\nStore: `{}` · idle gaps above {:.0f} s excluded\n\n",
                               st.at("store").get<std::string>(), st.at("idle_gap_s").get<double>());
  md +=
      "## Annotators\n\n| annotator | samples done | active (min) | median per sample (s) | mean per sample (s) | "
      "reviews received | rejected | rejection rate | reviews given |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& a : st.at("annotators")) {
    md += fmt::format("| {} | {} | {:.1f} | {} | {} | {} | {} | {} | {} |\n", a.at("name").get<std::string>(),
                      a.at("samples_done").get<int>(), a.at("active_s").get<double>() / 60,
                      Fmt(a.at("median_active_s_per_sample"), 1), Fmt(a.at("mean_active_s_per_sample"), 1),
                      a.at("reviews_received").get<int>(), a.at("rejected").get<int>(), Fmt(a.at("rejection_rate"), 3),
                      a.at("reviews_given").get<int>());
  }
  md += "\n## Per day (UTC)\n\n| day | annotator | samples done | active (min) |\n|---|---|---:|---:|\n";
  for (const auto& d : st.at("days")) {
    md +=
        fmt::format("| {} | {} | {} | {:.1f} |\n", d.at("day").get<std::string>(), d.at("annotator").get<std::string>(),
                    d.at("samples_done").get<int>(), d.at("active_s").get<double>() / 60);
  }
  md += "\n## Categories\n\n| category | samples | filtered | aligned | approved |\n|---|---:|---:|---:|---:|\n";
  for (const auto& c : st.at("categories")) {
    md += fmt::format("| {} | {} | {} | {} | {} |\n", c.at("category").get<std::string>(), c.at("samples").get<int>(),
                      c.at("filtered").get<int>(), c.at("aligned").get<int>(), c.at("approved").get<int>());
  }
  return md;
}

namespace {

std::string ProgressSvg(const nlohmann::json& progress) {
  const double w = 520, h = 240, ml = 50, mb = 30, mt = 24;
  double t0 = std::numeric_limits<double>::max(), t1 = std::numeric_limits<double>::lowest(), ymax = 1;
  for (const auto& p : progress) {
    for (const auto& pt : p.at("points")) {
      const double t = ParseIsoSeconds(pt[0].get<std::string>(), 0);
      t0 = std::min(t0, t), t1 = std::max(t1, t);
      ymax = std::max(ymax, pt[1].get<double>());
    }
  }
  if (!(t1 > t0)) t1 = t0 + 1;
  std::string out = fmt::format(
      "<figure><svg class=\"plot\" id=\"progress\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" "
      "height=\"{:.0f}\"><text x=\"4\" y=\"16\" font-weight=\"bold\">samples done over time (cumulative)</text>"
      "<line x1=\"{:.0f}\" y1=\"{:.0f}\" x2=\"{:.0f}\" y2=\"{:.0f}\" stroke=\"#444\"/>"
      "<line x1=\"{:.0f}\" y1=\"{:.0f}\" x2=\"{:.0f}\" y2=\"{:.0f}\" stroke=\"#444\"/>"
      "<text x=\"{:.0f}\" y=\"{:.0f}\" font-size=\"10\" text-anchor=\"end\">{:.0f}</text>"
      "<text x=\"{:.0f}\" y=\"{:.0f}\" font-size=\"10\">{}</text><text x=\"{:.0f}\" y=\"{:.0f}\" font-size=\"10\" "
      "text-anchor=\"end\">{}</text>",
      w + ml + 130, h + mt + mb, ml, mt, ml, mt + h, ml, mt + h, ml + w, mt + h, ml - 4, mt + 8, ymax, ml, mt + h + 14,
      XmlEscape(progress.empty() ? "" : progress[0]["points"][0][0].get<std::string>().substr(0, 16)), ml + w,
      mt + h + 14, XmlEscape(fmt::format("+{:.1f} h", (t1 - t0) / 3600)));
  int k = 0;
  for (const auto& p : progress) {
    std::string pts;
    double y_prev = mt + h;
    for (const auto& pt : p.at("points")) {
      const double x = ml + (ParseIsoSeconds(pt[0].get<std::string>(), 0) - t0) / (t1 - t0) * w;
      const double y = mt + h - pt[1].get<double>() / ymax * h;
      pts += fmt::format("{:.1f},{:.1f} {:.1f},{:.1f} ", x, y_prev, x, y);  // a step per sample
      y_prev = y;
    }
    out += fmt::format(
        "<polyline class=\"mark line\" data-annotator=\"{0}\" fill=\"none\" stroke=\"{1}\" "
        "stroke-width=\"2\" points=\"{2}\"><title>{0}</title></polyline>"
        "<text x=\"{3:.0f}\" y=\"{4:.0f}\" font-size=\"11\" fill=\"{1}\">{0}</text>",
        XmlEscape(p.at("annotator").get<std::string>()), kPalette[k % 8], pts, ml + w + 8, mt + 12 + 14.0 * k);
    ++k;
  }
  return out + "</svg></figure>\n";
}

std::string TimePerSampleSvg(const nlohmann::json& annotators) {
  double hi = 0;
  for (const auto& a : annotators)
    if (a["median_active_s_per_sample"].is_number()) hi = std::max(hi, a["median_active_s_per_sample"].get<double>());
  if (!(hi > 0)) hi = 1;
  const double ml = 120, w = 380, row = 22;
  std::string out = fmt::format(
      "<figure><svg class=\"plot bars\" id=\"time-per-sample\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" "
      "height=\"{:.0f}\"><text x=\"4\" y=\"16\" font-weight=\"bold\">median active time per sample</text>",
      ml + w + 90, 30 + row * static_cast<double>(annotators.size()) + 10);
  double y = 30;
  int k = 0;
  for (const auto& a : annotators) {
    const std::string name = a.at("name").get<std::string>();
    const double v = a["median_active_s_per_sample"].is_number() ? a["median_active_s_per_sample"].get<double>() : 0;
    out += fmt::format(
        "<text x=\"{:.0f}\" y=\"{:.1f}\" text-anchor=\"end\" font-size=\"11\">{}</text>"
        "<rect class=\"mark bar\" data-annotator=\"{}\" x=\"{:.0f}\" y=\"{:.1f}\" width=\"{:.1f}\" "
        "height=\"14\" fill=\"{}\"><title>{}: {:.1f} s</title></rect>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{:.1f} min</text>",
        ml - 6, y + 11, XmlEscape(name), XmlEscape(name), ml, y, std::max(1.0, v / hi * w), kPalette[k % 8],
        XmlEscape(name), v, ml + std::max(1.0, v / hi * w) + 6, y + 11, v / 60);
    y += row;
    ++k;
  }
  return out + "</svg></figure>\n";
}

std::string CategoriesSvg(const nlohmann::json& categories) {
  double hi = 1;
  for (const auto& c : categories) hi = std::max(hi, c.at("samples").get<double>());
  const double ml = 140, w = 380, row = 22;
  std::string out = fmt::format(
      "<figure><svg class=\"plot bars\" id=\"categories\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" "
      "height=\"{:.0f}\"><text x=\"4\" y=\"16\" font-weight=\"bold\">samples per category (dark: aligned)</text>",
      ml + w + 90, 30 + row * static_cast<double>(categories.size()) + 10);
  double y = 30;
  for (const auto& c : categories) {
    const std::string name = c.at("category").get<std::string>();
    const double n = c.at("samples").get<double>(), aligned = c.at("aligned").get<double>();
    out += fmt::format(
        "<text x=\"{:.0f}\" y=\"{:.1f}\" text-anchor=\"end\" font-size=\"11\">{}</text>"
        "<rect class=\"mark bar total\" data-category=\"{}\" x=\"{:.0f}\" y=\"{:.1f}\" width=\"{:.1f}\" "
        "height=\"14\" fill=\"#c6dbef\"><title>{}: {} samples</title></rect>",
        ml - 6, y + 11, XmlEscape(name), XmlEscape(name), ml, y, n / hi * w, XmlEscape(name), n);
    if (aligned > 0) {  // no mark for nothing
      out += fmt::format(
          "<rect class=\"mark bar aligned\" data-category=\"{}\" x=\"{:.0f}\" y=\"{:.1f}\" "
          "width=\"{:.1f}\" height=\"14\" fill=\"#2171b5\"><title>{}: {} aligned</title></rect>",
          XmlEscape(name), ml, y, std::max(1.0, aligned / hi * w), XmlEscape(name), aligned);
    }
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{:.0f} / {:.0f}</text>", ml + n / hi * w + 6,
                       y + 11, aligned, n);
    y += row;
  }
  return out + "</svg></figure>\n";
}

}  // namespace

std::string StatsHtml(const nlohmann::json& st) {
  std::string out =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>hoikit annotation statistics</title><style>"
      "body{font-family:sans-serif;margin:1.5em;}table{border-collapse:collapse;margin:0.5em 0;}"
      "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right;}th{background:#eee;}"
      "td:first-child,th:first-child{text-align:left;}figure{margin:0.5em 0;}</style></head><body>\n"
      "<h1>Annotation statistics</h1>\n";
  out += fmt::format(
      "<p>Store <code>{}</code>; gaps between an annotator's actions above {:.0f} s are idle and not "
      "counted.</p>\n",
      XmlEscape(st.at("store").get<std::string>()), st.at("idle_gap_s").get<double>());
  out +=
      "<h2>Annotators</h2>\n<table id=\"annotators-table\"><thead><tr><th>annotator</th><th>samples done</th>"
      "<th>active (min)</th><th>median per sample (s)</th><th>rejection rate</th><th>reviews given</th></tr>"
      "</thead><tbody>\n";
  for (const auto& a : st.at("annotators")) {
    out += fmt::format("<tr><td>{}</td><td>{}</td><td>{:.1f}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                       XmlEscape(a.at("name").get<std::string>()), a.at("samples_done").get<int>(),
                       a.at("active_s").get<double>() / 60, Fmt(a.at("median_active_s_per_sample"), 1),
                       Fmt(a.at("rejection_rate"), 3), a.at("reviews_given").get<int>());
  }
  out += "</tbody></table>\n<h2>Progress</h2>\n" + ProgressSvg(st.at("progress"));
  out += "<h2>Time per sample</h2>\n" + TimePerSampleSvg(st.at("annotators"));
  out +=
      "<h2>Per day (UTC)</h2>\n<table id=\"days-table\"><thead><tr><th>day</th><th>annotator</th><th>samples done</th>"
      "<th>active (min)</th></tr></thead><tbody>\n";
  for (const auto& d : st.at("days")) {
    out += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1f}</td></tr>\n",
                       XmlEscape(d.at("day").get<std::string>()), XmlEscape(d.at("annotator").get<std::string>()),
                       d.at("samples_done").get<int>(), d.at("active_s").get<double>() / 60);
  }
  out += "</tbody></table>\n<h2>Categories</h2>\n" + CategoriesSvg(st.at("categories"));
  out +=
      "<table id=\"categories-table\"><thead><tr><th>category</th><th>samples</th><th>filtered</th><th>aligned</th>"
      "<th>approved</th></tr></thead><tbody>\n";
  for (const auto& c : st.at("categories")) {
    out += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                       XmlEscape(c.at("category").get<std::string>()), c.at("samples").get<int>(),
                       c.at("filtered").get<int>(), c.at("aligned").get<int>(), c.at("approved").get<int>());
  }
  out += "</tbody></table>\n" + HtmlRenderCheck();
  return out + "</body></html>\n";
}

}  // namespace hoi::store
