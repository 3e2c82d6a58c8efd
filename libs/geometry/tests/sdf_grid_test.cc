#include "hoi/geometry/sdf_grid.h"

#include <gtest/gtest.h>

#include "hoi/core/error.h"
#include "test_shapes.h"

namespace hoi::geometry {
namespace {

TEST(InsideDistanceGridTest, CubeValuesAndInterpolation) {
  const auto s = testing::Cube(0.5);
  const MeshQuery q(s.vertices, s.faces);
  const InsideDistanceGrid g(q, 32, 1.2);
  EXPECT_EQ(g.Resolution(), 32);
  EXPECT_NEAR(g.Lower().x(), -0.6, 1e-12);
  EXPECT_NEAR(g.Upper().z(), 0.6, 1e-12);
  ASSERT_EQ(g.Values().size(), 32u * 32 * 32);
  // Node (x, y, z) = lo + i·1.2/31; node 15 is at −0.6 + 15·1.2/31 = −0.019355, inside.
  const double c = -0.6 + 15 * 1.2 / 31;
  EXPECT_NEAR(g.Values()[15 + 32 * (15 + 32 * 15)], 0.5 + c, 1e-12);  // nearest face x = −0.5
  EXPECT_EQ(g.Values()[0], 0.0);                                      // corner node, outside
  // At a node the sample equals the node value; between nodes it interpolates linearly.
  EXPECT_NEAR(g.Sample({c, c, c}), 0.5 + c, 1e-12);
  const double c2 = -0.6 + 16 * 1.2 / 31;
  EXPECT_NEAR(g.Sample({0.5 * (c + c2), c, c}),
              0.5 * (g.Values()[15 + 32 * (15 + 32 * 15)] + g.Values()[16 + 32 * (15 + 32 * 15)]), 1e-12);
  EXPECT_EQ(g.Sample({0.7, 0, 0}), 0.0);   // outside the grid
  EXPECT_EQ(g.Sample({0.55, 0, 0}), 0.0);  // inside the grid, outside the mesh: every node 0
  // Deep inside a 1 m cube, the interpolated depth is close to the true depth 0.5 − |x|max.
  EXPECT_NEAR(g.Sample({0.2, 0.1, -0.05}), 0.3, 0.02);
  EXPECT_THROW(InsideDistanceGrid(q, 1), hoi::Error);
}

}  // namespace
}  // namespace hoi::geometry
