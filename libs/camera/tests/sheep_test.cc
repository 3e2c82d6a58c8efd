// Projected silhouettes of the real Open3DHOI sheep sample against its masks: the README's
// reference IoUs (measured independently with pixel centres at integer coordinates).

#include <gtest/gtest.h>

#include <filesystem>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/test_data.h"

namespace hoi::camera {
namespace {

namespace fs = std::filesystem;

class SheepTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path dir = hoi::testing::TestData("open3dhoi/sheep");
    if (!fs::exists(dir / "h_mesh.obj")) return;
    auto* d = new Data;
    d->camera = CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json", 800, 426);
    const nlohmann::json params = ReadJsonFile(dir / "smplx_parameters.json");
    geometry::Sim3 cam_from_body;
    for (int i = 0; i < 3; ++i) cam_from_body.translation[i] = params["cam_trans"][i].get<double>();
    // Meshes are in the body frame: camera frame = file + cam_trans (world = camera here).
    d->human = mesh::ReadMesh(dir / "h_mesh.obj").Transformed(cam_from_body);
    d->annotated = mesh::ReadMesh(dir / "obj_annot1.obj").Transformed(cam_from_body);
    d->coarse = mesh::ReadMesh(dir / "obj_pcd_h_align.obj").Transformed(cam_from_body);
    d->person_mask = image::ReadMask(dir / "person_mask.png", 800, 426);
    d->object_mask = image::ReadMask(dir / "object_mask.png", 800, 426);
    d->union_mask = d->person_mask | d->object_mask;
    data_ = d;
  }
  static void TearDownTestSuite() {
    delete data_;
    data_ = nullptr;
  }
  void SetUp() override {
    HOI_SKIP_WITHOUT_TEST_DATA(hoi::testing::TestData("open3dhoi/sheep/h_mesh.obj"));  // else data_ is loaded
  }
  struct Data {
    PinholeCamera camera;
    mesh::TriangleMesh human, annotated, coarse;
    cv::Mat person_mask, object_mask, union_mask;
  };
  static Data* data_;
};
SheepTest::Data* SheepTest::data_ = nullptr;

constexpr double kTol = 0.002;

TEST_F(SheepTest, CameraAndMeshes) {
  EXPECT_NEAR(data_->camera.fx, 9838.867, 1e-3);
  EXPECT_EQ(data_->camera.cx, 250.0);
  EXPECT_EQ(data_->camera.cy, 221.5);
  EXPECT_EQ(data_->human.NumVertices(), 10475);
  EXPECT_EQ(data_->human.NumFaces(), 20908);
  EXPECT_EQ(data_->annotated.NumVertices(), 20848);
  EXPECT_EQ(data_->annotated.NumFaces(), 41556);
}

TEST_F(SheepTest, HumanSilhouetteIoU) {
  const RasterBuffers rb = Rasterize(data_->camera, data_->human);
  EXPECT_NEAR(image::MaskIoU(rb.silhouette, data_->person_mask), 0.6841, kTol);
  // Depth is camera z near cam_trans.z.
  double lo = 0, hi = 0;
  cv::minMaxLoc(rb.depth, &lo, &hi, nullptr, nullptr, rb.silhouette);
  EXPECT_GT(lo, 27.5);
  EXPECT_LT(hi, 29.5);
}

TEST_F(SheepTest, ObjectSilhouetteIoU) {
  EXPECT_NEAR(image::MaskIoU(Rasterize(data_->camera, data_->annotated).silhouette, data_->object_mask), 0.4546, kTol);
  EXPECT_NEAR(image::MaskIoU(Rasterize(data_->camera, data_->coarse).silhouette, data_->object_mask), 0.5433, kTol);
}

TEST_F(SheepTest, PixelCentreConventionIsDistinguishable) {
  // Pixel centres at +0.5 (shifting the principal point by half a pixel) would move the
  // object IoU by ≈ 0.0045, outside the tolerance of the reference figure.
  PinholeCamera shifted = data_->camera;
  shifted.cx -= 0.5;
  shifted.cy -= 0.5;
  const double iou = image::MaskIoU(Rasterize(shifted, data_->annotated).silhouette, data_->object_mask);
  EXPECT_GT(std::abs(iou - 0.4546), 0.003);
}

TEST_F(SheepTest, HumanPlusObjectIoU) {
  const MultiRasterBuffers annotated = RasterizeMany(data_->camera, {&data_->human, &data_->annotated});
  EXPECT_NEAR(image::MaskIoU(annotated.silhouette, data_->union_mask), 0.6134, kTol);
  const MultiRasterBuffers coarse = RasterizeMany(data_->camera, {&data_->human, &data_->coarse});
  EXPECT_NEAR(image::MaskIoU(coarse.silhouette, data_->union_mask), 0.6361, kTol);
  // Both meshes appear, and mesh ids agree with the face ids' ranges.
  int human = 0, object = 0;
  for (int y = 0; y < 426; ++y) {
    for (int x = 0; x < 800; ++x) {
      const int m = annotated.mesh_id.at<int>(y, x);
      human += m == 0;
      object += m == 1;
      if (m == 0) {
        EXPECT_LT(annotated.face_id.at<int>(y, x), 20908);
      }
    }
  }
  EXPECT_GT(human, 10000);
  EXPECT_GT(object, 2000);
}

TEST_F(SheepTest, RescaledCameraGivesConsistentSilhouette) {
  // At 2048 px the silhouette downsampled by area agrees with the full-resolution one.
  const PinholeCamera big = data_->camera.Rescaled(2048);
  const RasterBuffers rb = Rasterize(big, data_->human);
  const double area_ratio = static_cast<double>(cv::countNonZero(rb.silhouette)) /
                            cv::countNonZero(Rasterize(data_->camera, data_->human).silhouette);
  EXPECT_NEAR(area_ratio, (2048.0 / 800) * (1091.0 / 426), 0.03 * area_ratio);
}

TEST_F(SheepTest, ShadedRenderAndWireframe) {
  const cv::Mat bg = image::ReadRgb(hoi::testing::TestData("open3dhoi/sheep/image.jpg"));
  const cv::Mat shaded =
      RenderShaded(data_->camera, {&data_->human, &data_->annotated}, bg, {cv::Vec3b(180, 180, 220)}, 1.0);
  const MultiRasterBuffers rb = RasterizeMany(data_->camera, {&data_->human, &data_->annotated});
  int changed_outside = 0, changed_inside = 0;
  for (int y = 0; y < 426; ++y) {
    for (int x = 0; x < 800; ++x) {
      const bool differs = shaded.at<cv::Vec3b>(y, x) != bg.at<cv::Vec3b>(y, x);
      if (rb.mesh_id.at<int>(y, x) < 0) {
        changed_outside += differs;
      } else {
        changed_inside += differs;
      }
    }
  }
  EXPECT_EQ(changed_outside, 0);
  EXPECT_GT(changed_inside, 10000);
  const RasterBuffers object = Rasterize(data_->camera, data_->annotated);
  cv::Mat wire = bg.clone();
  DrawWireframe(wire, data_->camera, data_->annotated, cv::Vec3b(0, 255, 0));
  int drawn = 0, drawn_outside = 0;
  for (int y = 0; y < 426; ++y) {
    for (int x = 0; x < 800; ++x) {
      const bool d = wire.at<cv::Vec3b>(y, x) != bg.at<cv::Vec3b>(y, x);
      drawn += d;
      // Wire pixels lie on or next to the object's own silhouette (sampling rounds by ≤ 0.5 px).
      if (d) {
        bool near = false;
        for (int dy = -1; dy <= 1 && !near; ++dy)
          for (int dx = -1; dx <= 1 && !near; ++dx) {
            const int yy = std::clamp(y + dy, 0, 425), xx = std::clamp(x + dx, 0, 799);
            near = object.face_id.at<int>(yy, xx) >= 0;
          }
        drawn_outside += !near;
      }
    }
  }
  EXPECT_GT(drawn, 2000);
  EXPECT_EQ(drawn_outside, 0);
}

}  // namespace
}  // namespace hoi::camera
