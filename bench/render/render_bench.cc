// Offscreen VTK render benchmarks (needs an X server: run under xvfb-run):
//   BM_SixViews       upload of a ~20,000-face mesh, six 200 px renders and their read-back (what
//                     hoi-filter pays when a sample's object changes);
//   BM_OneMoreFrame   one more 200 px frame of the already uploaded mesh (an orbit or a pose step).
// Run: xvfb-run -a build/release/bench/render/bench_render

#include <benchmark/benchmark.h>

#include <vector>

#include "hoi/mesh/primitives.h"
#include "hoi/render/offscreen_renderer.h"

namespace {

using hoi::mesh::TriangleMesh;

// 1,700 boxes of 12 faces on a 40-wide grid: 20,400 faces, one colour per vertex.
TriangleMesh ManyBoxes() {
  const TriangleMesh box = hoi::mesh::MakeBox({0.2, 0.15, 0.1});
  const int kBoxes = 1700;
  TriangleMesh big;
  big.vertices.resize(8 * kBoxes, 3);
  big.faces.resize(12 * kBoxes, 3);
  big.colors.resize(8 * kBoxes, 3);
  for (int b = 0; b < kBoxes; ++b) {
    big.vertices.block(8 * b, 0, 8, 3) =
        box.vertices.rowwise() + Eigen::RowVector3d(0.2 + 0.01 * (b % 40), 0.15 + 0.01 * (b / 40), 3.1);
    big.faces.block(12 * b, 0, 12, 3) = box.faces.array() + 8 * b;
    for (int i = 0; i < 8; ++i) big.colors.row(8 * b + i) << 0.9f, 0.2f + 0.1f * i, 0.1f;
  }
  return big;
}

void BM_SixViews(benchmark::State& state) {
  hoi::render::OffscreenRenderer renderer;
  const TriangleMesh mesh = ManyBoxes();
  hoi::render::RenderSixViews(renderer, mesh, 200);  // GL context and shaders
  for (auto _ : state) benchmark::DoNotOptimize(hoi::render::RenderSixViews(renderer, mesh, 200));
  state.counters["faces"] = static_cast<double>(mesh.NumFaces());
}
BENCHMARK(BM_SixViews)->Unit(benchmark::kMillisecond);

void BM_OneMoreFrame(benchmark::State& state) {
  hoi::render::OffscreenRenderer renderer;
  const TriangleMesh mesh = ManyBoxes();
  hoi::render::RenderSixViews(renderer, mesh, 200);  // uploads the mesh
  const hoi::camera::PinholeCamera cam =
      hoi::camera::SixViewCamera(hoi::camera::SixView::kLeft, hoi::camera::MeshBounds({&mesh}), 200);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.Render(cam));
}
BENCHMARK(BM_OneMoreFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
