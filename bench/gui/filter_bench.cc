// Responsiveness of hoi-filter's interactive paths, on the real widgets (Qt xcb) and VTK
// offscreen renders. Needs an X server:
//   xvfb-run -a -s "-screen 0 1600x1000x24" build/bench/gui/bench_filter
// Uses the sheep sample of ../shared/testdata (800×426 photo, 20,848-vertex object,
// 10,475-vertex SMPL-X human) when present; otherwise procedural stand-ins of the same sizes
// (the benchmark's label says which).
//
// - BrushSegment*: one mouse-move segment of a brush stroke (4 image pixels long, as a fast
//   drag delivers them). Model: the Qt-free paint only. Widget: the mouse event, paint,
//   recomposite of the dirty rectangle and the repaint it asks for (event loop, flushed to the
//   X server). Args: photo width, height, brush radius (px).
// - SixViews: the object check's six views (mesh upload + six VTK renders + read-back +
//   tiling), as the app does per sample. Arg: pixels per view.
// - PickerHover*, PickerClick: the contact picker's face-id picking: a hover over the part
//   already highlighted (a face-id lookup), a hover onto another part (recolour, VTK render,
//   CPU face-id raster, repaint), a click (toggle, recolour, render, list update, repaint).
// - App*: the real hoi-filter window on a store holding the sheep sample (skipped without
//   the test data), so the store writes count: a contact click (pick, toggle, recolour,
//   render, SetContactParts, repaint) and a mask save (the whole 928×554 canvas as PNG, lease
//   renewal, AddMaskVersion) and its undo (revoke + reload of the editor).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <QApplication>
#include <QMouseEvent>
#include <QStandardPaths>
#include <QtTest/QtTest>
#include <algorithm>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <string>

#include "filter_window.h"
#include "hoi/body/part_map.h"
#include "hoi/core/log.h"
#include "hoi/gui/mask_canvas.h"
#include "hoi/gui/part_picker.h"
#include "hoi/image/image.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/render/offscreen_renderer.h"
#include "hoi/store/dataset_io.h"

namespace {

namespace fs = std::filesystem;

fs::path SheepDir() { return fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep"; }
bool HaveSheep() { return fs::exists(SheepDir() / "image.jpg"); }

// The sheep photo resized to width × height, or a textured stand-in.
cv::Mat Photo(int width, int height) {
  if (HaveSheep()) {
    cv::Mat photo = hoi::image::ReadRgb(SheepDir() / "image.jpg"), out;
    if (photo.cols == width && photo.rows == height) return photo;
    cv::resize(photo, out, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    return out;
  }
  cv::Mat p(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      p.at<cv::Vec3b>(y, x) = cv::Vec3b(60 + (x * 7 + y * 3) % 120, 80 + (y / 5) % 90, 100 + (x / 9) % 80);
  return p;
}

hoi::mesh::TriangleMesh ReadOr(const char* file, int icosphere_level, double radius) {
  if (HaveSheep()) return hoi::mesh::ReadMesh(SheepDir() / file);
  return hoi::mesh::MakeIcosphere(icosphere_level, radius);
}

bool ShowAndWait(QWidget& w) {
  w.show();
  return QTest::qWaitForWindowExposed(&w);
}

void SendMouse(QWidget* target, QEvent::Type type, const QPointF& pos, Qt::MouseButton button,
               Qt::MouseButtons buttons) {
  QMouseEvent e(type, pos, target->mapToGlobal(pos), button, buttons, Qt::NoModifier);
  QCoreApplication::sendEvent(target, &e);
}

void BrushSegment(benchmark::State& state, bool widget_path) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const double radius = static_cast<double>(state.range(2));
  const int margin = 64;
  hoi::gui::MaskCanvas canvas;
  canvas.resize(1380, 760);  // the mask screen's canvas in the app's 1400×900 window
  if (!ShowAndWait(canvas)) {
    state.SkipWithError("the canvas window was not exposed (no X server? run under xvfb-run)");
    return;
  }
  canvas.SetPhotoAndMask(Photo(width, height), cv::Mat::zeros(height, width, CV_8UC1), margin);
  canvas.SetBrushRadius(radius);
  QCoreApplication::processEvents();
  // A zigzag over the canvas (also beyond the photo's border), 4 image px per segment.
  const double step = 4.0, x0 = -margin / 2.0, x1 = width + margin / 2.0;
  double x = x0, y = height * 0.2, dir = 1;
  auto next = [&] {
    x += dir * step;
    if (x > x1 || x < x0) {
      dir = -dir;
      x += 2 * dir * step;
      y += 2 * radius;
      if (y > height * 0.8) y = height * 0.2;
    }
    return cv::Point2d(x, y);
  };
  hoi::gui::MaskEditModel& model = canvas.model();
  if (widget_path) {
    SendMouse(&canvas, QEvent::MouseButtonPress, canvas.ImageToWidget({x, y}), Qt::LeftButton, Qt::LeftButton);
  } else {
    model.BeginStroke({x, y}, radius, false);
  }
  for (auto _ : state) {
    const cv::Point2d p = next();
    if (widget_path) {
      SendMouse(&canvas, QEvent::MouseMove, canvas.ImageToWidget(p), Qt::NoButton, Qt::LeftButton);
      // The paint the widget asked for (its dirty rectangles), flushed to the X server.
      QCoreApplication::processEvents();
    } else {
      model.ContinueStroke(p);
    }
  }
  if (widget_path) {
    SendMouse(&canvas, QEvent::MouseButtonRelease, canvas.ImageToWidget({x, y}), Qt::LeftButton, Qt::NoButton);
  } else {
    model.EndStroke();
  }
  state.SetLabel(std::string(HaveSheep() ? "sheep photo" : "synthetic photo") + ", canvas " +
                 std::to_string(width + 2 * margin) + "x" + std::to_string(height + 2 * margin));
}

void BrushSegmentModel(benchmark::State& state) { BrushSegment(state, false); }
void BrushSegmentWidget(benchmark::State& state) { BrushSegment(state, true); }

// Sheep-sized (800×426) and 2048 px (2048×1091, same aspect) photos; brush radius 12 and 40 px.
BENCHMARK(BrushSegmentModel)
    ->Args({800, 426, 12})
    ->Args({800, 426, 40})
    ->Args({2048, 1091, 12})
    ->Args({2048, 1091, 40})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BrushSegmentWidget)
    ->Args({800, 426, 12})
    ->Args({800, 426, 40})
    ->Args({2048, 1091, 12})
    ->Args({2048, 1091, 40})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void SixViews(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const hoi::mesh::TriangleMesh object = ReadOr("obj_annot1.obj", 5, 0.3);
  hoi::render::OffscreenRenderer renderer;
  renderer.SetBackground({40, 40, 40});
  hoi::render::RenderSixViews(renderer, object, size);  // warm-up: GL context, shaders
  for (auto _ : state) {
    const std::vector<cv::Mat> views = hoi::render::RenderSixViews(renderer, object, size);
    benchmark::DoNotOptimize(hoi::render::TileImages(views, 3).data);
  }
  state.SetLabel(std::string(HaveSheep() ? "sheep object" : "icosphere") + ", " + std::to_string(object.NumVertices()) +
                 " vertices");
}
// 200 px is hoi-filter's default (FilterOptions::six_view_size).
BENCHMARK(SixViews)->Arg(160)->Arg(200)->Arg(320)->Unit(benchmark::kMillisecond)->UseRealTime();

// Two pixels on the picker view's centre column, each in the middle of a run of ≥ 8 pixels
// of one part, over different parts; false when there are none.
bool TwoPartPixels(const hoi::gui::PartPicker& picker, QPoint* a, QPoint* b) {
  const int cx = picker.view()->width() / 2, h = picker.view()->height();
  int run_start = 0, run_part = -2, first = -1;
  for (int y = 0; y <= h; ++y) {
    const int part = y < h ? picker.PartAtPixel({cx, y}) : -3;
    if (part == run_part) continue;
    if (run_part >= 0 && y - run_start >= 8) {
      const QPoint mid(cx, (run_start + y) / 2);
      if (first < 0) {
        first = run_part;
        *a = mid;
      } else if (run_part != first) {
        *b = mid;
        return true;
      }
    }
    run_part = part;
    run_start = y;
  }
  return false;
}

// 34 parts as bands of the vertices' height (picking costs the same whichever part a face has).
Eigen::VectorXi HeightBands(const hoi::mesh::TriangleMesh& human) {
  Eigen::VectorXi parts(human.NumVertices());
  const double lo = human.vertices.col(1).minCoeff(), hi = human.vertices.col(1).maxCoeff();
  for (int v = 0; v < human.NumVertices(); ++v) {
    const int p = static_cast<int>((human.vertices(v, 1) - lo) / (hi - lo + 1e-12) * hoi::body::kNumParts);
    parts(v) = std::clamp(p, 0, hoi::body::kNumParts - 1);
  }
  return parts;
}

// The picker with the human mesh and 34 height bands as parts (picking cost does not depend
// on which part a face has), shown at the contact screen's size.
struct PickerScene {
  std::unique_ptr<hoi::gui::PartPicker> picker;
  QPoint a, b;  // view pixels over two different parts
  std::string label;
  bool ok = false;
};

PickerScene MakePicker() {
  PickerScene s;
  const hoi::mesh::TriangleMesh human = ReadOr("h_mesh.obj", 5, 0.9);
  const Eigen::VectorXi parts = HeightBands(human);
  s.picker = std::make_unique<hoi::gui::PartPicker>();
  s.picker->resize(820, 760);  // the contact screen's picker in the app's 1400×900 window
  if (!ShowAndWait(*s.picker)) return s;
  s.picker->SetBody(human, parts);
  QCoreApplication::processEvents();
  s.picker->view()->Refresh();
  s.ok = TwoPartPixels(*s.picker, &s.a, &s.b);
  s.label = std::string(HaveSheep() ? "sheep h_mesh" : "icosphere") + ", " + std::to_string(human.NumFaces()) +
            " faces, view " + std::to_string(s.picker->view()->width()) + "x" +
            std::to_string(s.picker->view()->height());
  return s;
}

void PickerHoverSamePart(benchmark::State& state) {
  PickerScene s = MakePicker();
  if (!s.ok) {
    state.SkipWithError("picker not shown or no two parts found (no X server? run under xvfb-run)");
    return;
  }
  QWidget* view = s.picker->view();
  SendMouse(view, QEvent::MouseMove, s.a, Qt::NoButton, Qt::NoButton);
  int i = 0;
  for (auto _ : state) {
    const QPoint p = s.a + QPoint(0, (i++ % 2));  // one pixel apart, same part
    SendMouse(view, QEvent::MouseMove, p, Qt::NoButton, Qt::NoButton);
  }
  state.SetLabel(s.label);
}
BENCHMARK(PickerHoverSamePart)->Unit(benchmark::kMicrosecond)->UseRealTime();

void PickerHoverNewPart(benchmark::State& state) {
  PickerScene s = MakePicker();
  if (!s.ok) {
    state.SkipWithError("picker not shown or no two parts found (no X server? run under xvfb-run)");
    return;
  }
  QWidget* view = s.picker->view();
  int i = 0;
  for (auto _ : state) {
    SendMouse(view, QEvent::MouseMove, (i++ % 2) ? s.a : s.b, Qt::NoButton, Qt::NoButton);
    view->repaint();
  }
  state.SetLabel(s.label);
}
BENCHMARK(PickerHoverNewPart)->Unit(benchmark::kMillisecond)->UseRealTime();

void PickerClick(benchmark::State& state) {
  PickerScene s = MakePicker();
  if (!s.ok) {
    state.SkipWithError("picker not shown or no two parts found (no X server? run under xvfb-run)");
    return;
  }
  QWidget* view = s.picker->view();
  SendMouse(view, QEvent::MouseMove, s.a, Qt::NoButton, Qt::NoButton);
  for (auto _ : state) {
    SendMouse(view, QEvent::MouseButtonPress, s.a, Qt::LeftButton, Qt::LeftButton);
    SendMouse(view, QEvent::MouseButtonRelease, s.a, Qt::LeftButton, Qt::NoButton);
    view->repaint();
  }
  state.SetLabel(s.label);
}
BENCHMARK(PickerClick)->Unit(benchmark::kMillisecond)->UseRealTime();

// The hoi-filter window on a fresh store with the sheep sample and a banded part map.
struct App {
  fs::path dir;
  std::unique_ptr<hoi::filter::FilterWindow> window;
  bool ok = false;
  std::string error;
  ~App() {
    window.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

std::unique_ptr<App> MakeApp() {
  auto app = std::make_unique<App>();
  if (!HaveSheep()) {
    app->error = "shared test data absent (../shared/testdata/open3dhoi/sheep)";
    return app;
  }
  static int counter = 0;
  app->dir =
      fs::temp_directory_path() / ("hoi_filter_bench_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(app->dir);
  fs::create_directories(app->dir);
  const fs::path store = app->dir / "bench.hoidb";
  {
    auto st = hoi::store::AnnotationStore::Open(store, {.create = true});
    if (hoi::store::ImportDataset(st, SheepDir()).imported != 1) {
      app->error = "importing the sheep sample failed";
      return app;
    }
  }
  hoi::body::PartMap pm;
  pm.version = "hoikit-partmap/1:bench-height-bands";
  pm.part_of_vertex = HeightBands(hoi::mesh::ReadMesh(SheepDir() / "h_mesh.obj"));
  hoi::body::WritePartMap(app->dir / "part_map.json", pm);
  hoi::filter::FilterOptions o;
  o.store = store;
  o.annotator = "bench";
  o.part_map = app->dir / "part_map.json";
  app->window = std::make_unique<hoi::filter::FilterWindow>(o);
  app->window->resize(1400, 900);
  if (!ShowAndWait(*app->window) || !app->window->OpenFirst()) {
    app->error = "the window was not shown or the sample not opened (no X server? run under xvfb-run)";
    return app;
  }
  app->ok = true;
  return app;
}

void AppContactClick(benchmark::State& state) {
  auto app = MakeApp();
  if (!app->ok) {
    state.SkipWithError(app->error.c_str());
    return;
  }
  hoi::filter::FilterWindow& w = *app->window;
  w.ShowScreen(hoi::filter::FilterWindow::kContacts);
  QCoreApplication::processEvents();
  QPoint a, b;
  if (!TwoPartPixels(*w.picker(), &a, &b)) {
    state.SkipWithError("no body part under the picker's centre column");
    return;
  }
  QWidget* view = w.picker()->view();
  SendMouse(view, QEvent::MouseMove, a, Qt::NoButton, Qt::NoButton);
  QCoreApplication::processEvents();
  for (auto _ : state) {
    SendMouse(view, QEvent::MouseButtonPress, a, Qt::LeftButton, Qt::LeftButton);
    SendMouse(view, QEvent::MouseButtonRelease, a, Qt::LeftButton, Qt::NoButton);
    QCoreApplication::processEvents();
  }
  state.SetLabel("sheep sample, " + std::to_string(w.store().ContactHistory(w.current_sample().toStdString()).size()) +
                 " contact records");
}
BENCHMARK(AppContactClick)->Unit(benchmark::kMillisecond)->UseRealTime();

void AppMaskSaveAndUndo(benchmark::State& state) {
  auto app = MakeApp();
  if (!app->ok) {
    state.SkipWithError(app->error.c_str());
    return;
  }
  hoi::filter::FilterWindow& w = *app->window;
  w.ShowScreen(hoi::filter::FilterWindow::kMask);
  QCoreApplication::processEvents();
  const bool save = state.range(0) == 0;
  for (auto _ : state) {
    if (save) {
      w.SaveMask();
    } else {
      state.PauseTiming();
      w.SaveMask();
      state.ResumeTiming();
      w.UndoLastDecision();
    }
    QCoreApplication::processEvents();
  }
  const cv::Size c = w.mask_canvas()->model().padded().size();
  state.SetLabel(std::string(save ? "save" : "undo of a save") + ", canvas " + std::to_string(c.width) + "x" +
                 std::to_string(c.height) + "; " + w.last_status().toStdString());
}
// Arg 0: save a mask version; 1: undo a save (revoke + reload of the editor).
BENCHMARK(AppMaskSaveAndUndo)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);              // takes Qt's own options (-platform …)
  QStandardPaths::setTestModeEnabled(true);  // the app windows' settings stay out of the user's
  hoi::InitLogging("error");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
