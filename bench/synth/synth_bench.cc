// Benchmarks: generating synthetic samples (hoi-synth) and the coarse alignment (hoi-coarse).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "hoi/body/smplx_model.h"
#include "hoi/coarse/coarse_align.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/synth/scene.h"

namespace fs = std::filesystem;

static fs::path BenchDir(const std::string& name) {
  return fs::temp_directory_path() / ("hoi_bench_synth_" + name + "_" + std::to_string(::getpid()));
}

// Whole samples written to disk (mannequin model written once per iteration too), 640×480.
static void BM_GenerateSamples(benchmark::State& state) {
  const fs::path dir = BenchDir("gen");
  hoi::synth::SynthOptions o;
  o.count = static_cast<int>(state.range(0));
  o.jobs = 1;
  for (auto _ : state) {
    fs::remove_all(dir);
    benchmark::DoNotOptimize(hoi::synth::GenerateDataset(dir, o));
  }
  state.SetItemsProcessed(state.iterations() * o.count);
  fs::remove_all(dir);
}
BENCHMARK(BM_GenerateSamples)->Arg(1)->Arg(5)->Unit(benchmark::kMillisecond);

// CoarseAlign on one generated sample (depth 640×480), inputs already in memory.
static void BM_CoarseAlign(benchmark::State& state) {
  const fs::path dir = BenchDir("coarse");
  fs::remove_all(dir);
  hoi::synth::SynthOptions o;
  o.count = 1;
  const auto s = hoi::synth::GenerateDataset(dir, o)[0];
  const fs::path d = dir / s.category / s.sample_id;
  hoi::coarse::CoarseInput in;
  const cv::Mat photo = hoi::image::ReadRgb(d / "image.jpg");
  in.camera = hoi::camera::CameraFromCalibration(d / "calibration.json", d / "extrinsic.json", photo.cols, photo.rows);
  const Eigen::Vector3d ct = hoi::body::CamTranslation(hoi::ReadJsonFile(d / "smplx_parameters.json"));
  const hoi::geometry::Sim3 w{Eigen::Matrix3d::Identity(), ct, 1.0};
  in.human = hoi::mesh::ReadMesh(d / "h_mesh.obj").Transformed(w);
  in.object = hoi::mesh::ReadMesh(d / "obj_pcd_h_align.obj").Transformed(w);
  in.depth = hoi::image::ReadDepth(d / "depth.png");
  in.person_mask = hoi::image::ReadMask(d / "person_mask.png");
  in.object_mask = hoi::image::ReadMask(d / "object_mask.png");
  hoi::coarse::CoarseOptions opt;
  opt.object_scale = state.range(0) ? hoi::coarse::ObjectScale::kDepth : hoi::coarse::ObjectScale::kKeep;
  for (auto _ : state) benchmark::DoNotOptimize(hoi::coarse::CoarseAlign(in, opt));
  fs::remove_all(dir);
}
BENCHMARK(BM_CoarseAlign)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
