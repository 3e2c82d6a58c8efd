// Analytic tests of the collision metric and the FCL pre-check (docs/metrics.md §3).
#include "hoi/metrics/collision.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "hoi/core/error.h"
#include "hoi/mesh/primitives.h"
#include "hoi/metrics/object_pose.h"

namespace hoi::metrics {
namespace {

using geometry::Sim3;

// Mean inside-depth over a sphere of radius r (uniform area) whose centre is at distance D
// from the centre of a sphere of radius R: depth(u) = max(0, R − ρ(u)),
// ρ² = r² + D² − 2rDu, u = cos θ uniform in [−1, 1] (Archimedes). Requires partial overlap.
double MeanDepthOnSphere(double r, double D, double R) {
  const double rho_min = std::abs(D - r);
  auto F = [&](double rho) { return R * rho * rho / 2 - rho * rho * rho / 3; };
  return (F(R) - F(rho_min)) / (2 * r * D);
}

struct Spheres {
  mesh::TriangleMesh human = mesh::MakeIcosphere(5, 1.0);
  mesh::TriangleMesh object = mesh::MakeIcosphere(5, 0.5);
};

TEST(Collision, TwoSpheresWithKnownOverlap) {
  Spheres s;
  const ObjectPoseEvaluator pose(s.object);
  const CollisionEvaluator eval(s.human, s.object, pose.Samples());
  Sim3 at;
  at.translation = {1.2, 0, 0};
  const double size = ObjectSize(s.object);
  const CollisionResult c = eval.Evaluate(at, size);
  const double obj_in_human = MeanDepthOnSphere(0.5, 1.2, 1.0);
  const double human_in_obj = MeanDepthOnSphere(1.0, 1.2, 0.5);
  EXPECT_NEAR(c.object_in_human_m, obj_in_human, 0.03 * obj_in_human);
  EXPECT_NEAR(c.human_in_object_m, human_in_obj, 0.05 * human_in_obj);
  EXPECT_NEAR(c.value, (obj_in_human + human_in_obj) / size, 0.04 * c.value);
  EXPECT_GT(c.intersecting_pairs, 0);
  EXPECT_FALSE(c.pairs_truncated);
  // Fraction of object samples inside: the cap with ρ < R, (R² − (D − r)²) / (4rD).
  const double frac = (1.0 - 0.7 * 0.7) / (4 * 0.5 * 1.2);
  EXPECT_NEAR(static_cast<double>(c.object_samples_inside) / c.object_samples, frac, 0.015);
}

TEST(Collision, ObjectScaleEntersBothDepthsLikeAPreScaledMesh) {
  // The object posed at s = 0.6 (radius 0.5 → 0.3) 1.1 m from the human sphere's centre:
  // both depths are those of the sphere of radius 0.3, analytically and against a copy of the
  // mesh pre-scaled by s and posed at s = 1.
  Spheres s;
  const double scale = 0.6;
  const ObjectPoseEvaluator pose(s.object);
  const CollisionEvaluator eval(s.human, s.object, pose.Samples());
  Sim3 at;
  at.scale = scale;
  at.translation = {1.1, 0, 0};
  const double size = scale * ObjectSize(s.object);
  const CollisionResult c = eval.Evaluate(at, size);
  const double obj_in_human = MeanDepthOnSphere(0.3, 1.1, 1.0);
  const double human_in_obj = MeanDepthOnSphere(1.0, 1.1, 0.3);
  EXPECT_NEAR(c.object_in_human_m, obj_in_human, 0.03 * obj_in_human);
  // Only ≈ 2 % of the human samples are inside, and the facets of the human icosphere lie up to
  // ≈ 0.15 mm inside its sphere (10 % of this mean depth): 15 %. Dropping the factor s would be
  // 67 % off.
  EXPECT_NEAR(c.human_in_object_m, human_in_obj, 0.15 * human_in_obj);
  EXPECT_NEAR(c.value, (c.object_in_human_m + c.human_in_object_m) / size, 1e-15);

  mesh::TriangleMesh pre_scaled = s.object;
  pre_scaled.vertices *= scale;
  const ObjectPoseEvaluator pose_pre(pre_scaled);
  const CollisionEvaluator eval_pre(s.human, pre_scaled, pose_pre.Samples());
  Sim3 at_unit;
  at_unit.translation = at.translation;
  const CollisionResult p = eval_pre.Evaluate(at_unit, ObjectSize(pre_scaled));
  EXPECT_NEAR(ObjectSize(pre_scaled), size, 1e-12);
  EXPECT_EQ(c.object_samples_inside, p.object_samples_inside);
  EXPECT_EQ(c.human_samples_inside, p.human_samples_inside);
  EXPECT_NEAR(c.object_in_human_m, p.object_in_human_m, 1e-9);
  EXPECT_NEAR(c.human_in_object_m, p.human_in_object_m, 1e-9);
  EXPECT_NEAR(c.value, p.value, 1e-9);
}

TEST(Collision, PrecheckPropagationEqualsPerSampleWindingNumbers) {
  Spheres s;
  const ObjectPoseEvaluator pose(s.object);
  CollisionOptions ref_options;
  ref_options.precheck = false;
  const CollisionEvaluator fast(s.human, s.object, pose.Samples());
  const CollisionEvaluator ref(s.human, s.object, pose.Samples(), ref_options);
  Sim3 at;
  at.translation = {0.9, 0.3, -0.2};
  at.scale = 0.8;
  const CollisionResult a = fast.Evaluate(at, 0.5), b = ref.Evaluate(at, 0.5);
  EXPECT_EQ(a.object_samples_inside, b.object_samples_inside);
  EXPECT_EQ(a.human_samples_inside, b.human_samples_inside);
  EXPECT_NEAR(a.value, b.value, 1e-12);
  EXPECT_LT(a.winding_queries, b.winding_queries / 5);
  EXPECT_EQ(b.intersecting_pairs, -1);
}

TEST(Collision, ContainedSphereWithoutSurfaceIntersection) {
  Spheres s;
  const auto small = mesh::MakeIcosphere(4, 0.25);
  const ObjectPoseEvaluator pose(small);
  const CollisionEvaluator eval(s.human, small, pose.Samples());
  const double size = ObjectSize(small);
  const CollisionResult c = eval.Evaluate(Sim3::Identity(), size);
  EXPECT_EQ(c.intersecting_pairs, 0);
  EXPECT_EQ(c.object_samples_inside, c.object_samples);
  EXPECT_EQ(c.human_samples_inside, 0);
  EXPECT_NEAR(c.object_in_human_m, 1.0 - 0.25, 0.003);  // every sample 0.75 m deep
  EXPECT_NEAR(c.value, 0.75 / size, 0.003 / size);
  EXPECT_LE(c.winding_queries, 2);  // one per connected component and direction
}

TEST(Collision, DisjointSpheresAreExactlyZeroAndCheap) {
  Spheres s;
  const ObjectPoseEvaluator pose(s.object);
  const CollisionEvaluator eval(s.human, s.object, pose.Samples());
  Sim3 at;
  at.translation = {0.0, 1.6, 0.0};  // 0.1 m gap, inside the human's bounding box corner region
  const CollisionResult c = eval.Evaluate(at, 0.5);
  EXPECT_EQ(c.value, 0.0);
  EXPECT_EQ(c.intersecting_pairs, 0);
  EXPECT_EQ(c.object_samples_inside + c.human_samples_inside, 0);
  EXPECT_LE(c.winding_queries, 2);
}

TEST(Collision, OpenHumanMeshNearItsHoleIsTestedSampleBySample) {
  // Open the human sphere (remove the faces around +x); an object poking through the hole
  // must give the same answer with and without the pre-check.
  Spheres s;
  mesh::TriangleMesh open = s.human;
  int kept = 0;
  for (int f = 0; f < open.NumFaces(); ++f) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += open.vertices.row(open.faces(f, k)).transpose() / 3;
    if (c.x() < 0.995) open.faces.row(kept++) = open.faces.row(f);
  }
  open.faces.conservativeResize(kept, 3);
  ASSERT_GT(CountBoundaryEdges(open), 0);
  ASSERT_FALSE(FindHoles(open).empty());
  const auto obj = mesh::MakeIcosphere(4, 0.2);
  const ObjectPoseEvaluator pose(obj);
  CollisionOptions ref_options;
  ref_options.precheck = false;
  const CollisionEvaluator fast(open, obj, pose.Samples());
  const CollisionEvaluator ref(open, obj, pose.Samples(), ref_options);
  Sim3 at;
  at.translation = {0.93, 0.0, 0.0};
  const CollisionResult a = fast.Evaluate(at, 0.3), b = ref.Evaluate(at, 0.3);
  EXPECT_EQ(a.object_samples_inside, b.object_samples_inside);
  EXPECT_NEAR(a.value, b.value, 1e-12);
}

TEST(IntersectMeshes, CountsPairsOnlyWhenSurfacesCross) {
  const auto a = mesh::MakeBox({0.5, 0.5, 0.5});
  auto b = a;
  b.vertices.col(0).array() += 0.3;
  const IntersectionCheck crossing = IntersectMeshes(a, b);
  EXPECT_GT(crossing.intersecting_pairs, 0);
  EXPECT_EQ(crossing.pairs.size(), static_cast<std::size_t>(crossing.intersecting_pairs));
  b.vertices.col(0).array() += 1.0;
  EXPECT_EQ(IntersectMeshes(a, b).intersecting_pairs, 0);
  const IntersectionCheck capped = IntersectMeshes(a, mesh::MakeIcosphere(3, 0.7), 3);
  EXPECT_EQ(capped.intersecting_pairs, 3);
  EXPECT_TRUE(capped.truncated);
}

TEST(Collision, BadInputs) {
  const auto obj = mesh::MakeIcosphere(2, 0.2);
  const ObjectPoseEvaluator pose(obj);
  EXPECT_THROW(CollisionEvaluator(mesh::TriangleMesh{}, obj, pose.Samples()), Error);
  const CollisionEvaluator eval(mesh::MakeIcosphere(2), obj, pose.Samples());
  EXPECT_THROW(eval.Evaluate(Sim3::Identity(), 0.0), Error);
}

}  // namespace
}  // namespace hoi::metrics

namespace hoi::metrics {
namespace {

// Collision with the paper-compatible grid value of `object` posed by `pose` against `human`.
CollisionResult WithGrid(const mesh::TriangleMesh& human, const mesh::TriangleMesh& object, const Sim3& pose) {
  const ObjectPoseEvaluator samples(object);
  CollisionOptions options;
  options.grid = true;
  const CollisionEvaluator eval(human, object, samples.Samples(), options);
  return eval.Evaluate(pose, pose.scale * ObjectSize(object));
}

TEST(Collision, GridModeScalesTheObjectGridByThePose) {
  // A small "human" sphere (radius 0.25) inside the object, a sphere of canonical radius 0.5
  // posed at s = 2 (radius 1): every human vertex lies 0.75 m deep in the posed object, i.e.
  // 0.375 in the canonical grid times s. No object vertex is inside the human.
  const auto human = mesh::MakeIcosphere(2, 0.25);
  Sim3 doubled;
  doubled.scale = 2.0;
  const CollisionResult c = WithGrid(human, mesh::MakeIcosphere(4, 0.5), doubled);
  EXPECT_NEAR(c.grid_sum_m / human.NumVertices(), 0.75, 0.05);
  EXPECT_NEAR(c.human_in_object_m, 0.75, 0.015);  // the sample-based depth agrees
  EXPECT_EQ(c.object_in_human_m, 0.0);
}

TEST(Collision, PaperCompatibleGridMode) {
  // A small sphere (radius 0.25) centred inside a unit sphere: every object vertex lies
  // 0.75 m deep (grid interpolation error aside); no human vertex is inside the object.
  const auto human = mesh::MakeIcosphere(4, 1.0);
  const auto obj = mesh::MakeIcosphere(2, 0.25);
  EXPECT_NEAR(WithGrid(human, obj, Sim3::Identity()).grid_sum_m / obj.NumVertices(), 0.75, 0.03);
  // Without the option the grid value is absent.
  const ObjectPoseEvaluator pose(obj);
  const CollisionEvaluator plain(human, obj, pose.Samples());
  EXPECT_TRUE(std::isnan(plain.Evaluate(geometry::Sim3::Identity(), 1.0).grid_sum_m));
  // Disjoint: exactly 0 (grid nodes outside the human hold 0).
  Sim3 far;
  far.translation = {3, 0, 0};
  EXPECT_EQ(WithGrid(human, obj, far).grid_sum_m, 0.0);
}

}  // namespace
}  // namespace hoi::metrics
