// Update latency of the alignment app (hoi-align) on the real window, on the sheep sample
// (../shared/testdata/open3dhoi/sheep: 20,848-vertex / 41,556-face object, 10,475-vertex human,
// 800×426 photo) and on one synthetic sample (hoi-synth, seed 1, OSX camera, 640×480).
// Needs an X server (Qt xcb; VTK renders through GLX, in software under Xvfb):
//   xvfb-run -a -s "-screen 0 1600x1000x24" build/bench/gui/bench_align
// Benchmarks (Time: wall time per iteration; CPU: CPU time of the whole process, all threads —
// the rasterizer's pool and Mesa's llvmpipe threads included —, which varies less than the wall
// time on a loaded machine; counters are means per iteration, milliseconds, wall clock):
//   AlignKeyStep       one isolated key press, fully updated: the immediate part (silhouette,
//                      IoUs, photo overlay, fields) + the deferred part (collision, contact,
//                      three novel views) + the draft write (flushed every step here; the app
//                      writes it at most every 500 ms) + the repaint (paint_ms).
//   AlignImmediateStep what each event of a held key costs before the app returns to the event
//                      loop (the deferred part is coalesced and runs once after the burst).
//   AlignKeyRepeat10   ten queued steps (a held key whose events arrive faster than they are
//                      handled) processed by the event loop until the final pose is fully
//                      updated; time per iteration is for all ten.
//   NovelViews         the three novel views alone (VTK, actors reused, object moved by its
//                      user transform), as the app renders them (300×300 each); second
//                      argument 1: meshes decimated as the app does, 0: full meshes.
//   AutosaveWrite      one draft write (atomic JSON write with fsync), as the throttled
//                      autosave does at most every 500 ms.
// Benchmarks on the sheep are skipped with a message when the shared test data is absent.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <QApplication>
#include <QCoreApplication>
#include <QElapsedTimer>
#include <QMetaObject>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "align_window.h"
#include "hoi/body/part_map.h"
#include "hoi/core/file.h"
#include "hoi/gui/sample_scene.h"
#include "hoi/render/offscreen_renderer.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/synth/scene.h"

namespace {

namespace fs = std::filesystem;
using hoi::align::AlignOptions;
using hoi::align::AlignWindow;

fs::path BenchRoot() { return fs::temp_directory_path() / ("hoi_align_bench_" + std::to_string(::getpid())); }

struct Sample {
  std::string skip;  // non-empty: why the sample is unavailable
  AlignOptions options;
};

hoi::store::AnnotationStore CreateStore(const fs::path& path) {
  hoi::store::OpenOptions create;
  create.create = true;
  return hoi::store::AnnotationStore::Open(path, create);
}

// The sheep, imported into a fresh store, with a part map of 34 index-contiguous parts and
// three annotated contact parts (so the contact readout runs, as it does on annotated data).
const Sample& Sheep() {
  static const Sample s = [] {
    Sample s;
    const fs::path data = fs::path(HOI_TESTDATA_DIR) / "open3dhoi";
    if (!fs::exists(data / "sheep" / "h_mesh.obj")) {
      s.skip = "shared test data ../shared/testdata/open3dhoi/sheep is absent";
      return s;
    }
    const fs::path root = BenchRoot() / "sheep";
    fs::create_directories(root);
    auto st = CreateStore(root / "store.hoidb");
    const auto report = hoi::store::ImportDataset(st, data);
    if (report.imported != 1) {
      s.skip = "importing the sheep failed";
      return s;
    }
    const std::string name = st.ListSamples().at(0).name;
    hoi::body::PartMap map;
    map.version = "hoikit-partmap/1:bench-contiguous";
    const int n = 10475;
    map.part_of_vertex.resize(n);
    for (int v = 0; v < n; ++v) map.part_of_vertex[v] = v * hoi::body::kNumParts / n;
    hoi::body::WritePartMap(root / "part_map.json", map);
    st.SetContactParts(name, {14, 15, 23}, map.version, hoi::store::Author::Annotator("bench"));
    s.options.store = root / "store.hoidb";
    s.options.part_map = root / "part_map.json";
    return s;
  }();
  return s;
}

// One synthetic sample (hoi-synth seed 1) with its true contact parts and part map.
const Sample& Synthetic() {
  static const Sample s = [] {
    Sample s;
    const fs::path root = BenchRoot() / "synth";
    hoi::synth::SynthOptions so;
    so.count = 1;
    so.seed = 1;
    hoi::synth::GenerateDataset(root / "data", so);
    auto st = CreateStore(root / "store.hoidb");
    const auto report = hoi::store::ImportDataset(st, root / "data");
    if (report.imported != 1) {
      s.skip = "importing the synthetic sample failed";
      return s;
    }
    s.options.store = root / "store.hoidb";
    s.options.part_map = root / "data" / "models" / "part_map.json";
    return s;
  }();
  return s;
}

const Sample& Get(int which) { return which == 0 ? Sheep() : Synthetic(); }
const char* Label(int which) { return which == 0 ? "sheep" : "synthetic"; }

// The window on the sample, opened and shown (a fresh annotator per window: no lease clash).
std::unique_ptr<AlignWindow> OpenWindow(const Sample& s) {
  static int counter = 0;
  AlignOptions o = s.options;
  o.annotator = "bench" + std::to_string(counter++);
  o.all_samples = true;
  auto w = std::make_unique<AlignWindow>(o);
  w->resize(1500, 950);
  w->show();
  QCoreApplication::processEvents();
  if (!w->OpenFirst()) return nullptr;
  w->FlushUpdates();
  return w;
}

// Sums of the per-update timings, reported as means.
struct Sums {
  double immediate = 0, overlay = 0, iou = 0, metrics = 0, views = 0, deferred = 0;
  void Add(const AlignWindow& w) {
    immediate += w.timings().immediate_ms;
    overlay += w.timings().overlay_ms;
    iou += w.readout().iou_ms;
    metrics += w.readout().metrics_ms;
    views += w.timings().views_ms;
    deferred += w.timings().deferred_ms;
  }
  void Report(benchmark::State& state) const {
    const auto avg = benchmark::Counter::kAvgIterations;
    state.counters["immediate_ms"] = benchmark::Counter(immediate, avg);
    state.counters["overlay_ms"] = benchmark::Counter(overlay, avg);
    state.counters["iou_ms"] = benchmark::Counter(iou, avg);
    state.counters["metrics_ms"] = benchmark::Counter(metrics, avg);
    state.counters["views_ms"] = benchmark::Counter(views, avg);
    state.counters["deferred_ms"] = benchmark::Counter(deferred, avg);
  }
};

void AlignKeyStep(benchmark::State& state) {
  const Sample& s = Get(static_cast<int>(state.range(0)));
  if (!s.skip.empty()) return state.SkipWithError(s.skip.c_str());
  auto w = OpenWindow(s);
  if (!w) return state.SkipWithError("could not open the sample");
  state.SetLabel(Label(static_cast<int>(state.range(0))));
  Sums sums;
  double paint_ms = 0;
  int i = 0;
  for (auto _ : state) {
    w->Step(AlignWindow::Op::kTranslate, 0, (i++ % 2) ? -1 : +1, false);  // ±1 cm in x
    w->FlushUpdates();                                                    // deferred part and the pending draft write
    sums.Add(*w);
    QElapsedTimer paint;
    paint.start();
    QCoreApplication::processEvents();  // the window repaints the photo and the views
    paint_ms += paint.nsecsElapsed() / 1e6;
  }
  sums.Report(state);
  state.counters["paint_ms"] = benchmark::Counter(paint_ms, benchmark::Counter::kAvgIterations);
  state.counters["autosave_ms"] = w->timings().autosave_ms;
}

void AlignImmediateStep(benchmark::State& state) {
  const Sample& s = Get(static_cast<int>(state.range(0)));
  if (!s.skip.empty()) return state.SkipWithError(s.skip.c_str());
  auto w = OpenWindow(s);
  if (!w) return state.SkipWithError("could not open the sample");
  state.SetLabel(Label(static_cast<int>(state.range(0))));
  double iou = 0, immediate_ms = 0;
  int i = 0;
  for (auto _ : state) {
    w->Step(AlignWindow::Op::kTranslate, 0, (i++ % 2) ? -1 : +1, false);
    iou += w->readout().iou_ms;
  }
  w->FlushUpdates();
  immediate_ms = w->timings().immediate_ms;
  state.counters["iou_ms"] = benchmark::Counter(iou, benchmark::Counter::kAvgIterations);
  state.counters["last_immediate_ms"] = immediate_ms;
}

void AlignKeyRepeat10(benchmark::State& state) {
  const Sample& s = Get(static_cast<int>(state.range(0)));
  if (!s.skip.empty()) return state.SkipWithError(s.skip.c_str());
  auto w = OpenWindow(s);
  if (!w) return state.SkipWithError("could not open the sample");
  state.SetLabel(Label(static_cast<int>(state.range(0))));
  constexpr int kEvents = 10;
  double coalesced = 0;
  int sign = +1;
  for (auto _ : state) {
    AlignWindow* win = w.get();
    for (int k = 0; k < kEvents; ++k) {
      QMetaObject::invokeMethod(
          win, [win, sign] { win->Step(AlignWindow::Op::kTranslate, 0, sign, false); }, Qt::QueuedConnection);
    }
    sign = -sign;
    do {
      QCoreApplication::processEvents();
    } while (w->updates_pending());
    coalesced += w->timings().coalesced;
  }
  state.counters["coalesced"] = benchmark::Counter(coalesced, benchmark::Counter::kAvgIterations);
  state.counters["deferred_runs"] =
      benchmark::Counter(kEvents * static_cast<double>(state.iterations()) / std::max(coalesced, 1.0));
  w->FlushUpdates();
}

void NovelViews(benchmark::State& state) {
  const Sample& s = Get(static_cast<int>(state.range(0)));
  if (!s.skip.empty()) return state.SkipWithError(s.skip.c_str());
  auto w = OpenWindow(s);  // for the sample's novel-view cameras
  if (!w) return state.SkipWithError("could not open the sample");
  const hoi::gui::SampleScene sc =
      hoi::gui::LoadSampleScene(w->store(), w->current_sample().toStdString(), {hoi::store::kStageCoarse});
  // The same meshes, cameras and renderer calls as the app.
  // range(1) = 1: the meshes decimated as the app does (AlignOptions::novel_view_max_vertices);
  // 0: the full meshes (as before the decimation).
  const int max_vertices = state.range(1) ? AlignOptions{}.novel_view_max_vertices : 0;
  const auto decimated = [max_vertices](const hoi::mesh::TriangleMesh& m) {
    return max_vertices > 0 && m.NumVertices() > max_vertices ? hoi::mesh::Decimate(m, max_vertices) : m;
  };
  hoi::render::OffscreenRenderer r;
  r.SetBackground({45, 45, 50});
  const hoi::mesh::TriangleMesh human = decimated(sc.human), object = decimated(sc.object_canonical);
  r.AddMesh(human, {225, 170, 120});
  r.AddMesh(object, {90, 200, 230});
  state.SetLabel(std::string(Label(static_cast<int>(state.range(0)))) + (max_vertices ? " decimated" : " full") + " (" +
                 std::to_string(human.NumFaces() + object.NumFaces()) + " faces)");
  hoi::geometry::Sim3 pose = w->pose();
  int i = 0;
  for (auto _ : state) {
    pose.translation.x() += (i++ % 2) ? -0.01 : 0.01;
    r.SetTransform(1, sc.world_from_body * pose);
    for (int v = 0; v < 3; ++v) benchmark::DoNotOptimize(r.Render(w->novel_camera(v)).data);
  }
}

void AutosaveWrite(benchmark::State& state) {
  const fs::path path = BenchRoot() / "draft.json";
  fs::create_directories(path.parent_path());
  hoi::geometry::Sim3 pose;
  for (auto _ : state) {
    pose.translation.x() += 0.01;
    hoi::WriteJsonFile(path, {{"sample", "animal/sheep"},
                              {"annotator", "bench"},
                              {"object_from_canonical",
                               {{"translation", {pose.translation.x(), pose.translation.y(), pose.translation.z()}}}}});
  }
}

BENCHMARK(AlignKeyStep)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(AlignImmediateStep)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(AlignKeyRepeat10)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(NovelViews)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(AutosaveWrite)->Unit(benchmark::kMillisecond)->MinTime(1.0)->UseRealTime()->MeasureProcessCPUTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  static int qt_argc = argc;
  QApplication app(qt_argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  fs::remove_all(BenchRoot(), ec);
  return 0;
}
