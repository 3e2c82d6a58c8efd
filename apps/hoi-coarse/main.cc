// hoi-coarse: depth-based coarse object placement (Open3DHOI Algorithm 1, docs/coarse.md)
// for samples of an annotation store; writes the `coarse` stage with a run.
#include <CLI/CLI.hpp>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/coarse/coarse_align.h"
#include "hoi/core/error.h"
#include "hoi/core/ids.h"
#include "hoi/core/log.h"
#include "hoi/core/progress.h"
#include "hoi/core/thread_pool.h"
#include "hoi/core/version.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"

namespace {

constexpr const char* kInputStage = hoi::store::kStageInput;

struct Job {
  std::string name;
  hoi::coarse::CoarseInput input;
  hoi::geometry::Sim3 start_pose;  // object_from_canonical of the input
  std::string start_stage;
  int mesh_version = 1;  // the sample's latest object mesh version, which is placed
  bool write_input_stage = false;
  hoi::mesh::TriangleMesh canonical;
  Eigen::Vector3d cam_trans;
  std::optional<hoi::coarse::CoarseResult> result;
  std::string error;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hoi-coarse: places each sample's object next to the human from the depth map (Open3DHOI Algorithm 1, "
      "as resolved in docs/coarse.md) and appends the result as a pose of stage --stage (default coarse), "
      "authored by a new run. The start pose is the sample's `input` stage when present, else its oldest "
      "`coarse` pose (the imported one); when the sample has no `input` stage, that start pose is also "
      "recorded as `input` so evaluations can compare before and after. Only the sample's latest object mesh "
      "version is placed (start poses and the written pose are of that version); --stale processes only samples "
      "whose latest version has no pose of --stage yet (new reconstructions from `hoi-store import-object`)."};
  std::string store_path, stage = hoi::store::kStageCoarse, from, human_points = "visible", object_scale = "depth",
                          statistic = "mean_pairwise", mesh_out, log_level = "info";
  std::vector<std::string> samples;
  int jobs = 0;
  bool stale = false;
  double depth_unit = 0.001, object_depth_band = 1.0;
  app.add_option("store", store_path, "annotation store (.hoidb file or postgresql:// URL)")
      ->required()
      ->check(hoi::store::StoreLocationError);
  app.add_option("samples", samples, "sample names <category>/<sample_id> (default: all with depth.png)");
  app.add_flag(
      "--stale", stale,
      "only samples whose latest object mesh version has no pose of --stage (of the given samples, or of all)");
  app.add_option("--jobs", jobs, "samples processed in parallel (0 = all cores)");
  app.add_option("--stage", stage, "stage to write");
  app.add_option("--from", from, "stage of the start pose (default: input, else the oldest coarse pose)");
  app.add_option("--human-points", human_points, "visible (z-buffer) or front_half (the paper's nearer half)")
      ->check(CLI::IsMember({"visible", "front_half"}));
  app.add_option("--object-scale", object_scale,
                 "depth: estimate the object size from its depth points (default); keep: keep the input size")
      ->check(CLI::IsMember({"keep", "depth"}));
  app.add_option("--statistic", statistic, "spread statistic for the depth scale: mean_pairwise or rms")
      ->check(CLI::IsMember({"mean_pairwise", "rms"}));
  app.add_option("--object-depth-band", object_depth_band,
                 "drop object depth points farther from their median depth than this factor x the start object's "
                 "bounding-box diagonal: mask pixels on the background, flying depth pixels (default 1; 0 keeps all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--depth-unit", depth_unit, "metres per unit of depth.png (default 0.001)");
  app.add_option("--mesh-out", mesh_out, "also write <dir>/<category>/<sample_id>/obj_coarse.obj (body frame)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  app.set_version_flag("--version", hoi::VersionText("hoi-coarse"));
  CLI11_PARSE(app, argc, argv);

  try {
    hoi::InitLogging(log_level);
    hoi::coarse::CoarseOptions options;
    options.human_points = hoi::coarse::ParseHumanPoints(human_points);
    options.object_scale = hoi::coarse::ParseObjectScale(object_scale);
    options.statistic = hoi::coarse::ParseScaleStatistic(statistic);
    options.object_depth_band = object_depth_band;

    auto store = hoi::store::AnnotationStore::Open(store_path);
    if (samples.empty() || stale) {
      hoi::store::SampleFilter filter;
      if (stale) filter.stage_absent_for_latest_mesh = stage;
      const std::set<std::string> given(samples.begin(), samples.end());
      for (const auto& name : given) store.GetSample(name);  // an unknown name is an error
      samples.clear();
      for (const auto& s : store.ListSamples(filter)) {
        if (given.empty() || given.count(s.name)) samples.push_back(s.name);
      }
      if (samples.empty()) {
        spdlog::info("hoi-coarse: no sample to place{}", stale ? " (none stale)" : "");
        return 0;
      }
    }
    // Read everything first (the store is not shared across threads).
    std::vector<Job> work;
    int failures = 0;
    for (const auto& name : samples) {
      Job job;
      job.name = name;
      try {
        const hoi::store::SampleAssets a = store.GetAssets(name);
        HOI_CHECK(!a.depth.empty(), "{}: no depth.png", name);
        HOI_CHECK(!a.human_mesh.empty(), "{}: no h_mesh.obj", name);
        std::optional<hoi::store::ObjectPose> start;
        const int v = job.mesh_version = hoi::store::LatestMeshVersion(store, name);
        if (!from.empty()) {
          start = store.LatestPose(name, from, v);
          job.start_stage = from;
        } else if ((start = store.LatestPose(name, kInputStage, v))) {
          job.start_stage = kInputStage;
        } else {
          const auto history = store.PoseHistory(name, hoi::store::kStageCoarse, v);
          if (!history.empty()) start = history.front();
          job.start_stage = hoi::store::kStageCoarse;
          job.write_input_stage = true;
        }
        HOI_CHECK(start.has_value(), "{}: no start pose (stage {}) of object mesh version {}", name, job.start_stage,
                  v);
        job.start_pose = start->object_from_canonical;
        job.input.camera = hoi::camera::CameraFromJson(a.camera);
        job.cam_trans = hoi::body::CamTranslation(a.smplx_params, name + " smplx parameters");
        const hoi::geometry::Sim3 world_from_body{Eigen::Matrix3d::Identity(), job.cam_trans, 1.0};
        job.input.human = hoi::mesh::ReadMesh(store.Resolve(a.human_mesh)).Transformed(world_from_body);
        job.canonical = hoi::store::LoadObjectMesh(store, name, v);
        job.input.object = job.canonical.Transformed(world_from_body * job.start_pose);
        job.input.depth = hoi::image::ReadDepth(store.Resolve(a.depth), {depth_unit});
        hoi::image::CheckSameSize(job.input.depth, a.image_width, a.image_height, store.Resolve(a.depth).string());
        job.input.person_mask = hoi::store::RequireCurrentMask(store, name, a, "person");
        job.input.object_mask = hoi::store::RequireCurrentMask(store, name, a, "object");
      } catch (const hoi::Error& e) {
        job.error = e.what();
      }
      work.push_back(std::move(job));
    }

    hoi::ThreadPool pool(hoi::ResolveThreadCount(jobs));
    auto progress = hoi::StderrProgress("hoi-coarse");
    std::mutex mutex;
    size_t done = 0;
    pool.ParallelFor(0, work.size(), [&](size_t i) {
      Job& job = work[i];
      if (job.error.empty()) {
        try {
          job.result = hoi::coarse::CoarseAlign(job.input, options);
        } catch (const hoi::Error& e) {
          job.error = e.what();
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      progress(++done, work.size(), job.name);
    });

    const nlohmann::json config = {{"stage", stage},
                                   {"from", from.empty() ? "input|oldest coarse" : from},
                                   {"human_points", human_points},
                                   {"object_scale", object_scale},
                                   {"statistic", statistic},
                                   {"object_depth_band", object_depth_band},
                                   {"depth_metres_per_unit", depth_unit},
                                   {"samples", samples.size()}};
    const std::string run_id = store.BeginRun("hoi-coarse", config, hoi::Version());
    const hoi::store::Author author = hoi::store::Author::Run(run_id);
    for (const Job& job : work) {
      if (!job.result) {
        ++failures;
        std::cerr << "hoi-coarse: " << job.name << ": " << job.error << "\n";
        continue;
      }
      const hoi::geometry::Sim3 body_from_world{Eigen::Matrix3d::Identity(), -job.cam_trans, 1.0};
      const hoi::geometry::Sim3 world_from_body{Eigen::Matrix3d::Identity(), job.cam_trans, 1.0};
      // Pose of the canonical mesh: body ← world ← delta ← world ← body ← start pose.
      const hoi::geometry::Sim3 pose = body_from_world * job.result->object_delta * world_from_body * job.start_pose;
      store.WriteTransaction([&] {
        if (job.write_input_stage) store.AddPose(job.name, kInputStage, job.start_pose, author, job.mesh_version);
        store.AddPose(job.name, stage, pose, author, job.mesh_version);
        store.AddMetric(run_id, job.name, stage, "depth_scale", job.result->depth_scale);
        store.AddMetric(run_id, job.name, stage, "human_pairs", job.result->human_pairs);
        store.AddMetric(run_id, job.name, stage, "object_points", job.result->object_points);
        store.AddMetric(run_id, job.name, stage, "object_outliers", job.result->object_outliers);
        store.AddMetric(run_id, job.name, stage, "human_residual_m", job.result->human_residual_m);
        store.AddMetric(run_id, job.name, stage, "object_scale", job.result->object_scale);
      });
      if (!mesh_out.empty())
        hoi::mesh::WriteMesh(std::filesystem::path(mesh_out) / job.name / "obj_coarse.obj",
                             job.canonical.Transformed(pose));
      std::cout << job.name << "\tdepth_scale " << job.result->depth_scale << "\tpairs " << job.result->human_pairs
                << "\tshift_cm "
                << 100.0 *
                       (pose * job.canonical.VertexCentroid() - job.start_pose * job.canonical.VertexCentroid()).norm()
                << "\n";
    }
    store.FinishRun(run_id, failures == 0 ? "ok" : (failures == static_cast<int>(work.size()) ? "failed" : "partial"));
    spdlog::info("hoi-coarse: run {}: {} placed, {} failed", run_id, work.size() - failures, failures);
    return failures == 0 ? 0 : (failures == static_cast<int>(work.size()) ? 1 : 3);
  } catch (const std::exception& e) {
    std::cerr << "hoi-coarse: error: " << e.what() << "\n";
    return 1;
  }
}
