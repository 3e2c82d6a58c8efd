// Store benchmarks: importing the real sheep sample into a fresh store (and its parts:
// mesh loading, similarity registration), idempotent re-import, AddPose and LatestPose.
// Run: build/bench/store/bench_store [--benchmark_filter=...]

#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>

#include "hoi/core/log.h"
#include "hoi/geometry/registration.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi::store;

const fs::path kSheep = fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep";

fs::path TempStorePath(const std::string& tag) {
  static int counter = 0;
  const fs::path dir = fs::temp_directory_path() / fmt::format("hoi_store_bench_{}_{}", getpid(), counter++);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir / (tag + ".hoidb");
}

void BM_ImportSheepFreshStore(benchmark::State& state) {
  if (!fs::is_directory(kSheep)) {
    state.SkipWithError("shared test data absent");
    return;
  }
  hoi::InitLogging("error");
  std::uintmax_t source_bytes = 0;
  for (const auto& e : fs::directory_iterator(kSheep)) source_bytes += e.file_size();
  double store_bytes = 0, blob_bytes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const fs::path p = TempStorePath("import");
    state.ResumeTiming();
    {
      auto store = AnnotationStore::Open(p, {.create = true});
      const ImportReport r = ImportDataset(store, kSheep);
      if (r.imported != 1) state.SkipWithError("import failed");
      state.PauseTiming();
      sqlite3_exec(store.raw_handle(), "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
      sqlite3_stmt* s = nullptr;
      sqlite3_prepare_v2(store.raw_handle(), "SELECT coalesce(sum(length(data)), 0) FROM blobs", -1, &s, nullptr);
      if (sqlite3_step(s) == SQLITE_ROW) blob_bytes = static_cast<double>(sqlite3_column_int64(s, 0));
      sqlite3_finalize(s);
      store_bytes = static_cast<double>(fs::file_size(p));
      state.ResumeTiming();
    }
    state.PauseTiming();
    fs::remove_all(p.parent_path());
    state.ResumeTiming();
  }
  // The store keeps the sample's files (schema 5): its size against the source folder, and how
  // much of it is the compressed blobs (the rest is what a store of schema 4 held).
  state.counters["source_MB"] = source_bytes / 1e6;
  state.counters["store_MB"] = store_bytes / 1e6;
  state.counters["blobs_MB"] = blob_bytes / 1e6;
  state.counters["store_without_blobs_MB"] = (store_bytes - blob_bytes) / 1e6;
}
BENCHMARK(BM_ImportSheepFreshStore)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReimportSheepSkipped(benchmark::State& state) {
  if (!fs::is_directory(kSheep)) {
    state.SkipWithError("shared test data absent");
    return;
  }
  hoi::InitLogging("error");
  const fs::path p = TempStorePath("reimport");
  auto store = AnnotationStore::Open(p, {.create = true});
  ImportDataset(store, kSheep);
  for (auto _ : state) {
    const ImportReport r = ImportDataset(store, kSheep);
    if (r.skipped != 1) state.SkipWithError("expected a skip");
  }
  fs::remove_all(p.parent_path());
}
BENCHMARK(BM_ReimportSheepSkipped)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LoadSheepMeshes(benchmark::State& state) {
  if (!fs::is_directory(kSheep)) {
    state.SkipWithError("shared test data absent");
    return;
  }
  for (auto _ : state) {
    auto a = hoi::mesh::ReadMesh(kSheep / "obj_annot1.obj");
    auto c = hoi::mesh::ReadMesh(kSheep / "obj_pcd_h_align.obj");
    auto h = hoi::mesh::ReadMesh(kSheep / "h_mesh.obj");
    benchmark::DoNotOptimize(a.vertices.data());
    benchmark::DoNotOptimize(c.vertices.data());
    benchmark::DoNotOptimize(h.vertices.data());
  }
}
BENCHMARK(BM_LoadSheepMeshes)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RegisterSheep(benchmark::State& state) {
  if (!fs::is_directory(kSheep)) {
    state.SkipWithError("shared test data absent");
    return;
  }
  const auto a = hoi::mesh::ReadMesh(kSheep / "obj_annot1.obj");
  const auto c = hoi::mesh::ReadMesh(kSheep / "obj_pcd_h_align.obj");
  for (auto _ : state) {
    auto s = hoi::geometry::RegisterSimilarity(c.vertices, &c.colors, a.vertices, &a.colors);
    benchmark::DoNotOptimize(s.scale);
  }
}
BENCHMARK(BM_RegisterSheep)->Unit(benchmark::kMillisecond)->UseRealTime();

// A store with `samples` samples and `poses` coarse poses on the one that is queried.
struct PoseStore {
  fs::path path;
  std::optional<AnnotationStore> store;
  PoseStore(int samples, int poses) {
    path = TempStorePath("poses");
    store.emplace(AnnotationStore::Open(path, {.create = true}));
    store->WriteTransaction([&] {
      SampleAssets a;
      a.image_width = 800;
      a.image_height = 426;
      a.content_hash = "x";
      for (int i = 0; i < samples; ++i) store->AddSample("cat", fmt::format("s{:05}", i), a);
      hoi::geometry::Sim3 s;
      for (int i = 0; i < poses; ++i) {
        s.translation.x() = 0.001 * i;
        store->AddPose("cat/s00000", kStageCoarse, s, Author::Annotator("bench"));
        store->AddPose(fmt::format("cat/s{:05}", i % samples), kStageFine, s, Author::Annotator("bench"));
      }
    });
  }
  ~PoseStore() {
    store.reset();
    fs::remove_all(path.parent_path());
  }
};

void BM_AddPose(benchmark::State& state) {
  PoseStore ps(static_cast<int>(state.range(0)), 0);
  hoi::geometry::Sim3 s;
  int i = 0;
  for (auto _ : state) {
    s.translation.y() = 0.001 * (i++);
    benchmark::DoNotOptimize(ps.store->AddPose("cat/s00000", kStageOptimized, s, Author::Annotator("bench")));
  }
}
BENCHMARK(BM_AddPose)->Arg(1000)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_LatestPose(benchmark::State& state) {
  PoseStore ps(1000, static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto p = ps.store->LatestPose("cat/s00000", kStageCoarse);
    benchmark::DoNotOptimize(p->object_from_canonical.scale);
  }
}
BENCHMARK(BM_LatestPose)->Arg(10)->Arg(10000)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
