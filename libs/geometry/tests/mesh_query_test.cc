#include "hoi/geometry/mesh_query.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "hoi/core/error.h"
#include "test_shapes.h"

namespace hoi::geometry {
namespace {

Points RandomPoints(int n, double half, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Points p(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) p(i, k) = (2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0) * half;
  return p;
}

TEST(ClosestPointOnTriangleTest, Regions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Interior: projection onto the plane.
  ClosestPoint r = ClosestPointOnTriangle({0.2, 0.3, 2.0}, a, b, c);
  EXPECT_NEAR(r.distance, 2.0, 1e-15);
  EXPECT_LT((r.point - Eigen::Vector3d(0.2, 0.3, 0)).norm(), 1e-15);
  EXPECT_LT((r.barycentric - Eigen::Vector3d(0.5, 0.2, 0.3)).norm(), 1e-15);
  // Vertex region of a.
  r = ClosestPointOnTriangle({-1, -1, 0}, a, b, c);
  EXPECT_NEAR(r.distance, std::sqrt(2.0), 1e-15);
  EXPECT_LT((r.barycentric - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  // Edge bc: the hypotenuse, distance from (1,1,0) is √2/2.
  r = ClosestPointOnTriangle({1, 1, 0}, a, b, c);
  EXPECT_NEAR(r.distance, std::sqrt(0.5), 1e-15);
  EXPECT_LT((r.point - Eigen::Vector3d(0.5, 0.5, 0)).norm(), 1e-15);
  // Degenerate triangle (all on a line) still returns the distance to the segment.
  r = ClosestPointOnTriangle({0.5, 1, 0}, a, b, Eigen::Vector3d(2, 0, 0));
  EXPECT_NEAR(r.distance, 1.0, 1e-15);
}

TEST(MeshQueryTest, ClosestMatchesBruteForce) {
  const auto s = testing::Icosphere(3, 0.4);
  MeshQuery q(s.vertices, s.faces);
  const Points pts = RandomPoints(500, 0.8, 11);
  const Eigen::VectorXd d = q.Distances(pts);
  for (int i = 0; i < pts.rows(); ++i) {
    const Eigen::Vector3d p = pts.row(i).transpose();
    double best = std::numeric_limits<double>::infinity();
    int best_f = -1;
    for (int f = 0; f < s.faces.rows(); ++f) {
      const double di =
          ClosestPointOnTriangle(p, s.vertices.row(s.faces(f, 0)).transpose(),
                                 s.vertices.row(s.faces(f, 1)).transpose(), s.vertices.row(s.faces(f, 2)).transpose())
              .distance;
      if (di < best) best = di, best_f = f;
    }
    ASSERT_NEAR(d(i), best, 1e-14) << i;
    const ClosestPoint c = q.Closest(p);
    ASSERT_NEAR(c.distance, best, 1e-14);
    // The reported face and barycentrics reproduce the point.
    const Eigen::Vector3d rebuilt = c.barycentric(0) * s.vertices.row(s.faces(c.face, 0)).transpose() +
                                    c.barycentric(1) * s.vertices.row(s.faces(c.face, 1)).transpose() +
                                    c.barycentric(2) * s.vertices.row(s.faces(c.face, 2)).transpose();
    ASSERT_LT((rebuilt - c.point).norm(), 1e-14);
    (void)best_f;
  }
}

TEST(MeshQueryTest, CubeDistances) {
  const auto s = testing::Cube(0.5);
  MeshQuery q(s.vertices, s.faces);
  EXPECT_NEAR(q.Closest({0, 0, 0}).distance, 0.5, 1e-15);
  EXPECT_NEAR(q.Closest({0.1, 0.2, 0.4}).distance, 0.1, 1e-15);
  EXPECT_NEAR(q.Closest({1.5, 1.5, 0}).distance, std::sqrt(2.0), 1e-15);  // nearest = edge
}

TEST(MeshQueryTest, WindingNumberInsideOutsideClosedMesh) {
  const auto s = testing::Cube(0.5);
  MeshQuery q(s.vertices, s.faces);
  EXPECT_NEAR(q.WindingNumberExact({0, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(q.WindingNumberExact({0.49, -0.3, 0.2}), 1.0, 1e-12);
  EXPECT_NEAR(q.WindingNumberExact({0.51, 0, 0}), 0.0, 1e-12);
  EXPECT_NEAR(q.WindingNumberExact({3, -2, 1}), 0.0, 1e-12);
  EXPECT_NEAR(q.WindingNumber({0, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(q.WindingNumber({30, -20, 10}), 0.0, 1e-9);
  // Reversed orientation gives −1 inside.
  Faces flipped = s.faces;
  flipped.col(1).swap(flipped.col(2));
  MeshQuery r(s.vertices, flipped);
  EXPECT_NEAR(r.WindingNumberExact({0.1, 0.1, 0.1}), -1.0, 1e-12);
}

TEST(MeshQueryTest, WindingNumberHalfAtCentreOfHemisphere) {
  // Keep the faces of the upper half of a sphere: the centre sees half the solid angle.
  const auto s = testing::Icosphere(4, 1.0);
  std::vector<int> keep;
  for (int f = 0; f < s.faces.rows(); ++f) {
    double z = 0;
    for (int k = 0; k < 3; ++k) z += s.vertices(s.faces(f, k), 2);
    if (z > 0) keep.push_back(f);
  }
  Faces half(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) half.row(static_cast<Eigen::Index>(i)) = s.faces.row(keep[i]);
  MeshQuery q(s.vertices, half);
  // The ragged rim of the icosphere is not exactly the equator; 0.5 within a few 1e-2.
  EXPECT_NEAR(q.WindingNumberExact({0, 0, 0}), 0.5, 0.03);
  EXPECT_NEAR(q.WindingNumber({0, 0, 0}), q.WindingNumberExact({0, 0, 0}), 1e-3);
}

TEST(MeshQueryTest, FastWindingAgreesWithExact) {
  const auto s = testing::Icosphere(5, 0.5);  // 20,480 triangles
  MeshQuery q(s.vertices, s.faces);
  const Points pts = RandomPoints(400, 0.9, 5);
  const Eigen::VectorXd fast = q.WindingNumbers(pts);
  double max_err = 0;
  int inside = 0;
  for (int i = 0; i < pts.rows(); ++i) {
    const Eigen::Vector3d p = pts.row(i).transpose();
    const double exact = q.WindingNumberExact(p);
    max_err = std::max(max_err, std::abs(fast(i) - exact));
    ASSERT_NEAR(fast(i), q.WindingNumber(p), 1e-15);
    const bool in = p.norm() < 0.5;
    // Exact inside test away from the surface (the faceted sphere is within 1e-3 of radius 0.5).
    if (std::abs(p.norm() - 0.5) > 2e-3) {
      EXPECT_EQ(exact > 0.5, in) << p.transpose();
    }
    inside += in;
  }
  EXPECT_LT(max_err, 1e-3);
  EXPECT_GT(inside, 20);  // the sample really covers both sides
}

TEST(MeshQueryTest, RejectsBadFaces) {
  const auto s = testing::Cube(0.5);
  Faces bad = s.faces;
  bad(3, 1) = 8;
  EXPECT_THROW(MeshQuery(s.vertices, bad), hoi::Error);
  EXPECT_THROW(MeshQuery(s.vertices, Faces(0, 3)), hoi::Error);
}

}  // namespace
}  // namespace hoi::geometry
