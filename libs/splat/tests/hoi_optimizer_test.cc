#include "hoi/splat/hoi_optimizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/thread_pool.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/mesh/primitives.h"
#include "hoi/testing/toy_scene.h"

namespace hoi::splat {
namespace {

// The far, narrow-field toy scene (hoi/testing/toy_scene.h): a box "human" and a coloured ball
// touching it, 28 m away, f = 3150 px at 256 px width. `object` is the TRUE object pose.
using Scene = hoi::testing::ToyHoiScene;
Scene MakeScene() { return hoi::testing::FarToyScene(); }

nlohmann::json SmallConfig() {
  nlohmann::json c = DefaultOptimizerConfig();
  c["image_long_side"] = 128;
  c["init"]["object_gaussians"] = 1000;
  c["iterations"]["stage1"] = 40;
  c["iterations"]["stage2"] = 0;
  c["threads"] = 2;
  return c;
}

// The optimizer input of a scene: its photo, masks, camera and human (the object is set per test).
OptimizerInput InputFor(const Scene& s) {
  OptimizerInput in;
  in.image = s.image;
  in.human_mask = s.human_mask;
  in.object_mask = s.object_mask;
  in.camera = s.camera;
  in.human = s.human;
  return in;
}

TEST(HoiOptimizer, RecoversAnImagePlaneShiftOfTheObject) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  // Start 6 cm right and 4 cm down of the truth (≈ 4.4 and 2.9 px).
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.06, 0.04, 0), 1.0});
  int calls = 0;
  const OptimizerResult r =
      OptimizeHoi(in, SmallConfig(), [&](std::size_t, std::size_t, const std::string&) { ++calls; });
  EXPECT_EQ(calls, 40);
  ASSERT_EQ(r.losses.size(), 40u);
  const Eigen::Vector3d c0 = in.object.VertexCentroid();
  const Eigen::Vector3d c_final = r.delta * c0;
  const Eigen::Vector3d c_true = s.object.VertexCentroid();
  const double err0 = (c0 - c_true).head<2>().norm(), err1 = (c_final - c_true).head<2>().norm();
  EXPECT_LT(err1, 0.4 * err0) << "image-plane error " << err0 << " -> " << err1;
  EXPECT_LT(r.losses.back().terms.at("total"), r.losses.front().terms.at("total"));
  EXPECT_EQ(r.render_final.size(), cv::Size(128, 96));
  EXPECT_EQ(r.render_side_final.type(), CV_8UC3);
}

// Cancel is checked before every iteration: a cancel from the progress callback (as a window's
// Cancel button sets it from another thread) stops the run after that iteration, with the pose
// reached so far; a token cancelled before the start runs no iteration and moves nothing.
TEST(HoiOptimizer, CancelStopsBeforeTheNextIteration) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.06, 0.04, 0), 1.0});
  CancelToken cancel;
  int calls = 0;
  const OptimizerResult r = OptimizeHoi(
      in, SmallConfig(),
      [&](std::size_t done, std::size_t total, const std::string&) {
        ++calls;
        EXPECT_EQ(total, 40u);
        if (done == 7) cancel.Cancel();
      },
      cancel);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(calls, 7);
  EXPECT_EQ(r.losses.size(), 7u);
  EXPECT_GT((r.delta.translation).norm(), 0.0);  // seven iterations moved the object
  EXPECT_EQ(r.render_final.size(), cv::Size(128, 96));
  // The summary says so.
  EXPECT_EQ(r.summary.termination, OptimizerSummary::Termination::kCancelled);
  EXPECT_EQ(r.summary.message, "cancelled before iteration 8 of 40");
  EXPECT_EQ(r.summary.stages[0].iterations, 7);
  EXPECT_EQ(r.summary.stages[0].iterations_planned, 40);
  EXPECT_EQ(r.summary.stages[1].iterations, 0);
  EXPECT_TRUE(r.summary.stages[1].final_terms.empty());
  EXPECT_EQ(r.summary.stages[0].final_terms, r.losses.back().terms);

  CancelToken before;
  before.Cancel();
  calls = 0;
  const OptimizerResult none = OptimizeHoi(
      in, SmallConfig(), [&](std::size_t, std::size_t, const std::string&) { ++calls; }, before);
  EXPECT_TRUE(none.cancelled);
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(none.losses.empty());
  EXPECT_LT((none.delta.translation).norm(), 1e-12);
  EXPECT_LT((none.delta.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(none.delta.scale, 1.0);
  EXPECT_EQ(none.summary.stages[0].iterations, 0);
  EXPECT_EQ(none.summary.ToJson()["termination"], "cancelled");
}

// The summary of a whole run (both stages): per stage the iterations and the first and last
// iteration's terms, the Gaussians, the contact source, and times that add up.
TEST(HoiOptimizer, SummaryReportsEachStage) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.03, 0.02, 0), 1.0});
  nlohmann::json config = SmallConfig();
  config["iterations"]["stage1"] = 6;
  config["iterations"]["stage2"] = 4;
  const OptimizerResult r = OptimizeHoi(in, config);
  const OptimizerSummary& sum = r.summary;
  EXPECT_EQ(sum.termination, OptimizerSummary::Termination::kCompleted);
  EXPECT_EQ(sum.message, "all 10 iterations run");
  EXPECT_EQ(sum.stages[0].iterations, 6);
  EXPECT_EQ(sum.stages[1].iterations, 4);
  EXPECT_EQ(sum.stages[0].initial_terms, r.losses[0].terms);
  EXPECT_EQ(sum.stages[0].final_terms, r.losses[5].terms);
  EXPECT_EQ(sum.stages[1].initial_terms, r.losses[6].terms);
  EXPECT_EQ(sum.stages[1].final_terms, r.losses[9].terms);
  EXPECT_EQ(sum.stages[0].final_terms.count("collision"), 0u);  // HOI terms in stage 2 only
  EXPECT_EQ(sum.stages[1].final_terms.count("collision"), 1u);
  EXPECT_EQ(sum.num_human_gaussians, s.human.NumVertices());
  EXPECT_EQ(sum.num_object_gaussians, 1000);
  EXPECT_EQ(sum.contact_source, "predicted");
  EXPECT_EQ(sum.contact_region_vertices, r.contact_region_vertices);
  EXPECT_FALSE(sum.body_pose_corrected);
  EXPECT_GT(sum.stages[0].seconds, 0.0);
  EXPECT_GT(sum.stages[1].seconds, 0.0);
  EXPECT_LE(sum.setup_seconds + sum.stages[0].seconds + sum.stages[1].seconds, sum.total_seconds);
  EXPECT_EQ(sum.total_seconds, r.seconds);
  const nlohmann::json j = sum.ToJson();
  EXPECT_EQ(j["stages"][1]["iterations"], 4);
  EXPECT_EQ(j["stages"][0]["final_terms"]["total"].get<double>(), r.losses[5].terms.at("total"));
  EXPECT_NE(sum.BriefReport().find("stage 2: 4/4 iterations"), std::string::npos) << sum.BriefReport();
}

// The ball partly BEHIND the "human" (a dense ellipsoid, one Gaussian per vertex like the
// SMPL-X body): the object mask is the ball's visible part only.
Scene MakeOccludedScene() {
  Scene s = MakeScene();
  mesh::TriangleMesh e = mesh::MakeIcosphere(4, 1.0);
  for (int i = 0; i < e.NumVertices(); ++i)
    e.vertices.row(i) = e.vertices.row(i).cwiseProduct(Eigen::RowVector3d(0.2, 0.6, 0.15));
  s.human = e.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.25, 0, 28.0), 1.0});
  s.human.colors = mesh::Colors::Constant(s.human.NumVertices(), 3, 0.8f);
  // Ball centre (0.05, 0.1, 28.5): its left part is hidden behind the ellipsoid (x ≤ −0.05).
  s.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.15, 0.0, 0.5), 1.0});
  s.Render();
  return s;
}

// Started at the true pose, the render terms must keep the object where it is although the
// human hides part of it: the object render is compared to the visible mask only where the
// human's mask does not cover. Without that (occlusion.object = false) the centroid, area and
// mask terms pull the object off the hidden part (to +x) and shrink it.
TEST(HoiOptimizer, OccludedObjectStaysAtItsTruePose) {
  const Scene s = MakeOccludedScene();
  // A fair part of the ball is hidden: its visible mask is well below its full silhouette.
  const camera::MultiRasterBuffers alone = camera::RasterizeMany(s.camera, {&s.object});
  const int visible = cv::countNonZero(s.object_mask), full = cv::countNonZero(alone.mesh_id == 0);
  ASSERT_GT(visible, 100);
  ASSERT_LT(visible, 0.85 * full);
  OptimizerInput in = InputFor(s);
  in.object = s.object;
  const Eigen::Vector3d c_true = s.object.VertexCentroid();
  auto run = [&](bool handle_occlusion, Eigen::Vector3d* shift, double* scale) {
    nlohmann::json cfg = SmallConfig();
    cfg["init"]["object_gaussians"] = 4000;
    cfg["render_loss"]["occlusion"]["object"] = handle_occlusion;
    cfg["render_loss"]["calibrate_spill"] = false;  // (it would balance the start pose by itself)
    const OptimizerResult r = OptimizeHoi(in, cfg);
    *shift = r.delta * c_true - c_true;
    *scale = r.delta.scale;
  };
  Eigen::Vector3d shift_fixed, shift_naive;
  double scale_fixed, scale_naive;
  run(true, &shift_fixed, &scale_fixed);
  run(false, &shift_naive, &scale_naive);
  // 1 px of the 128-px working image is ≈ 1.8 cm at 28.5 m.
  EXPECT_LT(shift_fixed.norm(), 0.02) << "with occlusion handling: " << shift_fixed.transpose();
  EXPECT_NEAR(scale_fixed, 1.0, 0.05);
  EXPECT_GT(shift_naive.x(), 0.035) << "without it: " << shift_naive.transpose() << ", scale " << scale_naive;
  EXPECT_LT(scale_naive, 0.9);
}

// A small object (the ball ≈ 14 px across at 128 px): from the true pose, the silhouette terms
// against a hard mask shrink it (the Gaussians' alpha spills ≈ 1 px past the outline); with the
// start render's spill calibrated into the targets it keeps its size and place.
TEST(HoiOptimizer, SpillCalibrationKeepsASmallObjectsScale) {
  Scene s = MakeScene();
  s.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0, 0), 1.0});
  s.Render();
  OptimizerInput in = InputFor(s);
  in.object = s.object;
  const Eigen::Vector3d c_true = s.object.VertexCentroid();
  double scale[2], shift[2];
  for (int calibrate = 0; calibrate < 2; ++calibrate) {
    nlohmann::json cfg = SmallConfig();
    cfg["init"]["object_gaussians"] = 4000;
    cfg["render_loss"]["calibrate_spill"] = calibrate == 1;
    const OptimizerResult r = OptimizeHoi(in, cfg);
    scale[calibrate] = r.delta.scale;
    shift[calibrate] = (r.delta * c_true - c_true).norm();
  }
  EXPECT_NEAR(scale[1], 1.0, 0.03) << "calibrated";
  EXPECT_LT(shift[1], 0.01) << "calibrated";
  EXPECT_LT(scale[0], 0.95) << "hard targets";
}

// The ordinal depth is the only term that may move the object along the viewing ray: the
// ball moved 0.6 m toward the camera is in front of the "human" where the human's mask claims
// the pixels, so it must go back (+z), although the render terms' pull along the ray is dropped.
TEST(HoiOptimizer, OrdinalDepthMovesTheObjectAlongTheRay) {
  const Scene s = MakeOccludedScene();
  OptimizerInput in = InputFor(s);
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.6), 1.0});
  nlohmann::json cfg = SmallConfig();
  cfg["iterations"]["stage1"] = 0;
  cfg["iterations"]["stage2"] = 60;
  cfg["hoi_loss"]["depth"]["coverage"] = 0.1;  // the human render's opacities start at 0.1
  cfg["learning_rates"]["translation_ray"] = 0.02;
  MergeConfig(cfg, OptimizerPreset("gs+depth"), "test");
  const OptimizerResult r = OptimizeHoi(in, cfg);
  ASSERT_TRUE(r.losses.front().terms.count("depth"));
  EXPECT_GT(r.losses.front().terms.at("depth"), 0.0);
  const Eigen::Vector3d c0 = in.object.VertexCentroid();
  EXPECT_GT((r.delta * c0).z(), c0.z() + 0.01) << "moved to " << (r.delta * c0).transpose();
  EXPECT_LT(r.losses.back().terms.at("depth"), r.losses.front().terms.at("depth"));
}

TEST(HoiOptimizer, OrdinalDepthAndCollisionPushTheObjectOutOfTheHuman) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  // Push the ball 12 cm left into the box: its left part is then inside the human.
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.12, 0, 0), 1.0});
  nlohmann::json cfg = SmallConfig();
  cfg["iterations"]["stage1"] = 0;
  cfg["iterations"]["stage2"] = 25;
  MergeConfig(cfg, OptimizerPreset("gs+colli"), "test");
  const OptimizerResult r = OptimizeHoi(in, cfg);
  ASSERT_FALSE(r.losses.empty());
  ASSERT_TRUE(r.losses.front().terms.count("collision"));
  EXPECT_GT(r.losses.front().terms.at("collision"), 0.0);
  EXPECT_LT(r.losses.back().terms.at("collision"), 0.5 * r.losses.front().terms.at("collision"));
}

TEST(HoiOptimizer, ContactMovesTheObjectTowardTheHumanWithoutResizingIt) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  // The ball 15 cm right of its touching position: only the contact term acts.
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.15, 0, 0), 1.0});
  nlohmann::json cfg = SmallConfig();
  cfg["iterations"]["stage1"] = 0;
  cfg["iterations"]["stage2"] = 20;
  cfg["hoi_loss"]["contact"]["weight"] = 1.0;
  MergeConfig(cfg, OptimizerPreset("full"), "test");
  cfg["hoi_loss"]["depth"]["enabled"] = false;
  cfg["hoi_loss"]["collision"]["enabled"] = false;
  for (const char* k : {"l1", "mask", "ssim"})
    for (const char* w : {"all", "human", "object"}) cfg["render_loss"][k][w] = 0.0;
  cfg["render_loss"]["centroid"] = 0.0;
  cfg["render_loss"]["area"] = 0.0;
  const OptimizerResult r = OptimizeHoi(in, cfg);
  ASSERT_TRUE(r.losses.front().terms.count("contact"));
  EXPECT_LT(r.losses.back().terms.at("contact"), 0.7 * r.losses.front().terms.at("contact"));
  const Eigen::Vector3d c0 = in.object.VertexCentroid();
  EXPECT_LT((r.delta * c0).x(), c0.x() - 0.01);  // moved toward the human (at −x)
  EXPECT_DOUBLE_EQ(r.delta.scale, 1.0);          // a one-way Chamfer never inflates the object
}

// The dense-ellipsoid "human" of the occluded scene with the ball beside it (touching its +x
// side at the same depth, fully visible) and a part map: the +x cap is right_palm (the
// true contact), the −x cap left_palm (the far side, behind the body as seen from the ball),
// the rest torso.
struct PartScene {
  Scene scene;
  body::PartMap part_map;
};

PartScene MakePartScene() {
  PartScene p;
  Scene& s = p.scene;
  s = MakeOccludedScene();
  s.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.15, 0.0, -0.5), 1.0});
  s.Render();
  p.part_map.version = "test-partmap";
  p.part_map.part_of_vertex.resize(s.human.NumVertices());
  for (int i = 0; i < s.human.NumVertices(); ++i) {
    const double x = s.human.vertices(i, 0) + 0.25;  // ellipsoid frame, radius 0.2 along x
    p.part_map.part_of_vertex(i) = x > 0.14    ? body::PartId("right_palm")
                                   : x < -0.14 ? body::PartId("left_palm")
                                               : body::PartId("torso");
  }
  return p;
}

// The annotated term set for a region that is trusted to place depth: stronger than the
// defaults (weight 0.03, the closest quarter of the part, the ray on its own Adam moment).
// The defaults are weaker because on hoi-synth, where the coarse depth is already within a
// few cm, these settings walked the depth of several samples by 10-35 cm (docs/optimizer.md).
nlohmann::json RegionConfig() {
  nlohmann::json cfg = SmallConfig();
  MergeConfig(cfg, OptimizerPreset("full"), "test");
  cfg["iterations"]["stage1"] = 30;
  cfg["iterations"]["stage2"] = 60;
  nlohmann::json& a = cfg["hoi_loss"]["contact"]["annotated"];
  a["weight"] = 0.03;
  a["closest_fraction"] = 0.25;
  a["separate_ray_step"] = true;
  cfg["hoi_loss"]["contact"]["source"] = "auto";  // not the default (predicted)
  // The term alone: without the depth initialisation (on by default), which would move the
  // ball first (ContactDepthInitialisationCorrectsAWrongDepth).
  cfg["hoi_loss"]["contact"]["depth_init"]["enabled"] = false;
  return cfg;
}

// The part scene with the ball 30 cm behind its true depth and the right palm annotated
// (`p` must outlive the input: it holds the part map).
OptimizerInput BallBehindAnnotatedPalm(const PartScene& p) {
  OptimizerInput in = InputFor(p.scene);
  in.part_map = &p.part_map;
  in.object = p.scene.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.3), 1.0});
  in.annotated_contact_parts = {body::PartId("right_palm")};
  return in;
}

// A trusted region places depth: the ball starts 30 cm behind its true depth (the render terms
// cannot see that at 28 m); the annotated right_palm brings it back within 2 cm, the predicted
// region (the paper's term at its default weight) does not.
TEST(HoiOptimizer, AnnotatedRegionBringsTheObjectToItsDepth) {
  const PartScene p = MakePartScene();
  OptimizerInput in = BallBehindAnnotatedPalm(p);
  const Eigen::Vector3d c_true = p.scene.object.VertexCentroid(), c0 = in.object.VertexCentroid();
  const OptimizerResult r = OptimizeHoi(in, RegionConfig());
  EXPECT_EQ(r.contact_source, "annotated");
  EXPECT_GT(r.contact_region_vertices, 10);
  ASSERT_TRUE(r.losses.back().terms.count("contact"));
  const Eigen::Vector3d c = r.delta * c0;
  EXPECT_LT((c - c_true).norm(), 0.02) << "ended at " << (c - c_true).transpose();

  nlohmann::json predicted = RegionConfig();
  predicted["hoi_loss"]["contact"]["source"] = "predicted";
  const OptimizerResult q = OptimizeHoi(in, predicted);
  EXPECT_EQ(q.contact_source, "predicted");
  EXPECT_GT(((q.delta * c0) - c_true).norm(), 0.1) << "the predicted region fixed the depth too";
}

// Depth-aware contact initialisation with the defaults (predicted contact term, the evidence
// gate): the ball 30 cm behind its depth comes back to where the annotated palm first touches
// it (the palm holds it from the side, so that is a few cm short of the true depth): within
// 6 cm; without the initialisation it stays > 10 cm off. From the true depth the gate keeps
// the pose: the palm already touches (gap below min_gap_m, 3 cm).
TEST(HoiOptimizer, ContactDepthInitialisationCorrectsAWrongDepth) {
  const PartScene p = MakePartScene();
  OptimizerInput in = BallBehindAnnotatedPalm(p);
  const Eigen::Vector3d c_true = p.scene.object.VertexCentroid(), c0 = in.object.VertexCentroid();
  nlohmann::json cfg = DefaultOptimizerConfig();
  ASSERT_TRUE(cfg["hoi_loss"]["contact"]["depth_init"]["enabled"].get<bool>());  // source stays predicted
  const OptimizerResult r = OptimizeHoi(in, cfg);
  EXPECT_EQ(r.contact_source, "predicted");
  EXPECT_TRUE(r.depth_init_searched);
  EXPECT_TRUE(r.depth_init_applied);
  EXPECT_NEAR(r.depth_init_m, -0.3, 0.06);
  EXPECT_EQ(r.depth_init_move.dz_m, r.depth_init_m);
  // A contact on the ball's side: the 25 cm move closes 10 cm of the 11 cm gap (a ratio of
  // 0.4, above min_closing 0.3; a gap across the ray would close far less).
  EXPECT_NEAR(r.depth_init_move.gap_m, 0.11, 0.01);
  EXPECT_LT(r.depth_init_move.gap_after_m, 0.03);
  const double closing = (r.depth_init_move.gap_m - r.depth_init_move.gap_after_m) / std::fabs(r.depth_init_m);
  EXPECT_GT(closing, 0.3);
  EXPECT_LT(closing, 0.5);
  EXPECT_EQ(r.summary.ToJson()["depth_init_search"]["proposed_m"].get<double>(), r.depth_init_m);
  {
    OptimizerInput at_truth = in;
    at_truth.object = p.scene.object;
    nlohmann::json short_cfg = cfg;
    short_cfg["iterations"]["stage1"] = 1;
    short_cfg["iterations"]["stage2"] = 1;
    const OptimizerResult t = OptimizeHoi(at_truth, short_cfg);
    EXPECT_TRUE(t.depth_init_searched);
    EXPECT_FALSE(t.depth_init_applied);
    EXPECT_EQ(t.depth_init_m, 0.0);
    EXPECT_LT(t.depth_init_move.gap_m, 0.03);
  }
  EXPECT_LT(((r.delta * c0) - c_true).norm(), 0.06) << "ended at " << ((r.delta * c0) - c_true).transpose();
  cfg["hoi_loss"]["contact"]["depth_init"]["enabled"] = false;
  const OptimizerResult q = OptimizeHoi(in, cfg);
  EXPECT_FALSE(q.depth_init_applied);
  EXPECT_GT(((q.delta * c0) - c_true).norm(), 0.1);
  // No annotation: nothing to initialise from (two iterations suffice to see it).
  in.annotated_contact_parts.clear();
  cfg["hoi_loss"]["contact"]["depth_init"]["enabled"] = true;
  cfg["iterations"]["stage1"] = 1;
  cfg["iterations"]["stage2"] = 1;
  EXPECT_FALSE(OptimizeHoi(in, cfg).depth_init_applied);
}

// ContactDepthOffset on constructed points: a part 10 cm in front of a plate of points along
// the ray, and a part already touching (offset 0).
TEST(HoiOptimizer, ContactDepthOffsetIsTheLeastMoveThatTouches) {
  geometry::Points plate(121, 3);
  for (int i = 0; i < 11; ++i)
    for (int j = 0; j < 11; ++j) plate.row(i * 11 + j) << -0.05 + 0.01 * i, -0.05 + 0.01 * j, 25.0;
  geometry::Points human(2, 3);
  human << 0.0, 0.0, 24.9, 0.0, 0.0, 25.0;
  const Eigen::Vector3d ray(0, 0, 1);
  const ContactDepthMove front = ContactDepthOffset(human, {{0}}, plate, ray, 0.6, 0.005, 0.002);
  EXPECT_NEAR(front.dz_m, -0.1, 1e-9);
  EXPECT_NEAR(front.gap_m, 0.1, 1e-9);
  EXPECT_NEAR(front.gap_after_m, 0.0, 1e-9);
  EXPECT_NEAR(ContactDepthOffset(human, {{1}}, plate, ray, 0.6, 0.005, 0.002).dz_m, 0.0, 1e-9);
  // Both parts: the mean of the two distances is flat between −0.1 and 0: the least move, 0.
  const ContactDepthMove both = ContactDepthOffset(human, {{0}, {1}}, plate, ray, 0.6, 0.005, 0.002);
  EXPECT_NEAR(both.dz_m, 0.0, 1e-9);
  EXPECT_NEAR(both.gap_m, 0.05, 1e-9);
  // Out of range: the nearest grid end.
  const ContactDepthMove near_end = ContactDepthOffset(human, {{0}}, plate, ray, 0.05, 0.005, 0.002);
  EXPECT_NEAR(near_end.dz_m, -0.05, 1e-9);
  EXPECT_NEAR(near_end.gap_after_m, 0.05, 1e-9);
  EXPECT_THROW(ContactDepthOffset(human, {{5}}, plate, ray, 0.6, 0.005, 0.002), Error);
  EXPECT_THROW(ContactDepthOffset(human, {{0}}, plate, ray, 0.6, 0.0, 0.002), Error);
}

// The evidence gate on constructed points (the plate above): a part 10 cm in front of it is a
// wrong depth (gap 10 cm, closed by the whole 10 cm move); a part 1 cm in front is contact
// already (gap below 2.5 cm: kept); a part 30 cm to the side and 10 cm in front is a gap
// across the ray: the least move to within tolerance of the best (7 cm) closes only 1.5 cm
// of the 31.6 cm gap (ratio 0.21), so a gate of 0.5 keeps the depth and none moves it.
TEST(HoiOptimizer, DepthMoveIsWarrantedOnlyWhereItClosesAGap) {
  geometry::Points plate(121, 3);
  for (int i = 0; i < 11; ++i)
    for (int j = 0; j < 11; ++j) plate.row(i * 11 + j) << -0.05 + 0.01 * i, -0.05 + 0.01 * j, 25.0;
  geometry::Points human(3, 3);
  human << 0.0, 0.0, 24.9, 0.0, 0.0, 24.99, 0.35, 0.0, 24.9;
  const Eigen::Vector3d ray(0, 0, 1);
  const ContactDepthMove wrong = ContactDepthOffset(human, {{0}}, plate, ray, 0.6, 0.005, 0.002);
  const ContactDepthMove touching = ContactDepthOffset(human, {{1}}, plate, ray, 0.6, 0.005, 0.002);
  const ContactDepthMove across = ContactDepthOffset(human, {{2}}, plate, ray, 0.6, 0.005, 0.002);
  EXPECT_NEAR(touching.dz_m, -0.01, 1e-9);
  EXPECT_NEAR(touching.gap_m, 0.01, 1e-9);
  EXPECT_NEAR(across.dz_m, -0.07, 1e-9);
  EXPECT_NEAR(across.gap_m, std::hypot(0.3, 0.1), 1e-9);
  EXPECT_NEAR(across.gap_after_m, std::hypot(0.3, 0.03), 1e-9);
  EXPECT_TRUE(DepthMoveWarranted(wrong, 0.025, 0.5));
  EXPECT_FALSE(DepthMoveWarranted(touching, 0.025, 0.5));
  EXPECT_TRUE(DepthMoveWarranted(touching, 0.0, 0.5));  // without the gap threshold it moves
  EXPECT_FALSE(DepthMoveWarranted(across, 0.025, 0.5));
  EXPECT_TRUE(DepthMoveWarranted(across, 0.025, 0.2));
  EXPECT_TRUE(DepthMoveWarranted(across, 0.0, 0.0));               // no gate: the earlier rule
  EXPECT_FALSE(DepthMoveWarranted(ContactDepthMove{}, 0.0, 0.0));  // no move
}

// A wrong region: the ball touches the FRONT of the ellipsoid (between it and the camera) but
// the annotation names the back, so the pull runs along the viewing ray through the body,
// where no render term resists. The barrier stops the ball at the body's front; without the
// barrier (and without the collision and ordinal-depth terms, which alone are weaker than the
// strong pull) it is dragged into the body.
TEST(HoiOptimizer, BarrierKeepsAWrongRegionFromPullingTheObjectThroughTheBody) {
  PartScene p = MakePartScene();
  Scene& s = p.scene;
  // Ball centre (−0.15, 0.1, 27.6): its back is 2 cm in front of the ellipsoid's front.
  s.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.35, 0.0, -0.4), 1.0});
  s.Render();
  for (int i = 0; i < s.human.NumVertices(); ++i)
    p.part_map.part_of_vertex(i) = s.human.vertices(i, 2) - 28.0 > 0.1 ? body::PartId("back") : body::PartId("torso");
  OptimizerInput in = InputFor(s);
  in.part_map = &p.part_map;
  in.object = s.object;
  in.annotated_contact_parts = {body::PartId("back")};
  const geometry::MeshQuery human_query(s.human.vertices, s.human.faces);
  // Fraction of the final ball's vertices inside the human.
  auto inside_fraction = [&](const OptimizerResult& r) {
    const mesh::TriangleMesh moved = in.object.Transformed(r.delta);
    const Eigen::VectorXd w = human_query.WindingNumbers(moved.vertices);
    return static_cast<double>((w.array() > 0.5).count()) / static_cast<double>(w.size());
  };
  nlohmann::json cfg = RegionConfig();
  cfg["hoi_loss"]["collision"]["enabled"] = false;
  cfg["hoi_loss"]["depth"]["enabled"] = false;
  const OptimizerResult with = OptimizeHoi(in, cfg);
  cfg["hoi_loss"]["contact"]["annotated"]["barrier"] = 0.0;
  const OptimizerResult without = OptimizeHoi(in, cfg);
  const Eigen::Vector3d c0 = in.object.VertexCentroid();
  EXPECT_LT(inside_fraction(with), 0.03);
  EXPECT_LT((with.delta * c0).z() - c0.z(), 0.08);  // the 2 cm gap and a few cm: stopped at the front
  EXPECT_GT(inside_fraction(without), 0.15);
  EXPECT_GT((without.delta * c0).z() - c0.z(), 0.15);
  ASSERT_TRUE(with.losses.back().terms.count("contact"));
}

TEST(HoiOptimizer, ContactSourceRule) {
  EXPECT_EQ(ResolveContactSource("auto", true, "s"), "annotated");
  EXPECT_EQ(ResolveContactSource("auto", false, "s"), "predicted");
  EXPECT_EQ(ResolveContactSource("predicted", true, "s"), "predicted");
  EXPECT_EQ(ResolveContactSource("both", true, "s"), "both");
  EXPECT_THROW(ResolveContactSource("annotated", false, "s"), hoi::Error);
  EXPECT_THROW(ResolveContactSource("both", false, "s"), hoi::Error);
  EXPECT_THROW(ResolveContactSource("guess", true, "s"), hoi::Error);
  // Annotated parts need a part map; an unknown source is a config error.
  const PartScene p = MakePartScene();
  OptimizerInput in = InputFor(p.scene);
  in.object = p.scene.object;
  in.annotated_contact_parts = {body::PartId("right_palm")};
  nlohmann::json automatic = SmallConfig();
  automatic["hoi_loss"]["contact"]["source"] = "auto";
  EXPECT_THROW(OptimizeHoi(in, automatic), hoi::Error);
  in.part_map = &p.part_map;
  in.annotated_contact_parts = {40};
  EXPECT_THROW(OptimizeHoi(in, automatic), hoi::Error);
  nlohmann::json bad = SmallConfig();
  bad["hoi_loss"]["contact"]["source"] = "guess";
  in.annotated_contact_parts = {};
  EXPECT_THROW(OptimizeHoi(in, bad), hoi::Error);
  bad = SmallConfig();
  bad["hoi_loss"]["contact"]["source"] = "annotated";
  EXPECT_THROW(OptimizeHoi(in, bad), hoi::Error);
}

TEST(HoiOptimizer, ScaleStaysWithinTheConfiguredRatioOfTheInput) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  // Start at 60 % of the true size about the true centre: the silhouette asks for 1/0.6.
  const Eigen::Vector3d c = s.object.VertexCentroid();
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), 0.4 * c, 0.6});
  nlohmann::json cfg = SmallConfig();
  cfg["limits"]["scale_ratio"] = 1.1;
  const OptimizerResult r = OptimizeHoi(in, cfg);
  EXPECT_LE(r.delta.scale, 1.1 + 1e-12);
  EXPECT_GT(r.delta.scale, 1.05);  // it grew, up to the limit
  nlohmann::json bad = DefaultOptimizerConfig();
  bad["limits"]["scale_ratio"] = 0.9;
  EXPECT_THROW(OptimizeHoi(in, bad), Error);
}

TEST(HoiOptimizer, ConfigMergeSettingsAndPresets) {
  nlohmann::json c = DefaultOptimizerConfig();
  ApplyConfigSetting(c, "iterations.stage1=5");
  EXPECT_EQ(c["iterations"]["stage1"], 5);
  ApplyConfigSetting(c, "hoi_loss.contact.enabled=false");
  EXPECT_FALSE(c["hoi_loss"]["contact"]["enabled"].get<bool>());
  ApplyConfigSetting(c, "learning_rates.rotation=0.02");
  EXPECT_DOUBLE_EQ(c["learning_rates"]["rotation"].get<double>(), 0.02);
  EXPECT_THROW(ApplyConfigSetting(c, "iterations.stage3=5"), hoi::Error);
  EXPECT_THROW(ApplyConfigSetting(c, "iterations.stage1=abc"), hoi::Error);
  EXPECT_THROW(ApplyConfigSetting(c, "iterations"), hoi::Error);
  for (const auto& name : OptimizerPresetNames()) {
    nlohmann::json d = DefaultOptimizerConfig();
    EXPECT_NO_THROW(MergeConfig(d, OptimizerPreset(name), name));
  }
  EXPECT_THROW(OptimizerPreset("gs+magic"), hoi::Error);
  nlohmann::json full = DefaultOptimizerConfig();
  MergeConfig(full, OptimizerPreset("gs-only"), "gs-only");
  EXPECT_FALSE(full["hoi_loss"]["depth"]["enabled"].get<bool>());
}

// The shipped JSON files are the built-in defaults and presets (they cannot drift apart).
TEST(HoiOptimizer, ResourceFilesEqualBuiltIns) {
  const std::filesystem::path dir = std::filesystem::path(HOI_SOURCE_DIR) / "resources" / "optimizer";
  EXPECT_EQ(ReadJsonFile(dir / "default.json"), DefaultOptimizerConfig());
  for (const auto& name : OptimizerPresetNames())
    EXPECT_EQ(ReadJsonFile(dir / "presets" / (name + ".json")), OptimizerPreset(name)) << name;
}

// The typed entry point with a caller's pool gives the JSON entry point's result bit for bit
// (the result does not depend on ExecutionOptions).
TEST(HoiOptimizer, TypedOptionsAndACallersPoolGiveTheSameResult) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  in.object = s.object.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, 0, 0), 1.0});
  nlohmann::json config = SmallConfig();
  config["iterations"]["stage1"] = 10;
  const OptimizerResult from_json = OptimizeHoi(in, config);
  ThreadPool pool(3);
  ExecutionOptions execution;
  execution.pool = &pool;
  const OptimizerResult typed = OptimizeHoi(in, OptimizerOptions::FromJson(config), execution);
  EXPECT_EQ(typed.delta.translation, from_json.delta.translation);
  EXPECT_EQ(typed.delta.rotation, from_json.delta.rotation);
  EXPECT_EQ(typed.delta.scale, from_json.delta.scale);
  ASSERT_EQ(typed.losses.size(), from_json.losses.size());
  EXPECT_EQ(typed.losses.back().terms, from_json.losses.back().terms);
  EXPECT_NE(typed.delta.translation, Eigen::Vector3d::Zero());
}

TEST(HoiOptimizer, RejectsBadInputs) {
  const Scene s = MakeScene();
  OptimizerInput in = InputFor(s);
  in.object_mask = cv::Mat::zeros(s.object_mask.size(), CV_8UC1);
  in.object = s.object;
  EXPECT_THROW(OptimizeHoi(in, SmallConfig()), hoi::Error);
  in.object_mask = s.object_mask;
  nlohmann::json bad = SmallConfig();
  bad["init"]["object_source"] = "voxels";
  EXPECT_THROW(OptimizeHoi(in, bad), hoi::Error);
}

}  // namespace
}  // namespace hoi::splat
