// hoi-optimize: the HOI-Gaussian optimizer (libs/splat) over samples of an annotation store.
// Writes the `optimized` stage (authored by a run that records the full config), and per
// sample under --out: renders, a losses CSV, the predicted contact parts and the posed mesh.
#include <CLI/CLI.hpp>
#include <atomic>
#include <fstream>
#include <iostream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <utility>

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
#include "hoi/splat/body_pose_correction.h"
#include "hoi/splat/hoi_optimizer.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/part_maps.h"
#include "hoi/store/runs.h"
#include "hoi/store/sample_masks.h"

namespace {

using nlohmann::json;

std::string LossesCsv(const std::vector<hoi::splat::IterationLosses>& losses) {
  std::vector<std::string> keys;
  for (const auto& l : losses)
    for (const auto& [k, v] : l.terms)
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  std::ostringstream out;
  out << "iteration,stage";
  for (const auto& k : keys) out << "," << k;
  out << "\n";
  for (const auto& l : losses) {
    out << l.iteration << "," << l.stage;
    for (const auto& k : keys) {
      const auto it = l.terms.find(k);
      out << ",";
      if (it != l.terms.end()) out << fmt::format("{:.9g}", it->second);
    }
    out << "\n";
  }
  return out.str();
}

// True when the sample already has a pose of `stage` written by `run_id`.
bool DoneByRun(const hoi::store::AnnotationStore& store, const std::string& name, const std::string& stage,
               const std::string& run_id) {
  for (const auto& p : store.PoseHistory(name, stage))
    if (p.author.run_id == run_id) return true;
  return false;
}

// The annotated contact row a sample had (null when none): its parts by name, author and
// whether the optimizer could use it (a part map matching the human mesh).
json AnnotatedContactJson(const std::optional<hoi::store::ContactParts>& c, bool usable) {
  if (!c) return nullptr;
  json names = json::array();
  for (const int p : c->part_ids) names.push_back(hoi::body::PartNames().at(p));
  return {{"id", c->id},
          {"parts", names},
          {"part_ids", c->part_ids},
          {"annotator", c->author.annotator},
          {"created_at", c->created_at},
          {"part_map_version", c->part_map_version},
          {"usable", usable}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hoi-optimize: runs the HOI-Gaussian optimizer (Open3DHOI §4, DESIGN.md) on samples of an annotation "
      "store. Each sample starts from its latest pose of --from-stage; the result is appended as a pose of "
      "--stage (default optimized) authored by a run recording the full configuration. Per sample, --out gets "
      "<category>/<sample_id>/{render_initial,render_final,render_side_initial,render_side_final}.png, "
      "losses.csv, contact_parts.json, object_optimized.obj (body frame) and result.json. With --smplx-model (or "
      "$HOI_SMPLX_MODEL) the human is posed from that SMPL-X .npz and the sample's smplx parameters instead of "
      "h_mesh.obj, per-joint body-pose corrections are learned (learn.body_pose, learning_rates.body_pose, "
      "hoi_loss.pose_prior.weight), and each sample also gets body_pose.json (corrected parameters in the "
      "dataset's key layout and the corrections) and human_optimized.obj (body frame). Resumable: a run "
      "with the same configuration is continued and samples it already finished are skipped. Contact region "
      "(hoi_loss.contact.source): predicted (default) is the paper's Gaussian region; auto uses the sample's latest "
      "contact parts marked by an annotator "
      "(never the parts a run wrote) when it has them and a part map matches the human mesh, else the "
      "predicted Gaussian region; annotated and both require them (the sample fails otherwise), predicted "
      "ignores them. With annotated parts (whatever the source) the object first moves along the viewing ray "
      "until they touch it, when they are more than hoi_loss.contact.depth_init.min_gap_m from it and the "
      "move closes the gap by at least min_closing of its length (depth_init; docs/optimizer.md). "
      "result.json records the source used, that move and the run's summary (per stage the iterations run, the "
      "first and last iteration's loss terms and seconds; why it stopped). Runs headless."};
  std::string store_path, out_dir, preset = "full", config_file, from_stage = hoi::store::kStageCoarse,
                                   stage = hoi::store::kStageOptimized, shard = "0/1", part_map_path, model_path,
                                   smplx_model_path, log_level = "info";
  std::vector<std::string> samples, settings;
  int jobs = 1;
  bool print_config = false, fresh = false;
  app.add_option("store", store_path, "annotation store (.hoidb file or postgresql:// URL)")
      ->required()
      ->check(hoi::store::StoreLocationError);
  app.add_option("--sample", samples, "sample name(s) <category>/<sample_id> (default: all with a --from-stage pose)");
  app.add_option("--from-stage", from_stage, "stage of the start pose (default coarse)");
  app.add_option("--stage", stage, "stage to write (default optimized)");
  app.add_option("--preset", preset, "gs-only, gs+depth, gs+colli, gs+depth+colli, full (default), silhouette");
  app.add_option("--config", config_file, "JSON file merged over the defaults and the preset");
  app.add_option("--set", settings, "override one value, e.g. --set iterations.stage2=80 (repeatable)");
  app.add_option("--jobs", jobs, "samples optimised in parallel (default 1; each uses cores/jobs threads)");
  app.add_option("--shard", shard, "i/N: process only samples whose index modulo N is i (default 0/1)");
  app.add_option("--part-map", part_map_path, "34-part map JSON (hoikit-partmap/1) for the contact parts");
  app.add_option("--model", model_path,
                 "SMPL-X .npz whose part map to use (else $HOI_SMPLX_MODEL, if set): derived once and kept in the "
                 "store by the model's hash");
  app.add_option("--smplx-model", smplx_model_path,
                 "SMPL-X .npz (else $HOI_SMPLX_MODEL, if set): pose the human from it and the sample's smplx "
                 "parameters and learn body-pose corrections (writes body_pose.json, human_optimized.obj); "
                 "also the part map's source when neither --part-map nor --model is given");
  app.add_option("--out", out_dir, "output folder")->required();
  app.add_flag("--fresh", fresh,
               "start a new run even when one with the same configuration exists (else that run is continued, "
               "whatever --jobs and threads it ran with: "
               "samples it already did are skipped, an interrupted run is taken over, and processes started with "
               "the same configuration claim samples one by one, so each sample is optimized once; a process of "
               "another host counts as gone when its heartbeat is older than $HOI_RUN_STALE_SECONDS, default 600)");
  app.add_flag("--print-config", print_config, "print the effective configuration and exit");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  app.set_version_flag("--version", hoi::VersionText("hoi-optimize"));
  CLI11_PARSE(app, argc, argv);

  try {
    hoi::InitLogging(log_level);
    json config = hoi::splat::DefaultOptimizerConfig();
    hoi::splat::MergeConfig(config, hoi::splat::OptimizerPreset(preset), "preset " + preset);
    if (!config_file.empty()) hoi::splat::MergeConfig(config, hoi::ReadJsonFile(config_file), config_file);
    for (const auto& s : settings) hoi::splat::ApplyConfigSetting(config, s);
    if (print_config) {
      std::cout << config.dump(2) << "\n";
      return 0;
    }
    int shard_i = 0, shard_n = 1;
    {
      const auto slash = shard.find('/');
      HOI_CHECK(slash != std::string::npos, "--shard '{}': expected i/N", shard);
      try {
        shard_i = std::stoi(shard.substr(0, slash));
        shard_n = std::stoi(shard.substr(slash + 1));
      } catch (const std::exception&) {
        HOI_THROW("--shard '{}': expected i/N with integers", shard);
      }
      HOI_CHECK(shard_n >= 1 && shard_i >= 0 && shard_i < shard_n, "--shard '{}': need 0 <= i < N", shard);
    }
    HOI_CHECK(jobs >= 1, "--jobs must be >= 1");
    // Execution settings: how fast the work goes, not what it is (kept out of the run's identity).
    const int threads = config["threads"].get<int>() == 0 ? std::max(1, hoi::ResolveThreadCount(0) / jobs)
                                                          : config["threads"].get<int>();

    // SMPL-X model for the human (optional): --smplx-model, else $HOI_SMPLX_MODEL.
    std::optional<hoi::body::SmplxModel> smplx_model;
    if (!smplx_model_path.empty() || std::getenv("HOI_SMPLX_MODEL"))
      smplx_model = hoi::body::SmplxModel::Load(hoi::body::ResolveModelPath(smplx_model_path));
    auto store = hoi::store::AnnotationStore::Open(store_path);
    // Part map (optional): a model's is the one kept in the store (derived and kept there once).
    std::optional<hoi::body::PartMap> part_map;
    const auto model_map = [&](const hoi::body::SmplxModel& model) {
      hoi::store::ModelPartMap m =
          hoi::store::PartMapOfModel(store, model, hoi::store::FolderCacheOfPartMaps(store_path));
      spdlog::info("hoi-optimize: part map of {} {}", model.SourcePath().string(),
                   m.source == hoi::store::ModelPartMap::Source::kStore ? "from the store"
                   : m.kept                                             ? "derived and kept in the store"
                                                                        : "derived (not kept: " + m.problem + ")");
      return std::move(m.map);
    };
    if (!part_map_path.empty()) {
      part_map = hoi::body::ReadPartMap(part_map_path);
    } else if (model_path.empty() && smplx_model) {
      part_map = model_map(*smplx_model);
    } else if (!model_path.empty() || std::getenv("HOI_SMPLX_MODEL")) {
      part_map = model_map(hoi::body::SmplxModel::Load(hoi::body::ResolveModelPath(model_path)));
    } else {
      spdlog::warn("hoi-optimize: no --part-map or --model: contact parts are not predicted");
    }
    if (samples.empty()) {
      hoi::store::SampleFilter f;
      f.stage_present = from_stage;
      for (const auto& s : store.ListSamples(f)) samples.push_back(s.name);
    }
    std::vector<std::string> mine;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (static_cast<int>(i % shard_n) == shard_i) mine.push_back(samples[i]);

    // The run: same tool + configuration (+ stages, preset) continues an unfinished or finished
    // run, whatever --jobs and threads it ran with (store::RunIdentity drops "execution").
    json identity_config = config;
    identity_config.erase("threads");
    json run_config = {{"optimizer", identity_config},
                       {"preset", preset},
                       {"from_stage", from_stage},
                       {"stage", stage},
                       {"part_map", part_map ? part_map->version : ""},
                       {"execution", {{"jobs", jobs}, {"threads", threads}}}};
    config["threads"] = threads;
    if (smplx_model) run_config["smplx_model"] = smplx_model->Fingerprint();  // absent: the h_mesh.obj path
    // Found and created in one transaction, so processes started at once share one run; an
    // interrupted run (its process died) is taken over. Samples are claimed one by one below.
    const hoi::store::RunStart run =
        fresh ? hoi::store::RunStart{store.BeginRun("hoi-optimize", run_config, hoi::Version())}
              : hoi::store::ContinueRun(store, "hoi-optimize", run_config, hoi::Version());
    const std::string& run_id = run.id;
    spdlog::info("hoi-optimize: {}run {}", run.taken_over ? "takes over interrupted " : "", run_id);
    // Its heartbeat while it runs, so another host sees whether this process still lives.
    std::optional<hoi::store::RunHeartbeat> heartbeat(std::in_place, store, run_id);

    std::vector<std::string> todo;
    for (const auto& name : mine) {
      if (DoneByRun(store, name, stage, run_id)) {
        spdlog::info("hoi-optimize: {} already done by run {}, skipped", name, run_id);
        continue;
      }
      todo.push_back(name);
    }

    hoi::ThreadPool pool(jobs);
    auto progress = hoi::StderrProgress("hoi-optimize", true);
    std::mutex mutex;
    std::size_t done = 0;
    std::atomic<int> failures{0}, elsewhere{0};
    pool.ParallelFor(0, todo.size(), [&](std::size_t i) {
      const std::string& name = todo[i];
      try {
        // Each worker has its own store connection.
        auto st = hoi::store::AnnotationStore::Open(store_path);
        // Another process on the same run may hold or have finished this sample.
        if (!st.ClaimSampleForRun(run_id, name) || DoneByRun(st, name, stage, run_id)) {
          spdlog::info("hoi-optimize: {} is done or in progress by another process of run {}, skipped", name, run_id);
          ++elsewhere;
          std::lock_guard<std::mutex> lock(mutex);
          progress(++done, todo.size(), name);
          return;
        }
        const hoi::store::SampleAssets a = st.GetAssets(name);
        const auto start = st.LatestPose(name, from_stage);
        HOI_CHECK(start.has_value(), "{}: no pose of stage '{}'", name, from_stage);
        HOI_CHECK(!a.human_mesh.empty() && !a.object_mesh.empty(), "{}: human or object mesh missing", name);
        const Eigen::Vector3d cam_trans = hoi::body::CamTranslation(a.smplx_params, name + " smplx parameters");
        const hoi::geometry::Sim3 world_from_body{Eigen::Matrix3d::Identity(), cam_trans, 1.0};
        const hoi::mesh::TriangleMesh canonical = hoi::store::LoadObjectMesh(st, name, *start);  // its mesh version
        hoi::splat::OptimizerInput in;
        in.camera = hoi::camera::CameraFromJson(a.camera);
        in.image = hoi::image::ReadRgb(st.Resolve(a.image));
        hoi::image::CheckSameSize(in.image, a.image_width, a.image_height, st.Resolve(a.image).string());
        in.human_mask = hoi::store::RequireCurrentMask(st, name, a, "person");
        in.object_mask = hoi::store::RequireCurrentMask(st, name, a, "object");
        hoi::body::SmplxParams body_params;
        if (smplx_model) {
          body_params = hoi::body::ParamsFromJson(a.smplx_params, name + " smplx parameters");
          in.smplx_model = &*smplx_model;
          in.smplx_params = body_params;
          in.world_from_body = world_from_body;
          in.human = hoi::splat::PosedHumanMesh(*smplx_model, body_params, world_from_body);
        } else {
          in.human = hoi::mesh::ReadMesh(st.Resolve(a.human_mesh)).Transformed(world_from_body);
        }
        in.object = canonical.Transformed(world_from_body * start->object_from_canonical);
        if (part_map && part_map->part_of_vertex.size() == in.human.NumVertices()) in.part_map = &*part_map;
        // Contact region: the latest parts an ANNOTATOR marked (never the rows a run wrote,
        // such as this tool's predictions); hoi_loss.contact.source decides whether they are used.
        const std::optional<hoi::store::ContactParts> annotated = st.LatestAnnotatedContactParts(name);
        if (annotated && !annotated->part_ids.empty()) {
          if (!in.part_map) {
            spdlog::warn(
                "{}: annotated contact parts cannot be used: no part map matching the human mesh ({} "
                "vertices; give --part-map or --model)",
                name, in.human.NumVertices());
          } else {
            if (!annotated->part_map_version.empty() && annotated->part_map_version != part_map->version)
              spdlog::warn("{}: contacts were annotated with part map '{}', optimizing with '{}'", name,
                           annotated->part_map_version, part_map->version);
            in.annotated_contact_parts = annotated->part_ids;
          }
        }
        hoi::ProgressCallback iter_progress;
        if (jobs == 1) iter_progress = hoi::StderrProgress("hoi-optimize " + name);
        const hoi::splat::OptimizerResult r = hoi::splat::OptimizeHoi(in, config, iter_progress);
        const hoi::geometry::Sim3 body_from_world{Eigen::Matrix3d::Identity(), -cam_trans, 1.0};
        const hoi::geometry::Sim3 pose = body_from_world * r.delta * world_from_body * start->object_from_canonical;
        // Files first, then the store (the store marks the sample done).
        const std::filesystem::path dir = std::filesystem::path(out_dir) / name;
        std::filesystem::create_directories(dir);
        hoi::image::WriteImage(dir / "render_initial.png", r.render_initial);
        hoi::image::WriteImage(dir / "render_final.png", r.render_final);
        hoi::image::WriteImage(dir / "render_side_initial.png", r.render_side_initial);
        hoi::image::WriteImage(dir / "render_side_final.png", r.render_side_final);
        hoi::WriteFileAtomic(dir / "losses.csv", LossesCsv(r.losses));
        json parts = json::array();
        for (const int p : r.contact_parts) parts.push_back(hoi::body::PartNames()[p]);
        hoi::WriteJsonFile(dir / "contact_parts.json", {{"sample", name},
                                                        {"run_id", run_id},
                                                        {"parts", parts},
                                                        {"part_ids", r.contact_parts},
                                                        {"part_map_version", in.part_map ? part_map->version : ""},
                                                        {"contact_vertices", r.contact_vertices.size()}});
        hoi::mesh::WriteMesh(dir / "object_optimized.obj", canonical.Transformed(pose));
        if (smplx_model) {
          // The corrected body (body frame) and its parameters; the input ones when not learned.
          const hoi::body::SmplxParams corrected = r.body_params.value_or(body_params);
          hoi::mesh::WriteMesh(dir / "human_optimized.obj", smplx_model->PosedMesh(corrected));
          json correction = json::array();
          for (Eigen::Index j = 0; j < r.body_pose_correction.rows(); ++j)
            correction.push_back(
                {r.body_pose_correction(j, 0), r.body_pose_correction(j, 1), r.body_pose_correction(j, 2)});
          hoi::WriteJsonFile(dir / "body_pose.json",
                             {{"sample", name},
                              {"run_id", run_id},
                              {"model_fingerprint", smplx_model->Fingerprint()},
                              {"learned", r.body_params.has_value()},
                              {"parameters", hoi::body::ParamsToJson(corrected, cam_trans)},
                              {"initial_parameters", hoi::body::ParamsToJson(body_params, cam_trans)},
                              {"correction_axis_angle", correction},
                              {"correction_rows", "0 root_pose, 1..21 body_pose joints (radians, added)"}});
        }
        hoi::WriteJsonFile(dir / "result.json",
                           {{"sample", name},
                            {"run_id", run_id},
                            {"from_stage", from_stage},
                            {"stage", stage},
                            {"object_from_canonical", hoi::store::Sim3ToJson(pose)},
                            {"start_object_from_canonical", hoi::store::Sim3ToJson(start->object_from_canonical)},
                            {"contact_source", r.contact_source},
                            {"contact_region_vertices", r.contact_region_vertices},
                            {"depth_init_m", r.depth_init_applied ? nlohmann::json(r.depth_init_m) : nlohmann::json()},
                            {"annotated_contact", AnnotatedContactJson(annotated, !in.annotated_contact_parts.empty())},
                            {"seconds", r.seconds},
                            {"cancelled", r.cancelled},
                            {"summary", r.summary.ToJson()}});
        const hoi::store::Author author = hoi::store::Author::Run(run_id);
        st.WriteTransaction([&] {
          st.AddPose(name, stage, pose, author, start->mesh_version);
          if (in.part_map) st.SetContactParts(name, r.contact_parts, part_map->version, author);
          st.AddMetric(run_id, name, stage, "seconds", r.seconds);
          if (!r.losses.empty()) st.AddMetric(run_id, name, stage, "final_loss", r.losses.back().terms.at("total"));
        });
      } catch (const std::exception& e) {
        ++failures;
        std::lock_guard<std::mutex> lock(mutex);
        std::cerr << "hoi-optimize: " << name << ": " << e.what() << "\n";
      }
      std::lock_guard<std::mutex> lock(mutex);
      progress(++done, todo.size(), name);
    });
    const int f = failures.load();
    const int worked = static_cast<int>(todo.size()) - elsewhere.load();
    // The run is finished by the last of its processes (the others hand it over).
    heartbeat.reset();
    if (!hoi::store::FinishRunPart(store, run_id, f == 0 ? "ok" : (f == worked ? "failed" : "partial")))
      spdlog::info("hoi-optimize: run {} goes on in another process", run_id);
    spdlog::info("hoi-optimize: run {}: {} optimised, {} failed, {} skipped", run_id, worked - f, f,
                 mine.size() - worked);
    std::cout << run_id << "\n";
    return f == 0 ? 0 : (f == worked ? 1 : 3);
  } catch (const std::exception& e) {
    std::cerr << "hoi-optimize: error: " << e.what() << "\n";
    return 1;
  }
}
