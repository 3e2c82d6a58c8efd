// The sheep sample's README figures that hoi::geometry + hoi::mesh can reproduce directly.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "hoi/geometry/chamfer.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/test_data.h"

namespace hoi::mesh {
namespace {

namespace fs = std::filesystem;

class SheepFiguresTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path dir = hoi::testing::TestData("open3dhoi/sheep");
    for (const char* file : {"h_mesh.obj", "obj_annot1.obj", "obj_pcd_h_align.obj"})
      HOI_SKIP_WITHOUT_TEST_DATA(dir / file);
    human_ = ReadMesh(dir / "h_mesh.obj");
    annot_ = ReadMesh(dir / "obj_annot1.obj");
    coarse_ = ReadMesh(dir / "obj_pcd_h_align.obj");
  }
  TriangleMesh human_, annot_, coarse_;
};

TEST_F(SheepFiguresTest, ObjectSizeIsCubeRootOfVolume) {
  EXPECT_NEAR(std::cbrt(std::abs(SignedVolume(annot_))), 0.355624, 1e-6);
  EXPECT_NEAR(std::cbrt(std::abs(SignedVolume(coarse_))), 0.355557, 1e-6);
}

TEST_F(SheepFiguresTest, ObjectVerticesInsideHumanByWindingNumber) {
  const geometry::MeshQuery human(human_.vertices, human_.faces);
  const Eigen::VectorXd wa = human.WindingNumbers(annot_.vertices);
  const Eigen::VectorXd wc = human.WindingNumbers(coarse_.vertices);
  EXPECT_EQ((wa.array() > 0.5).count(), 106);  // README: 106 of 20,848
  EXPECT_EQ((wc.array() > 0.5).count(), 0);
}

TEST_F(SheepFiguresTest, ChamferOnVertices) {
  // README: 19.448 cm (mean NN each way, summed).
  EXPECT_NEAR(geometry::ChamferDistance(annot_.vertices, coarse_.vertices), 0.19448, 1e-5);
}

TEST_F(SheepFiguresTest, ChamferOnSurfaceSamples) {
  // README: 19.83 ± 0.06 cm over seeds with 10,000 independent samples per mesh.
  const Points a = SampleSurface(annot_, 10000, 11).points, c = SampleSurface(coarse_, 10000, 12).points;
  EXPECT_NEAR(geometry::ChamferDistance(a, c), 0.1983, 0.002);
}

TEST_F(SheepFiguresTest, CoarseObjectClearsTheHuman) {
  // README: the coarse object's surface is 1.295 cm from the human's at the closest; vertex-to-
  // surface distances both ways bound that from above and reach it where a vertex is closest.
  const geometry::MeshQuery human(human_.vertices, human_.faces), object(coarse_.vertices, coarse_.faces);
  const double d = std::min(human.Distances(coarse_.vertices).minCoeff(), object.Distances(human_.vertices).minCoeff());
  EXPECT_NEAR(d, 0.01295, 5e-5);
}

}  // namespace
}  // namespace hoi::mesh
