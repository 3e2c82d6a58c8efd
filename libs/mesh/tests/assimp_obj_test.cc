// Documents why hoi::mesh reads OBJ itself instead of through assimp (Debian 12: assimp 5.2):
// assimp keeps "v x y z r g b" colours, but not the file's vertex order or count — it emits one
// vertex per face corner, and with aiProcess_JoinIdenticalVertices it rebuilds the vertices in
// first-use order and drops unreferenced ones. Open3DHOI relies on vertex order (vertex ids,
// permuted copies), so ReadMesh uses the direct reader; this test fails if assimp changes.

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh {
namespace {

// Five vertices, the last unused; the first face starts at vertex 3.
constexpr const char* kObj =
    "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 1\nv 0 1 0 1 1 0\nv 5 5 5 0.5 0.5 0.5\nf 3 4 1\nf 1 2 3\n";

TEST(AssimpObjTest, AssimpKeepsColoursButNotVertexOrderOrCount) {
  {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFileFromMemory(kObj, std::strlen(kObj), 0, "obj");
    ASSERT_NE(scene, nullptr) << importer.GetErrorString();
    const aiMesh* m = scene->mMeshes[0];
    EXPECT_TRUE(m->HasVertexColors(0));
    EXPECT_EQ(m->mNumVertices, 6u);  // one per face corner, not the file's 5
  }
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFileFromMemory(kObj, std::strlen(kObj), aiProcess_JoinIdenticalVertices, "obj");
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  const aiMesh* m = scene->mMeshes[0];
  ASSERT_EQ(m->mNumVertices, 4u);  // the unused vertex is gone
  // First vertex is the file's third (first used), with its colour (0, 0, 1).
  EXPECT_FLOAT_EQ(m->mVertices[0].x, 1.0f);
  EXPECT_FLOAT_EQ(m->mVertices[0].y, 1.0f);
  ASSERT_TRUE(m->HasVertexColors(0));
  EXPECT_FLOAT_EQ(m->mColors[0][0].b, 1.0f);
}

TEST(AssimpObjTest, DirectReaderKeepsFileOrderCountAndColours) {
  const auto dir = std::filesystem::path(HOI_BINARY_DIR) / "test_tmp";
  std::filesystem::create_directories(dir);
  const auto path = dir / "assimp_order.obj";
  std::ofstream(path) << kObj;
  const TriangleMesh m = ReadMesh(path);
  std::filesystem::remove(path);
  ASSERT_EQ(m.NumVertices(), 5);
  EXPECT_EQ(m.vertices(2, 0), 1.0);
  EXPECT_EQ(m.vertices(2, 1), 1.0);
  EXPECT_EQ(m.colors(2, 2), 1.0f);
  EXPECT_EQ(m.vertices(4, 0), 5.0);
  EXPECT_EQ(m.faces.row(0), Eigen::RowVector3i(2, 3, 0));
}

}  // namespace
}  // namespace hoi::mesh
