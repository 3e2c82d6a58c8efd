#include "hoi/geometry/chamfer.h"

#include <gtest/gtest.h>

#include "hoi/core/error.h"
#include "test_shapes.h"

namespace hoi::geometry {
namespace {

TEST(ChamferTest, CubeAgainstShiftedCopyIsTwiceTheShift) {
  const Points cube = testing::Cube(0.5).vertices;
  Points shifted = cube;
  shifted.col(0).array() += 0.1;
  const ChamferResult r = ChamferDistances(cube, shifted);
  EXPECT_NEAR(r.a_to_b, 0.1, 1e-12);
  EXPECT_NEAR(r.b_to_a, 0.1, 1e-12);
  EXPECT_NEAR(ChamferDistance(cube, shifted), 0.2, 1e-12);  // not squared: 0.02 would be wrong
  EXPECT_EQ(ChamferDistance(cube, cube), 0.0);
}

TEST(ChamferTest, DirectionsDifferForUnequalSets) {
  Points a(1, 3), b(3, 3);
  a << 0, 0, 0;
  b << 0, 0, 0, 1, 0, 0, 0, 3, 0;
  const ChamferResult r = ChamferDistances(a, b);
  EXPECT_NEAR(r.a_to_b, 0.0, 1e-15);
  EXPECT_NEAR(r.b_to_a, 4.0 / 3.0, 1e-15);
  EXPECT_THROW(ChamferDistance(Points(0, 3), b), hoi::Error);
}

}  // namespace
}  // namespace hoi::geometry
