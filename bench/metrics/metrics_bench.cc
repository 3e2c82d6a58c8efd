// All metrics of one sheep-sized sample (../shared/testdata/open3dhoi/sheep: 41,556-face
// object, 10,475-vertex human). Run on one core:  taskset -c 0 build/bench/metrics/bench_metrics
// The metric code itself is single-threaded (rasterizer threads = 1).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/geometry/mesh_geodesic.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/image/image.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"
#include "hoi/metrics/sample_evaluator.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi;

struct Fixture {
  bool ok = false;
  metrics::SampleData data;
  geometry::Sim3 coarse;  // annotated → coarse: a translation of the annotated (canonical) mesh
  geometry::Sim3 offset;  // a pose that intersects less, for variety
};

const Fixture& Sheep() {
  static const Fixture f = [] {
    Fixture f;
    const fs::path dir = fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep";
    if (!fs::exists(dir / "obj_annot1.obj")) return f;
    f.data.name = "animal/sheep";
    f.data.category = "animal";
    f.data.human = mesh::ReadMesh(dir / "h_mesh.obj");
    f.data.object_canonical = mesh::ReadMesh(dir / "obj_annot1.obj");
    const mesh::TriangleMesh coarse = mesh::ReadMesh(dir / "obj_pcd_h_align.obj");
    f.coarse.translation = coarse.VertexCentroid() - f.data.object_canonical.VertexCentroid();
    f.data.human_mask = image::ReadMask(dir / "person_mask.png");
    f.data.object_mask = image::ReadMask(dir / "object_mask.png");
    camera::PinholeCamera cam = camera::CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json",
                                                              f.data.human_mask.cols, f.data.human_mask.rows);
    cam.cam_from_world_translation +=
        cam.cam_from_world_rotation * body::CamTranslation(ReadJsonFile(dir / "smplx_parameters.json"));
    f.data.camera = cam;
    // A part map with 34 index-contiguous parts (~308 vertices each); 3 parts annotated.
    auto map = std::make_shared<body::PartMap>();
    map->version = "bench";
    map->part_of_vertex.resize(f.data.human.NumVertices());
    for (int v = 0; v < f.data.human.NumVertices(); ++v) {
      map->part_of_vertex[v] = v * body::kNumParts / f.data.human.NumVertices();
    }
    f.data.part_map = map;
    f.data.contact_parts = std::vector<int>{14, 15, 23};
    f.ok = true;
    return f;
  }();
  return f;
}

#define REQUIRE_SHEEP(state)                                          \
  if (!Sheep().ok) {                                                  \
    state.SkipWithError("shared test data (open3dhoi/sheep) absent"); \
    return;                                                           \
  }

// Per-sample setup: Size, 10,000 + 10,000 surface samples, two BVHs, the human silhouette.
void BM_SampleSetup(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  for (auto _ : state) {
    metrics::SampleEvaluator eval(Sheep().data);
    benchmark::DoNotOptimize(eval.CanonicalSize());
  }
}
BENCHMARK(BM_SampleSetup)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// Every metric of one pose (pose errors, collision with FCL pre-check, contact, Co², IoUs).
void BM_EvaluatePose(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  static const metrics::SampleEvaluator eval(Sheep().data);
  const geometry::Sim3 pose = state.range(0) == 0 ? geometry::Sim3::Identity() : Sheep().coarse;
  bool printed = false;
  for (auto _ : state) {
    const metrics::SampleMetrics m = eval.Evaluate(pose, geometry::Sim3::Identity());
    benchmark::DoNotOptimize(m.values.size());
    if (!printed) {
      printed = true;
      std::cerr << (state.range(0) == 0 ? "annotated" : "coarse") << ":";
      for (const auto& [k, v] : m.values) std::cerr << " " << k << "=" << v;
      for (const auto& e : m.errors) std::cerr << " ERROR " << e;
      std::cerr << "\n";
    }
  }
}
BENCHMARK(BM_EvaluatePose)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// Setup plus one pose: the cost of "all metrics of one sample".
void BM_AllMetricsOneSample(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  for (auto _ : state) {
    metrics::SampleEvaluator eval(Sheep().data);
    benchmark::DoNotOptimize(eval.Evaluate(geometry::Sim3::Identity(), geometry::Sim3::Identity()).values.size());
  }
}
BENCHMARK(BM_AllMetricsOneSample)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_PoseErrors(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  static const metrics::ObjectPoseEvaluator eval(Sheep().data.object_canonical);
  for (auto _ : state) benchmark::DoNotOptimize(eval.Evaluate(Sheep().coarse, geometry::Sim3::Identity()).chamfer_cm);
}
BENCHMARK(BM_PoseErrors)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_Collision(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  static const metrics::ObjectPoseEvaluator pose(Sheep().data.object_canonical);
  metrics::CollisionOptions options;
  options.precheck = state.range(0) != 0;
  const metrics::CollisionEvaluator eval(Sheep().data.human, Sheep().data.object_canonical, pose.Samples(), options);
  for (auto _ : state) benchmark::DoNotOptimize(eval.Evaluate(geometry::Sim3::Identity(), 0.3556).value);
}
BENCHMARK(BM_Collision)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_IntersectMeshes(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        metrics::IntersectMeshes(Sheep().data.object_canonical, Sheep().data.human).intersecting_pairs);
  }
}
BENCHMARK(BM_IntersectMeshes)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_ObjectSilhouette(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  const auto object = Sheep().data.object_canonical.Transformed(geometry::Sim3::Identity());
  for (auto _ : state) benchmark::DoNotOptimize(metrics::Silhouette(*Sheep().data.camera, object, 1).data);
}
BENCHMARK(BM_ObjectSilhouette)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// Pieces of the per-sample setup.
void BM_SetupPieces(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  const auto& d = Sheep().data;
  for (auto _ : state) {
    switch (state.range(0)) {
      case 0:
        benchmark::DoNotOptimize(metrics::ObjectSize(d.object_canonical));
        break;
      case 1:
        benchmark::DoNotOptimize(mesh::SampleSurface(d.object_canonical, 10000, 1).points.data());
        break;
      case 2: {
        geometry::MeshQuery q(d.object_canonical.vertices, d.object_canonical.faces);
        benchmark::DoNotOptimize(&q);
      } break;
      case 3: {
        geometry::MeshQuery q(d.human.vertices, d.human.faces);
        benchmark::DoNotOptimize(&q);
      } break;
      case 4:
        benchmark::DoNotOptimize(metrics::FindHoles(d.human).size());
        break;
      case 5:
        benchmark::DoNotOptimize(metrics::Silhouette(*d.camera, d.human, 1).data);
        break;
      case 6: {
        metrics::ObjectPoseEvaluator e(d.object_canonical);
        benchmark::DoNotOptimize(&e);
      } break;
    }
  }
  static const char* kNames[] = {"ObjectSize",     "SampleSurface10k", "MeshQueryObject",    "MeshQueryHuman",
                                 "FindHolesHuman", "HumanSilhouette",  "ObjectPoseEvaluator"};
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(BM_SetupPieces)->DenseRange(0, 6)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace

// DECO's geodesic error on the real 10,475-vertex SMPL-X human (two multi-source fast-marching
// runs): truth = the vertices within 2 cm of the annotated object or inside it, prediction =
// those within 4 cm. Prints once, for 100 source vertices and every vertex 2–10 cm away on that
// body, the edge graph's distance over fast marching's (how much longer the edge graph is) and
// fast marching's over the Euclidean distance (the body's curvature and fold-overs: the
// geodesic is never shorter than the straight line).
void BM_GeodesicContactError(benchmark::State& state) {
  REQUIRE_SHEEP(state);
  const mesh::TriangleMesh& human = Sheep().data.human;
  const geometry::MeshQuery object(Sheep().data.object_canonical.vertices, Sheep().data.object_canonical.faces);
  const std::vector<bool> truth = metrics::GeometricContactVertices(human.vertices, object, 0.02);
  const std::vector<bool> predicted = metrics::GeometricContactVertices(human.vertices, object, 0.04);
  static bool printed = false;
  if (!printed) {
    printed = true;
    std::vector<double> graph_over_fm, fm_over_euclid;
    for (int k = 0; k < 100; ++k) {
      const int src = static_cast<int>((static_cast<long>(k) * 104729) % human.NumVertices());
      const std::vector<double> g = geometry::EdgeGraphDistances(human.vertices, human.faces, {src});
      const std::vector<double> f = geometry::FastMarchingDistances(human.vertices, human.faces, {src});
      for (int v = 0; v < human.NumVertices(); ++v) {
        const double e = (human.vertices.row(v) - human.vertices.row(src)).norm();
        if (e < 0.02 || e > 0.10 || !std::isfinite(f[v])) continue;
        graph_over_fm.push_back(g[v] / f[v]);
        fm_over_euclid.push_back(f[v] / e);
      }
    }
    auto show = [](const char* what, std::vector<double> r) {
      std::sort(r.begin(), r.end());
      double mean = 0;
      for (double x : r) mean += x / static_cast<double>(r.size());
      std::cerr << what << ": " << r.size() << " pairs, mean " << mean << ", median " << r[r.size() / 2] << ", 5th "
                << r[r.size() / 20] << ", 95th " << r[r.size() * 19 / 20] << "\n";
    };
    show("edge graph / fast marching, vertex pairs 2-10 cm apart on the sheep human", graph_over_fm);
    show("fast marching / Euclidean, the same pairs", fm_over_euclid);
    std::cerr << "contact vertices: " << std::count(truth.begin(), truth.end(), true) << " true, "
              << std::count(predicted.begin(), predicted.end(), true) << " predicted\n";
  }
  for (auto _ : state) {
    const metrics::ContactGeodesicError e =
        metrics::GeodesicContactError(human.vertices, human.faces, predicted, truth);
    benchmark::DoNotOptimize(e.predicted_m);
  }
}
BENCHMARK(BM_GeodesicContactError)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

BENCHMARK_MAIN();
