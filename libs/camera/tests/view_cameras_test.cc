// The cameras that look at meshes from outside the photo (view_cameras.h), by their geometry:
// where the target projects, which way is up, and that the framed sphere stays in the image.
#include "hoi/camera/view_cameras.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "hoi/core/error.h"
#include "hoi/mesh/primitives.h"

namespace hoi::camera {
namespace {

TEST(LookAtCamera, LooksAtTarget) {
  const PinholeCamera cam = LookAtCamera({1, 0, 0}, {0, 0, 0}, {0, -1, 0}, 64, 48, 30);
  const Eigen::Vector3d in_cam =
      cam.cam_from_world_rotation * Eigen::Vector3d(0, 0, 0) + cam.cam_from_world_translation;
  EXPECT_NEAR(in_cam.x(), 0, 1e-12);
  EXPECT_NEAR(in_cam.y(), 0, 1e-12);
  EXPECT_NEAR(in_cam.z(), 1, 1e-12);
  // World −y (up) maps to image-up (camera −y).
  EXPECT_NEAR((cam.cam_from_world_rotation * Eigen::Vector3d(0, -1, 0)).y(), -1, 1e-12);
  EXPECT_NEAR(cam.cam_from_world_rotation.determinant(), 1, 1e-12);
  // 30° vertical field of view over 48 rows; the principal point at the image centre.
  EXPECT_NEAR(cam.fy, 24.0 / std::tan(15.0 * M_PI / 180.0), 1e-9);
  EXPECT_EQ(cam.cx, 31.5);
  EXPECT_EQ(cam.cy, 23.5);
  EXPECT_THROW(LookAtCamera({1, 2, 3}, {1, 2, 3}, {0, -1, 0}, 8, 8), Error);
}

TEST(MeshBounds, BoxOfAllMeshes) {
  const mesh::TriangleMesh a = mesh::MakeBox({1, 1, 1});
  const mesh::TriangleMesh b =
      mesh::MakeBox({1, 1, 1}).Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(4, 0, 0), 1.0});
  const Bounds bounds = MeshBounds({&a, nullptr, &b});
  EXPECT_TRUE(bounds.center.isApprox(Eigen::Vector3d(2, 0, 0)));
  EXPECT_NEAR(bounds.radius, 0.5 * std::sqrt(36.0 + 4 + 4), 1e-12);
  const mesh::TriangleMesh empty;
  EXPECT_THROW(MeshBounds({&empty}), Error);
}

// Every view sees the centre at the principal point from outside the sphere, with all eight
// corners of the framed box inside the image.
TEST(ViewCameras, FrameTheBoundsFromTheirDirection) {
  const mesh::TriangleMesh box =
      mesh::MakeBox({0.3, 0.2, 0.1}).Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, -1, 6), 1.0});
  const Bounds b = MeshBounds({&box});
  auto check = [&](const PinholeCamera& cam, const Eigen::Vector3d& expected_eye_dir, const std::string& name) {
    double depth = 0;
    const Eigen::Vector2d c = cam.Project(b.center, &depth);
    EXPECT_NEAR(c.x(), cam.cx, 1e-9) << name;
    EXPECT_NEAR(c.y(), cam.cy, 1e-9) << name;
    EXPECT_GT(depth, b.radius) << name;
    const Eigen::Vector3d eye = -cam.cam_from_world_rotation.transpose() * cam.cam_from_world_translation;
    EXPECT_GT((eye - b.center).normalized().dot(expected_eye_dir), 1 - 1e-9) << name;
    for (int i = 0; i < box.NumVertices(); ++i) {
      const Eigen::Vector2d p = cam.Project(box.vertices.row(i).transpose());
      EXPECT_TRUE(p.x() > 0 && p.x() < cam.width - 1 && p.y() > 0 && p.y() < cam.height - 1) << name << " corner " << i;
    }
  };
  const Eigen::Vector3d six_dirs[6] = {{0, 0, -1}, {0, 0, 1}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}};
  for (int v = 0; v < 6; ++v) check(SixViewCamera(static_cast<SixView>(v), b, 100), six_dirs[v], SixViewNames()[v]);
  const Eigen::Vector3d novel_dirs[3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}};
  for (int v = 0; v < 3; ++v)
    check(NovelViewCamera(static_cast<NovelView>(v), b, 160, 90), novel_dirs[v], NovelViewNames()[v]);
}

}  // namespace
}  // namespace hoi::camera
