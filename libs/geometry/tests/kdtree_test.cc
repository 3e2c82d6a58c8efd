#include "hoi/geometry/kdtree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "hoi/core/error.h"

namespace hoi::geometry {
namespace {

Points RandomPoints(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Points p(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) p(i, k) = static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5;
  return p;
}

TEST(KdTreeTest, MatchesBruteForce) {
  const Points pts = RandomPoints(3000, 1);
  const Points queries = RandomPoints(2000, 2) * 1.3;
  KdTree tree(pts);
  EXPECT_EQ(tree.Size(), 3000);
  Eigen::VectorXi idx;
  Eigen::VectorXd dist;
  tree.NearestAll(queries, &idx, &dist);
  for (int q = 0; q < queries.rows(); ++q) {
    Eigen::Index best;
    const double d2 = (pts.rowwise() - queries.row(q)).rowwise().squaredNorm().minCoeff(&best);
    ASSERT_EQ(idx(q), best) << q;
    ASSERT_NEAR(dist(q), std::sqrt(d2), 1e-15) << q;
    const auto single = tree.Nearest(queries.row(q).transpose());
    ASSERT_EQ(single.first, best);
    ASSERT_NEAR(single.second, d2, 1e-15);
  }
}

TEST(KdTreeTest, KNearestSortedAndCorrect) {
  const Points pts = RandomPoints(500, 3);
  KdTree tree(pts);
  const Eigen::Vector3d q(0.1, -0.2, 0.05);
  std::vector<int> idx;
  std::vector<double> d2;
  tree.KNearest(q, 10, &idx, &d2);
  ASSERT_EQ(idx.size(), 10u);
  std::vector<std::pair<double, int>> all;
  for (int i = 0; i < pts.rows(); ++i) all.push_back({(pts.row(i).transpose() - q).squaredNorm(), i});
  std::sort(all.begin(), all.end());
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(idx[k], all[k].second);
    EXPECT_NEAR(d2[k], all[k].first, 1e-15);
  }
  tree.KNearest(q, 1000, &idx, &d2);  // more than the tree holds
  EXPECT_EQ(idx.size(), 500u);
}

TEST(KdTreeTest, EmptyTreeThrowsOnQuery) {
  KdTree tree{Points(0, 3)};
  EXPECT_EQ(tree.Size(), 0);
  EXPECT_THROW(tree.Nearest(Eigen::Vector3d::Zero()), hoi::Error);
}

TEST(KdTreeTest, RejectsNonFinitePoints) {
  Points p = RandomPoints(10, 4);
  p(3, 1) = std::nan("");
  EXPECT_THROW(KdTree{p}, hoi::Error);
}

}  // namespace
}  // namespace hoi::geometry
