#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hoi/core/error.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/errors.h"

namespace hoi::mesh {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(MeshOpsTest, BoxVolumeAreaAndOrientation) {
  TriangleMesh box = MakeBox({0.5, 1.0, 1.5});  // 1 × 2 × 3 m
  EXPECT_NEAR(SignedVolume(box), 6.0, 1e-12);
  EXPECT_NEAR(SurfaceArea(box), 2 * (2 + 3 + 6), 1e-12);
  // Reversed faces flip the sign of the volume.
  box.faces.col(1).swap(box.faces.col(2));
  EXPECT_NEAR(SignedVolume(box), -6.0, 1e-12);
}

TEST(MeshOpsTest, SphereVolumeConvergesToFourThirdsPi) {
  const TriangleMesh s = MakeIcosphere(5, 1.0);
  EXPECT_EQ(s.NumVertices(), 10 * 1024 + 2);
  EXPECT_EQ(s.NumFaces(), 20 * 1024);
  // Inscribed polyhedron: slightly less than 4π/3 (≈4.18879), within 0.1 %.
  const double v = SignedVolume(s);
  EXPECT_LT(v, 4.0 / 3.0 * kPi);
  EXPECT_NEAR(v, 4.0 / 3.0 * kPi, 4e-3);
  EXPECT_NEAR(SurfaceArea(s), 4 * kPi, 1.3e-2);
}

TEST(MeshOpsTest, OpenGridAndCylinderHaveTheirAreasAndUpwardOrOutwardNormals) {
  const TriangleMesh g = MakeGrid(4, 0.5);  // 1.5 × 1.5 m
  EXPECT_EQ(g.NumVertices(), 16);
  EXPECT_EQ(g.NumFaces(), 18);
  EXPECT_NEAR(SurfaceArea(g), 2.25, 1e-12);
  EXPECT_EQ(g.vertices.row(2 + 4 * 3), Eigen::RowVector3d(1.0, 1.5, 0));  // vertex (i, j) = i + n·j
  for (int f = 0; f < g.NumFaces(); ++f) {
    const Eigen::Vector3d a = g.vertices.row(g.faces(f, 0)), b = g.vertices.row(g.faces(f, 1)),
                          c = g.vertices.row(g.faces(f, 2));
    EXPECT_GT((b - a).cross(c - a).z(), 0) << f;  // counter-clockwise seen from +z
  }
  const TriangleMesh c = MakeOpenCylinder(64, 3, 0.1, 0.4);
  EXPECT_EQ(c.NumVertices(), 192);
  EXPECT_EQ(c.NumFaces(), 256);
  EXPECT_NEAR(SurfaceArea(c), 64 * 2 * 0.1 * std::sin(M_PI / 64) * 0.4, 1e-12);  // the prism's side
  for (int f = 0; f < c.NumFaces(); ++f) {
    const Eigen::Vector3d a = c.vertices.row(c.faces(f, 0)), b = c.vertices.row(c.faces(f, 1)),
                          d = c.vertices.row(c.faces(f, 2));
    const Eigen::Vector3d centre = (a + b + d) / 3;
    EXPECT_GT((b - a).cross(d - a).dot(Eigen::Vector3d(centre.x(), centre.y(), 0)), 0) << f;  // outward
  }
  EXPECT_THROW(MakeGrid(1, 0.5), Error);
  EXPECT_THROW(MakeOpenCylinder(2, 3, 0.1, 0.4), Error);
}

TEST(MeshOpsTest, TransformedScalesVolumeByCube) {
  const TriangleMesh box = MakeBox({1, 1, 1});
  geometry::Sim3 t;
  t.scale = 2.0;
  t.rotation = geometry::RotationFromAxisAngle({0.3, 0.2, -0.1});
  t.translation = {1, 2, 3};
  const TriangleMesh moved = box.Transformed(t);
  EXPECT_NEAR(SignedVolume(moved), 8.0 * 8.0, 1e-10);
  EXPECT_LT((moved.VertexCentroid() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
}

TEST(MeshOpsTest, ValidateNamesTheProblem) {
  TriangleMesh m = MakeBox({1, 1, 1});
  m.Validate("box");
  m.faces(5, 2) = -1;
  EXPECT_EQ(hoi::testing::ErrorOf([&] { m.Validate("box.obj"); }),
            "box.obj: face 5 has vertex index -1 out of range [0, 8)");
  m = MakeBox({1, 1, 1});
  m.colors.resize(3, 3);
  EXPECT_THROW(m.Validate("box"), hoi::Error);
  m = MakeBox({1, 1, 1});
  m.vertices(2, 0) = INFINITY;
  EXPECT_THROW(m.Validate("box"), hoi::Error);
  EXPECT_THROW(TriangleMesh().VertexCentroid(), hoi::Error);
}

TEST(SampleSurfaceTest, DeterministicOnSurfaceAndAreaUniform) {
  // Box 1 × 1 × 4: the four long sides hold 16 of the 18 m² of surface.
  const TriangleMesh box = MakeBox({0.5, 0.5, 2.0});
  const SurfaceSamples a = SampleSurface(box, 20000, 42);
  const SurfaceSamples b = SampleSurface(box, 20000, 42);
  const SurfaceSamples c = SampleSurface(box, 20000, 43);
  EXPECT_EQ((a.points - b.points).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT((a.points - c.points).cwiseAbs().maxCoeff(), 0.1);
  int on_caps = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d bc = a.barycentric.row(i).transpose();
    ASSERT_GE(bc.minCoeff(), 0.0);
    ASSERT_NEAR(bc.sum(), 1.0, 1e-12);
    const int f = a.faces(i);
    const Eigen::Vector3d p = bc(0) * box.vertices.row(box.faces(f, 0)).transpose() +
                              bc(1) * box.vertices.row(box.faces(f, 1)).transpose() +
                              bc(2) * box.vertices.row(box.faces(f, 2)).transpose();
    ASSERT_LT((p - a.points.row(i).transpose()).norm(), 1e-15);
    if (std::abs(std::abs(p.z()) - 2.0) < 1e-12) ++on_caps;
  }
  // Expected 2/18 of the samples on the two caps: 2222 ± 3σ (σ ≈ 44).
  EXPECT_NEAR(on_caps, 20000.0 * 2 / 18, 140);
  // Fixed seed, fixed numbers on every platform: std::mt19937_64's raw output is specified
  // bit for bit by the standard, and the conversion to doubles is our own.
  const SurfaceSamples two = SampleSurface(box, 2, 7);
  EXPECT_EQ(two.faces(0), 9);
  EXPECT_EQ(two.faces(1), 11);
  EXPECT_NEAR(two.points(0, 1), -0.35992170601288431, 1e-15);
  EXPECT_NEAR(two.points(0, 2), 1.8972835727314363, 1e-15);
  EXPECT_NEAR(two.points(1, 1), 0.479292625083313, 1e-15);
  EXPECT_THROW(SampleSurface(TriangleMesh(), 10, 1), hoi::Error);
}

}  // namespace
}  // namespace hoi::mesh
