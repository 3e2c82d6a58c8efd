#include "hoi/camera/rasterizer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hoi/core/error.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/toy_scene.h"

namespace hoi::camera {
namespace {

using mesh::TriangleMesh;

// A camera whose pixel coordinates equal the camera-frame (x, y) at z = 1: f = 1, c = 0.
// Vertices at z = 1 then land exactly on the pixel coordinates we give them.
PinholeCamera UnitCamera(int w, int h) {
  PinholeCamera cam;
  cam.width = w;
  cam.height = h;
  cam.fx = cam.fy = 1.0;
  cam.cx = cam.cy = 0.0;
  return cam;
}

TriangleMesh MeshFromPixels(const std::vector<Eigen::Vector2d>& px, const std::vector<Eigen::Vector3i>& faces,
                            double z = 1.0) {
  TriangleMesh m;
  m.vertices.resize(static_cast<Eigen::Index>(px.size()), 3);
  for (std::size_t i = 0; i < px.size(); ++i) m.vertices.row(i) << px[i].x() * z, px[i].y() * z, z;
  m.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) m.faces.row(i) = faces[i].transpose();
  return m;
}

TriangleMesh SingleFace(const TriangleMesh& m, int f) {
  TriangleMesh one;
  one.vertices = m.vertices;
  one.faces = m.faces.row(f);
  return one;
}

// Per-pixel count of how many single-face rasterizations cover it.
cv::Mat CoverageCount(const PinholeCamera& cam, const TriangleMesh& m) {
  cv::Mat count(cam.height, cam.width, CV_32SC1, cv::Scalar(0));
  for (int f = 0; f < m.NumFaces(); ++f) {
    const RasterBuffers rb = Rasterize(cam, SingleFace(m, f), {.num_threads = 1});
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) count.at<int>(y, x) += rb.silhouette.at<uchar>(y, x) == 255;
  }
  return count;
}

TEST(RasterizerTest, TopLeftRuleOnAxisAlignedTriangle) {
  // Triangle (0,0) (4,0) (0,4): centres on the left edge x = 0 and on the top edge y = 0 are
  // covered, centres on the hypotenuse x + y = 4 (a right edge) are not: exactly 10 pixels.
  const PinholeCamera cam = UnitCamera(8, 8);
  for (const bool flip : {false, true}) {  // both windings
    const TriangleMesh m =
        MeshFromPixels({{0, 0}, {4, 0}, {0, 4}}, {flip ? Eigen::Vector3i(0, 2, 1) : Eigen::Vector3i(0, 1, 2)});
    const RasterBuffers rb = Rasterize(cam, m);
    int covered = 0;
    for (int y = 0; y < 8; ++y) {
      for (int x = 0; x < 8; ++x) {
        const bool expect = x + y < 4;
        EXPECT_EQ(rb.silhouette.at<uchar>(y, x) == 255, expect) << x << "," << y;
        covered += rb.silhouette.at<uchar>(y, x) == 255;
      }
    }
    EXPECT_EQ(covered, 10);
  }
}

TEST(RasterizerTest, SharedEdgeCoveredExactlyOnce) {
  // A square split along its diagonal; the diagonal and the square's sides pass through pixel
  // centres. Every centre inside the square (left/top sides included) is covered once.
  const PinholeCamera cam = UnitCamera(16, 16);
  const TriangleMesh m = MeshFromPixels({{2, 3}, {12, 3}, {12, 13}, {2, 13}}, {{0, 1, 2}, {0, 2, 3}});
  const cv::Mat count = CoverageCount(cam, m);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      const int expect = (x >= 2 && x < 12 && y >= 3 && y < 13) ? 1 : 0;
      EXPECT_EQ(count.at<int>(y, x), expect) << x << "," << y;
    }
  }
  // The same through one call: the face-id buffer splits the diagonal consistently.
  const RasterBuffers rb = Rasterize(cam, m);
  EXPECT_EQ(cv::countNonZero(rb.silhouette), 100);
}

TEST(RasterizerTest, JitteredGridPartitionsPixelsExactly) {
  // A triangulated grid whose vertices are jittered — some snapped onto pixel centres and
  // half-integers so that many centres fall exactly on edges and vertices. Rasterizing each
  // face separately, no pixel is covered twice and none inside the grid is missed.
  const PinholeCamera cam = UnitCamera(48, 40);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(-1.4, 1.4);
  const int n = 6;
  const double step = 6.0;
  std::vector<Eigen::Vector2d> px;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      Eigen::Vector2d p(4 + i * step, 3 + j * step);
      const bool border = i == 0 || j == 0 || i == n || j == n;
      if (!border) {
        p += Eigen::Vector2d(jitter(rng), jitter(rng));
        if ((i + j) % 3 == 0)
          p = p.array().round();  // on a pixel centre
        else if ((i + j) % 3 == 1)
          p = (2 * p).array().round() / 2;  // half-integer
      }
      px.push_back(p);
    }
  }
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      if ((i + j) % 2 == 0) {
        faces.emplace_back(a, b, d);
        faces.emplace_back(a, d, c);
      } else {
        faces.emplace_back(a, b, c);
        faces.emplace_back(b, d, c);
      }
    }
  }
  const TriangleMesh m = MeshFromPixels(px, faces);
  const cv::Mat count = CoverageCount(cam, m);
  const double x0 = 4, x1 = 4 + n * step, y0 = 3, y1 = 3 + n * step;
  int twice = 0, missed = 0, outside = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const int c = count.at<int>(y, x);
      const bool inside = x >= x0 && x < x1 && y >= y0 && y < y1;
      twice += c > 1;
      missed += inside && c == 0;
      outside += !inside && c > 0;
    }
  }
  EXPECT_EQ(twice, 0);
  EXPECT_EQ(missed, 0);
  EXPECT_EQ(outside, 0);
  // One call over the whole mesh covers the same pixels.
  const RasterBuffers rb = Rasterize(cam, m);
  EXPECT_EQ(cv::countNonZero(rb.silhouette), static_cast<int>((x1 - x0) * (y1 - y0)));
}

TEST(RasterizerTest, FanAroundPixelCentreCoversCentreOnce) {
  // Eight triangles meeting at the pixel centre (10, 10).
  const PinholeCamera cam = UnitCamera(21, 21);
  std::vector<Eigen::Vector2d> px = {{10, 10}};
  for (int k = 0; k < 8; ++k) {
    const double a = k * M_PI / 4;
    px.emplace_back(10 + 7 * std::cos(a), 10 + 7 * std::sin(a));
  }
  px[1] = {17, 10};
  px[3] = {10, 17};
  px[5] = {3, 10};
  px[7] = {10, 3};
  std::vector<Eigen::Vector3i> faces;
  for (int k = 0; k < 8; ++k) faces.emplace_back(0, 1 + k, 1 + (k + 1) % 8);
  const cv::Mat count = CoverageCount(cam, MeshFromPixels(px, faces));
  EXPECT_EQ(count.at<int>(10, 10), 1);
  double max_count = 0;
  cv::minMaxLoc(count, nullptr, &max_count);
  EXPECT_EQ(max_count, 1);
  // The spokes along the axes are shared edges through pixel centres.
  for (int d = 1; d < 7; ++d) {
    EXPECT_EQ(count.at<int>(10, 10 + d), 1);
    EXPECT_EQ(count.at<int>(10 + d, 10), 1);
    EXPECT_EQ(count.at<int>(10, 10 - d), 1);
    EXPECT_EQ(count.at<int>(10 - d, 10), 1);
  }
}

// Brute-force coverage of one triangle at pixel centres (strict inside, long double).
bool StrictlyInside(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double x, double y) {
  const auto e = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, long double u, long double v) {
    return (static_cast<long double>(q.x()) - p.x()) * (v - p.y()) -
           (static_cast<long double>(q.y()) - p.y()) * (u - p.x());
  };
  const long double w0 = e(b, c, x, y), w1 = e(c, a, x, y), w2 = e(a, b, x, y);
  return (w0 > 0 && w1 > 0 && w2 > 0) || (w0 < 0 && w1 < 0 && w2 < 0);
}

TEST(RasterizerTest, CoverageEqualsPixelCentreTestForRandomTriangles) {
  // Through a real perspective camera: projected vertices from Project(), coverage compared
  // with an independent point-in-triangle test at the integer pixel centres.
  PinholeCamera cam;
  cam.width = 120;
  cam.height = 90;
  cam.fx = 300;
  cam.fy = 310;
  cam.cx = 59.5;
  cam.cy = 45;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.25, 0.25), z(2.0, 4.0);
  int mismatches = 0, covered = 0;
  for (int t = 0; t < 40; ++t) {
    TriangleMesh m;
    m.vertices.resize(3, 3);
    for (int i = 0; i < 3; ++i) {
      const double zi = z(rng);
      m.vertices.row(i) << u(rng) * zi, u(rng) * zi, zi;
    }
    m.faces.resize(1, 3);
    m.faces << 0, 1, 2;
    const RasterBuffers rb = Rasterize(cam, m, {.num_threads = 2});
    const Eigen::Vector2d a = cam.Project(m.vertices.row(0).transpose());
    const Eigen::Vector2d b = cam.Project(m.vertices.row(1).transpose());
    const Eigen::Vector2d c = cam.Project(m.vertices.row(2).transpose());
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const bool got = rb.silhouette.at<uchar>(y, x) == 255;
        mismatches += got != StrictlyInside(a, b, c, x, y);
        covered += got;
        EXPECT_EQ(got, rb.face_id.at<int>(y, x) == 0);
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(covered, 1000);
}

TEST(RasterizerTest, PlaneAtKnownDepthAndTiltedPlane) {
  PinholeCamera cam = hoi::testing::CentredCamera(64, 48, 100);
  // Fronto-parallel square at z = 7.25 m filling the view.
  TriangleMesh plane;
  plane.vertices.resize(4, 3);
  plane.vertices << -5, -5, 7.25, 5, -5, 7.25, 5, 5, 7.25, -5, 5, 7.25;
  plane.faces.resize(2, 3);
  plane.faces << 0, 1, 2, 0, 2, 3;
  RasterBuffers rb = Rasterize(cam, plane);
  EXPECT_EQ(cv::countNonZero(rb.silhouette), 64 * 48);
  double lo = 0, hi = 0;
  cv::minMaxLoc(rb.depth, &lo, &hi);
  EXPECT_FLOAT_EQ(lo, 7.25f);
  EXPECT_FLOAT_EQ(hi, 7.25f);
  // Tilted plane z = 5 + 0.5·x through a perspective camera: depth is the ray–plane hit
  // (perspective-correct), not a screen-space linear blend of vertex depths.
  TriangleMesh tilted;
  tilted.vertices.resize(3, 3);
  tilted.vertices << -3, -3, 5 - 1.5, 3, -3, 5 + 1.5, 0, 4, 5;
  tilted.faces.resize(1, 3);
  tilted.faces << 0, 1, 2;
  rb = Rasterize(cam, tilted);
  int checked = 0;
  double max_err = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      if (rb.face_id.at<int>(y, x) != 0) continue;
      const double rx = (x - cam.cx) / cam.fx, ry = (y - cam.cy) / cam.fy;
      // z = 5 + 0.5·(rx·z)  →  z = 5 / (1 − 0.5·rx)
      const double z = 5.0 / (1.0 - 0.5 * rx);
      max_err = std::max(max_err, std::abs(rb.depth.at<float>(y, x) - z));
      // Barycentrics reproduce the 3D point on the pixel's ray.
      const cv::Vec3f b = rb.barycentric.at<cv::Vec3f>(y, x);
      EXPECT_NEAR(b[0] + b[1] + b[2], 1.0, 1e-5);
      const Eigen::Vector3d p = b[0] * tilted.vertices.row(0).transpose() + b[1] * tilted.vertices.row(1).transpose() +
                                b[2] * tilted.vertices.row(2).transpose();
      EXPECT_NEAR(p.x() / p.z(), rx, 1e-5);
      EXPECT_NEAR(p.y() / p.z(), ry, 1e-5);
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
  EXPECT_LT(max_err, 2e-5);
  // Empty pixels: depth 0, face −1, barycentrics 0.
  EXPECT_EQ(rb.depth.at<float>(47, 0), 0.0f);
  EXPECT_EQ(rb.face_id.at<int>(47, 0), -1);
  EXPECT_EQ(rb.barycentric.at<cv::Vec3f>(47, 0), cv::Vec3f(0, 0, 0));
}

TEST(RasterizerTest, MillimetreGapAt28MetresResolves) {
  const PinholeCamera cam = [] {
    PinholeCamera c;
    c.width = 80;
    c.height = 60;
    c.fx = c.fy = 9838.867;
    c.cx = 40;
    c.cy = 30;
    return c;
  }();
  const auto quad = [](double z, double half) {
    TriangleMesh m;
    m.vertices.resize(4, 3);
    m.vertices << -half, -half, z, half, -half, z, half, half, z, -half, half, z;
    m.faces.resize(2, 3);
    m.faces << 0, 1, 2, 0, 2, 3;
    return m;
  };
  const TriangleMesh near_quad = quad(28.000, 0.08);  // covers ~56 px
  const TriangleMesh far_quad = quad(28.001, 0.12);   // larger, 1 mm behind
  for (const bool near_first : {true, false}) {
    const std::vector<const TriangleMesh*> order = near_first ? std::vector<const TriangleMesh*>{&near_quad, &far_quad}
                                                              : std::vector<const TriangleMesh*>{&far_quad, &near_quad};
    const int near_index = near_first ? 0 : 1;
    const MultiRasterBuffers rb = RasterizeMany(cam, order);
    int near_px = 0, far_px = 0;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const int m = rb.mesh_id.at<int>(y, x);
        if (m < 0) continue;
        const double rx = (x - cam.cx) / cam.fx * 28.0, ry = (y - cam.cy) / cam.fy * 28.0;
        const bool in_near = std::abs(rx) <= 0.08 && std::abs(ry) <= 0.08;
        EXPECT_EQ(m == near_index, in_near) << x << "," << y;
        const double expect_z = m == near_index ? 28.000 : 28.001;
        EXPECT_NEAR(rb.depth.at<float>(y, x), expect_z, 1e-5);
        (m == near_index ? near_px : far_px) += 1;
      }
    }
    EXPECT_GT(near_px, 1000);
    EXPECT_GT(far_px, 1000);
  }
}

TEST(RasterizerTest, ThreadCountDoesNotChangeResults) {
  PinholeCamera cam = hoi::testing::CentredCamera(200, 150, 180);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), z(3.0, 3.5);
  TriangleMesh m;
  const int nf = 300;
  m.vertices.resize(3 * nf, 3);
  m.faces.resize(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d c(u(rng), u(rng) * 0.7, z(rng));
    for (int k = 0; k < 3; ++k) {
      m.vertices.row(3 * f + k) = (c + 0.3 * Eigen::Vector3d(u(rng), u(rng), 0.2 * u(rng))).transpose();
    }
    m.faces.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  const RasterBuffers one = Rasterize(cam, m, {.num_threads = 1});
  const RasterBuffers four = Rasterize(cam, m, {.num_threads = 4});
  EXPECT_EQ(cv::norm(one.depth, four.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.face_id, four.face_id, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.barycentric, four.barycentric, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(one.silhouette), 10000);
  // Without barycentrics: the other buffers are unchanged.
  const RasterBuffers no_bary = Rasterize(cam, m, {.num_threads = 2, .compute_barycentric = false});
  EXPECT_TRUE(no_bary.barycentric.empty());
  EXPECT_EQ(cv::norm(one.depth, no_bary.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.face_id, no_bary.face_id, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.silhouette, no_bary.silhouette, cv::NORM_INF), 0.0);
  // Nearest wins: each covered pixel holds the minimum depth over the faces covering it.
  cv::Mat min_depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0));
  for (int g = 0; g < nf; ++g) {
    const RasterBuffers single = Rasterize(cam, SingleFace(m, g), {.num_threads = 1});
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const float z = single.depth.at<float>(y, x);
        float& best = min_depth.at<float>(y, x);
        if (z > 0 && (best == 0 || z < best)) best = z;
      }
    }
  }
  EXPECT_EQ(cv::norm(one.depth, min_depth, cv::NORM_INF), 0.0);
}

TEST(RasterizerTest, BackfaceCulling) {
  const PinholeCamera cam = UnitCamera(10, 10);
  // CCW seen from the camera (at the origin looking down +z, y down): with vertices
  // (1,1) (8,1) (1,8) at z = 1 the normal (b−a)×(c−a) points along +z, i.e. away from the
  // camera: a back face.
  const TriangleMesh back = MeshFromPixels({{1, 1}, {8, 1}, {1, 8}}, {{0, 1, 2}});
  const TriangleMesh front = MeshFromPixels({{1, 1}, {8, 1}, {1, 8}}, {{0, 2, 1}});
  EXPECT_EQ(cv::countNonZero(Rasterize(cam, back, {.cull_backfaces = true}).silhouette), 0);
  EXPECT_GT(cv::countNonZero(Rasterize(cam, front, {.cull_backfaces = true}).silhouette), 20);
  EXPECT_GT(cv::countNonZero(Rasterize(cam, back).silhouette), 20);
}

TEST(RasterizerTest, NearPlaneClipping) {
  // A large floor-like triangle reaching behind the camera: visible where its points are in
  // front of the camera; compare with ray casting at each pixel centre.
  PinholeCamera cam = hoi::testing::CentredCamera(60, 40, 30);
  TriangleMesh m;
  m.vertices.resize(3, 3);
  m.vertices << -4, 1, -3, 4, 1, -3, 0, 1, 12;  // plane y = 1 (below the camera)
  m.faces.resize(1, 3);
  m.faces << 0, 1, 2;
  const RasterBuffers rb = Rasterize(cam, m);
  int mismatches = 0, covered = 0;
  const Eigen::Vector3d a = m.vertices.row(0), b = m.vertices.row(1), c = m.vertices.row(2);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d ray((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
      bool hit = false;
      double hit_z = 0;
      if (ray.y() > 0) {
        const double t = 1.0 / ray.y();
        const Eigen::Vector3d p = t * ray;
        // Inside the triangle in the plane (x, z).
        const auto e = [](const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q) {
          return (p1.x() - p0.x()) * (q.z() - p0.z()) - (p1.z() - p0.z()) * (q.x() - p0.x());
        };
        const double w0 = e(b, c, p), w1 = e(c, a, p), w2 = e(a, b, p);
        hit = (w0 > 0 && w1 > 0 && w2 > 0) || (w0 < 0 && w1 < 0 && w2 < 0);
        hit_z = p.z();
      }
      const bool got = rb.silhouette.at<uchar>(y, x) == 255;
      mismatches += got != hit;
      covered += got;
      if (got && hit) {
        EXPECT_NEAR(rb.depth.at<float>(y, x), hit_z, 1e-4 * hit_z);
      }
      if (got) {
        // Barycentrics of the original face, even on the clipped part.
        const cv::Vec3f bc = rb.barycentric.at<cv::Vec3f>(y, x);
        const Eigen::Vector3d p = bc[0] * a + bc[1] * b + bc[2] * c;
        EXPECT_NEAR(p.y(), 1.0, 1e-4);
        EXPECT_NEAR(p.z(), rb.depth.at<float>(y, x), 1e-3);
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(covered, 300);
  // Entirely behind the camera: nothing.
  TriangleMesh behind = m;
  behind.vertices.col(2).array() = -1.0;
  EXPECT_EQ(cv::countNonZero(Rasterize(cam, behind).silhouette), 0);
}

TEST(RasterizerTest, NoMeshesGivesEmptyBuffersOfCameraSize) {
  const PinholeCamera cam = UnitCamera(37, 29);  // sizes not multiples of the tile size
  const MultiRasterBuffers rb = RasterizeMany(cam, {});
  ASSERT_EQ(rb.depth.cols, 37);
  ASSERT_EQ(rb.depth.rows, 29);
  EXPECT_EQ(cv::countNonZero(rb.silhouette), 0);
  EXPECT_EQ(cv::countNonZero(rb.depth), 0);
  double lo = 0, hi = 0;
  cv::minMaxLoc(rb.face_id, &lo, &hi);
  EXPECT_EQ(lo, -1);
  EXPECT_EQ(hi, -1);
  cv::minMaxLoc(rb.mesh_id, &lo, &hi);
  EXPECT_EQ(hi, -1);
  EXPECT_EQ(cv::norm(rb.barycentric, cv::NORM_INF), 0.0);
}

TEST(RasterizerTest, RejectsBadMeshes) {
  const PinholeCamera cam = UnitCamera(10, 10);
  TriangleMesh m = MeshFromPixels({{1, 1}, {8, 1}, {1, 8}}, {{0, 1, 3}});
  EXPECT_THAT(hoi::testing::ErrorOf([&] { Rasterize(cam, m); }), ::testing::HasSubstr("face 0"));
  m.faces << 0, 1, 2;
  m.vertices(1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Rasterize(cam, m), hoi::Error);
  PinholeCamera bad = cam;
  bad.fx = 0;
  m.vertices(1, 0) = 8;
  EXPECT_THROW(Rasterize(bad, m), hoi::Error);
}

TriangleMesh Cube(const Eigen::Vector3d& centre, double half) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) = (centre + half * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1)).transpose();
  }
  // Outward CCW faces.
  m.faces.resize(12, 3);
  m.faces << 0, 2, 3, 0, 3, 1,  // z−
      4, 5, 7, 4, 7, 6,         // z+
      0, 1, 5, 0, 5, 4,         // y−
      2, 6, 7, 2, 7, 3,         // y+
      0, 4, 6, 0, 6, 2,         // x−
      1, 3, 7, 1, 7, 5;         // x+
  return m;
}

TEST(RasterizerTest, ClosedCubeCoversEachPixelOnceFromFrontFaces) {
  PinholeCamera cam;
  cam.width = 64;
  cam.height = 64;
  cam.fx = cam.fy = 60;
  cam.cx = cam.cy = 31.5;
  TriangleMesh cube = Cube(Eigen::Vector3d(0.1, -0.05, 3), 0.8);
  // Rotate so three faces are visible.
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c(0.1, -0.05, 3);
    cube.vertices.row(i) = (r * (cube.vertices.row(i).transpose() - c) + c).transpose();
  }
  const RasterBuffers all = Rasterize(cam, cube);
  const RasterBuffers culled = Rasterize(cam, cube, {.cull_backfaces = true});
  // Front faces alone tile the silhouette: each pixel once.
  cv::Mat count(cam.height, cam.width, CV_32SC1, cv::Scalar(0));
  for (int f = 0; f < 12; ++f) {
    const RasterBuffers s = Rasterize(cam, SingleFace(cube, f), {.cull_backfaces = true});
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) count.at<int>(y, x) += s.silhouette.at<uchar>(y, x) == 255;
  }
  double max_count = 0;
  cv::minMaxLoc(count, nullptr, &max_count);
  EXPECT_EQ(max_count, 1);
  EXPECT_EQ(cv::countNonZero(count), cv::countNonZero(all.silhouette));
  EXPECT_EQ(cv::norm(all.silhouette, culled.silhouette, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(all.face_id, culled.face_id, cv::NORM_INF), 0.0);
}

TEST(RenderShadedTest, LambertHeadlightColoursAndOpacity) {
  PinholeCamera cam;
  cam.width = 40;
  cam.height = 30;
  cam.fx = cam.fy = 400;
  cam.cx = 20;
  cam.cy = 15;
  TriangleMesh plane;
  plane.vertices.resize(4, 3);
  plane.vertices << -0.5, -0.5, 10, 0, -0.5, 10, 0, 0.5, 10, -0.5, 0.5, 10;  // left half of the view
  plane.faces.resize(2, 3);
  plane.faces << 0, 1, 2, 0, 2, 3;
  plane.colors.resize(4, 3);
  plane.colors.setZero();
  plane.colors.col(0).setOnes();  // red
  const cv::Mat img = RenderShaded(cam, {&plane});
  // Next to the principal point the view ray is along the normal: full intensity.
  EXPECT_EQ(img.at<cv::Vec3b>(15, 19), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(15, 30), cv::Vec3b(0, 0, 0));  // background, black
  // Over a white background at opacity 0.5.
  const cv::Mat white(cam.height, cam.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Mat half = RenderShaded(cam, {&plane}, white, {}, 0.5);
  EXPECT_EQ(half.at<cv::Vec3b>(15, 19), cv::Vec3b(255, 128, 128));
  EXPECT_EQ(half.at<cv::Vec3b>(15, 30), cv::Vec3b(255, 255, 255));
  // A plane tilted by 60° about the y axis, no colours: default_rgb, intensity ambient + 0.75·cos 60°.
  TriangleMesh tilted = plane;
  tilted.colors.resize(0, 3);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI / 3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d c(0, 0, 10);
    Eigen::Vector3d p = tilted.vertices.row(i).transpose();
    p.x() += 0.25;  // centre on the axis
    tilted.vertices.row(i) = (r * (p - c) + c).transpose();
  }
  const cv::Mat t = RenderShaded(cam, {&tilted}, cv::Mat(), {cv::Vec3b(0, 200, 100)});
  const cv::Vec3b centre = t.at<cv::Vec3b>(15, 20);
  const double intensity = kShadeAmbient + (1 - kShadeAmbient) * 0.5;
  EXPECT_NEAR(centre[1], 200 * intensity, 1.01);
  EXPECT_NEAR(centre[2], 100 * intensity, 1.01);
  EXPECT_EQ(centre[0], 0);
  EXPECT_THROW(RenderShaded(cam, {&plane}, cv::Mat(10, 10, CV_8UC3)), hoi::Error);
  EXPECT_THROW(RenderShaded(cam, {&plane}, cv::Mat(), {}, 1.5), hoi::Error);
}

TEST(RenderShadedTest, VertexColoursInterpolateAndNearerMeshWins) {
  PinholeCamera cam;
  cam.width = 50;
  cam.height = 50;
  cam.fx = cam.fy = 50;
  cam.cx = cam.cy = 24.5;
  TriangleMesh a;
  a.vertices.resize(4, 3);
  a.vertices << -1, -1, 2, 1, -1, 2, 1, 1, 2, -1, 1, 2;
  a.faces.resize(2, 3);
  a.faces << 0, 1, 2, 0, 2, 3;
  a.colors.resize(4, 3);
  a.colors << 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0;  // black left, white right
  TriangleMesh b = a;
  b.vertices.col(2).array() = 3.0;  // behind
  b.colors.resize(0, 3);
  const cv::Mat img = RenderShaded(cam, {&b, &a}, cv::Mat(), {cv::Vec3b(0, 0, 255), cv::Vec3b(0, 255, 0)});
  // Colour follows x: the grey level increases left to right (a is in front of b).
  const int left = img.at<cv::Vec3b>(25, 10)[0], mid = img.at<cv::Vec3b>(25, 25)[0],
            right = img.at<cv::Vec3b>(25, 40)[0];
  EXPECT_LT(left, mid);
  EXPECT_LT(mid, right);
  // Grey, not b's blue.
  EXPECT_EQ(img.at<cv::Vec3b>(25, 25)[0], img.at<cv::Vec3b>(25, 25)[2]);
}

TEST(DrawWireframeTest, HiddenEdgesAreNotDrawn) {
  PinholeCamera cam;
  cam.width = 101;
  cam.height = 101;
  cam.fx = cam.fy = 100;
  cam.cx = cam.cy = 50;
  // Axis-aligned cube straight ahead: the back face projects inside the front face.
  const TriangleMesh cube = Cube(Eigen::Vector3d(0, 0, 3), 0.5);
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(0, 0, 0));
  DrawWireframe(img, cam, cube, cv::Vec3b(255, 255, 0));
  const auto lit = [&](int x, int y) { return img.at<cv::Vec3b>(y, x) == cv::Vec3b(255, 255, 0); };
  // Front face z = 2.5: square of half-size 100·0.5/2.5 = 20 px around (50, 50).
  EXPECT_TRUE(lit(30, 40));
  EXPECT_TRUE(lit(70, 55));
  EXPECT_TRUE(lit(45, 30));
  EXPECT_TRUE(lit(55, 70));
  // Back face z = 3.5: half-size 14.3 px; its edges are hidden behind the front face.
  int hidden_lit = 0;
  for (int t = -10; t <= 10; ++t) {
    hidden_lit += lit(36, 50 + t) || lit(64, 50 + t) || lit(50 + t, 36) || lit(50 + t, 64);
  }
  EXPECT_EQ(hidden_lit, 0);
  // The front face's diagonal (a visible triangle edge) is drawn; far corners stay empty.
  int diagonal = 0;
  for (int t = -15; t <= 15; ++t) diagonal += lit(50 + t, 50 + t) || lit(50 + t, 50 - t);
  EXPECT_GE(diagonal, 25);
  EXPECT_FALSE(lit(5, 5));
  EXPECT_THROW(DrawWireframe(img, cam, cube, cv::Vec3b(1, 1, 1), 0), hoi::Error);
  cv::Mat small(10, 10, CV_8UC3);
  EXPECT_THROW(DrawWireframe(small, cam, cube, cv::Vec3b(1, 1, 1)), hoi::Error);
}

}  // namespace
}  // namespace hoi::camera
