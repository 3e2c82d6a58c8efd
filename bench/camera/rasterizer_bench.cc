// Rasterizer benchmarks on the real Open3DHOI sheep sample (../shared/testdata): the 41,556-face
// annotated object at the image's 800×426 and at 2048 px long side, the human, and a shaded
// render of human + object. Run: build/.../bench/camera/bench_camera [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"

namespace {

namespace fs = std::filesystem;
using hoi::camera::PinholeCamera;
using hoi::mesh::TriangleMesh;

struct Sheep {
  PinholeCamera camera;
  TriangleMesh human, object;
  cv::Mat image;
};

const Sheep* LoadSheep() {
  static const Sheep* sheep = []() -> const Sheep* {
    const fs::path dir = fs::path(HOI_TESTDATA_DIR) / "open3dhoi/sheep";
    if (!fs::exists(dir / "obj_annot1.obj")) return nullptr;
    auto* s = new Sheep;
    s->camera = hoi::camera::CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json", 800, 426);
    const nlohmann::json params = hoi::ReadJsonFile(dir / "smplx_parameters.json");
    hoi::geometry::Sim3 cam_from_body;
    for (int i = 0; i < 3; ++i) cam_from_body.translation[i] = params["cam_trans"][i].get<double>();
    s->human = hoi::mesh::ReadMesh(dir / "h_mesh.obj").Transformed(cam_from_body);
    s->object = hoi::mesh::ReadMesh(dir / "obj_annot1.obj").Transformed(cam_from_body);
    s->image = hoi::image::ReadRgb(dir / "image.jpg");
    return s;
  }();
  return sheep;
}

void RasterizeObject(benchmark::State& state) {
  const Sheep* s = LoadSheep();
  if (s == nullptr) {
    state.SkipWithError("shared test data absent (open3dhoi/sheep)");
    return;
  }
  const int long_side = static_cast<int>(state.range(0));
  const PinholeCamera cam = long_side == 800 ? s->camera : s->camera.Rescaled(long_side);
  hoi::camera::RasterOptions options;
  options.num_threads = static_cast<int>(state.range(1));
  int covered = 0;
  for (auto _ : state) {
    const hoi::camera::RasterBuffers rb = hoi::camera::Rasterize(cam, s->object, options);
    covered = cv::countNonZero(rb.silhouette);
    benchmark::DoNotOptimize(covered);
  }
  state.counters["faces"] = s->object.NumFaces();
  state.counters["pixels_covered"] = covered;
  state.SetLabel(std::to_string(cam.width) + "x" + std::to_string(cam.height));
}
// Args: long side (px), threads (0 = all cores).
BENCHMARK(RasterizeObject)
    ->Args({800, 1})
    ->Args({800, 0})
    ->Args({2048, 1})
    ->Args({2048, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void RasterizeHumanAndObject(benchmark::State& state) {
  const Sheep* s = LoadSheep();
  if (s == nullptr) {
    state.SkipWithError("shared test data absent (open3dhoi/sheep)");
    return;
  }
  hoi::camera::RasterOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto rb = hoi::camera::RasterizeMany(s->camera, {&s->human, &s->object}, options);
    benchmark::DoNotOptimize(rb.depth.data);
  }
}
BENCHMARK(RasterizeHumanAndObject)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

void RenderShadedHumanAndObject(benchmark::State& state) {
  const Sheep* s = LoadSheep();
  if (s == nullptr) {
    state.SkipWithError("shared test data absent (open3dhoi/sheep)");
    return;
  }
  const int long_side = static_cast<int>(state.range(0));
  const PinholeCamera cam = long_side == 800 ? s->camera : s->camera.Rescaled(long_side);
  cv::Mat bg = s->image;
  if (long_side != 800) cv::resize(s->image, bg, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  for (auto _ : state) {
    cv::Mat img = hoi::camera::RenderShaded(cam, {&s->human, &s->object}, bg, {cv::Vec3b(190, 190, 220)});
    benchmark::DoNotOptimize(img.data);
  }
  state.SetLabel(std::to_string(cam.width) + "x" + std::to_string(cam.height));
}
BENCHMARK(RenderShadedHumanAndObject)->Arg(800)->Arg(2048)->Unit(benchmark::kMillisecond)->UseRealTime();

void DrawWireframeObject(benchmark::State& state) {
  const Sheep* s = LoadSheep();
  if (s == nullptr) {
    state.SkipWithError("shared test data absent (open3dhoi/sheep)");
    return;
  }
  for (auto _ : state) {
    cv::Mat img = s->image.clone();
    hoi::camera::DrawWireframe(img, s->camera, s->object, cv::Vec3b(0, 255, 0));
    benchmark::DoNotOptimize(img.data);
  }
}
BENCHMARK(DrawWireframeObject)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
