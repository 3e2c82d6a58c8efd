// hoi-eval: evaluates object poses (stages of an annotation store, or another method's
// predictions read from files) against a reference stage and writes per-sample JSON/CSV,
// summary.json (with bootstrap intervals, coverage, paired comparisons), a Markdown and an HTML
// report in the form of the paper's Tables 1 and 2 with per-category and per-verb breakdowns
// (and, for predicted SMPL-X humans and per-vertex contacts, their errors),
// and an SVG of the error distributions; records the run and its values in the store; gates
// for CI (--fail-if, --baseline, --require-coverage). `hoi-eval validate` checks a predictions
// file. Metric definitions: docs/metrics.md. Runs with no display.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <iostream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "hoi/body/mannequin.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/dataset_layout.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/log.h"
#include "hoi/core/progress.h"
#include "hoi/core/temp_dir.h"
#include "hoi/core/thread_pool.h"
#include "hoi/core/version.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/body_pose.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/gates.h"
#include "hoi/metrics/projection.h"
#include "hoi/metrics/report.h"
#include "hoi/metrics/sample_evaluator.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/predictions.h"
#include "hoi/store/runs.h"
#include "hoi/store/sample_masks.h"
#include "hoi/store/stage_predictions.h"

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
  // Predictions from files.
  std::string predictions;
  std::string method;          // the predictions' method name (default: the file's stem)
  std::string frame = "body";  // posed-mesh folders
  double max_registration_rms_mm = 1.0;
  bool methods_given = false;  // --methods on the command line (with --predictions: also those stages)
  std::string smplx_model;     // human predictions: --smplx-model, else $HOI_SMPLX_MODEL, else the mannequin
  double contact_vertex_threshold_cm = 2.0;
  // Statistics and gates.
  double require_coverage = 0;
  std::vector<std::string> fail_if;
  std::string baseline;
  double tolerance = 0.05;
  std::vector<std::string> compare;
  std::string symmetry;  // --symmetry FILE
  int bootstrap = 1000;
  bool bootstrap_groups = false;
  std::uint64_t bootstrap_seed = 20250603;
};

// Exit statuses (also in --help).
constexpr int kExitNotComputed = 2;
constexpr int kExitRegression = 3;
constexpr int kExitCoverage = 4;

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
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
    const fs::path candidate = fs::path(st.dataset_root()) / DatasetLayout::kPartMapFile;
    if (fs::exists(candidate)) path = candidate;
  }
  if (path.empty()) return nullptr;
  *where = path.string();
  return std::make_shared<const body::PartMap>(body::ReadPartMap(path));
}

struct SampleJob {
  store::Sample sample;
  std::vector<metrics::EvalRecord> records;
  std::set<std::string> covered;  // methods with a pose (or a prediction) for this sample
};

// Where each method's pose comes from: the store's latest pose of that stage, or the entry of
// the predictions file for the predictions' method.
struct PoseSources {
  const Args& args;
  const store::Predictions* predictions = nullptr;  // null without --predictions
  const body::SmplxModel* smplx = nullptr;          // set when a prediction has a human

  bool IsPrediction(const std::string& method) const { return predictions && method == args.method; }
  // The entry of the predictions file for `sample`; null when it has none.
  const store::PredictionEntry* Entry(const std::string& sample) const {
    auto it = predictions->entries.find(sample);
    return it == predictions->entries.end() ? nullptr : &it->second;
  }
  std::optional<store::ObjectPose> Pose(const store::AnnotationStore& st, const std::string& sample,
                                        const std::string& method) const {
    if (!IsPrediction(method)) return st.LatestPose(sample, method, args.mesh_version);
    const store::PredictionEntry* e = Entry(sample);
    if (!e || !e->object_from_canonical) return std::nullopt;
    store::ObjectPose p;
    p.stage = method;
    p.object_from_canonical = *e->object_from_canonical;
    p.mesh_version = e->mesh_version > 0 ? e->mesh_version : store::LatestMeshVersion(st, sample);
    return p;
  }
  std::string MissingMessage(const std::string& sample, const std::string& method) const {
    if (IsPrediction(method)) {
      return fmt::format("pose: no prediction for sample {} in {} (counts against coverage)", sample,
                         predictions->path.string());
    }
    return args.mesh_version == 0 ? fmt::format("pose: sample {} has no pose of stage '{}'", sample, method)
                                  : fmt::format("pose: sample {} has no pose of stage '{}' for object mesh version {}",
                                                sample, method, args.mesh_version);
  }
};

// <prefix>tp/fp/fn and <prefix>precision/recall/f1 (docs/metrics.md §8, its empty-set rules).
void AddContactCounts(const std::string& prefix, const metrics::ContactCounts& c,
                      std::map<std::string, double>& values) {
  values[prefix + "tp"] = c.tp;
  values[prefix + "fp"] = c.fp;
  values[prefix + "fn"] = c.fn;
  values[prefix + "precision"] = c.precision();
  values[prefix + "recall"] = c.recall();
  values[prefix + "f1"] = c.f1();
}

// Predicted against annotated parts (docs/metrics.md §8).
void AddContactPrediction(const std::vector<int>& predicted, const std::vector<int>& annotated,
                          std::map<std::string, double>& values) {
  const std::set<int> p(predicted.begin(), predicted.end()), g(annotated.begin(), annotated.end());
  metrics::ContactCounts c;
  for (int x : p) (g.count(x) ? c.tp : c.fp) += 1;
  for (int x : g) c.fn += p.count(x) ? 0 : 1;
  AddContactCounts("contact_", c, values);
}

// Per-vertex labels against the human vertices in contact with the reference-posed object
// (metrics::GeometricContactVertices; docs/metrics.md §8): counts, precision/recall/F1 and DECO's
// geodesic error both ways.
void AddVertexContactPrediction(const std::vector<bool>& predicted, const mesh::TriangleMesh& human,
                                const mesh::TriangleMesh& reference_object, double threshold_m,
                                std::map<std::string, double>& values) {
  HOI_CHECK(static_cast<int>(predicted.size()) == human.NumVertices(),
            "wrong vertex count: contact_vertices has {} labels, the sample's human mesh has {} vertices",
            predicted.size(), human.NumVertices());
  const geometry::MeshQuery query(reference_object.vertices, reference_object.faces);
  const std::vector<bool> truth = metrics::GeometricContactVertices(human.vertices, query, threshold_m);
  metrics::ContactCounts c;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (predicted[i])
      (truth[i] ? c.tp : c.fp) += 1;
    else if (truth[i])
      c.fn += 1;
  }
  AddContactCounts("contact_vertex_", c, values);
  // DECO's geodesic error over the human mesh's surface (fast marching; docs/metrics.md §8), cm.
  const metrics::ContactGeodesicError geo =
      metrics::GeodesicContactError(human.vertices, human.faces, predicted, truth);
  if (std::isfinite(geo.predicted_m)) values["contact_vertex_geodesic_cm"] = 100 * geo.predicted_m;
  if (std::isfinite(geo.missed_m)) values["contact_vertex_geodesic_missed_cm"] = 100 * geo.missed_m;
  values["contact_vertex_geodesic_unreachable"] = geo.unreachable;
}

// A predicted SMPL-X human against the sample's parameters, both through `model`, in the body
// frame (docs/metrics.md §7): MPJPE over the 22 body joints (pelvis and 21 body joints),
// MPVPE over all vertices, plain and PA-; the predicted human's silhouette against the person mask.
void AddHumanPrediction(const body::SmplxModel& model, const store::SampleAssets& assets, const std::string& name,
                        const store::PredictionEntry& e, const metrics::SampleData& data, metrics::EvalRecord& r) {
  try {
    HOI_CHECK(!assets.smplx_params.is_null(), "sample {}: no SMPL-X parameters recorded (the reference human)", name);
    const body::SmplxOutput gt = model.Forward(body::ParamsFromJson(assets.smplx_params, name + " smplx_parameters"));
    const body::SmplxOutput pred = model.Forward(e.human->params);
    const geometry::Sim3 body_from_pred = store::HumanBodyFromPrediction(assets, name, *e.human, e.frame);
    constexpr int kJoints = 1 + body::kNumBodyJoints;
    const geometry::Points pred_vertices = body_from_pred.Apply(pred.vertices);
    const metrics::HumanPoseErrors err = metrics::ComputeHumanPoseErrors(
        body_from_pred.Apply(pred.joints.topRows(kJoints)), pred_vertices, gt.joints.topRows(kJoints), gt.vertices);
    r.values["human_mpjpe_mm"] = err.mpjpe_mm;
    r.values["human_pa_mpjpe_mm"] = err.pa_mpjpe_mm;
    r.values["human_mpvpe_mm"] = err.mpvpe_mm;
    r.values["human_pa_mpvpe_mm"] = err.pa_mpvpe_mm;
    if (gt.vertices.rows() == data.human.NumVertices()) {
      const double off = (gt.vertices - data.human.vertices).rowwise().norm().maxCoeff();
      if (off > 0.01) {
        spdlog::warn(
            "sample {}: the SMPL-X model {} puts the reference human up to {:.1f} cm off its human mesh: "
            "is it the dataset's model?",
            name, model.SourcePath().string(), 100 * off);
      }
    }
    if (!data.camera || data.human_mask.empty()) {
      r.errors.push_back(fmt::format("iou_human_pred: sample {} has no camera or person mask", name));
      return;
    }
    mesh::TriangleMesh posed;
    posed.vertices = pred_vertices;
    posed.faces = model.FaceIndices();
    r.values["iou_human_pred"] =
        metrics::MaskIoU(metrics::Silhouette(*data.camera, posed), data.human_mask, "person mask");
  } catch (const std::exception& ex) {
    r.errors.push_back(fmt::format("human: {}", ex.what()));
  }
}

void EvaluateSample(const store::AnnotationStore& st, SampleJob& job, const Args& args,
                    const std::vector<std::string>& methods, const metrics::MetricOptions& options,
                    const std::shared_ptr<const body::PartMap>& part_map, const PoseSources& sources,
                    const std::map<std::string, metrics::Symmetry>& symmetries) {
  const std::string& name = job.sample.name;
  std::vector<std::string> verbs;
  auto fail_all = [&](const std::string& message) {
    for (const auto& m : methods) {
      metrics::EvalRecord r{name, job.sample.category, m, {}, {message}, verbs};
      job.records.push_back(r);
    }
  };
  // The prediction of each stage of the store as kept there (its pose and stage prediction), in
  // the form of a predictions file's entry, so both are scored alike.
  std::map<std::string, std::optional<store::PredictionEntry>> stored;
  try {
    for (const auto& m : methods) {
      bool covered = false;
      if (sources.IsPrediction(m)) {
        covered = sources.Entry(name) != nullptr;
      } else {
        covered = (stored[m] = store::StoredPredictionEntry(st, name, m, args.mesh_version)).has_value();
      }
      if (covered) job.covered.insert(m);
    }
    std::set<std::string> verb_set;
    for (const auto& t : st.Triplets(name)) verb_set.insert(t.verb);
    verbs.assign(verb_set.begin(), verb_set.end());
  } catch (const std::exception& e) {
    fail_all(fmt::format("sample: {}", e.what()));
    return;
  }
  try {
    const store::SampleAssets assets = st.GetAssets(name);
    metrics::SampleData data;
    data.name = name;
    data.category = job.sample.category;
    HOI_CHECK(!assets.human_mesh.empty(), "sample {}: no human mesh recorded", name);
    data.human = mesh::ReadMesh(st.Resolve(assets.human_mesh));
    data.part_map = part_map;
    if (const metrics::Symmetry* sym = metrics::FindSymmetry(symmetries, name, job.sample.category))
      data.symmetry = *sym;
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
        spdlog::warn("sample {}: contacts were annotated with part map '{}', evaluating with '{}'", name,
                     c->part_map_version, part_map->version);
      }
    }
    std::string mask_error;
    if (!assets.camera.is_null() && assets.image_width > 0) {
      camera::PinholeCamera cam = camera::CameraFromJson(assets.camera);
      // Poses and meshes are in the body frame: camera = extrinsic(body + cam_trans).
      const geometry::Sim3 cam_from_body = *store::CamFromBody(assets, name);
      cam.cam_from_world_rotation = cam_from_body.rotation;
      cam.cam_from_world_translation = cam_from_body.translation;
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
      if (const auto pose = sources.Pose(st, name, method)) evaluator(pose->mesh_version);
    }
    if (evaluators.empty()) evaluator(store::LatestMeshVersion(st, name));
    for (const auto& method : methods) {
      metrics::EvalRecord r{name, job.sample.category, method, {}, {}, verbs};
      const store::PredictionEntry* e = sources.IsPrediction(method) ? sources.Entry(name)
                                        : stored[method]             ? &*stored[method]
                                                                     : nullptr;
      if (e) {
        if (e->contact_parts) {
          if (data.contact_parts) {
            AddContactPrediction(*e->contact_parts, *data.contact_parts, r.values);
          } else {
            r.errors.push_back(fmt::format("contact prediction: sample {} has no annotated contact parts", name));
          }
        }
        if (e->registration_rms_m) r.values["registration_rms_mm"] = 1000 * *e->registration_rms_m;
        if (e->contact_vertices) {
          try {
            HOI_CHECK(reference.has_value(), "sample {} has no pose of the reference stage '{}' to place the object",
                      name, args.reference);
            const metrics::SampleEvaluator& ev = evaluator(reference->mesh_version);
            AddVertexContactPrediction(*e->contact_vertices, data.human,
                                       ev.Data().object_canonical.Transformed(reference->object_from_canonical),
                                       args.contact_vertex_threshold_cm / 100, r.values);
          } catch (const std::exception& ex) {
            r.errors.push_back(fmt::format("contact_vertices: {}", ex.what()));
          }
        }
        if (e->human) AddHumanPrediction(*sources.smplx, assets, name, *e, data, r);
      }
      const auto pose = sources.Pose(st, name, method);
      if (!pose) {
        // An entry that predicts no pose (contacts or a human only) is covered: no pose error.
        if (!e) r.errors.push_back(sources.MissingMessage(name, method));
        job.records.push_back(std::move(r));
        continue;
      }
      std::optional<geometry::Sim3> ref;
      const bool cross_version = reference && reference->mesh_version != pose->mesh_version;
      if (reference && !cross_version) {
        ref = reference->object_from_canonical;
      } else if (!reference) {
        r.errors.push_back(
            fmt::format("pose: sample {} has no pose of the reference stage '{}'", name, args.reference));
      }
      metrics::SampleMetrics m = evaluator(pose->mesh_version).Evaluate(pose->object_from_canonical, ref);
      for (const auto& [k, v] : r.values) m.values[k] = v;  // the prediction's own figures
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
        m.errors.push_back(
            fmt::format("rotation: not defined between object mesh versions {} (pose) and {} "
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

// The samples to evaluate (or validate): --samples, else --category, else all.
std::vector<store::Sample> SelectSamples(const store::AnnotationStore& st, const Args& args) {
  std::vector<store::Sample> samples;
  if (!args.samples.empty()) {
    for (const auto& n : SplitComma(args.samples)) samples.push_back(st.GetSample(n));
  } else {
    store::SampleFilter filter;
    if (!args.category.empty()) filter.category = args.category;
    samples = st.ListSamples(filter);
  }
  HOI_CHECK(!samples.empty(), "store {}: no samples match", args.store);
  return samples;
}

store::PredictionOptions PredictionOptionsOf(const Args& args) {
  store::PredictionOptions o;
  o.mesh_frame = store::ParsePredictionFrame(args.frame, "--frame");
  o.max_registration_rms_m = args.max_registration_rms_mm / 1000;
  return o;
}

// hoi-eval validate: every problem of a predictions file, one line per sample.
int Validate(const Args& args) {
  HOI_CHECK(store::IsPostgresLocation(args.store) || fs::exists(args.store), "store {} does not exist", args.store);
  store::OpenOptions ro;
  ro.readonly = true;
  const store::AnnotationStore st = store::AnnotationStore::Open(args.store, ro);
  const auto samples = SelectSamples(st, args);
  const store::PredictionOptions options = PredictionOptionsOf(args);
  const store::Predictions predictions = store::ReadPredictions(st, args.predictions, options);
  const store::ValidationReport report = store::ValidatePredictions(st, predictions, samples, options);
  for (const auto& line : report.Lines()) std::cout << line << "\n";
  const std::size_t covered = report.expected - report.missing.size();
  std::cout << fmt::format("{}: {} entries accepted, {} problems, {} of {} samples missing (coverage {:.4f}){}\n",
                           args.predictions, predictions.entries.size(), report.problems.size(), report.missing.size(),
                           report.expected, report.expected ? static_cast<double>(covered) / report.expected : 0.0,
                           report.ok() ? "; valid" : "");
  return report.ok() ? 0 : kExitRegression;
}

int Run(const Args& args) {
  std::vector<std::string> methods;
  if (args.predictions.empty() || args.methods_given) methods = SplitComma(args.methods);
  HOI_CHECK(!methods.empty() || !args.predictions.empty(), "--methods: no method given");
  HOI_CHECK(args.out.size() > 0, "--out: no output folder given");
  if (!args.predictions.empty()) {
    HOI_CHECK(std::find(methods.begin(), methods.end(), args.method) == methods.end(),
              "--method '{}' is also a stage in --methods; name the predictions differently", args.method);
    methods.push_back(args.method);
  }
  metrics::MetricOptions options;
  options.squash = metrics::ParseSquash(args.squash);
  options.contact.sum_over_parts = args.contact_sum;
  options.collision.precheck = !args.no_precheck;
  options.collision.grid = args.grid_collision;
  options.collision.human_samples = args.human_samples;
  options.collision.human_seed = args.seed + 1;
  options.pose.chamfer_samples = args.chamfer_samples;
  options.pose.seed = args.seed;

  HOI_CHECK(store::IsPostgresLocation(args.store) || fs::exists(args.store), "store {} does not exist", args.store);
  // --no-record reads only: the store is opened read-only (never created or migrated).
  store::AnnotationStore st = store::AnnotationStore::Open(args.store, {.readonly = args.no_record});
  std::string part_map_path;
  const auto part_map = LoadPartMap(args, st, &part_map_path);
  if (!part_map) spdlog::warn("no part map (--part-map, $HOI_PART_MAP): contact and Co² are not computed");

  const std::vector<store::Sample> samples = SelectSamples(st, args);
  std::optional<store::Predictions> predictions;
  if (!args.predictions.empty()) {
    predictions = store::ReadPredictions(st, args.predictions, PredictionOptionsOf(args));
    for (const auto& p : predictions->problems) {
      spdlog::warn("predictions: {}: {}: {}", p.sample.empty() ? "(no sample)" : p.sample, p.source, p.message);
    }
  }
  // The SMPL-X model for human predictions: --smplx-model, else $HOI_SMPLX_MODEL, else hoikit's
  // mannequin (written to a temporary folder; the human errors then mean something only for data
  // made with it, e.g. hoi-synth's).
  std::optional<body::SmplxModel> smplx;
  std::optional<ScopedTempDir> mannequin_dir;
  std::string smplx_path;
  const bool stored_humans = std::any_of(methods.begin(), methods.end(), [&](const std::string& m) {
    return !(predictions && m == args.method) && store::StageHasHumanPredictions(st, m);
  });
  if (stored_humans || (predictions && std::any_of(predictions->entries.begin(), predictions->entries.end(),
                                                   [](const auto& kv) { return kv.second.human.has_value(); }))) {
    const char* env = std::getenv("HOI_SMPLX_MODEL");
    fs::path model_file;
    if (!args.smplx_model.empty() || (env && *env)) {
      model_file = body::ResolveModelPath(args.smplx_model);
      smplx_path = model_file.string();
    } else {
      mannequin_dir.emplace("hoi_eval_mannequin");
      model_file = mannequin_dir->path() / "mannequin.npz";
      body::WriteMannequinModel(model_file);
      smplx_path = "mannequin";
      spdlog::warn("human predictions: no --smplx-model or $HOI_SMPLX_MODEL, using hoikit's mannequin");
    }
    smplx = body::SmplxModel::Load(model_file);
  }
  const PoseSources sources{args, predictions ? &*predictions : nullptr, smplx ? &*smplx : nullptr};
  std::vector<std::pair<std::string, std::string>> comparisons;
  for (const auto& c : args.compare) {
    const auto ab = SplitComma(c);
    HOI_CHECK(ab.size() == 2 && ab[0] != ab[1], "--compare '{}': expected two different methods A,B", c);
    for (const auto& m : ab) {
      HOI_CHECK(std::find(methods.begin(), methods.end(), m) != methods.end(),
                "--compare '{}': '{}' is not an evaluated method", c, m);
    }
    comparisons.emplace_back(ab[0], ab[1]);
  }
  std::map<std::string, metrics::Symmetry> symmetries;
  if (!args.symmetry.empty()) symmetries = metrics::ReadSymmetries(args.symmetry);
  std::optional<nlohmann::json> baseline;
  if (!args.baseline.empty()) baseline = ReadJsonFile(args.baseline);  // read before the work: fail early

  nlohmann::json config = {{"methods", methods},
                           {"reference", args.reference},
                           {"mesh_version", args.mesh_version},
                           {"squash", args.squash},
                           {"contact_sum", args.contact_sum},
                           {"contact_annotator", args.contact_annotator},
                           {"precheck", !args.no_precheck},
                           {"grid_collision", args.grid_collision},
                           {"chamfer_samples", args.chamfer_samples},
                           {"human_samples", args.human_samples},
                           {"seed", args.seed},
                           {"part_map", part_map_path},
                           {"part_map_version", part_map ? part_map->version : ""},
                           {"samples", samples.size()},
                           {"execution", {{"jobs", args.jobs}}},
                           {"predictions", args.predictions},
                           {"predictions_method", args.predictions.empty() ? "" : args.method},
                           {"bootstrap", args.bootstrap},
                           {"bootstrap_seed", args.bootstrap_seed},
                           {"symmetry", args.symmetry},
                           {"smplx_model", smplx_path},
                           {"contact_vertex_threshold_cm", args.contact_vertex_threshold_cm}};
  // Runs whose process died before they finished: their stages may lack samples.
  nlohmann::json interrupted = nlohmann::json::array();
  for (const auto& r : store::InterruptedRuns(st)) {
    interrupted.push_back(store::RunToJson(r));
    if (r.tool != "hoi-eval") {
      spdlog::warn("run {} of {} was interrupted (process {} on {} is gone): its poses may be incomplete", r.id, r.tool,
                   r.owner_pid, r.owner_host);
    }
  }
  // An interrupted evaluation of the same configuration (whatever its --jobs) is taken over and
  // completed; otherwise a run of its own (a finished evaluation is kept as it was).
  std::string run_id;
  // Its heartbeat while it runs, so another host sees whether this process still lives.
  std::optional<store::RunHeartbeat> heartbeat;
  if (!args.no_record) {
    const store::RunStart run =
        store::ContinueRun(st, "hoi-eval", config, Version(), store::ContinueRuns::kInterrupted);
    run_id = run.id;
    if (run.taken_over) spdlog::warn("hoi-eval: takes over interrupted run {}", run_id);
    heartbeat.emplace(st, run_id);
  }

  std::vector<SampleJob> jobs(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) jobs[i].sample = samples[i];
  const auto progress = StderrProgress("hoi-eval", true);
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const int threads = ResolveThreadCount(args.jobs);
  // One pool for the whole run: the samples, then the summaries' intervals and the report files.
  std::optional<ThreadPool> pool;
  if (threads > 1) pool.emplace(threads);  // threads − 1 workers plus the calling thread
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
      EvaluateSample(*conn, jobs[i], args, methods, options, part_map, sources, symmetries);
      const std::size_t n = ++done;
      std::lock_guard lock(progress_mutex);
      progress(n, jobs.size(), jobs[i].sample.name);
    };
    if (!pool) {
      for (std::size_t i = 0; i < jobs.size(); ++i) body(i);
    } else {
      pool->ParallelFor(0, jobs.size(), body);
    }
  }
  std::vector<metrics::EvalRecord> records;
  std::map<std::string, metrics::Coverage> coverage;
  for (const auto& m : methods) coverage[m].samples = static_cast<int>(jobs.size());
  for (auto& j : jobs) {
    for (const auto& m : j.covered) ++coverage[m].covered;
    for (auto& r : j.records) records.push_back(std::move(r));
  }
  int failed_groups = 0;
  for (const auto& r : records) {
    for (const auto& e : r.errors) {
      ++failed_groups;
      spdlog::warn("{} / {}: {}", r.sample, r.method, e);
    }
  }

  metrics::ReportInputs in;
  in.methods = methods;
  in.coverage = coverage;
  in.summary.bootstrap_resamples = args.bootstrap;
  in.summary.bootstrap_seed = args.bootstrap_seed;
  in.summary.category_intervals = args.bootstrap_groups;
  in.summary.compare = comparisons;
  in.summary.pool = pool ? &*pool : nullptr;
  in.summary_extra = {{"tool", "hoi-eval"},
                      {"version", Version()},
                      {"schema_version", st.schema_version()},
                      {"run_id", run_id},
                      {"interrupted_runs", interrupted},
                      {"store", st.path().string()},
                      {"config", config},
                      {"definitions", "docs/metrics.md"}};
  in.note = fmt::format(
      "hoikit {}, store schema version {}. Store `{}`, reference stage `{}`, {} samples, squash {}; "
      "Rotation = ‖R_pred·R_refᵀ − I‖_F; definitions in docs/metrics.md.",
      Version(), st.schema_version(), fs::path(args.store).filename().string(), args.reference, samples.size(),
      args.squash);
  // The values are recorded in the store on a thread of their own while the report folder is
  // written (the store's connection is used by that thread alone until it is joined); the run is
  // finished only when both succeeded, so a failure of either leaves it unfinished (interrupted).
  std::future<void> recording;
  if (!args.no_record) {
    recording = std::async(std::launch::async, [&] {
      std::vector<store::MetricValue> values;
      for (const auto& r : records) {
        for (const auto& [metric, value] : r.values) {
          if (std::isfinite(value)) values.push_back({run_id, r.sample, r.method, metric, value});
        }
      }
      st.AddMetrics(run_id, values);
    });
  }
  nlohmann::json summary;
  try {
    summary = metrics::WriteReportFolder(args.out, records, in);
  } catch (...) {
    if (recording.valid()) recording.wait();
    throw;
  }
  if (recording.valid()) {
    recording.get();
    heartbeat.reset();
    st.FinishRun(run_id, failed_groups == 0 ? "ok" : "ok_with_errors");
  }
  std::cout << fmt::format("{} samples, {} methods, {} metric groups not computed; wrote {}{}\n", samples.size(),
                           methods.size(), failed_groups, args.out, run_id.empty() ? "" : "; run " + run_id);

  // Gates, in the order of their exit statuses' precedence: regressions, then coverage.
  bool regression = false;
  for (const auto& expr : args.fail_if) {
    const metrics::GateOutcome g = metrics::EvaluateFailIf(expr, summary);
    if (g.failed) {
      regression = true;
      std::cout << fmt::format("gate failed: --fail-if '{}'\n", expr);
      for (const auto& l : g.lines) std::cout << "  " << l << "\n";
    }
  }
  if (baseline) {
    const metrics::GateOutcome g = metrics::CompareToBaseline(summary, *baseline, args.tolerance);
    if (g.failed) {
      regression = true;
      std::cout << fmt::format("regression against the baseline {} (tolerance {:g}):\n", args.baseline, args.tolerance);
      for (const auto& l : g.lines) std::cout << "  " << l << "\n";
    }
  }
  bool low_coverage = false;
  for (const auto& [m, c] : coverage) {
    if (args.require_coverage > 0 && c.fraction() < args.require_coverage) {
      low_coverage = true;
      std::cout << fmt::format("coverage of {} is {:.4f} ({} of {} samples), below the required {:g}\n", m,
                               c.fraction(), c.covered, c.samples, args.require_coverage);
    }
  }
  if (regression) return kExitRegression;
  if (low_coverage) return kExitCoverage;
  return failed_groups == 0 ? 0 : kExitNotComputed;
}

// Options shared by evaluation and `validate`.
void AddPredictionOptions(CLI::App& app, Args& args) {
  app.add_option("--frame", args.frame,
                 "frame of the meshes of a posed-mesh folder: body | camera (JSON files state their own frame)")
      ->capture_default_str();
  app.add_option("--max-registration-rms-mm", args.max_registration_rms_mm,
                 "a posed mesh whose registration residual exceeds this is refused (not a posed copy)")
      ->capture_default_str();
  app.add_option("--samples", args.samples, "comma-separated sample names <category>/<id> (default: all)");
  app.add_option("--category", args.category, "only samples of this category");
  app.add_option("--log-level", args.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
}

int ValidateMain(int argc, char** argv) {
  CLI::App app{
      "hoi-eval validate: check a predictions file or posed-mesh folder against a store\n"
      "(schemas/predictions.schema.json): missing and extra samples, NaN/Inf, non-orthonormal R,\n"
      "non-positive scale, wrong vertex counts, meshes that are not posed copies, a frame mismatch\n"
      "(an object tens of metres from the body in the body frame), duplicate entries, SMPL-X\n"
      "parameters of the wrong shape or not finite, per-vertex contact labels whose count is not the\n"
      "human mesh's vertex count. Prints one line per problem. Exit status: 0 valid, 3 problems\n"
      "found, 1 fatal error (unreadable file)."};
  Args args;
  app.add_option("store", args.store, "annotation store (.hoidb file or postgresql:// URL)")->required();
  app.add_option("--predictions", args.predictions, "predictions: .json, .jsonl or a folder of posed meshes")
      ->required();
  AddPredictionOptions(app, args);
  CLI11_PARSE(app, argc, argv);
  InitLogging(args.log_level);
  try {
    return Validate(args);
  } catch (const std::exception& e) {
    std::cerr << "hoi-eval validate: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "validate") return ValidateMain(argc - 1, argv + 1);
  CLI::App app{
      "hoi-eval: evaluate object poses against a reference stage: stages of an annotation store\n"
      "(--methods), or another method's predictions read from files (--predictions, --method;\n"
      "formats in schemas/predictions.schema.json: object poses, contact parts, per-vertex contact\n"
      "labels, SMPL-X humans). A stage kept by `hoi-store import-predictions` scores its humans\n"
      "and contacts as the file does. `hoi-eval validate STORE --predictions PATH`\n"
      "checks such a file first (see `hoi-eval validate --help`).\n"
      "Writes OUT/samples/<sample>.json, OUT/samples.json, OUT/samples.csv, OUT/summary.json\n"
      "(per method, per category and per interaction verb: count, mean and median of every metric\n"
      "with seeded bootstrap 95 % intervals; coverage; paired comparisons), OUT/report.md and\n"
      "OUT/report.html (leaderboard, paper Table 1 / Table 2 form, IoUs, medians, intervals,\n"
      "comparisons, per category and verb; the HTML with SVG error CDFs, per-category bars and\n"
      "Co² against translation) and OUT/errors.svg; records the run and every value in the store.\n"
      "A run of the same configuration (whatever --jobs) whose process died is taken over and\n"
      "completed instead of a new one begun; interrupted runs of the store are warned about and\n"
      "listed in summary.json (interrupted_runs). A process of this host is gone when its PID is;\n"
      "one of another host when its heartbeat (written while it runs) is older than\n"
      "$HOI_RUN_STALE_SECONDS (default 600).\n"
      "Metrics that cannot be computed for a sample are listed and the batch goes on.\n"
      "Exit status: 0 all computed, 2 some not computed, 3 a --fail-if gate or the --baseline\n"
      "comparison failed, 4 a method's coverage is below --require-coverage, 1 fatal error.\n"
      "Definitions: docs/metrics.md."};
  Args args;
  app.add_option("store", args.store, "annotation store (.hoidb file or postgresql:// URL)")->required();
  auto* methods_opt = app.add_option("--methods", args.methods,
                                     "comma-separated stages to evaluate, with their kept humans and contacts (with "
                                     "--predictions: only when given)")
                          ->capture_default_str();
  app.add_option("--reference", args.reference, "reference stage")->capture_default_str();
  app.add_option("--out", args.out, "output folder")->required();
  app.add_option("--jobs", args.jobs, "samples evaluated in parallel (<= 0: all cores)")->capture_default_str();
  app.add_option("--mesh-version", args.mesh_version,
                 "evaluate each method's latest pose of this object mesh version (0: the latest pose of any "
                 "version; the reference is always its stage's latest pose)")
      ->capture_default_str();
  app.add_option("--predictions", args.predictions,
                 "evaluate another method's predictions: a .json or .jsonl file of poses (and contact parts) or a "
                 "folder <category>/<sample>/object_mesh.obj|.ply of posed meshes");
  app.add_option("--method", args.method, "name of the predictions' method (default: the file or folder name)");
  AddPredictionOptions(app, args);
  app.add_option("--smplx-model", args.smplx_model,
                 "SMPL-X .npz for human predictions (\"smplx\" entries: MPJPE, MPVPE, PA-, human IoU); default "
                 "$HOI_SMPLX_MODEL, else hoikit's mannequin");
  app.add_option("--contact-vertex-threshold-cm", args.contact_vertex_threshold_cm,
                 "per-vertex contact predictions: a human vertex within this distance of the reference-posed object "
                 "(or inside it) is in contact (precision/recall/F1 and DECO's geodesic error, docs/metrics.md §8)")
      ->capture_default_str();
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
  app.add_option("--human-samples", args.human_samples, "surface samples on the human (collision)")
      ->capture_default_str();
  app.add_option("--seed", args.seed, "sampling seed (object: seed, human: seed + 1)")->capture_default_str();
  app.add_option("--symmetry", args.symmetry,
                 "JSON of object symmetries per category or sample ({\"axis\": [x,y,z]} continuous, with \"order\": n "
                 "n-fold, or {\"rotations\": [...]}; canonical frame, about the vertex centroid): rotation errors and "
                 "MSSD/MSPD respect them (docs/metrics.md §2b)");
  app.add_option("--bootstrap", args.bootstrap, "bootstrap resamples for the 95 % intervals (0: none)")
      ->capture_default_str();
  app.add_option("--bootstrap-seed", args.bootstrap_seed, "seed of the bootstrap")->capture_default_str();
  app.add_flag("--bootstrap-groups", args.bootstrap_groups,
               "also bootstrap intervals for every per-category and per-verb mean and median");
  app.add_option("--compare", args.compare,
                 "A,B: paired per-sample differences of two evaluated methods, wins/losses/ties and the Wilcoxon "
                 "signed-rank p-value (repeatable)");
  app.add_option("--require-coverage", args.require_coverage,
                 "fail (exit 4) when a method has a pose for less than this fraction of the samples, e.g. 0.98");
  app.add_option("--fail-if", args.fail_if,
                 "fail (exit 3) when the expression holds, e.g. 'co2.mean > 0.2' or 'optimized.translation_cm.median "
                 ">= 5 or coverage < 0.98' (docs/metrics.md §13; repeatable)");
  app.add_option("--baseline", args.baseline,
                 "an earlier summary.json: fail (exit 3) when a method's mean got worse than it by more than "
                 "--tolerance");
  app.add_option("--tolerance", args.tolerance, "relative tolerance of --baseline (0.05: 5 % of the baseline mean)")
      ->capture_default_str();
  app.set_version_flag("--version", hoi::VersionText("hoi-eval"));
  CLI11_PARSE(app, argc, argv);
  InitLogging(args.log_level);
  args.methods_given = methods_opt->count() > 0;
  if (!args.predictions.empty() && args.method.empty()) {
    const fs::path p = fs::path(args.predictions).lexically_normal();
    args.method = (p.has_filename() ? p : p.parent_path()).stem().string();
  }
  try {
    return Run(args);
  } catch (const std::exception& e) {
    std::cerr << "hoi-eval: error: " << e.what() << "\n";
    return 1;
  }
}
