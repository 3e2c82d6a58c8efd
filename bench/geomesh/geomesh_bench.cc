// Benchmarks of mesh loading and geometry queries on the Open3DHOI sheep sample.
// Run: build/bench/geomesh/bench_geomesh [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "hoi/geometry/chamfer.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/registration.h"
#include "hoi/mesh/triangle_mesh.h"

namespace {

namespace fs = std::filesystem;
using hoi::geometry::Points;

fs::path Sheep(const char* file) { return fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep" / file; }

bool HaveData(benchmark::State& state) {
  if (fs::exists(Sheep("obj_annot1.obj")) && fs::exists(Sheep("h_mesh.obj"))) return true;
  state.SkipWithError("shared test data absent");
  return false;
}

// 10,000 query points: half on/near the surface (samples jittered by ±2 cm), half uniform in
// the 1.2× bounding box.
Points Queries(const hoi::mesh::TriangleMesh& m) {
  const auto s = hoi::mesh::SampleSurface(m, 5000, 1);
  std::mt19937_64 rng(2);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const Eigen::Vector3d lo = m.vertices.colwise().minCoeff(), hi = m.vertices.colwise().maxCoeff();
  const Eigen::Vector3d c = 0.5 * (lo + hi), h = 0.6 * (hi - lo);
  Points q(10000, 3);
  for (int i = 0; i < 5000; ++i)
    q.row(i) = s.points.row(i) + Eigen::RowVector3d(u() - 0.5, u() - 0.5, u() - 0.5) * 0.04;
  for (int i = 5000; i < 10000; ++i)
    q.row(i) << c.x() + (2 * u() - 1) * h.x(), c.y() + (2 * u() - 1) * h.y(), c.z() + (2 * u() - 1) * h.z();
  return q;
}

void BM_ReadObject(benchmark::State& state) {
  if (!HaveData(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(hoi::mesh::ReadMesh(Sheep("obj_annot1.obj")));
}
BENCHMARK(BM_ReadObject)->Unit(benchmark::kMillisecond);

void BM_ReadHuman(benchmark::State& state) {
  if (!HaveData(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(hoi::mesh::ReadMesh(Sheep("h_mesh.obj")));
}
BENCHMARK(BM_ReadHuman)->Unit(benchmark::kMillisecond);

void BM_BuildMeshQueryObject(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto m = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  for (auto _ : state) benchmark::DoNotOptimize(hoi::geometry::MeshQuery(m.vertices, m.faces));
}
BENCHMARK(BM_BuildMeshQueryObject)->Unit(benchmark::kMillisecond);

void WindingBench(benchmark::State& state, const char* file) {
  if (!HaveData(state)) return;
  const auto m = hoi::mesh::ReadMesh(Sheep(file));
  const hoi::geometry::MeshQuery q(m.vertices, m.faces);
  const Points pts = Queries(m);
  for (auto _ : state) benchmark::DoNotOptimize(q.WindingNumbers(pts));
  state.SetItemsProcessed(state.iterations() * pts.rows());
}
void BM_WindingNumbers10kObject(benchmark::State& state) { WindingBench(state, "obj_annot1.obj"); }
void BM_WindingNumbers10kHuman(benchmark::State& state) { WindingBench(state, "h_mesh.obj"); }
BENCHMARK(BM_WindingNumbers10kObject)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WindingNumbers10kHuman)->Unit(benchmark::kMillisecond);

void BM_ClosestDistances10kObject(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto m = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  const hoi::geometry::MeshQuery q(m.vertices, m.faces);
  const Points pts = Queries(m);
  for (auto _ : state) benchmark::DoNotOptimize(q.Distances(pts));
  state.SetItemsProcessed(state.iterations() * pts.rows());
}
BENCHMARK(BM_ClosestDistances10kObject)->Unit(benchmark::kMillisecond);

void BM_Chamfer10kSamples(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto a = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  const auto b = hoi::mesh::ReadMesh(Sheep("obj_pcd_h_align.obj"));
  const Points pa = hoi::mesh::SampleSurface(a, 10000, 1).points, pb = hoi::mesh::SampleSurface(b, 10000, 1).points;
  for (auto _ : state) benchmark::DoNotOptimize(hoi::geometry::ChamferDistance(pa, pb));
}
BENCHMARK(BM_Chamfer10kSamples)->Unit(benchmark::kMillisecond);

void BM_RegisterSheep(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto a = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  const auto b = hoi::mesh::ReadMesh(Sheep("obj_pcd_h_align.obj"));
  for (auto _ : state) {
    benchmark::DoNotOptimize(hoi::geometry::RegisterSimilarity(b.vertices, &b.colors, a.vertices, &a.colors));
  }
}
BENCHMARK(BM_RegisterSheep)->Unit(benchmark::kMillisecond);

void BM_DecimateObjectTo4000(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto m = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  for (auto _ : state) benchmark::DoNotOptimize(hoi::mesh::Decimate(m, 4000));
}
BENCHMARK(BM_DecimateObjectTo4000)->Unit(benchmark::kMillisecond);

void BM_SampleSurface10k(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto m = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  for (auto _ : state) benchmark::DoNotOptimize(hoi::mesh::SampleSurface(m, 10000, 1));
}
BENCHMARK(BM_SampleSurface10k)->Unit(benchmark::kMillisecond);

// The Collision metric's pattern: 10,000 object surface samples against the human and 10,000
// human samples against the object, winding numbers both ways (BVH builds included).
void BM_CollisionPatternBothWays(benchmark::State& state) {
  if (!HaveData(state)) return;
  const auto obj = hoi::mesh::ReadMesh(Sheep("obj_annot1.obj"));
  const auto hum = hoi::mesh::ReadMesh(Sheep("h_mesh.obj"));
  const Points po = hoi::mesh::SampleSurface(obj, 10000, 1).points, ph = hoi::mesh::SampleSurface(hum, 10000, 1).points;
  for (auto _ : state) {
    const hoi::geometry::MeshQuery qo(obj.vertices, obj.faces), qh(hum.vertices, hum.faces);
    benchmark::DoNotOptimize(qh.WindingNumbers(po));
    benchmark::DoNotOptimize(qo.WindingNumbers(ph));
  }
}
BENCHMARK(BM_CollisionPatternBothWays)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
