// Agreement with the independent reference figures of ../shared/testdata/open3dhoi/sheep
// (README there): coarse (obj_pcd_h_align.obj) against annotated (obj_annot1.obj).
//
// Paths tested: (1) mesh-level, needing no correspondence — Size, scale, centroid translation,
// Chamfer from independent samples on each mesh, IoUs, intersecting pairs; (2) pose-of-
// canonical — the annotated mesh is the canonical one (reference pose = identity) and the
// coarse pose is recovered with geometry::RegisterSimilarity (as the store's import does),
// then rotation, translation and the once-drawn-samples Chamfer.
#include <gtest/gtest.h>

#include <filesystem>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/geometry/registration.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"
#include "hoi/testing/test_data.h"

namespace hoi::metrics {
namespace {

namespace fs = std::filesystem;
using geometry::Sim3;

fs::path SheepDir() { return hoi::testing::TestData("open3dhoi/sheep"); }

class Sheep : public ::testing::Test {
 protected:
  void SetUp() override {
    HOI_SKIP_WITHOUT_TEST_DATA(SheepDir() / "obj_annot1.obj");
    if (!loaded_) {
      annotated_ = mesh::ReadMesh(SheepDir() / "obj_annot1.obj");
      coarse_ = mesh::ReadMesh(SheepDir() / "obj_pcd_h_align.obj");
      human_ = mesh::ReadMesh(SheepDir() / "h_mesh.obj");
      cam_trans_ = body::CamTranslation(ReadJsonFile(SheepDir() / "smplx_parameters.json"));
      loaded_ = true;
    }
  }
  static inline bool loaded_ = false;
  static inline mesh::TriangleMesh annotated_, coarse_, human_;
  static inline Eigen::Vector3d cam_trans_;
};

TEST_F(Sheep, SizeScaleTranslationAndIndependentSampleChamfer) {
  EXPECT_NEAR(ObjectSize(annotated_), 0.355624, 2e-6);
  EXPECT_NEAR(ObjectSize(coarse_), 0.355557, 2e-6);
  const PoseErrors e = MeshPoseErrors(coarse_, annotated_);
  EXPECT_NEAR(e.scale, 1.88e-4, 0.01e-4);
  EXPECT_NEAR(e.translation_cm, 23.553, 0.001);
  EXPECT_NEAR(e.chamfer_cm, 19.83, 0.3);
}

TEST_F(Sheep, PoseOfCanonicalRotationTranslationChamfer) {
  geometry::RegistrationResult reg;
  const Sim3 coarse_from_annotated = geometry::RegisterSimilarity(annotated_.vertices, &annotated_.colors,
                                                                  coarse_.vertices, &coarse_.colors, {}, &reg);
  EXPECT_TRUE(reg.one_to_one);
  const ObjectPoseEvaluator eval(annotated_);
  const PoseErrors e = eval.Evaluate(coarse_from_annotated, Sim3::Identity());
  EXPECT_NEAR(e.rotation_deg, 0.0294, 0.002);
  EXPECT_NEAR(e.rotation_frobenius, 7.26e-4, 0.05e-4);
  EXPECT_NEAR(e.translation_cm, 23.553, 0.002);
  EXPECT_NEAR(e.scale, 1.88e-4, 0.01e-4);
  EXPECT_NEAR(e.chamfer_cm, 19.83, 0.3);
  // Mesh-level and pose-level centroid translations are the same quantity.
  EXPECT_NEAR(e.translation_cm, MeshPoseErrors(coarse_, annotated_).translation_cm, 1e-3);
}

TEST_F(Sheep, ProjectionIoUsAtFullResolution) {
  const cv::Mat person = image::ReadMask(SheepDir() / "person_mask.png");
  const cv::Mat object = image::ReadMask(SheepDir() / "object_mask.png");
  ASSERT_EQ(person.cols, 800);
  ASSERT_EQ(person.rows, 426);
  const camera::PinholeCamera cam = camera::CameraFromCalibration(
      SheepDir() / "calibration.json", SheepDir() / "extrinsic.json", person.cols, person.rows);
  Sim3 to_camera_world;
  to_camera_world.translation = cam_trans_;  // body frame → camera (world) frame
  const auto human = human_.Transformed(to_camera_world);
  const ProjectionIoU a = ComputeProjectionIoU(cam, human, annotated_.Transformed(to_camera_world), person, object);
  const ProjectionIoU c = ComputeProjectionIoU(cam, human, coarse_.Transformed(to_camera_world), person, object);
  EXPECT_NEAR(a.human, 0.6841, 0.002);
  EXPECT_NEAR(a.object, 0.4546, 0.002);
  EXPECT_NEAR(c.object, 0.5433, 0.002);
  EXPECT_NEAR(a.human_object, 0.6134, 0.002);
  EXPECT_NEAR(c.human_object, 0.6361, 0.002);
}

TEST_F(Sheep, IntersectionPreCheckAndCollision) {
  EXPECT_EQ(IntersectMeshes(annotated_, human_).intersecting_pairs, 319);
  EXPECT_EQ(IntersectMeshes(coarse_, human_).intersecting_pairs, 0);
  // Collision of both poses, pre-check path against the per-sample reference path.
  const ObjectPoseEvaluator pose(annotated_);
  CollisionOptions ref_options;
  ref_options.precheck = false;
  const CollisionEvaluator fast(human_, annotated_, pose.Samples());
  const CollisionEvaluator ref(human_, annotated_, pose.Samples(), ref_options);
  const double size = ObjectSize(annotated_);
  const CollisionResult a = fast.Evaluate(Sim3::Identity(), size);
  const CollisionResult b = ref.Evaluate(Sim3::Identity(), size);
  EXPECT_EQ(a.object_samples_inside, b.object_samples_inside);
  EXPECT_EQ(a.human_samples_inside, b.human_samples_inside);
  EXPECT_NEAR(a.value, b.value, 1e-12);
  // 106 of 20,848 object vertices (0.51 %) lie inside the human: a similar share of samples.
  EXPECT_GT(a.object_samples_inside, 10);
  EXPECT_LT(a.object_samples_inside, 300);
  EXPECT_GT(a.value, 0);
  geometry::RegistrationResult reg;
  const Sim3 coarse_pose = geometry::RegisterSimilarity(annotated_.vertices, &annotated_.colors, coarse_.vertices,
                                                        &coarse_.colors, {}, &reg);
  const CollisionResult c = fast.Evaluate(coarse_pose, size * coarse_pose.scale);
  EXPECT_EQ(c.intersecting_pairs, 0);
  EXPECT_EQ(c.value, 0.0);
  RecordProperty("annotated_collision", std::to_string(a.value));
}

}  // namespace
}  // namespace hoi::metrics
