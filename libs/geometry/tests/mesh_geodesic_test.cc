#include "hoi/geometry/mesh_geodesic.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "hoi/core/error.h"
#include "hoi/mesh/primitives.h"

namespace hoi::geometry {
namespace {

// Vertex (i, j) of mesh::MakeGrid(n, …).
struct Grid {
  int n;
  mesh::TriangleMesh m;
  Grid(int n_, double h) : n(n_), m(mesh::MakeGrid(n_, h)) {}
  int Id(int i, int j) const { return i + n * j; }
};

TEST(EdgeGraphDistancesTest, FlatGridIsExactAlongEdgesAndAnUpperBoundAcrossFaces) {
  const Grid g(11, 0.01);
  const std::vector<double> d = EdgeGraphDistances(g.m.vertices, g.m.faces, {g.Id(5, 5)});
  EXPECT_DOUBLE_EQ(d[g.Id(5, 5)], 0.0);
  // Along a row and along the diagonals of the triangulation: the Euclidean distance.
  EXPECT_NEAR(d[g.Id(9, 5)], 0.04, 1e-15);
  EXPECT_NEAR(d[g.Id(5, 0)], 0.05, 1e-15);
  EXPECT_NEAR(d[g.Id(8, 8)], 0.03 * std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(d[g.Id(2, 2)], 0.03 * std::sqrt(2.0), 1e-15);
  // Off the edge directions the edge graph is longer than the straight line on the plane:
  // (2, 1) cells: one diagonal and one edge, √2 + 1 against √5 (+8.0 %).
  EXPECT_NEAR(d[g.Id(7, 6)], 0.01 * (std::sqrt(2.0) + 1), 1e-15);
  EXPECT_NEAR(d[g.Id(7, 6)] / (0.01 * std::sqrt(5.0)) - 1, 0.0796, 1e-4);
  // Across the diagonals, (1, −1): two edges against √2 (+41 %), the worst direction.
  EXPECT_NEAR(d[g.Id(6, 4)], 0.02, 1e-15);
  // Every figure is at least the Euclidean distance (a path on the surface is never shorter).
  for (int v = 0; v < g.m.NumVertices(); ++v) {
    EXPECT_GE(d[v] + 1e-15, (g.m.vertices.row(v) - g.m.vertices.row(g.Id(5, 5))).norm()) << v;
  }
}

TEST(EdgeGraphDistancesTest, CylinderRingIsThePolygonArcAndTheAxisIsExact) {
  const int segments = 32, rings = 5;
  const double r = 0.1, height = 0.4;
  const mesh::TriangleMesh c = mesh::MakeOpenCylinder(segments, rings, r, height);
  auto id = [&](int s, int k) { return s + segments * k; };
  const std::vector<double> d = EdgeGraphDistances(c.vertices, c.faces, {id(0, 0)});
  // Up the generatrix: the height, exactly.
  EXPECT_NEAR(d[id(0, rings - 1)], height, 1e-15);
  // Half way round the bottom ring: 16 chords of 2r·sin(π/32), the polygon's half perimeter;
  // the smooth cylinder's arc πr is 0.16 % longer (the mesh's own discretisation, not the graph's).
  const double chords = segments / 2 * 2 * r * std::sin(M_PI / segments);
  EXPECT_NEAR(d[id(segments / 2, 0)], chords, 1e-14);
  EXPECT_NEAR(1 - chords / (M_PI * r), 0.0016, 1e-4);
}

TEST(EdgeGraphDistancesTest, UnreachableAndEmptySourcesAreInfiniteAndBadIndicesThrow) {
  Points v(6, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0;
  Faces f(2, 3);
  f << 0, 1, 2, 3, 4, 5;
  const std::vector<double> d = EdgeGraphDistances(v, f, {0});
  EXPECT_DOUBLE_EQ(d[1], 1.0);
  EXPECT_TRUE(std::isinf(d[4]));
  for (double x : EdgeGraphDistances(v, f, {})) EXPECT_TRUE(std::isinf(x));
  EXPECT_THROW(EdgeGraphDistances(v, f, {6}), Error);
  f(1, 2) = 9;
  EXPECT_THROW(EdgeGraphDistances(v, f, {0}), Error);
}

// Against true geodesics on a curved, irregularly triangulated surface: an icosphere (level 4,
// r = 10 cm), where the geodesic between two vertices is r times the angle between them. The
// distances from vertex 0 over the great circle, for every vertex more than 2 cm away, sorted.
struct Ratios {
  std::vector<double> sorted;
  double mean = 0;
  double median() const { return sorted[sorted.size() / 2]; }
};
using DistanceFunction = std::vector<double> (*)(const Points&, const Faces&, const std::vector<int>&);
Ratios IcosphereRatios(DistanceFunction distances, const char* what) {
  const double r = 0.1;
  const mesh::TriangleMesh s = mesh::MakeIcosphere(4, r);
  const std::vector<double> d = distances(s.vertices, s.faces, {0});
  const Eigen::Vector3d a = s.vertices.row(0).transpose().normalized();
  Ratios out;
  for (int v = 1; v < s.NumVertices(); ++v) {
    const double geodesic = r * std::acos(std::clamp(a.dot(s.vertices.row(v).transpose().normalized()), -1.0, 1.0));
    if (geodesic > 0.02) out.sorted.push_back(d[v] / geodesic);
  }
  std::sort(out.sorted.begin(), out.sorted.end());
  for (double x : out.sorted) out.mean += x / static_cast<double>(out.sorted.size());
  std::printf(
      "icosphere level 4, %zu vertices > 2 cm away, %s / great circle: mean %.4f median %.4f max %.4f "
      "min %.4f\n",
      out.sorted.size(), what, out.mean, out.median(), out.sorted.back(), out.sorted.front());
  return out;
}

TEST(EdgeGraphDistancesTest, IcosphereOverestimatesTheGreatCircleByAMeasuredMargin) {
  const Ratios q = IcosphereRatios(&EdgeGraphDistances, "edge graph");
  // Measured (docs/metrics.md §8): mean 1.0847, median 1.0732, max 1.2303, min 0.9998 (the
  // polyhedron's chords run inside the sphere, so a path along edges can be a hair shorter).
  EXPECT_NEAR(q.mean, 1.0847, 5e-4);
  EXPECT_NEAR(q.median(), 1.0732, 5e-4);
  EXPECT_NEAR(q.sorted.back(), 1.2303, 5e-4);
  EXPECT_GT(q.sorted.front(), 0.999);
}

TEST(FastMarchingDistancesTest, FlatGridIsExactInEveryDirection) {
  const mesh::TriangleMesh g = mesh::MakeGrid(11, 0.01);
  const int source = 5 + 11 * 5;
  const std::vector<double> d = FastMarchingDistances(g.vertices, g.faces, {source});
  double worst = 0;
  for (int v = 0; v < g.NumVertices(); ++v) {
    worst = std::max(worst, std::abs(d[v] - (g.vertices.row(v) - g.vertices.row(source)).norm()));
  }
  EXPECT_LT(worst, 1e-13);  // (2, 1) cells: √5, not √2 + 1; (1, −1): √2, not 2
}

TEST(FastMarchingDistancesTest, IcosphereAgainstTheGreatCircle) {
  const Ratios q = IcosphereRatios(&FastMarchingDistances, "fast marching");
  // Measured: mean 0.9969, median 0.9970, max 0.9998, min 0.9870 (the edge graph: 1.0847 mean,
  // 1.2303 max, above).
  EXPECT_NEAR(q.mean, 0.9969, 5e-4);
  EXPECT_LT(q.sorted.back(), 1.0);
  EXPECT_GT(q.sorted.front(), 0.986);
}

TEST(FastMarchingDistancesTest, CylinderUnreachableAndBadIndices) {
  const mesh::TriangleMesh c = mesh::MakeOpenCylinder(32, 5, 0.1, 0.4);
  const std::vector<double> d = FastMarchingDistances(c.vertices, c.faces, {0});
  EXPECT_NEAR(d[32 * 4], 0.4, 1e-15);                             // up the generatrix
  EXPECT_NEAR(d[16], 16 * 2 * 0.1 * std::sin(M_PI / 32), 1e-14);  // round the ring: the polygon
  Points v(6, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0;
  Faces f(2, 3);
  f << 0, 1, 2, 3, 4, 5;
  EXPECT_TRUE(std::isinf(FastMarchingDistances(v, f, {0})[4]));
  EXPECT_THROW(FastMarchingDistances(v, f, {6}), Error);
}

}  // namespace
}  // namespace hoi::geometry
