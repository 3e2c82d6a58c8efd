// One whole sample of the HOI-Gaussian optimizer (default config: 256 px, 100 + 60 iterations,
// three renders per iteration, all losses) on the Open3DHOI sheep test sample, from the coarse
// pose. Skips (with a message) when ../shared/testdata is absent.
//
// BM_WholeSampleSheep: no part map, so the contact region is the predicted one (the path of
// data without annotated contacts). BM_SheepContactSource/<0 predicted, 1 annotated, 2 both,
// 3 annotated with the unit scenes' strong setting, 4 predicted and 5 annotated with the
// depth-aware contact initialisation (hoi_loss.contact.depth_init, the defaults: gated), 6 and 7
// the same without its evidence gate>:
// the same sample with a contact annotation made from the photo — the man's LEFT palm and
// fingers cup the sheep's chin (the one unambiguous contact: his right hand holds the bucket;
// his left knee is beside the sheep's chest but whether they touch cannot be seen) — so the
// three sources can be compared in one run (time ratios) and by their error along the viewing
// ray and across it against the annotated pose obj_annot1.obj (counters ray_cm / image_cm,
// start values ray0_cm / image0_cm). The sheep's SMPL-X model (licensed) is not here, so its
// part map is transferred from the procedural mannequin posed with the sample's body and hand
// pose (zero shape): each sheep vertex takes the part of the nearest posed-mannequin vertex
// (counter transfer_mean_cm = mean distance of those pairs).
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "hoi/body/mannequin.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"
#include "hoi/splat/hoi_optimizer.h"

namespace {

namespace fs = std::filesystem;

fs::path SheepDir() { return fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep"; }

struct Sheep {
  hoi::splat::OptimizerInput input;
  hoi::mesh::TriangleMesh annotated;  // obj_annot1.obj in the working frame
};

Sheep LoadSheep() {
  const fs::path dir = SheepDir();
  Sheep s;
  hoi::splat::OptimizerInput& in = s.input;
  in.image = hoi::image::ReadRgb(dir / "image.jpg");
  in.human_mask = hoi::image::ReadMask(dir / "person_mask.png", in.image.cols, in.image.rows);
  in.object_mask = hoi::image::ReadMask(dir / "object_mask.png", in.image.cols, in.image.rows);
  in.camera = hoi::camera::CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json", in.image.cols,
                                                 in.image.rows);
  const auto params = hoi::ReadJsonFile(dir / "smplx_parameters.json");
  const hoi::geometry::Sim3 world_from_body{Eigen::Matrix3d::Identity(), hoi::body::CamTranslation(params), 1.0};
  in.human = hoi::mesh::ReadMesh(dir / "h_mesh.obj").Transformed(world_from_body);
  in.object = hoi::mesh::ReadMesh(dir / "obj_pcd_h_align.obj").Transformed(world_from_body);
  s.annotated = hoi::mesh::ReadMesh(dir / "obj_annot1.obj").Transformed(world_from_body);
  return s;
}

// The mannequin's part map carried over to the sheep's mesh (see the file comment).
hoi::body::PartMap SheepPartMap(double* mean_distance_m) {
  const hoi::ScopedTempDir tmp("hoi_bench_mannequin");
  hoi::body::WriteMannequinModel(tmp.path() / "mannequin.npz");
  const hoi::body::SmplxModel model = hoi::body::SmplxModel::Load(tmp.path() / "mannequin.npz");
  const hoi::body::PartMap source = hoi::body::BuildPartMap(model);
  hoi::body::SmplxParams p = hoi::body::ParamsFromJson(hoi::ReadJsonFile(SheepDir() / "smplx_parameters.json"));
  p.betas.setZero();
  p.expression.setZero();
  const hoi::mesh::TriangleMesh posed = model.PosedMesh(p);
  const hoi::mesh::TriangleMesh sheep = hoi::mesh::ReadMesh(SheepDir() / "h_mesh.obj");
  const hoi::geometry::KdTree tree(posed.vertices);
  Eigen::VectorXi idx;
  Eigen::VectorXd dist;
  tree.NearestAll(sheep.vertices, &idx, &dist);
  hoi::body::PartMap map;
  map.version = "transfer:" + source.version;
  map.part_of_vertex.resize(sheep.NumVertices());
  for (int i = 0; i < sheep.NumVertices(); ++i) map.part_of_vertex(i) = source.part_of_vertex(idx(i));
  *mean_distance_m = dist.mean();
  return map;
}

// Object-centroid error along the ray through the annotated centroid and across it, cm.
hoi::metrics::RayTranslationErrors RayErrors(const Sheep& s, const hoi::mesh::TriangleMesh& object) {
  const hoi::camera::PinholeCamera& cam = s.input.camera;
  const Eigen::Vector3d eye = -cam.cam_from_world_rotation.transpose() * cam.cam_from_world_translation;
  return hoi::metrics::SplitTranslationAlongRay(object.VertexCentroid(), s.annotated.VertexCentroid(), eye);
}

void Run(benchmark::State& state, const Sheep& s, nlohmann::json config) {
  config["threads"] = 2;
  double seconds = 0;
  hoi::splat::OptimizerResult r;
  for (auto _ : state) {
    r = hoi::splat::OptimizeHoi(s.input, config);
    seconds = r.seconds;
    benchmark::DoNotOptimize(r.delta.translation.data());
  }
  const auto before = RayErrors(s, s.input.object), after = RayErrors(s, s.input.object.Transformed(r.delta));
  const double iou0 = hoi::metrics::ComputeProjectionIoU(s.input.camera, s.input.human, s.input.object,
                                                         s.input.human_mask, s.input.object_mask, 2)
                          .object;
  const double iou1 =
      hoi::metrics::ComputeProjectionIoU(s.input.camera, s.input.human, s.input.object.Transformed(r.delta),
                                         s.input.human_mask, s.input.object_mask, 2)
          .object;
  state.counters["iou0"] = iou0;
  state.counters["iou"] = iou1;
  state.counters["transl0_cm"] = std::hypot(before.along_ray_cm, before.across_ray_cm);
  state.counters["transl_cm"] = std::hypot(after.along_ray_cm, after.across_ray_cm);
  state.counters["depth_init_cm"] = 100.0 * r.depth_init_m;  // applied (0 when the gate kept the depth)
  state.counters["proposed_cm"] = 100.0 * r.depth_init_move.dz_m;
  state.counters["gap_cm"] = 100.0 * r.depth_init_move.gap_m;
  state.counters["optimizer_s"] = seconds;
  state.counters["ray0_cm"] = before.along_ray_cm;
  state.counters["image0_cm"] = before.across_ray_cm;
  state.counters["ray_cm"] = after.along_ray_cm;
  state.counters["image_cm"] = after.across_ray_cm;
  state.counters["region_vertices"] = r.contact_region_vertices;
  state.SetLabel(r.contact_source);
}

void BM_WholeSampleSheep(benchmark::State& state) {
  if (!fs::exists(SheepDir() / "image.jpg")) {
    state.SkipWithError("no ../shared/testdata/open3dhoi/sheep");
    return;
  }
  nlohmann::json config = hoi::splat::DefaultOptimizerConfig();
  const Sheep s = LoadSheep();
  Run(state, s, config);
}

void BM_SheepContactSource(benchmark::State& state) {
  if (!fs::exists(SheepDir() / "image.jpg")) {
    state.SkipWithError("no ../shared/testdata/open3dhoi/sheep");
    return;
  }
  Sheep s = LoadSheep();
  double transfer_m = 0;
  const hoi::body::PartMap map = SheepPartMap(&transfer_m);
  s.input.part_map = &map;
  s.input.annotated_contact_parts = {hoi::body::PartId("left_palm"), hoi::body::PartId("left_fingers")};
  nlohmann::json config = hoi::splat::DefaultOptimizerConfig();
  const char* sources[] = {"predicted", "annotated", "both",      "annotated",
                           "predicted", "annotated", "predicted", "annotated"};
  config["hoi_loss"]["contact"]["source"] = sources[state.range(0)];
  if (state.range(0) == 3) {  // the strong setting of the unit scenes (docs/optimizer.md 7)
    nlohmann::json& a = config["hoi_loss"]["contact"]["annotated"];
    a["weight"] = 0.03;
    a["closest_fraction"] = 0.25;
    a["separate_ray_step"] = true;
  }
  // 4, 5: predicted / annotated with the depth-aware contact initialisation from the annotation
  // (the defaults: with its evidence gate); 6, 7: the same without the gate (every move applied).
  config["hoi_loss"]["contact"]["depth_init"]["enabled"] = state.range(0) >= 4;
  if (state.range(0) >= 6) {
    config["hoi_loss"]["contact"]["depth_init"]["min_gap_m"] = 0.0;
    config["hoi_loss"]["contact"]["depth_init"]["min_closing"] = 0.0;
  }
  Run(state, s, config);
  state.counters["transfer_mean_cm"] = 100.0 * transfer_m;
}

// The depth-aware contact initialisation alone (ContactDepthOffset, default grid: ±0.6 m in
// 5 mm steps) on the sheep: the annotated left palm and fingers against 4,000 surface samples
// of the coarse sheep — its cost against a whole sample (BM_WholeSampleSheep).
void BM_ContactDepthOffsetSheep(benchmark::State& state) {
  if (!fs::exists(SheepDir() / "image.jpg")) {
    state.SkipWithError("no ../shared/testdata/open3dhoi/sheep");
    return;
  }
  const Sheep s = LoadSheep();
  double transfer_m = 0;
  const hoi::body::PartMap map = SheepPartMap(&transfer_m);
  const std::vector<std::vector<int>> by_part = map.VerticesOfParts();
  const std::vector<std::vector<int>> parts = {by_part[hoi::body::PartId("left_palm")],
                                               by_part[hoi::body::PartId("left_fingers")]};
  const hoi::geometry::Points object = hoi::mesh::SampleSurface(s.input.object, 4000, 1).points;
  const hoi::camera::PinholeCamera& cam = s.input.camera;
  const Eigen::Vector3d eye = -cam.cam_from_world_rotation.transpose() * cam.cam_from_world_translation;
  const Eigen::Vector3d ray = (s.input.object.VertexCentroid() - eye).normalized();
  hoi::splat::ContactDepthMove move;
  for (auto _ : state) {
    move = hoi::splat::ContactDepthOffset(s.input.human.vertices, parts, object, ray, 0.6, 0.005, 0.005);
    benchmark::DoNotOptimize(move);
  }
  state.counters["depth_init_cm"] = 100.0 * move.dz_m;
  state.counters["gap_cm"] = 100.0 * move.gap_m;
  state.counters["gap_after_cm"] = 100.0 * move.gap_after_m;
  state.counters["part_vertices"] = static_cast<double>(parts[0].size() + parts[1].size());
}

}  // namespace

BENCHMARK(BM_ContactDepthOffsetSheep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WholeSampleSheep)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_SheepContactSource)->DenseRange(0, 7)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
