#include "hoi/geometry/registration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "hoi/core/error.h"
#include "test_shapes.h"

namespace hoi::geometry {
namespace {

double U(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// A bumpy ellipsoid (distinct principal axes) with colours that vary over the surface.
void MakeObject(Points* p, Colors* c) {
  const auto s = testing::Icosphere(4, 1.0);
  *p = s.vertices;
  c->resize(p->rows(), 3);
  for (Eigen::Index i = 0; i < p->rows(); ++i) {
    const Eigen::Vector3d v = p->row(i).transpose();
    // Bumps without any symmetry, so that the shape alone fixes the pose.
    const double bump = 1.0 + 0.05 * std::sin(7 * v.x() + 3 * v.y() + 1) * std::cos(5 * v.y() - 2 * v.z() + 0.5);
    p->row(i) << 0.30 * bump * v.x(), 0.18 * bump * v.y(), 0.10 * bump * v.z();
    // Quantised like 8-bit colours, so many points share a colour.
    c->row(i) << std::round(255 * (0.5 + 0.5 * v.x())) / 255, std::round(255 * (0.5 + 0.4 * v.y() * v.z())) / 255,
        std::round(255 * 0.3) / 255;
  }
}

TEST(RegistrationTest, RecoversRandomSimilarityWithShuffledOrder) {
  Points src;
  Colors src_c;
  MakeObject(&src, &src_c);
  std::mt19937_64 rng(2024);
  for (int trial = 0; trial < 3; ++trial) {
    Sim3 truth;
    const Eigen::Vector3d axis = Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    truth.rotation = RotationFromAxisAngle(axis * (0.3 + 2.5 * U(rng)));
    truth.scale = 0.7 + 0.8 * U(rng);
    truth.translation = Eigen::Vector3d(U(rng), U(rng), 28 + U(rng));
    std::vector<int> perm(static_cast<std::size_t>(src.rows()));
    for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int>(i);
    std::shuffle(perm.begin(), perm.end(), rng);
    const Points moved = truth.Apply(src);
    Points dst(src.rows(), 3);
    Colors dst_c(src.rows(), 3);
    for (Eigen::Index i = 0; i < src.rows(); ++i) {
      dst.row(perm[static_cast<std::size_t>(i)]) = moved.row(i);
      dst_c.row(perm[static_cast<std::size_t>(i)]) = src_c.row(i);
    }
    RegistrationResult r;
    const Sim3 t = RegisterSimilarity(src, &src_c, dst, &dst_c, {}, &r);
    EXPECT_NEAR(t.scale, truth.scale, 1e-9) << trial;
    EXPECT_LT(RotationAngle(t.rotation, truth.rotation), 1e-9) << trial;
    EXPECT_LT((t.translation - truth.translation).norm(), 1e-7) << trial;
    EXPECT_TRUE(r.one_to_one) << trial;
    EXPECT_TRUE(r.converged) << trial;
    EXPECT_LT(r.rms, 1e-9) << trial;
    for (Eigen::Index i = 0; i < src.rows(); ++i) ASSERT_EQ(r.dst_index(i), perm[static_cast<std::size_t>(i)]) << trial;
  }
}

TEST(RegistrationTest, WorksWithoutColoursForModerateMotion) {
  Points src;
  Colors unused;
  MakeObject(&src, &unused);
  Sim3 truth;
  truth.rotation = RotationFromAxisAngle({0.05, -0.1, 0.08});
  truth.scale = 1.05;
  truth.translation = {0.2, 0.1, 0.15};
  Points dst = truth.Apply(src);
  Points shuffled(dst.rows(), 3);
  for (Eigen::Index i = 0; i < dst.rows(); ++i) shuffled.row(i) = dst.row(dst.rows() - 1 - i);
  RegistrationResult r;
  const Sim3 t = RegisterSimilarity(src, nullptr, shuffled, nullptr, {}, &r);
  EXPECT_NEAR(t.scale, 1.05, 1e-9);
  EXPECT_LT(RotationAngle(t.rotation, truth.rotation), 1e-9);
  EXPECT_TRUE(r.one_to_one);
  EXPECT_EQ(r.dst_index(0), dst.rows() - 1);
}

TEST(RegistrationTest, NotOneToOneForDifferentSets) {
  Points src;
  Colors c;
  MakeObject(&src, &c);
  const Points dst = src.topRows(src.rows() / 2);
  const Colors dst_c = c.topRows(c.rows() / 2);
  RegistrationResult r;
  RegisterSimilarity(src, &c, dst, &dst_c, {}, &r);
  EXPECT_FALSE(r.one_to_one);
}

TEST(RegistrationTest, RejectsBadInput) {
  Points src;
  Colors c;
  MakeObject(&src, &c);
  EXPECT_THROW(RegisterSimilarity(src, &c, src, nullptr), hoi::Error);
  EXPECT_THROW(RegisterSimilarity(src.topRows(2), nullptr, src, nullptr), hoi::Error);
  const Colors short_c = c.topRows(5);
  EXPECT_THROW(RegisterSimilarity(src, &short_c, src, &short_c), hoi::Error);
}

}  // namespace
}  // namespace hoi::geometry
