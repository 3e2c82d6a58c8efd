#pragma once
// Test support: one toy human–object scene (camera, human and object meshes, and the photo and
// masks a camera sees of them), for tests of the stages that take a sample's inputs. Needs
// hoi::camera and hoi::mesh linked (the header is inline).
//
//   ToyHoiScene s = FarToyScene();         // box "human" and coloured ball 28 m away
//   s.object = s.object.Transformed(...);  // move a body, then
//   s.Render();                            // photo and masks again

#include <opencv2/core.hpp>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::testing {

// A camera at the origin looking down +z (identity extrinsic) with square pixels of focal length
// `focal_px` and the principal point at the image centre ((width − 1)/2, (height − 1)/2).
inline camera::PinholeCamera CentredCamera(int width, int height, double focal_px) {
  camera::PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = focal_px;
  c.cx = (width - 1) / 2.0;
  c.cy = (height - 1) / 2.0;
  return c;
}

struct ToyHoiScene {
  camera::PinholeCamera camera;
  mesh::TriangleMesh human, object;  // world frame (vertex colours for the photo)
  cv::Mat image;                     // RGB CV_8UC3, camera size: camera::RenderShaded of both
  cv::Mat human_mask, object_mask;   // CV_8UC1 0/255: the pixels where each body is in front

  // The photo and masks from the current camera and meshes.
  void Render() {
    const camera::MultiRasterBuffers buf = camera::RasterizeMany(camera, {&human, &object});
    human_mask = cv::Mat::zeros(camera.height, camera.width, CV_8UC1);
    object_mask = cv::Mat::zeros(camera.height, camera.width, CV_8UC1);
    human_mask.setTo(255, buf.mesh_id == 0);
    object_mask.setTo(255, buf.mesh_id == 1);
    image = camera::RenderShaded(camera, {&human, &object});
  }
};

// A far, narrow-field scene like the dataset's: a grey box "human" (0.4 × 1.2 × 0.3 m, centre
// (−0.25, 0, 28)) and a ball of radius 0.25 (orange to yellow from bottom to top, centre
// (0.2, 0.1, 28)) touching it, seen by a 160×120 camera at the origin looking down +z with
// f = 3150·160/256 px (the dataset's focal at a 256 px working size), rendered.
inline ToyHoiScene FarToyScene() {
  ToyHoiScene s;
  s.camera = CentredCamera(160, 120, 3150 * 160.0 / 256.0);
  s.human = mesh::MakeBox(Eigen::Vector3d(0.2, 0.6, 0.15));
  s.human = s.human.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.25, 0, 28.0), 1.0});
  s.human.colors = mesh::Colors::Constant(s.human.NumVertices(), 3, 0.8f);
  mesh::TriangleMesh ball = mesh::MakeIcosphere(3, 0.25);
  ball.colors.resize(ball.NumVertices(), 3);
  for (int i = 0; i < ball.NumVertices(); ++i) {
    const double y = ball.vertices(i, 1);
    ball.colors.row(i) << 0.9f, static_cast<float>(0.5 + y), 0.1f;  // vertical gradient
  }
  s.object = ball.Transformed({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.2, 0.1, 28.0), 1.0});
  s.Render();
  return s;
}

}  // namespace hoi::testing
