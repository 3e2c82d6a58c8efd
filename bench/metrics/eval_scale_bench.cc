// hoi-eval at the dataset's size (issue 16 point 7): S samples × 3 methods — two stages of the
// store (coarse, ground_truth) and one method read from a predictions file (JSONL poses, the
// ground truth moved 2 cm and turned 3°) — evaluated by the real hoi-eval process with --jobs J,
// recording its run and values in the store as a user's run does. The store: hoi-synth makes
// --base samples, hoi-store imports them, bench/scale/replicate_rows.py copies their rows up to S
// (the copies point at the same files, so the per-sample work is real and the disk stays small).
// Prints the wall time, the child's CPU time (getrusage of the hoi-eval process), samples per
// second and CPU ms per sample and per (sample, method) record, with the load average around
// the run (the machine may be shared: compare figures only from runs of similar load).
//
// Run: build/release/bench/metrics/bench_eval_scale [--samples 2500] [--base 100] [--jobs 2]
//        [--work DIR]      (default: a temporary folder under $TMPDIR, removed at the end)

#include <fmt/format.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/geometry/sim3.h"
#include "hoi/store/annotation_store.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi;
using Clock = std::chrono::steady_clock;

struct Options {
  int samples = 2500, base = 100, jobs = 2;
  std::string work;
};

double ChildCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double Load1() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : -1;
}

// Runs `cmd` through the shell; throws with the command and its status unless the status is
// at most `max_ok`.
int Run(const std::string& cmd, int max_ok = 0) {
  const int raw = std::system(cmd.c_str());
  const int status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
  HOI_CHECK(status <= max_ok, "bench_eval_scale: '{}' exited with {}", cmd, status);
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"hoi-eval at S samples × 3 methods (issue 16 point 7); prints one JSON line of figures"};
  app.add_option("--samples", o.samples, "samples in the grown store")->capture_default_str();
  app.add_option("--base", o.base, "samples made by hoi-synth before the rows are replicated")->capture_default_str();
  app.add_option("--jobs", o.jobs, "hoi-eval --jobs (and hoi-synth's)")->capture_default_str();
  app.add_option("--work", o.work, "work folder, kept (default: a temporary folder, removed)");
  CLI11_PARSE(app, argc, argv);
  try {
    HOI_CHECK(o.samples >= o.base && o.base > 0 && o.jobs > 0, "need --samples >= --base > 0 and --jobs > 0");
    std::optional<ScopedTempDir> tmp;
    if (o.work.empty()) tmp.emplace("hoi_bench_eval_scale");
    const fs::path work = o.work.empty() ? tmp->path() : fs::path(o.work);
    fs::create_directories(work);
    const fs::path data = work / "data", store = work / "store.hoidb", preds = work / "perturbed.jsonl",
                   out = work / "eval";
    fs::remove_all(data);
    fs::remove(store);
    fs::remove_all(out);

    const auto t0 = Clock::now();
    Run(fmt::format("{} --out {} --count {} --jobs {} --seed 7 --log-level error > /dev/null", HOI_SYNTH_BINARY,
                    data.string(), o.base, o.jobs));
    Run(fmt::format("{} init {} > /dev/null && {} import {} {} > /dev/null", HOI_STORE_BINARY, store.string(),
                    HOI_STORE_BINARY, store.string(), data.string()));
    Run(fmt::format("python3 {}/bench/scale/replicate_rows.py {} {} > /dev/null", HOI_SOURCE_DIR, store.string(),
                    o.samples));
    // The copies get their original's annotated contact parts and HOI triplets (replicate_rows.py
    // copies poses and decisions only), so contact, Co² and the per-verb tables cost what they would.
    {
      store::AnnotationStore st = store::AnnotationStore::Open(store);
      const auto samples = st.ListSamples();
      st.WriteTransaction([&] {
        for (const auto& s : samples) {
          const std::size_t k = s.name.rfind("_copy");
          if (k == std::string::npos) continue;
          const std::string original = s.name.substr(0, k);
          if (const auto c = st.LatestAnnotatedContactParts(original)) {
            st.SetContactParts(s.name, c->part_ids, c->part_map_version, c->author);
          }
          for (const auto& t : st.Triplets(original)) st.AddTriplet(s.name, t.verb, t.object, t.annotator);
        }
      });
    }
    // The third method: every sample's ground truth moved 2 cm along x and turned 3°.
    std::string jsonl;
    {
      store::OpenOptions ro;
      ro.readonly = true;
      const store::AnnotationStore st = store::AnnotationStore::Open(store, ro);
      const auto samples = st.ListSamples();
      HOI_CHECK(static_cast<int>(samples.size()) == o.samples, "store has {} samples, expected {}", samples.size(),
                o.samples);
      for (const auto& s : samples) {
        const auto gt = st.LatestPose(s.name, store::kStageGroundTruth);
        HOI_CHECK(gt.has_value(), "sample {} has no ground truth", s.name);
        geometry::Sim3 p = gt->object_from_canonical;
        p.translation.x() += 0.02;
        p.rotation = Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix() *
                     p.rotation;
        nlohmann::json line = store::Sim3ToJson(p);
        line["sample"] = s.name;
        line["frame"] = "body";
        jsonl += line.dump() + "\n";
      }
    }
    WriteFileAtomic(preds, jsonl);
    const double setup_s = std::chrono::duration<double>(Clock::now() - t0).count();

    const double load_before = Load1();
    const double cpu0 = ChildCpuSeconds();
    const auto t1 = Clock::now();
    const std::string cmd = fmt::format(
        "{} {} --methods coarse,ground_truth --predictions {} --method perturbed --reference ground_truth --out {} "
        "--jobs {} --log-level error 2> {}",
        HOI_EVAL_BINARY, store.string(), preds.string(), out.string(), o.jobs, (work / "eval.log").string());
    const int status = Run(cmd, 2);
    const double wall = std::chrono::duration<double>(Clock::now() - t1).count();
    const double cpu = ChildCpuSeconds() - cpu0;
    const double load_after = Load1();

    const nlohmann::json summary = ReadJsonFile(out / "summary.json");
    for (const char* m : {"coarse", "ground_truth", "perturbed"}) {
      HOI_CHECK(summary["coverage"][m]["covered"].get<int>() == o.samples, "method {}: coverage {} of {}", m,
                summary["coverage"][m]["covered"].dump(), o.samples);
    }
    const double records = 3.0 * o.samples;
    std::cout << fmt::format("command: {}\n", cmd);
    std::cout << nlohmann::json{{"figure", "eval_scale"},
                                {"samples", o.samples},
                                {"methods", 3},
                                {"jobs", o.jobs},
                                {"hoi_eval_status", status},
                                {"wall_s", wall},
                                {"cpu_s", cpu},
                                {"samples_per_s", o.samples / wall},
                                {"cpu_ms_per_sample", 1000 * cpu / o.samples},
                                {"cpu_ms_per_record", 1000 * cpu / records},
                                {"load1_before", load_before},
                                {"load1_after", load_after},
                                {"setup_s", setup_s},
                                {"translation_cm_mean_perturbed",
                                 summary["methods"]["perturbed"]["translation_cm"]["mean"]}}
                     .dump()
              << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "bench_eval_scale: " << e.what() << "\n";
    return 1;
  }
}
