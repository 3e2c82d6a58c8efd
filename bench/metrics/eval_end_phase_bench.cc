// hoi-eval's end phase (everything after the last sample is evaluated) at the dataset's size:
// records of S samples × M methods × C categories with every metric of MetricNames(), into a
// store of S samples that already holds P earlier evaluation runs. Measures, in one run, the
// pre-issue-20 way (one AddMetric per value, each with an audit row; summaries that scan the
// records once per category; one fsync'd JSON file per sample) against the current one
// (AddMetrics in bounded batches with one audit row per run; one-pass summaries; per-sample
// files renamed into place with one folder fsync), step by step, and prints the ratios.
//
// Run: build/release/bench/metrics/bench_eval_end_phase [--samples 2500] [--methods 3]
//        [--categories 100] [--prior-runs 2]      (files under $TMPDIR)
// The "old" steps are the old code paths composed from the same public functions.

#include <fmt/format.h>
#include <sqlite3.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <iostream>
#include <random>
#include <set>
#include <string>

#include "hoi/core/file.h"
#include "hoi/core/log.h"
#include "hoi/core/temp_dir.h"
#include "hoi/core/thread_pool.h"
#include "hoi/metrics/report.h"
#include "hoi/metrics/sample_evaluator.h"
#include "hoi/store/annotation_store.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

struct Options {
  int samples = 2500, methods = 3, categories = 100, prior_runs = 2;
  bool new_only = false;  // --new-only 1: skip the old way (for profiling the current one)
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const std::string v = argv[i + 1];
    if (k == "--samples")
      o.samples = std::stoi(v);
    else if (k == "--methods")
      o.methods = std::stoi(v);
    else if (k == "--categories")
      o.categories = std::stoi(v);
    else if (k == "--prior-runs")
      o.prior_runs = std::stoi(v);
    else if (k == "--new-only")
      o.new_only = std::stoi(v) != 0;
    else {
      std::cerr << "unknown option " << k << "\n";
      std::exit(1);
    }
  }
  return o;
}

std::vector<metrics::EvalRecord> MakeRecords(const Options& o) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<metrics::EvalRecord> records;
  for (int s = 0; s < o.samples; ++s) {
    const std::string cat = fmt::format("cat{:03d}", s % o.categories);
    const std::string name = fmt::format("{}/s{:05d}", cat, s);
    for (int m = 0; m < o.methods; ++m) {
      metrics::EvalRecord r{name, cat, fmt::format("method{}", m), {}, {}, {}};
      for (const auto& k : metrics::MetricNames()) r.values[k] = u(rng);
      r.verbs = {fmt::format("verb{}", s % 7)};
      records.push_back(std::move(r));
    }
  }
  return records;
}

std::vector<store::MetricValue> Values(const std::string& run, const std::vector<metrics::EvalRecord>& records) {
  std::vector<store::MetricValue> out;
  for (const auto& r : records)
    for (const auto& [k, v] : r.values) out.push_back({run, r.sample, r.method, k, v});
  return out;
}

struct Timings {
  double record = 0, files = 0, summaries = 0, total = 0;
};

// The pre-change end phase, from the same building blocks.
Timings OldEndPhase(store::AnnotationStore& st, const std::vector<metrics::EvalRecord>& records,
                    const std::vector<std::string>& methods, const fs::path& out) {
  Timings t;
  const auto t0 = Clock::now();
  fs::create_directories(out / "samples");
  std::map<std::string, nlohmann::json> per_sample;
  nlohmann::json all = nlohmann::json::array();
  for (const auto& r : records) {
    all.push_back(metrics::RecordToJson(r));
    per_sample[r.sample].push_back(metrics::RecordToJson(r));
  }
  for (const auto& [name, j] : per_sample) {
    std::string file = name;
    for (char& c : file)
      if (c == '/') c = '_';
    WriteJsonFile(out / "samples" / (file + ".json"), {{"sample", name}, {"records", j}});  // fsync each
  }
  WriteJsonFile(out / "samples.json", all);
  WriteFileAtomic(out / "samples.csv", metrics::RecordsToCsv(records));
  const auto t1 = Clock::now();
  // Summaries: one scan of all records per category, in summary.json and again in report.md.
  std::set<std::string> categories;
  for (const auto& r : records) categories.insert(r.category);
  nlohmann::json summary;
  summary["methods"] = metrics::Summarize(records).size();
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& c : categories) summary["categories"][c] = metrics::Summarize(records, c).size();
  }
  WriteJsonFile(out / "summary.json", summary);
  const auto t2 = Clock::now();
  const std::string run = st.BeginRun("bench-old", {}, "bench");
  st.WriteTransaction([&] {
    for (const auto& r : records)
      for (const auto& [k, v] : r.values) st.AddMetric(run, r.sample, r.method, k, v);
  });
  st.FinishRun(run);
  const auto t3 = Clock::now();
  t.files = Seconds(t0, t1);
  t.summaries = Seconds(t1, t2);
  t.record = Seconds(t2, t3);
  t.total = Seconds(t0, t3);
  (void)methods;
  return t;
}

Timings NewEndPhase(store::AnnotationStore& st, const std::vector<metrics::EvalRecord>& records,
                    const std::vector<std::string>& methods, const fs::path& out) {
  Timings t;
  const auto t0 = Clock::now();
  // As hoi-eval --jobs 0 does it: one pool of all cores for the intervals and the files, and the
  // values recorded on a thread of their own meanwhile.
  ThreadPool pool(0);
  metrics::ReportInputs in;
  in.methods = methods;
  in.summary.pool = &pool;
  const std::string run = st.BeginRun("bench-new", {}, "bench");
  Clock::time_point t_recorded;
  auto recording = std::async(std::launch::async, [&] {
    st.AddMetrics(run, Values(run, records));
    t_recorded = Clock::now();
  });
  metrics::WriteReportFolder(out, records, in);  // files + summaries + report.md/.html
  const auto t2 = Clock::now();
  recording.get();
  st.FinishRun(run);
  const auto t3 = Clock::now();
  t.files = Seconds(t0, t2);           // files and summaries together (one call), while recording
  t.record = Seconds(t0, t_recorded);  // overlaps the files
  t.total = Seconds(t0, t3);
  return t;
}

double RecordOnly(store::AnnotationStore& st, const std::vector<metrics::EvalRecord>& records, bool batched) {
  const auto t0 = Clock::now();
  const std::string run = st.BeginRun("bench-record", {}, "bench");
  if (batched) {
    st.AddMetrics(run, Values(run, records));
  } else {
    st.WriteTransaction([&] {
      for (const auto& r : records)
        for (const auto& [k, v] : r.values) st.AddMetric(run, r.sample, r.method, k, v);
    });
  }
  st.FinishRun(run);
  return Seconds(t0, Clock::now());
}

std::int64_t Count(store::AnnotationStore& st, const char* table) {
  sqlite3_stmt* stmt = nullptr;
  const std::string sql = fmt::format("SELECT count(*) FROM {}", table);
  if (sqlite3_prepare_v2(st.raw_handle(), sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) return -1;
  std::int64_t n = -1;
  if (sqlite3_step(stmt) == SQLITE_ROW) n = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  InitLogging("error");
  ScopedTempDir tmp("hoi_bench_end_phase");
  const auto records = MakeRecords(o);
  std::vector<std::string> methods;
  for (int m = 0; m < o.methods; ++m) methods.push_back(fmt::format("method{}", m));
  const std::size_t values = records.size() * metrics::MetricNames().size();
  std::cout << fmt::format("{} samples × {} methods × {} categories: {} records, {} metric values per run\n", o.samples,
                           o.methods, o.categories, records.size(), values);

  // Two stores of the same content: one for each way, so neither inherits the other's rows.
  auto make_store = [&](const std::string& tag, bool fill_prior_batched) {
    const fs::path p = tmp.path() / (tag + ".hoidb");
    auto st = store::AnnotationStore::Open(p, {.create = true});
    st.WriteTransaction([&] {
      for (int s = 0; s < o.samples; ++s) {
        store::SampleAssets a;
        a.human_mesh = "h.obj";
        a.object_mesh = "o.obj";
        st.AddSample(fmt::format("cat{:03d}", s % o.categories), fmt::format("s{:05d}", s), a);
      }
    });
    for (int k = 0; k < o.prior_runs; ++k) {
      const double sec = RecordOnly(st, records, fill_prior_batched);
      std::cout << fmt::format("  {} store, earlier run {} ({} way): {:.3f} s, {:.2f} µs per value\n", tag, k + 1,
                               fill_prior_batched ? "new" : "old", sec, 1e6 * sec / values);
    }
    return st;
  };
  const auto ts = Clock::now();
  if (o.new_only) {
    auto st = make_store("new", true);
    const Timings b = NewEndPhase(st, records, methods, tmp.path() / "new_out");
    std::cout << fmt::format(
        "end phase (current way only): files + summaries + reports {:.3f} s, recording {:.3f} s, "
        "total {:.3f} s\n",
        b.files, b.record, b.total);
    const auto s0 = Clock::now();
    const metrics::Summaries sum = metrics::SummarizeAll(records, {});
    (void)sum;
    std::cout << fmt::format("  of which SummarizeAll (bootstrap intervals): {:.3f} s\n", Seconds(s0, Clock::now()));
    return 0;
  }
  auto old_store = make_store("old", false);
  auto new_store = make_store("new", true);
  std::cout << fmt::format(
      "stores built in {:.1f} s ({} earlier runs each); old store: {} metric rows, {} audit rows; "
      "new store: {} metric rows, {} audit rows\n",
      Seconds(ts, Clock::now()), o.prior_runs, Count(old_store, "metrics"), Count(old_store, "audit_log"),
      Count(new_store, "metrics"), Count(new_store, "audit_log"));

  const Timings a = OldEndPhase(old_store, records, methods, tmp.path() / "old_out");
  const Timings b = NewEndPhase(new_store, records, methods, tmp.path() / "new_out");
  std::cout << fmt::format("{:<44} {:>10} {:>10} {:>8}\n", "step", "old (s)", "new (s)", "old/new");
  std::cout << fmt::format("{:<44} {:>10.3f} {:>10.3f} {:>8.1f}\n", "output files + summaries + reports",
                           a.files + a.summaries, b.files, (a.files + a.summaries) / b.files);
  std::cout << fmt::format("{:<44} {:>10.3f} {:>10.3f} {:>8.1f}\n", "recording the values in the store", a.record,
                           b.record, a.record / b.record);
  std::cout << fmt::format("{:<44} {:>10.3f} {:>10.3f} {:>8.1f}\n", "end phase total", a.total, b.total,
                           a.total / b.total);
  std::cout << fmt::format("(old: files {:.3f} s, per-category summaries {:.3f} s)\n", a.files, a.summaries);
  std::cout << fmt::format("recording cost per value: old {:.2f} µs, new {:.2f} µs\n", 1e6 * a.record / values,
                           1e6 * b.record / values);
  std::cout << fmt::format("after the run: old store {} audit rows, new store {} audit rows\n",
                           Count(old_store, "audit_log"), Count(new_store, "audit_log"));
  return 0;
}
