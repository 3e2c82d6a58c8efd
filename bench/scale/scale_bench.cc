// The scale benchmark (issue 20): hoikit at the dataset's size.
//
//   bench_scale make OUT_DIR --real N [--synth M]
//       Builds OUT_DIR/dataset (N replicas of the real sheep sample: 20,848-vertex /
//       41,556-face object, 10,475-vertex human, 800×426 photo; every replica's three meshes end
//       with their own "# replica k" comment line, so each mesh hashes differently and no cache
//       keyed by mesh content hits across replicas; photo, masks and camera files are hard
//       links) plus M synthetic samples (hoi-synth, seed 7; their category folders moved into
//       OUT_DIR/dataset), imports them into OUT_DIR/store.hoidb and records human and object "pass" decisions for every
//       sample (so hoi-align's default queue holds it). Prints the time of each step.
//   xvfb-run -a -s "-screen 0 1600x1000x24" bench_scale gui STORE [--next K] [--start-only]
//       Measures on the real windows (one JSON line per figure, milliseconds, wall clock):
//         align_first_window_ms  constructor → window shown with the first sample loaded
//         align_next_ms          PageDown → the next sample loaded and shown (median, max of K)
//         align_burst5_ms        five PageDown events queued at once → the event loop idle
//                                again with the fifth sample's successor shown
//         align_scores_ms        until the queue's ordering figures are all known
//         filter_first_window_ms, filter_next_ms   the same for hoi-filter (usable view: a big
//                                object's six views first drawn from its decimated copy)
//       Run it twice: the second launch shows what a second annotator (or a restart) pays.
#include <QApplication>
#include <QCoreApplication>
#include <QElapsedTimer>
#include <QTest>
#include <QThread>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "align_window.h"
#include "filter_window.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/synth/scene.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point since) { return std::chrono::duration<double, std::milli>(Clock::now() - since).count(); }

void Emit(const std::string& figure, double value, const std::string& extra = {}) {
  std::cout << "{\"figure\": \"" << figure << "\", \"ms\": " << value << extra << "}" << std::endl;
}

int Make(const fs::path& out, int n_real, int n_synth) {
  const fs::path sheep = fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep";
  if (n_real > 0 && !fs::exists(sheep / "h_mesh.obj")) {
    std::cerr << "bench_scale: the sheep sample (" << sheep.string() << ") is absent\n";
    return 77;
  }
  fs::remove_all(out);
  fs::create_directories(out / "dataset" / "sheep");
  auto t = Clock::now();
  for (int k = 0; k < n_real; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "rep%05d", k);
    const fs::path dir = out / "dataset" / "sheep" / name;
    fs::create_directory(dir);
    for (const auto& entry : fs::directory_iterator(sheep)) {
      const fs::path to = dir / entry.path().filename();
      if (entry.path().extension() == ".obj") {
        fs::copy_file(entry.path(), to);
        fs::permissions(to, fs::perms::owner_write, fs::perm_options::add);
        std::ofstream(to, std::ios::app) << "# replica " << k << "\n";
      } else {
        std::error_code ec;
        fs::create_hard_link(entry.path(), to, ec);
        if (ec) fs::copy_file(entry.path(), to);
      }
    }
  }
  std::cout << "replicas " << n_real << ": " << Ms(t) / 1000 << " s" << std::endl;
  t = Clock::now();
  if (n_synth > 0) {
    // Generated beside the dataset, then its category folders moved in (one dataset root).
    hoi::synth::SynthOptions so;
    so.count = n_synth;
    so.seed = 7;
    hoi::synth::GenerateDataset(out / "synth", so);
    for (const auto& entry : fs::directory_iterator(out / "synth")) {
      if (entry.is_directory() && entry.path().filename() != "models") {
        fs::rename(entry.path(), out / "dataset" / entry.path().filename());
      }
    }
  }
  std::cout << "synthetic " << n_synth << ": " << Ms(t) / 1000 << " s" << std::endl;
  t = Clock::now();
  hoi::store::OpenOptions create;
  create.create = true;
  auto store = hoi::store::AnnotationStore::Open(out / "store.hoidb", create);
  const hoi::store::ImportReport report = hoi::store::ImportDataset(store, out / "dataset");
  std::cout << "import " << report.imported << " samples: " << Ms(t) / 1000 << " s" << std::endl;
  // A refused sample (the import's own checks) is reported and left out; the bench goes on.
  for (const auto& f : report.failed) std::cerr << "bench_scale: refused " << f.file << ": " << f.reason << "\n";
  if (report.imported == 0) return 1;
  t = Clock::now();
  const auto author = hoi::store::Author::Annotator("scale-bench");
  store.EnsureAnnotator(author.annotator);
  store.WriteTransaction([&] {
    for (const auto& s : store.ListSamples()) {
      store.SetDecision(s.name, hoi::store::DecisionTarget::kHuman, hoi::store::Decision::kPass, author.annotator);
      store.SetDecision(s.name, hoi::store::DecisionTarget::kObject, hoi::store::Decision::kPass, author.annotator);
    }
  });
  std::cout << "decisions: " << Ms(t) / 1000 << " s" << std::endl;
  return 0;
}

// Runs the event loop until `done` or `timeout_ms`.
template <class Pred>
bool Spin(Pred done, double timeout_ms) {
  const auto t = Clock::now();
  while (!done()) {
    if (Ms(t) > timeout_ms) return false;
    QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
  }
  return true;
}

// The windows' load-state accessors; a build from before issue 20 (synchronous loads, ordering in
// the constructor) lacks them, and the same source then measures it with their fixed answers.
template <class W>
QString Shown(const W& w) {
  if constexpr (requires { w.shown_sample(); })
    return w.shown_sample();
  else
    return w.current_sample();
}
template <class W>
bool PrefetchPending(const W& w) {
  if constexpr (requires { w.prefetch_pending(); })
    return w.prefetch_pending();
  else
    return false;
}
template <class W>
bool FullViewsPending(const W& w) {
  if constexpr (requires { w.full_views_pending(); })
    return w.full_views_pending();
  else
    return false;
}
template <class W>
bool LoadPending(const W& w) {
  if constexpr (requires { w.load_pending(); })
    return w.load_pending();
  else
    return false;
}
template <class W>
int LoadsStarted(const W& w) {
  if constexpr (requires { w.loads_started(); })
    return w.loads_started();
  else
    return -1;
}
template <class W>
bool ScoringPending(const W& w) {
  if constexpr (requires { w.scoring_pending(); })
    return w.scoring_pending();
  else
    return false;
}

// A PageDown as the window gets it (QTest resolves shortcuts as the platform would).
void PressPageDown(QWidget* w) { QTest::keyClick(w, Qt::Key_PageDown); }

template <class Window, class Options>
void MeasureApp(const std::string& app, Options options, int next_count, bool start_only) {
  auto t = Clock::now();
  Window w(options);
  w.resize(1500, 950);
  w.show();
  const bool opened = w.OpenFirst();
  Spin([&] { return Shown(w) == w.current_sample() && !w.current_sample().isEmpty(); }, 600000);
  Emit(app + "_first_window_ms", Ms(t), opened ? "" : ", \"note\": \"no sample could be claimed\"");
  if (start_only) return;
  // Window shortcuts need the active window (no window manager under xvfb).
  w.activateWindow();
  if (!QTest::qWaitForWindowActive(&w)) std::cerr << app << ": the window did not become active\n";
  // Switching is measured between real-size samples: from the first listed sheep replica on.
  for (const QString& n : w.queue()->listed()) {
    if (n.startsWith("sheep/")) {
      w.queue()->Open(n);
      break;
    }
  }
  Spin([&] { return Shown(w) == w.current_sample() && !PrefetchPending(w); }, 600000);
  std::vector<double> next;
  for (int i = 0; i < next_count; ++i) {
    const QString before = w.current_sample();
    t = Clock::now();
    w.queue()->Next();
    Spin([&] { return w.current_sample() != before && Shown(w) == w.current_sample(); }, 600000);
    next.push_back(Ms(t));
    // Let a background prefetch of the following sample finish, as an annotator's look would.
    Spin([&] { return !PrefetchPending(w) && !FullViewsPending(w); }, 600000);
  }
  if (!next.empty()) {
    std::sort(next.begin(), next.end());
    Emit(app + "_next_ms", next[next.size() / 2],
         ", \"max_ms\": " + std::to_string(next.back()) + ", \"count\": " + std::to_string(next.size()));
  }
  if constexpr (std::is_same_v<Window, hoi::align::AlignWindow>) {
    const int loads_before = LoadsStarted(w);
    t = Clock::now();
    for (int i = 0; i < 5; ++i) PressPageDown(&w);
    Spin([&] { return Shown(w) == w.current_sample() && !LoadPending(w); }, 600000);
    Emit(app + "_burst5_ms", Ms(t),
         ", \"loads\": " + std::to_string(LoadsStarted(w) - loads_before) + ", \"moved_to\": \"" +
             w.current_sample().toStdString() + "\"");
    t = Clock::now();
    Spin([&] { return !ScoringPending(w); }, 3600000);
    Emit(app + "_scores_ms", Ms(t));
  }
}

int Gui(int argc, char** argv, const fs::path& store, int next_count, bool start_only) {
  QApplication app(argc, argv);
  {
    hoi::align::AlignOptions o;
    o.store = store;
    o.annotator = "scale-align";
    MeasureApp<hoi::align::AlignWindow>("align", o, next_count, start_only);
  }
  {
    hoi::filter::FilterOptions o;
    o.store = store;
    o.annotator = "scale-filter";
    MeasureApp<hoi::filter::FilterWindow>("filter", o, next_count, start_only);
  }
  return 0;
}

int Usage() {
  std::cerr << "usage: bench_scale make OUT_DIR --real N [--synth M]\n"
               "       bench_scale gui STORE [--next K] [--start-only]   (under xvfb-run)\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return Usage();
  const std::string mode = argv[1];
  const fs::path path = argv[2];
  int real = 0, synth = 0, next = 10;
  bool start_only = false;
  for (int i = 3; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--start-only") {
      start_only = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) return Usage();
    const int value = std::stoi(argv[i + 1]);
    if (flag == "--real")
      real = value;
    else if (flag == "--synth")
      synth = value;
    else if (flag == "--next")
      next = value;
    else
      return Usage();
  }
  try {
    if (mode == "make") return Make(path, real, synth);
    if (mode == "gui") return Gui(argc, argv, path, next, start_only);
  } catch (const std::exception& e) {
    std::cerr << "bench_scale: " << e.what() << "\n";
    return 1;
  }
  return Usage();
}
