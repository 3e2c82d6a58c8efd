// RegisterSimilarity (hoi::geometry) on the real sheep sample, read with hoi::mesh::ReadMesh.

#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/registration.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/test_data.h"

namespace hoi::mesh {
namespace {

namespace fs = std::filesystem;

TEST(RegistrationSheepTest, RecoversReadmeSimilarityWithExactCorrespondences) {
  const fs::path dir = hoi::testing::TestData("open3dhoi/sheep");
  for (const char* file : {"obj_annot1.obj", "obj_pcd_h_align.obj"}) HOI_SKIP_WITHOUT_TEST_DATA(dir / file);
  const TriangleMesh coarse = ReadMesh(dir / "obj_pcd_h_align.obj");
  const TriangleMesh annot = ReadMesh(dir / "obj_annot1.obj");
  geometry::RegistrationResult r;
  const geometry::Sim3 t =
      geometry::RegisterSimilarity(coarse.vertices, &coarse.colors, annot.vertices, &annot.colors, {}, &r);
  // README: annotated = s·R·coarse + t with s = 1.000188, rotation 0.0294°, ‖R − I‖_F = 7.26e-4.
  EXPECT_NEAR(t.scale, 1.000188, 5e-7);
  EXPECT_NEAR(geometry::RotationAngle(t.rotation, Eigen::Matrix3d::Identity()) * 180 / std::numbers::pi, 0.0294, 5e-4);
  EXPECT_NEAR((t.rotation - Eigen::Matrix3d::Identity()).norm(), 7.26e-4, 5e-6);
  EXPECT_NEAR((annot.VertexCentroid() - coarse.VertexCentroid()).norm(), 0.23553, 5e-6);
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(r.one_to_one);
  EXPECT_LT(r.rms, 2e-6);  // the files hold 6 significant digits
  // The permutation is the one a vertex-exact match gives: each coarse vertex, moved, lands on
  // its annotated twin (same colour) within the rounding of the files.
  const Points moved = t.Apply(coarse.vertices);
  int colour_mismatch = 0;
  for (int i = 0; i < coarse.NumVertices(); ++i) {
    const int j = r.dst_index(i);
    ASSERT_LT((moved.row(i) - annot.vertices.row(j)).norm(), 1e-5) << i;
    colour_mismatch += (coarse.colors.row(i) - annot.colors.row(j)).norm() > 1e-6f;
  }
  EXPECT_EQ(colour_mismatch, 0);
  // The naive fit (nearest neighbours in the raw poses, one Umeyama step) is wrong by degrees.
  geometry::KdTree tree(annot.vertices);
  Eigen::VectorXi nn;
  tree.NearestAll(coarse.vertices, &nn, nullptr);
  Points matched(coarse.NumVertices(), 3);
  for (int i = 0; i < coarse.NumVertices(); ++i) matched.row(i) = annot.vertices.row(nn(i));
  const geometry::Sim3 naive = geometry::UmeyamaFit(coarse.vertices, matched);
  EXPECT_GT(geometry::RotationAngle(naive.rotation, Eigen::Matrix3d::Identity()) * 180 / std::numbers::pi, 1.0);
}

}  // namespace
}  // namespace hoi::mesh
