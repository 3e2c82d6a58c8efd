// hoi-eval: evaluates object poses (stages/methods) of an annotation store against a
// reference stage and writes per-sample JSON/CSV, summary.json, a Markdown report in the form
// of the paper's Tables 1 and 2, a per-category breakdown and an SVG of the error
// distributions; records the run and its values in the store. Metric definitions:
// schemas/metrics.md. Runs with no display.

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <fmt/format.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>

#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/log.h"
#include "hoi/core/progress.h"
#include "hoi/core/thread_pool.h"
#include "hoi/core/version.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/report.h"
#include "hoi/metrics/sample_evaluator.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"

namespace fs = std::filesystem;
using namespace hoi;

namespace {

struct Args {
  std::string store;
  std::string methods = "coarse,optimized";
  std::string reference = store::kStageGroundTruth;
  std::string out;
  int jobs = 1;
  int mesh_version = 0;  // 0: each method's latest pose, whatever object mesh version it places
  std::string samples;
  std::string category;
  std::string squash = "2sigmoid-1";
  std::string part_map;
  bool contact_sum = false;
  std::string contact_annotator;  // empty: the latest contact parts of any annotator
  bool no_precheck = false;
  bool no_record = false;
  bool grid_collision = false;
  int chamfer_samples = 10000;
  int human_samples = 10000;
  std::uint64_t seed = 20250601;
  std::string log_level = "warn";
};

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string FileSafe(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  return out;
}

// Part map: --part-map, else $HOI_PART_MAP, else <dataset_root>/models/part_map.json.
std::shared_ptr<const body::PartMap> LoadPartMap(const Args& args, const store::AnnotationStore& st,
                                                 std::string* where) {
  fs::path path = args.part_map;
  if (path.empty()) {
    if (const char* env = std::getenv("HOI_PART_MAP"); env && *env) path = env;
  }
  if (path.empty() && !st.dataset_root().empty()) {
    const fs::path candidate = fs::path(st.dataset_root()) / "models" / "part_map.json";
    if (fs::exists(candidate)) path = candidate;
  }
  if (path.empty()) return nullptr;
  *where = path.string();
  return std::make_shared<const body::PartMap>(body::ReadPartMap(path));
}

struct SampleJob {
  store::Sample sample;
  std::vector<metrics::EvalRecord> records;
};

void EvaluateSample(const store::AnnotationStore& st, SampleJob& job, const Args& args,
                    const std::vector<std::string>& methods, const metrics::MetricOptions& options,
                    const std::shared_ptr<const body::PartMap>& part_map) {
  const std::string& name = job.sample.name;
  auto fail_all = [&](const std::string& message) {
    for (const auto& m : methods) {
      metrics::EvalRecord r{name, job.sample.category, m, {}, {message}};
      job.records.push_back(r);
    }
  };
  try {
    const store::SampleAssets assets = st.GetAssets(name);
    metrics::SampleData data;
    data.name = name;
    data.category = job.sample.category;
    HOI_CHECK(!assets.human_mesh.empty(), "sample {}: no human mesh recorded", name);
    data.human = mesh::ReadMesh(st.Resolve(assets.human_mesh));
    data.part_map = part_map;
    // Never a run's prediction; with --contact-annotator the latest row of that annotator.
    std::optional<store::ContactParts> annotated;
    if (args.contact_annotator.empty()) {
      annotated = st.LatestAnnotatedContactParts(name);
    } else {
      for (auto& c : st.ContactHistory(name))
        if (c.author.run_id.empty() && c.author.annotator == args.contact_annotator) annotated = std::move(c);
    }
    if (auto c = annotated) {
      data.contact_parts = c->part_ids;
      if (part_map && !c->part_map_version.empty() && c->part_map_version != part_map->version) {
        spdlog::warn("sample {}: contacts were annotated with part map '{}', evaluating with '{}'",
                     name, c->part_map_version, part_map->version);
      }
    }
    std::string mask_error;
    if (!assets.camera.is_null() && assets.image_width > 0) {
      camera::PinholeCamera cam = camera::CameraFromJson(assets.camera);
      // Poses and meshes are in the body frame: camera = extrinsic(body + cam_trans).
      const Eigen::Vector3d cam_trans = assets.smplx_params.is_null()
                                            ? Eigen::Vector3d::Zero()
                                            : body::CamTranslation(assets.smplx_params, name);
      cam.cam_from_world_translation += cam.cam_from_world_rotation * cam_trans;
      data.camera = cam;
      try {
        data.human_mask = store::LoadCurrentMask(st, name, assets, "person");
        data.object_mask = store::LoadCurrentMask(st, name, assets, "object");
      } catch (const Error& e) {
        mask_error = e.what();
        data.human_mask.release();
        data.object_mask.release();
      }
    }
    // A pose is evaluated with the object mesh version it places: one evaluator per version.
    std::map<int, std::unique_ptr<metrics::SampleEvaluator>> evaluators;
    auto evaluator = [&](int version) -> const metrics::SampleEvaluator& {
      auto& e = evaluators[version];
      if (!e) {
        metrics::SampleData d = data;
        d.object_canonical = store::LoadObjectMesh(st, name, version);
        e = std::make_unique<metrics::SampleEvaluator>(std::move(d), options);
      }
      return *e;
    };
    const auto reference = st.LatestPose(name, args.reference);
    // Build every evaluator needed before the first record, so an unusable mesh fails the sample once.
    if (reference) evaluator(reference->mesh_version);
    for (const auto& method : methods) {
      if (const auto pose = st.LatestPose(name, method, args.mesh_version)) evaluator(pose->mesh_version);
    }
    if (evaluators.empty()) evaluator(store::LatestMeshVersion(st, name));
    for (const auto& method : methods) {
      metrics::EvalRecord r{name, job.sample.category, method, {}, {}};
      const auto pose = st.LatestPose(name, method, args.mesh_version);
      if (!pose) {
        r.errors.push_back(args.mesh_version == 0
                               ? fmt::format("pose: sample {} has no pose of stage '{}'", name, method)
                               : fmt::format("pose: sample {} has no pose of stage '{}' for object mesh version {}",
                                             name, method, args.mesh_version));
        job.records.push_back(std::move(r));
        continue;
      }
      std::optional<geometry::Sim3> ref;
      const bool cross_version = reference && reference->mesh_version != pose->mesh_version;
      if (reference && !cross_version) {
        ref = reference->object_from_canonical;
      } else if (!reference) {
        r.errors.push_back(fmt::format("pose: sample {} has no pose of the reference stage '{}'", name,
                                       args.reference));
      }
      metrics::SampleMetrics m = evaluator(pose->mesh_version).Evaluate(pose->object_from_canonical, ref);
      if (cross_version) {
        // Different canonical meshes: no vertex or sample correspondence, so the errors come from the
        // posed meshes themselves (metrics::MeshPoseErrors) and the rotation is not defined.
        const metrics::PoseErrors e = metrics::MeshPoseErrors(
            evaluator(pose->mesh_version).Data().object_canonical.Transformed(pose->object_from_canonical),
            evaluator(reference->mesh_version).Data().object_canonical.Transformed(reference->object_from_canonical),
            options.pose);
        m.values["scale"] = e.scale;
        m.values["translation_cm"] = e.translation_cm;
        m.values["chamfer_cm"] = e.chamfer_cm;
        m.errors.push_back(fmt::format("rotation: not defined between object mesh versions {} (pose) and {} "
                                       "(reference); scale, translation and Chamfer compare the posed meshes",
                                       pose->mesh_version, reference->mesh_version));
      }
      r.values = std::move(m.values);
      for (auto& e : m.errors) {
        if (!mask_error.empty() && e.rfind("iou:", 0) == 0) e = "iou: " + mask_error;
        r.errors.push_back(std::move(e));
      }
      job.records.push_back(std::move(r));
    }
  } catch (const std::exception& e) {
    fail_all(fmt::format("sample: {}", e.what()));
  }
}

int Run(const Args& args) {
  const std::vector<std::string> methods = SplitComma(args.methods);
  HOI_CHECK(!methods.empty(), "--methods: no method given");
  metrics::MetricOptions options;
  options.squash = metrics::ParseSquash(args.squash);
  options.contact.sum_over_parts = args.contact_sum;
  options.collision.precheck = !args.no_precheck;
  options.collision.grid = args.grid_collision;
  options.collision.human_samples = args.human_samples;
  options.collision.human_seed = args.seed + 1;
  options.pose.chamfer_samples = args.chamfer_samples;
  options.pose.seed = args.seed;

  HOI_CHECK(fs::exists(args.store), "store {} does not exist", args.store);
  // --no-record reads only: the store is opened read-only (never created or migrated).
  store::AnnotationStore st = store::AnnotationStore::Open(args.store, {.readonly = args.no_record});
  std::string part_map_path;
  const auto part_map = LoadPartMap(args, st, &part_map_path);
  if (!part_map) spdlog::warn("no part map (--part-map, $HOI_PART_MAP): contact and Co² are not computed");

  std::vector<store::Sample> samples;
  if (!args.samples.empty()) {
    for (const auto& n : SplitComma(args.samples)) samples.push_back(st.GetSample(n));
  } else {
    store::SampleFilter filter;
    if (!args.category.empty()) filter.category = args.category;
    samples = st.ListSamples(filter);
  }
  HOI_CHECK(!samples.empty(), "store {}: no samples match", args.store);

  nlohmann::json config = {{"methods", methods},         {"reference", args.reference}, {"mesh_version", args.mesh_version},
                           {"squash", args.squash},      {"contact_sum", args.contact_sum},
                           {"contact_annotator", args.contact_annotator},
                           {"precheck", !args.no_precheck}, {"grid_collision", args.grid_collision}, {"chamfer_samples", args.chamfer_samples},
                           {"human_samples", args.human_samples}, {"seed", args.seed},
                           {"part_map", part_map_path},   {"part_map_version", part_map ? part_map->version : ""},
                           {"samples", samples.size()},   {"jobs", args.jobs}};
  std::string run_id;
  if (!args.no_record) run_id = st.BeginRun("hoi-eval", config, Version());

  std::vector<SampleJob> jobs(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) jobs[i].sample = samples[i];
  const auto progress = StderrProgress("hoi-eval", true);
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const int threads = ResolveThreadCount(args.jobs);
  {
    // One read connection per worker thread (a connection is never shared across threads).
    std::mutex conn_mutex;
    std::map<std::thread::id, std::unique_ptr<store::AnnotationStore>> conns;
    auto body = [&](std::size_t i) {
      store::AnnotationStore* conn;
      {
        std::lock_guard lock(conn_mutex);
        auto& slot = conns[std::this_thread::get_id()];
        if (!slot) {
          store::OpenOptions ro;
          ro.readonly = true;
          slot = std::make_unique<store::AnnotationStore>(store::AnnotationStore::Open(args.store, ro));
        }
        conn = slot.get();
      }
      EvaluateSample(*conn, jobs[i], args, methods, options, part_map);
      const std::size_t n = ++done;
      std::lock_guard lock(progress_mutex);
      progress(n, jobs.size(), jobs[i].sample.name);
    };
    if (threads <= 1) {
      for (std::size_t i = 0; i < jobs.size(); ++i) body(i);
    } else {
      ThreadPool pool(threads);  // threads − 1 workers plus the calling thread
      pool.ParallelFor(0, jobs.size(), body);
    }
  }
  std::vector<metrics::EvalRecord> records;
  for (auto& j : jobs) {
    for (auto& r : j.records) records.push_back(std::move(r));
  }
  int failed_groups = 0;
  for (const auto& r : records) {
    for (const auto& e : r.errors) {
      ++failed_groups;
      spdlog::warn("{} / {}: {}", r.sample, r.method, e);
    }
  }

  const fs::path out = args.out;
  fs::create_directories(out / "samples");
  nlohmann::json all = nlohmann::json::array();
  std::map<std::string, nlohmann::json> per_sample;
  for (const auto& r : records) {
    all.push_back(metrics::RecordToJson(r));
    per_sample[r.sample].push_back(metrics::RecordToJson(r));
  }
  for (const auto& [name, j] : per_sample) {
    WriteJsonFile(out / "samples" / (FileSafe(name) + ".json"), {{"sample", name}, {"records", j}});
  }
  WriteJsonFile(out / "samples.json", all);
  WriteFileAtomic(out / "samples.csv", metrics::RecordsToCsv(records));
  const nlohmann::json summary = metrics::SummaryToJson(
      records, {{"tool", "hoi-eval"}, {"version", Version()}, {"schema_version", st.schema_version()},
                {"run_id", run_id},
                {"store", fs::absolute(args.store).string()}, {"config", config},
                {"definitions", "schemas/metrics.md"}});
  WriteJsonFile(out / "summary.json", summary);
  const std::string note = fmt::format(
      "hoikit {}, store schema version {}. Store `{}`, reference stage `{}`, {} samples, squash {}; "
      "Rotation = ‖R_pred·R_refᵀ − I‖_F; definitions in schemas/metrics.md.",
      Version(), st.schema_version(), fs::path(args.store).filename().string(), args.reference, samples.size(),
      args.squash);
  WriteFileAtomic(out / "report.md", metrics::MarkdownReport(records, methods, note));
  WriteFileAtomic(out / "errors.svg",
                  metrics::ErrorDistributionSvg(records, methods,
                                                {"translation_cm", "rotation_deg", "chamfer_cm", "scale",
                                                 "co2", "collision", "contact", "iou_object"}));

  if (!args.no_record) {
    st.WriteTransaction([&] {
      for (const auto& r : records) {
        for (const auto& [metric, value] : r.values) {
          if (std::isfinite(value)) st.AddMetric(run_id, r.sample, r.method, metric, value);
        }
      }
    });
    st.FinishRun(run_id, failed_groups == 0 ? "ok" : "ok_with_errors");
  }
  std::cout << fmt::format("{} samples, {} methods, {} metric groups not computed; wrote {}{}\n",
                           samples.size(), methods.size(), failed_groups, out.string(),
                           run_id.empty() ? "" : "; run " + run_id);
  return failed_groups == 0 ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hoi-eval: evaluate object poses of an annotation store against a reference stage.\n"
      "Writes OUT/samples/<sample>.json, OUT/samples.json, OUT/samples.csv, OUT/summary.json\n"
      "(per method and per category: mean and median of every metric), OUT/report.md (paper\n"
      "Table 1 / Table 2 form, IoUs, medians, per category) and OUT/errors.svg; records the run\n"
      "and every value in the store. Metrics that cannot be computed for a sample are listed\n"
      "and the batch goes on. Exit status: 0 all computed, 2 some not computed, 1 fatal error.\n"
      "Definitions: schemas/metrics.md."};
  Args args;
  app.add_option("store", args.store, "annotation store (.hoidb)")->required();
  app.add_option("--methods", args.methods, "comma-separated stages to evaluate")->capture_default_str();
  app.add_option("--reference", args.reference, "reference stage")->capture_default_str();
  app.add_option("--out", args.out, "output folder")->required();
  app.add_option("--jobs", args.jobs, "samples evaluated in parallel (<= 0: all cores)")->capture_default_str();
  app.add_option("--mesh-version", args.mesh_version,
                 "evaluate each method's latest pose of this object mesh version (0: the latest pose of any "
                 "version; the reference is always its stage's latest pose)")
      ->capture_default_str();
  app.add_option("--samples", args.samples, "comma-separated sample names <category>/<id> (default: all)");
  app.add_option("--category", args.category, "only samples of this category");
  app.add_option("--squash", args.squash, "Co² squash: none | sigmoid | 2sigmoid-1")->capture_default_str();
  app.add_option("--part-map", args.part_map,
                 "34-part map JSON (default $HOI_PART_MAP, else <dataset_root>/models/part_map.json)");
  app.add_flag("--contact-sum", args.contact_sum, "contact: sum over annotated parts instead of the mean");
  app.add_option("--contact-annotator", args.contact_annotator,
                 "contact: the latest contact parts of this annotator (e.g. hoi-synth, the synthetic truth, when "
                 "hoi-synth --contact-noise added a noisy annotation) instead of the latest of any annotator");
  app.add_flag("--no-precheck", args.no_precheck,
               "collision: one winding number per sample (reference path) instead of the FCL pre-check");
  app.add_flag("--grid-collision", args.grid_collision,
               "also report collision_grid_m (paper-compatible 32³ inside-distance grids)");
  app.add_flag("--no-record", args.no_record, "do not record the run and values in the store");
  app.add_option("--chamfer-samples", args.chamfer_samples, "surface samples on the object")->capture_default_str();
  app.add_option("--human-samples", args.human_samples, "surface samples on the human (collision)")->capture_default_str();
  app.add_option("--seed", args.seed, "sampling seed (object: seed, human: seed + 1)")->capture_default_str();
  app.add_option("--log-level", args.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  app.set_version_flag("--version", hoi::VersionText("hoi-eval"));
  CLI11_PARSE(app, argc, argv);
  InitLogging(args.log_level);
  try {
    return Run(args);
  } catch (const std::exception& e) {
    std::cerr << "hoi-eval: error: " << e.what() << "\n";
    return 1;
  }
}
