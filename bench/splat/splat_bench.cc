// Forward + backward of the Gaussian rasterizer on a scene like the Open3DHOI sheep sample:
// a 1.7 m person (10,475 Gaussians on a body-sized surface) and a 0.6 m object (4,000) at
// ≈28 m, focal ≈3,150 px at 256 px long side (the 800×426 image rescaled), colour + alpha +
// depth losses. Args: long side in px, Gaussian count multiplier (percent), threads. "Time" is
// wall time; "CPU" is the calling thread's CPU time (with 2 threads about the wall time of an
// otherwise idle 2-core machine, as the pool's worker runs alongside). Also D-SSIM with its
// gradient (three per optimizer iteration).
// Compare within one run, e.g. taskset -c 1 bench_splat --benchmark_filter=ForwardBackward
#include <benchmark/benchmark.h>

#include <random>

#include "hoi/core/thread_pool.h"
#include "hoi/splat/losses.h"
#include "hoi/splat/rasterizer.h"

namespace {

using namespace hoi::splat;

struct Scene {
  hoi::camera::PinholeCamera camera;
  Points means;
  Covariances cov;
  Eigen::VectorXd logits;
  Colors3 colors;
};

// Points on a union of capsules shaped like a standing person (torso, head, arms, legs).
Scene MakeScene(int long_side, double count_factor) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> nrm(0, 1);
  Scene s;
  const double scale = long_side / 800.0;
  s.camera.width = long_side;
  s.camera.height = static_cast<int>(std::lround(426 * scale));
  s.camera.fx = s.camera.fy = 9838.867 * scale;
  s.camera.cx = (250 + 0.5) * scale - 0.5;
  s.camera.cy = (221.5 + 0.5) * scale - 0.5;
  const int n_h = static_cast<int>(10475 * count_factor), n_o = static_cast<int>(4000 * count_factor);
  const int n = n_h + n_o;
  s.means.resize(n, 3);
  s.cov.resize(n, 6);
  s.logits.resize(n);
  s.colors.resize(n, 3);
  struct Capsule {
    Eigen::Vector3d a, b;
    double r;
  };
  // A crouching person about 1.2 m tall in the image (the sheep sample's human box is 404 px
  // of 426 at f = 9,839 px, 28.5 m): trunk, head, arms, folded legs.
  const Capsule parts[] = {{{0, -0.25, 0}, {0, 0.2, 0}, 0.16},           {{0, -0.6, 0}, {0, -0.5, 0}, 0.1},
                           {{-0.2, -0.3, 0}, {-0.35, 0.15, -0.2}, 0.05}, {{0.2, -0.3, 0}, {0.35, 0.15, -0.2}, 0.05},
                           {{-0.1, 0.2, 0}, {-0.12, 0.55, -0.35}, 0.08}, {{0.1, 0.2, 0}, {0.12, 0.55, -0.35}, 0.08}};
  const Eigen::Vector3d body_center(-0.012, 0.0, 28.539);
  // Mean spacing of 10,475 points over ≈1.9 m² ≈ 1.35 cm; human σ = √0.1·d̄, object σ = d̄.
  // Object: 4,000 points over ≈2.3 m² ≈ 2.4 cm spacing.
  const double d_h = 0.0135 / std::sqrt(count_factor), d_o = 0.024 / std::sqrt(count_factor);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p;
    double sigma;
    if (i < n_h) {
      const Capsule& c = parts[i % 6];
      const double t = u01(rng);
      Eigen::Vector3d dir(nrm(rng), nrm(rng), nrm(rng));
      dir.normalize();
      p = body_center + c.a + t * (c.b - c.a) + c.r * dir;
      sigma = std::sqrt(0.1) * d_h;
      s.logits(i) = (dir.z() > 0) ? Logit(1e-5) : Logit(0.1);  // facing away: 1e-5
    } else {
      Eigen::Vector3d dir(nrm(rng), nrm(rng), nrm(rng));
      dir.normalize();
      // The sheep: box 342×305 px at full resolution ≈ 1.0 × 0.9 m, right of the person.
      p = body_center + Eigen::Vector3d(0.52, 0.13, 0.3) + Eigen::Vector3d(0.5, 0.42, 0.3).cwiseProduct(dir);
      sigma = d_o;
      s.logits(i) = Logit(0.1);
    }
    s.means.row(i) = p.transpose();
    const double s2 = sigma * sigma;
    s.cov.row(i) << s2, 0, 0, s2, 0, s2;
    s.colors.row(i) << u01(rng), u01(rng), u01(rng);
  }
  return s;
}

void BM_ForwardBackward(benchmark::State& state) {
  const Scene s = MakeScene(static_cast<int>(state.range(0)), state.range(1) / 100.0);
  hoi::ThreadPool pool(static_cast<int>(state.range(2)));
  GaussianRasterizer r(&pool, {});
  const RasterInput in{&s.means, &s.cov, &s.logits, &s.colors};
  const int w = s.camera.width, h = s.camera.height;
  cv::Mat gc(h, w, CV_32FC3, cv::Scalar::all(0.01)), ga(h, w, CV_32FC1, cv::Scalar(0.02)),
      gd(h, w, CV_32FC1, cv::Scalar(0.001));
  for (auto _ : state) {
    RenderImages img = r.Forward(s.camera, in);
    RasterGradients g = r.Backward(gc, ga, gd);
    benchmark::DoNotOptimize(g.means.data());
  }
  state.counters["gaussians"] = static_cast<double>(s.means.rows());
  state.counters["visible"] = r.NumVisible();
  state.counters["tile_entries"] = static_cast<double>(r.NumTileEntries());
}

void BM_Forward(benchmark::State& state) {
  const Scene s = MakeScene(static_cast<int>(state.range(0)), state.range(1) / 100.0);
  hoi::ThreadPool pool(static_cast<int>(state.range(2)));
  GaussianRasterizer r(&pool, {});
  const RasterInput in{&s.means, &s.cov, &s.logits, &s.colors};
  for (auto _ : state) {
    RenderImages img = r.Forward(s.camera, in);
    benchmark::DoNotOptimize(img.color.data);
  }
}

// D-SSIM with its gradient on a 256×136 colour image (one of three per optimizer iteration).
void BM_DssimLoss(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(std::lround(w * 426.0 / 800.0));
  cv::Mat a(h, w, CV_32FC3), b(h, w, CV_32FC3), g;
  cv::RNG rng(3);
  rng.fill(a, cv::RNG::UNIFORM, 0.0, 1.0);
  rng.fill(b, cv::RNG::UNIFORM, 0.0, 1.0);
  for (auto _ : state) {
    const double l = DssimLoss(a, b, &g);
    benchmark::DoNotOptimize(l);
  }
}

}  // namespace

// {long side px, Gaussian count %, threads}
BENCHMARK(BM_ForwardBackward)
    ->Args({256, 100, 2})
    ->Args({256, 100, 1})
    ->Args({512, 100, 2})
    ->Args({1024, 100, 2})
    ->Args({256, 50, 2})
    ->Args({256, 200, 2})
    ->Args({256, 400, 2})
    ->Unit(benchmark::kMillisecond);
// The same with the CPU time of all threads (the work, not the wait, under a loaded machine).
BENCHMARK(BM_ForwardBackward)
    ->Name("BM_ForwardBackwardAllThreadsCpu")
    ->Args({256, 100, 2})
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DssimLoss)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Forward)->Args({256, 100, 2})->Args({1024, 100, 2})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
