#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "hoi/core/error.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/test_data.h"

namespace hoi::mesh {
namespace {

// Every edge shared by exactly two faces, with opposite directions (closed, oriented manifold).
bool IsClosedManifold(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < m.NumFaces(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{m.faces(f, k), m.faces(f, (k + 1) % 3)}];
  for (const auto& [e, n] : directed) {
    if (n != 1) return false;
    const auto it = directed.find({e.second, e.first});
    if (it == directed.end() || it->second != 1) return false;
  }
  return true;
}

// Midpoint 1-to-4 subdivision (flat: new vertices stay on the old faces).
TriangleMesh Subdivide(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::RowVector3d> v;
  for (int i = 0; i < m.NumVertices(); ++i) v.push_back(m.vertices.row(i));
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    v.push_back(0.5 * (v[a] + v[b]));
    return mid[key] = static_cast<int>(v.size()) - 1;
  };
  TriangleMesh out;
  out.faces.resize(4 * m.NumFaces(), 3);
  for (int f = 0; f < m.NumFaces(); ++f) {
    const int a = m.faces(f, 0), b = m.faces(f, 1), c = m.faces(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.faces.row(4 * f) << a, ab, ca;
    out.faces.row(4 * f + 1) << b, bc, ab;
    out.faces.row(4 * f + 2) << c, ca, bc;
    out.faces.row(4 * f + 3) << ab, bc, ca;
  }
  out.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) out.vertices.row(static_cast<Eigen::Index>(i)) = v[i];
  return out;
}

TEST(DecimateTest, SphereKeepsVolumeShapeAndManifold) {
  TriangleMesh s = MakeIcosphere(5, 0.5);  // 10,242 vertices
  s.colors.resize(s.NumVertices(), 3);
  for (int i = 0; i < s.NumVertices(); ++i) s.colors.row(i) << 1.0f, static_cast<float>(s.vertices(i, 2) + 0.5), 0.0f;
  const TriangleMesh d = Decimate(s, 1000);
  EXPECT_NEAR(d.NumVertices(), 1000, 10);
  EXPECT_EQ(d.NumFaces(), 2 * d.NumVertices() - 4);  // Euler: closed genus-0 surface
  EXPECT_TRUE(IsClosedManifold(d));
  EXPECT_NEAR(SignedVolume(d) / SignedVolume(s), 1.0, 0.01);
  // Vertices stay on the sphere (within 1 % of the radius).
  for (int i = 0; i < d.NumVertices(); ++i) ASSERT_NEAR(d.vertices.row(i).norm(), 0.5, 0.005) << i;
  // Colours interpolated along collapsed edges: green still tracks height.
  ASSERT_TRUE(d.HasColors());
  for (int i = 0; i < d.NumVertices(); ++i) ASSERT_NEAR(d.colors(i, 1), d.vertices(i, 2) + 0.5, 0.03) << i;
}

TEST(DecimateTest, BoxCornersSurviveHeavyDecimation) {
  // A subdivided box: flat faces cost nothing to collapse, the 8 corners must remain.
  TriangleMesh box = MakeBox({1, 1, 1});
  for (int level = 0; level < 4; ++level) box = Subdivide(box);
  ASSERT_EQ(box.NumFaces(), 12 * 256);
  const TriangleMesh d = Decimate(box, 50);
  EXPECT_LE(d.NumVertices(), 50);
  EXPECT_NEAR(SignedVolume(d), 8.0, 1e-9);  // flat faces and kept corners: exact
  EXPECT_TRUE(IsClosedManifold(d));
  for (int c = 0; c < 8; ++c) {
    const Eigen::RowVector3d corner((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
    EXPECT_LT((d.vertices.rowwise() - corner).rowwise().norm().minCoeff(), 1e-6) << corner;
  }
}

TEST(DecimateTest, SheepObjectTo4000Vertices) {
  const auto path = hoi::testing::TestData("open3dhoi/sheep") / "obj_annot1.obj";
  HOI_SKIP_WITHOUT_TEST_DATA(path);
  const TriangleMesh m = ReadMesh(path);
  const TriangleMesh d = Decimate(m, 4000);
  EXPECT_NEAR(d.NumVertices(), 4000, 40);
  EXPECT_TRUE(d.HasColors());
  d.Validate("decimated sheep");
  EXPECT_NEAR(SignedVolume(d) / SignedVolume(m), 1.0, 0.02);
  // Decimated vertices stay close to the original surface (≤ 1 % of the object size 0.36 m).
  const geometry::MeshQuery q(m.vertices, m.faces);
  EXPECT_LT(q.Distances(d.vertices).maxCoeff(), 0.0036);
}

TEST(DecimateTest, NoOpAndBadTarget) {
  const TriangleMesh s = MakeIcosphere(1);
  EXPECT_EQ(Decimate(s, 1000).NumVertices(), s.NumVertices());
  EXPECT_THROW(Decimate(s, 2), hoi::Error);
}

}  // namespace
}  // namespace hoi::mesh
