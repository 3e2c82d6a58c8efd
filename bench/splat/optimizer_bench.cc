// One whole sample of the HOI-Gaussian optimizer (default config: 256 px, 100 + 60 iterations,
// three renders per iteration, all losses) on the Open3DHOI sheep test sample, from the coarse
// pose. Skips (with a message) when ../shared/testdata is absent.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/splat/hoi_optimizer.h"

namespace {

void BM_WholeSampleSheep(benchmark::State& state) {
  const std::filesystem::path dir = std::filesystem::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep";
  if (!std::filesystem::exists(dir / "image.jpg")) {
    state.SkipWithError("no ../shared/testdata/open3dhoi/sheep");
    return;
  }
  hoi::splat::OptimizerInput in;
  in.image = hoi::image::ReadRgb(dir / "image.jpg");
  in.human_mask = hoi::image::ReadMask(dir / "person_mask.png", in.image.cols, in.image.rows);
  in.object_mask = hoi::image::ReadMask(dir / "object_mask.png", in.image.cols, in.image.rows);
  in.camera = hoi::camera::CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json", in.image.cols,
                                                 in.image.rows);
  const auto params = hoi::ReadJsonFile(dir / "smplx_parameters.json");
  const hoi::geometry::Sim3 world_from_body{Eigen::Matrix3d::Identity(), hoi::body::CamTranslation(params), 1.0};
  in.human = hoi::mesh::ReadMesh(dir / "h_mesh.obj").Transformed(world_from_body);
  in.object = hoi::mesh::ReadMesh(dir / "obj_pcd_h_align.obj").Transformed(world_from_body);
  nlohmann::json config = hoi::splat::DefaultOptimizerConfig();
  config["threads"] = static_cast<int>(state.range(0));
  double seconds = 0;
  for (auto _ : state) {
    const hoi::splat::OptimizerResult r = hoi::splat::OptimizeHoi(in, config);
    seconds = r.seconds;
    benchmark::DoNotOptimize(r.delta.translation.data());
  }
  state.counters["optimizer_s"] = seconds;
}

}  // namespace

BENCHMARK(BM_WholeSampleSheep)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
