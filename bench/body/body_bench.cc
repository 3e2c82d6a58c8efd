// SMPL-X forward-pass benchmarks: a random model of the real size (10,475 vertices, 55
// joints, shapedirs 300 + 100 columns, posedirs 486), with and without pose blend shapes,
// and the procedural mannequin; the body-pose gradient (one iteration of the optimizer's
// corrections: Forward with keep_rest + SmplxPoseGradient::Compute). Single-threaded.
//   build/bench/body/bench_body --benchmark_min_time=1

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>

#include "hoi/body/mannequin.h"
#include "hoi/body/pose_gradient.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/npz.h"

namespace {

using hoi::NpyArray;
using hoi::body::kNumJoints;

hoi::body::SmplxModel RandomModel() {
  constexpr int kV = 10475, kF = 20908, kCols = 400, kPose = 486;
  std::mt19937 rng(7);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  std::uniform_int_distribution<int> vert(0, kV - 1), joint(0, kNumJoints - 1);
  std::map<std::string, NpyArray> a;
  std::vector<double> vt(kV * 3);
  for (auto& x : vt) x = 0.3 * n01(rng);
  a["v_template"] = NpyArray::FromDoubles({kV, 3}, vt);
  std::vector<std::uint32_t> f(kF * 3);
  for (auto& x : f) x = static_cast<std::uint32_t>(vert(rng));
  a["f"] = NpyArray::FromUInt32s({kF, 3}, f);
  std::vector<double> jr(static_cast<std::size_t>(kNumJoints) * kV, 0.0);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int k = 0; k < 5; ++k) jr[static_cast<std::size_t>(j) * kV + vert(rng)] += 0.2;
  }
  a["J_regressor"] = NpyArray::FromDoubles({kNumJoints, kV}, jr);
  std::vector<double> w(static_cast<std::size_t>(kV) * kNumJoints, 0.0);
  for (int v = 0; v < kV; ++v) {
    for (int k = 0; k < 4; ++k) w[static_cast<std::size_t>(v) * kNumJoints + joint(rng)] += 0.25;
  }
  a["weights"] = NpyArray::FromDoubles({kV, kNumJoints}, w);
  std::vector<std::int64_t> kt(2 * kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    kt[j] = hoi::body::SmplxParents()[j];
    kt[kNumJoints + j] = j;
  }
  a["kintree_table"] = NpyArray::FromInt64s({2, kNumJoints}, kt);
  std::vector<float> sd(static_cast<std::size_t>(kV) * 3 * kCols), pd(static_cast<std::size_t>(kV) * 3 * kPose);
  for (auto& x : sd) x = 0.01f * n01(rng);
  for (auto& x : pd) x = 0.01f * n01(rng);
  a["shapedirs"] = NpyArray::FromFloats({kV, 3, kCols}, sd);
  a["posedirs"] = NpyArray::FromFloats({kV, 3, kPose}, pd);
  std::vector<double> eye(45 * 45, 0.0), mean(45, 0.1);
  for (int i = 0; i < 45; ++i) eye[i * 45 + i] = 1.0;
  for (const char* s : {"l", "r"}) {
    a[std::string("hands_components") + s] = NpyArray::FromDoubles({45, 45}, eye);
    a[std::string("hands_mean") + s] = NpyArray::FromDoubles({45}, mean);
  }
  std::vector<std::int64_t> lf(51);
  for (auto& x : lf) x = vert(rng) % kF;
  a["lmk_faces_idx"] = NpyArray::FromInt64s({51}, lf);
  a["lmk_bary_coords"] = NpyArray::FromDoubles({51, 3}, std::vector<double>(153, 1.0 / 3));
  return hoi::body::SmplxModel::FromNpz(hoi::NpzFile::FromArrays(std::move(a), "random-model"));
}

hoi::body::SmplxParams RandomParams() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  hoi::body::SmplxParams p;
  for (int i = 0; i < 3; ++i) {
    p.root_pose[i] = u(rng);
    p.jaw_pose[i] = u(rng);
    p.transl[i] = u(rng);
  }
  for (int i = 0; i < 63; ++i) p.body_pose[i] = u(rng);
  for (int i = 0; i < 45; ++i) {
    p.lhand_pose[i] = u(rng);
    p.rhand_pose[i] = u(rng);
  }
  for (int i = 0; i < 10; ++i) {
    p.betas[i] = 2 * u(rng);
    p.expression[i] = 2 * u(rng);
  }
  return p;
}

const hoi::body::SmplxModel& Model() {
  static const hoi::body::SmplxModel m = RandomModel();
  return m;
}

void BM_ForwardRealSize(benchmark::State& state) {
  const auto& model = Model();
  const auto params = RandomParams();
  hoi::body::ForwardOptions opt;
  opt.pose_blend_shapes = state.range(0) != 0;
  for (auto _ : state) {
    auto out = model.Forward(params, opt);
    benchmark::DoNotOptimize(out.vertices.data());
  }
  state.SetLabel(opt.pose_blend_shapes ? "with pose blend shapes" : "without pose blend shapes");
}
BENCHMARK(BM_ForwardRealSize)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

const hoi::body::SmplxModel& Mannequin() {
  static const hoi::body::SmplxModel m = [] {
    const auto path = std::filesystem::temp_directory_path() / "hoi_bench_mannequin.npz";
    hoi::body::WriteMannequinModel(path);
    auto model = hoi::body::SmplxModel::Load(path);
    std::filesystem::remove(path);
    return model;
  }();
  return m;
}

void BM_ForwardMannequin(benchmark::State& state) {
  const hoi::body::SmplxModel& m = Mannequin();
  const auto params = RandomParams();
  for (auto _ : state) {
    auto out = m.Forward(params);
    benchmark::DoNotOptimize(out.vertices.data());
  }
  state.SetLabel(std::to_string(m.NumVertices()) + " vertices");
}
BENCHMARK(BM_ForwardMannequin)->Unit(benchmark::kMicrosecond);

// One iteration of body-pose corrections: the forward pass that keeps the rest data, then the
// reverse pass from a dense dL/d(vertices). Arg 0: model (1 real size, 0 mannequin); Arg 1:
// pose blend shapes on/off (the reverse pass then also runs the transposed posedirs product).
void BM_ForwardAndPoseGradient(benchmark::State& state) {
  const hoi::body::SmplxModel& m = state.range(0) ? Model() : Mannequin();
  const auto params = RandomParams();
  hoi::body::ForwardOptions opt;
  opt.pose_blend_shapes = state.range(1) != 0;
  opt.keep_rest = true;
  const hoi::body::SmplxPoseGradient grad(m);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0, 1);
  hoi::body::Points g(m.NumVertices(), 3);
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = n01(rng);
  for (auto _ : state) {
    const auto out = m.Forward(params, opt);
    const auto d = grad.Compute(params, out, g, opt);
    benchmark::DoNotOptimize(d.data());
  }
  state.SetLabel(std::to_string(m.NumVertices()) + " vertices, " + (opt.pose_blend_shapes ? "with" : "without") +
                 " pose blend shapes");
}
BENCHMARK(BM_ForwardAndPoseGradient)->Args({1, 1})->Args({1, 0})->Args({0, 1})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
