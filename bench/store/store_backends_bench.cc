// The store's everyday operations on both backends, in one run so they compare as ratios: an
// SQLite file against a PostgreSQL database over loopback TCP (a throw-away cluster started
// by scripts/postgres-test-cluster.sh for the run, stopped at its end).
//   lease claim   ClaimNext + Release of the align queue (200 samples)
//   align save    what hoi-align's Save does: renew the lease, AddPose (fine), LatestPose
//   load sample   the store reads of opening one sample in an app: assets, latest poses, masks,
//                 flag, contacts, mesh versions and every kept file's bytes (verified)
// Arg 0: SQLite, 1: PostgreSQL. Run: build/release/bench/store/bench_store_backends
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "hoi/core/log.h"
#include "hoi/core/temp_dir.h"
#include "hoi/store/annotation_store.h"
#include "hoi/testing/postgres.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi::store;

constexpr int kSamples = 200;

// One store per backend for the whole run: kSamples samples with a 64 KiB kept "image" each.
struct Stores {
  hoi::ScopedTempDir dir{"hoi_store_backends_bench"};
  std::unique_ptr<AnnotationStore> sqlite, postgres;
  std::string skip;
  Stores() {
    hoi::InitLogging("error");
    sqlite = std::make_unique<AnnotationStore>(AnnotationStore::Open(dir.path() / "bench.hoidb", {.create = true}));
    auto& cluster = hoi::testing::PostgresCluster::Get();
    if (cluster.available()) {
      const std::string db = cluster.CreateDatabase();
      postgres = std::make_unique<AnnotationStore>(AnnotationStore::Open(cluster.Url(db), {.create = true}));
    } else {
      skip = cluster.skip_reason();
    }
    for (AnnotationStore* st : {sqlite.get(), postgres.get()}) {
      if (st) Fill(*st);
    }
  }
  static void Fill(AnnotationStore& st) {
    std::string image(64 * 1024, '\0');
    for (std::size_t i = 0; i < image.size(); ++i) image[i] = static_cast<char>((i * 2654435761u) >> 13);
    st.WriteTransaction([&] {
      for (int i = 0; i < kSamples; ++i) {
        SampleAssets a;
        const std::string id = fmt::format("s{:04}", i);
        a.image = "cat/" + id + "/image.jpg";
        a.object_mesh = "cat/" + id + "/obj.obj";
        a.image_width = 640;
        a.image_height = 480;
        a.camera = {{"fx", 500.0}};
        a.content_hash = id;
        st.AddSample("cat", id, a);
        image[0] = static_cast<char>(i);
        st.AddSampleFile("cat/" + id, a.image, image);
        st.AddPose("cat/" + id, kStageCoarse, hoi::geometry::Sim3::Identity(), Author::Annotator("importer"));
      }
    });
  }
  AnnotationStore* Get(benchmark::State& state) {
    if (state.range(0) == 0) return sqlite.get();
    if (!postgres) state.SkipWithError(("PostgreSQL: " + skip).c_str());
    return postgres.get();
  }
};

Stores& TheStores() {
  static Stores s;
  return s;
}

void Label(benchmark::State& state) { state.SetLabel(state.range(0) == 0 ? "sqlite" : "postgresql-loopback"); }

void BM_LeaseClaim(benchmark::State& state) {
  AnnotationStore* st = TheStores().Get(state);
  if (!st) return;
  for (auto _ : state) {
    const auto s = st->ClaimNext("align", "bench", std::chrono::minutes(10));
    if (!s) {
      state.SkipWithError("no sample to claim");
      break;
    }
    st->Release(s->name, "align", "bench");
  }
  Label(state);
}
BENCHMARK(BM_LeaseClaim)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AlignSave(benchmark::State& state) {
  AnnotationStore* st = TheStores().Get(state);
  if (!st) return;
  const std::string sample = "cat/s0007";
  st->TryClaim(sample, "align", "annotator", std::chrono::hours(1));
  hoi::geometry::Sim3 pose = hoi::geometry::Sim3::Identity();
  int i = 0;
  for (auto _ : state) {
    pose.translation.x() = 0.001 * ++i;
    if (!st->Renew(sample, "align", "annotator", std::chrono::hours(1))) state.SkipWithError("lease lost");
    st->AddPose(sample, kStageFine, pose, Author::Annotator("annotator"));
    benchmark::DoNotOptimize(st->LatestPose(sample, kStageFine));
  }
  st->Release(sample, "align", "annotator");
  Label(state);
}
BENCHMARK(BM_AlignSave)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LoadSample(benchmark::State& state) {
  AnnotationStore* st = TheStores().Get(state);
  if (!st) return;
  int i = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string sample = fmt::format("cat/s{:04}", (i++ * 37) % kSamples);
    benchmark::DoNotOptimize(st->GetSample(sample));
    benchmark::DoNotOptimize(st->GetAssets(sample));
    benchmark::DoNotOptimize(st->LatestPoses(sample));
    benchmark::DoNotOptimize(st->LatestMask(sample, "object"));
    benchmark::DoNotOptimize(st->LatestMask(sample, "person"));
    benchmark::DoNotOptimize(st->CannotAnnotate(sample));
    benchmark::DoNotOptimize(st->LatestContactParts(sample));
    benchmark::DoNotOptimize(st->ObjectMeshVersions(sample));
    for (const auto& [path, sha] : st->SampleFiles(sample)) bytes += st->ReadSampleFile(path)->size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  Label(state);
}
BENCHMARK(BM_LoadSample)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
