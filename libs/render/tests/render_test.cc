// Offscreen VTK renders against the pinhole projection. Runs under xvfb-run.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "hoi/render/offscreen_renderer.h"

namespace hoi::render {
namespace {

// Axis-aligned box [lo, hi] with 12 outward triangles and a colour per vertex.
mesh::TriangleMesh Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  mesh::TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  }
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3,  // z = lo
      4, 5, 6, 5, 7, 6,         // z = hi
      0, 1, 4, 1, 5, 4,         // y = lo
      2, 6, 3, 3, 6, 7,         // y = hi
      0, 4, 2, 2, 4, 6,         // x = lo
      1, 3, 5, 3, 7, 5;         // x = hi
  m.colors.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.colors.row(i) << 0.9f, 0.2f + 0.1f * i, 0.1f;
  return m;
}

// Bounding rectangle of pixels that differ from the background colour.
cv::Rect Foreground(const cv::Mat& rgb, const cv::Vec3b& bg) {
  cv::Mat mask(rgb.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) mask.at<uchar>(y, x) = rgb.at<cv::Vec3b>(y, x) != bg ? 255 : 0;
  return cv::boundingRect(mask);
}

camera::PinholeCamera OffCentreCamera() {
  camera::PinholeCamera cam;
  cam.width = 200;
  cam.height = 150;
  cam.fx = cam.fy = 400;
  cam.cx = 70;  // principal point well off the image centre
  cam.cy = 90;
  return cam;
}

TEST(OffscreenRenderer, BoxFaceLandsWherePinholeProjectsIt) {
  OffscreenRenderer r;
  const cv::Vec3b bg(10, 20, 30);
  r.SetBackground(bg);
  // Front face z = 4 m, x ∈ [-0.2, 0.3], y ∈ [-0.1, 0.25]; the back at 4.5 m is hidden by it
  // only partly (perspective), so check against the projection of all 8 corners.
  const mesh::TriangleMesh box = Box({-0.2, -0.1, 4.0}, {0.3, 0.25, 4.5});
  r.AddMesh(box);
  const camera::PinholeCamera cam = OffCentreCamera();
  const cv::Mat img = r.Render(cam);
  ASSERT_EQ(img.cols, 200);
  ASSERT_EQ(img.rows, 150);
  ASSERT_EQ(img.type(), CV_8UC3);
  double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p = box.vertices.row(i).transpose();
    const double u = cam.fx * p.x() / p.z() + cam.cx, v = cam.fy * p.y() / p.z() + cam.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const cv::Rect fg = Foreground(img, bg);
  // Pixels whose centres (integers) lie inside [u0, u1] are covered: first ceil(u0), last floor(u1).
  EXPECT_NEAR(fg.x, std::ceil(u0), 1.0);
  EXPECT_NEAR(fg.x + fg.width - 1, std::floor(u1), 1.0);
  EXPECT_NEAR(fg.y, std::ceil(v0), 1.0);
  EXPECT_NEAR(fg.y + fg.height - 1, std::floor(v1), 1.0);
  // Vertex colours are used: the front face is reddish.
  const cv::Vec3b centre = img.at<cv::Vec3b>(static_cast<int>((v0 + v1) / 2), static_cast<int>((u0 + u1) / 2));
  EXPECT_GT(centre[0], centre[2] + 40);
}

TEST(OffscreenRenderer, TransformMovesTheDrawnMesh) {
  OffscreenRenderer r;
  const cv::Vec3b bg(0, 0, 0);
  r.SetBackground(bg);
  const int slot = r.AddMesh(Box({-0.1, -0.1, 4.0}, {0.1, 0.1, 4.2}), {200, 200, 200});
  const camera::PinholeCamera cam = OffCentreCamera();
  const cv::Rect before = Foreground(r.Render(cam), bg);
  geometry::Sim3 t;
  t.translation = Eigen::Vector3d(0.1, 0, 0);  // 10 cm right at 4 m: 400·0.1/4 = 10 px
  r.SetTransform(slot, t);
  const cv::Rect after = Foreground(r.Render(cam), bg);
  EXPECT_NEAR(after.x - before.x, 10, 1.5);
  EXPECT_NEAR(after.y, before.y, 1.0);
  r.SetVisible(slot, false);
  EXPECT_EQ(Foreground(r.Render(cam), bg).area(), 0);
}

TEST(SixViews, SixDistinctNonBlankViews) {
  OffscreenRenderer r;
  const cv::Vec3b bg(40, 40, 40);
  r.SetBackground(bg);
  const std::vector<cv::Mat> views = RenderSixViews(r, Box({0, 0, 3}, {0.4, 0.1, 3.2}), 96);
  ASSERT_EQ(views.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    const cv::Rect fg = Foreground(views[i], bg);
    EXPECT_GT(fg.area(), 96 * 96 / 20) << camera::SixViewNames()[i];
  }
  // The box is wide in x, thin in y: front view wider than tall; left view (along x) not.
  const cv::Rect front = Foreground(views[0], bg), left = Foreground(views[2], bg);
  EXPECT_GT(front.width, 2 * front.height);
  EXPECT_LT(left.width, front.width);
  const cv::Mat tiled = TileImages(views, 3);
  EXPECT_EQ(tiled.cols, 3 * 96 + 2 * 4);
  EXPECT_EQ(tiled.rows, 2 * 96 + 4);
}

// A second frame of an uploaded mesh equals the six-view render of the same view, pixel for
// pixel (the renderer keeps no state between frames that changes the picture). Timings of this
// path: bench/render (BM_SixViews, BM_OneMoreFrame).
TEST(SixViews, AnotherFrameOfTheUploadedMeshIsIdentical) {
  OffscreenRenderer r;
  const mesh::TriangleMesh m = Box({0, 0, 3}, {0.4, 0.3, 3.2});
  const std::vector<cv::Mat> views = RenderSixViews(r, m, 120);
  ASSERT_EQ(views.size(), 6u);
  const cv::Mat again = r.Render(camera::SixViewCamera(camera::SixView::kLeft, camera::MeshBounds({&m}), 120));
  ASSERT_EQ(again.size(), views[2].size());
  EXPECT_GT(cv::countNonZero(again.reshape(1) != 0), 0);
  EXPECT_EQ(cv::countNonZero(again.reshape(1) != views[2].reshape(1)), 0);
}

}  // namespace
}  // namespace hoi::render
