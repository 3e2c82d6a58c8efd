#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace hoi::mesh {
namespace {

namespace fs = std::filesystem;

class MeshIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(HOI_BINARY_DIR) / "test_tmp" /
           ("mesh_io_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  static std::string ErrorOf(const fs::path& p) {
    return hoi::testing::ErrorOf([&] { ReadMesh(p); });
  }
  fs::path dir_;
};

fs::path Sheep(const std::string& file) { return hoi::testing::TestData("open3dhoi/sheep") / file; }

TriangleMesh RandomColoredMesh() {
  TriangleMesh m = MakeIcosphere(2, 0.37);
  std::mt19937_64 rng(3);
  m.colors.resize(m.NumVertices(), 3);
  for (int i = 0; i < m.NumVertices(); ++i) {
    for (int k = 0; k < 3; ++k) {
      m.colors(i, k) = static_cast<float>((rng() >> 40) * 0x1.0p-24);
      m.vertices(i, k) += static_cast<double>(rng() >> 11) * 0x1.0p-53 * 1e-3;  // full-precision digits
    }
  }
  return m;
}

TEST_F(MeshIoTest, ReadsSheepObjectWithColoursInFileOrder) {
  HOI_SKIP_WITHOUT_TEST_DATA(Sheep("obj_annot1.obj"));
  const TriangleMesh m = ReadMesh(Sheep("obj_annot1.obj"));
  EXPECT_EQ(m.NumVertices(), 20848);
  EXPECT_EQ(m.NumFaces(), 41556);
  ASSERT_TRUE(m.HasColors());
  // First line: v 0.166423 -0.626132 -0.256994 0.380392 0.278431 0.266667
  EXPECT_DOUBLE_EQ(m.vertices(0, 0), 0.166423);
  EXPECT_DOUBLE_EQ(m.vertices(0, 2), -0.256994);
  EXPECT_FLOAT_EQ(m.colors(0, 0), 0.380392f);
  EXPECT_FLOAT_EQ(m.colors(0, 2), 0.266667f);
  EXPECT_DOUBLE_EQ(m.vertices(1, 1), -0.629841);  // second vertex stays second
  EXPECT_EQ(m.faces(0, 0), 0);
  EXPECT_EQ(m.faces(0, 2), 2);
  EXPECT_EQ(m.faces(1, 0), 2);
  m.Validate("obj_annot1.obj");
}

TEST_F(MeshIoTest, ReadsHumanMeshWithoutColours) {
  HOI_SKIP_WITHOUT_TEST_DATA(Sheep("h_mesh.obj"));
  const TriangleMesh m = ReadMesh(Sheep("h_mesh.obj"));
  EXPECT_EQ(m.NumVertices(), 10475);
  EXPECT_EQ(m.NumFaces(), 20908);
  EXPECT_FALSE(m.HasColors());
  EXPECT_DOUBLE_EQ(m.vertices(0, 0), 0.057789);
}

TEST_F(MeshIoTest, ObjRoundTripIsBitExact) {
  const TriangleMesh m = RandomColoredMesh();
  const fs::path p = dir_ / "round.obj";
  WriteMesh(p, m);
  const TriangleMesh r = ReadMesh(p);
  ASSERT_EQ(r.NumVertices(), m.NumVertices());
  ASSERT_TRUE(r.HasColors());
  EXPECT_EQ((r.vertices - m.vertices).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.colors - m.colors).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_TRUE((r.faces.array() == m.faces.array()).all());
}

TEST_F(MeshIoTest, PlyRoundTripIsBitExactWithAndWithoutColours) {
  TriangleMesh m = RandomColoredMesh();
  WriteMesh(dir_ / "c.ply", m);
  TriangleMesh r = ReadMesh(dir_ / "c.ply");
  EXPECT_EQ((r.vertices - m.vertices).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.colors - m.colors).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_TRUE((r.faces.array() == m.faces.array()).all());
  m.colors.resize(0, 3);
  WriteMesh(dir_ / "n.ply", m);
  r = ReadMesh(dir_ / "n.ply");
  EXPECT_FALSE(r.HasColors());
  EXPECT_EQ(r.NumFaces(), m.NumFaces());
}

TEST_F(MeshIoTest, SheepSurvivesObjAndPlyRoundTrip) {
  HOI_SKIP_WITHOUT_TEST_DATA(Sheep("obj_pcd_h_align.obj"));
  const TriangleMesh m = ReadMesh(Sheep("obj_pcd_h_align.obj"));
  for (const char* name : {"s.obj", "s.ply"}) {
    WriteMesh(dir_ / name, m);
    const TriangleMesh r = ReadMesh(dir_ / name);
    EXPECT_EQ((r.vertices - m.vertices).cwiseAbs().maxCoeff(), 0.0) << name;
    EXPECT_LT((r.colors - m.colors).cwiseAbs().maxCoeff(), 1e-6f) << name;
    EXPECT_TRUE((r.faces.array() == m.faces.array()).all()) << name;
  }
}

TEST_F(MeshIoTest, ObjFaceVariantsNegativeIndicesAndPolygons) {
  const fs::path p = Write("variants.obj",
                           "# comment\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                           "f 1/1/1 2/1/1 3/1/1\nf 1//1 3//1 4//1\nf -4 -3 -2 -1\r\nf 1/1 2/1 3/1\n");
  const TriangleMesh m = ReadMesh(p);
  EXPECT_EQ(m.NumVertices(), 4);
  ASSERT_EQ(m.NumFaces(), 1 + 1 + 2 + 1);
  EXPECT_EQ(m.faces.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(m.faces.row(2), Eigen::RowVector3i(0, 1, 2));  // quad fanned from its first corner
  EXPECT_EQ(m.faces.row(3), Eigen::RowVector3i(0, 2, 3));
  EXPECT_FALSE(m.HasColors());
}

TEST_F(MeshIoTest, ObjTextIsTheFileFormatInMemory) {
  const TriangleMesh m = RandomColoredMesh();
  const fs::path p = dir_ / "text.obj";
  WriteMesh(p, m);
  const std::string text = FormatObjText(m);
  EXPECT_EQ(text, ReadFileToString(p));  // the same bytes as the file
  const TriangleMesh r = ParseObjText(text, "in-memory");
  EXPECT_EQ((r.vertices - m.vertices).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.colors - m.colors).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_TRUE((r.faces.array() == m.faces.array()).all());
  EXPECT_THAT(hoi::testing::ErrorOf([&] { ParseObjText("v 0 0 0\nv 1 0 x\n", "store mesh v2"); }),
              ::testing::HasSubstr("store mesh v2:2: malformed vertex line"));
}

TEST_F(MeshIoTest, ObjErrorsNameFileAndLine) {
  EXPECT_EQ(ErrorOf(Write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999\n")),
            "range.obj:4: face index 99999 out of range (3 vertices defined so far)");
  EXPECT_NE(ErrorOf(Write("num.obj", "v 0 0 0\nv 1 0 x\n")).find("num.obj:2: malformed vertex line"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write("cut.obj", "v 0 0 0\nv 1 0 0\nv 0 1")).find("cut.obj:3: vertex line has 2 numbers"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write("face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n")).find("face.obj:4: face has 2 corners"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(Write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")).find("zero.obj:4: malformed face corner"),
      std::string::npos);
  EXPECT_NE(ErrorOf(Write("mixed.obj", "v 0 0 0 1 0 0\nv 1 0 0\n")).find("mixed.obj:2: vertex without colour"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write("nan.obj", "v 0 0 nan\n")).find("not finite"), std::string::npos);
  EXPECT_NE(ErrorOf(Write("key.obj", "v 0 0 0\nbogus 1\n")).find("key.obj:2: unknown OBJ statement 'bogus'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(dir_ / "missing.obj").find("missing.obj: file not found"), std::string::npos);
  EXPECT_NE(ErrorOf(Write("x.stl", "solid")).find("unsupported mesh format"), std::string::npos);
}

TEST_F(MeshIoTest, TruncatedOpen3dObjIsDetectedFromItsHeader) {
  HOI_SKIP_WITHOUT_TEST_DATA(Sheep("obj_annot1.obj"));
  std::string text = ReadFileToString(Sheep("obj_annot1.obj"));
  // Cut at a line boundary inside the face block: every line is well-formed.
  text.resize(text.rfind('\n', text.size() / 2) + 1);
  const std::string err = ErrorOf(Write("obj_annot1.obj", text));
  EXPECT_NE(err.find("obj_annot1.obj: header says"), std::string::npos) << err;
}

TEST_F(MeshIoTest, ReadsAsciiPlyWithUcharColoursAndPolygons) {
  const fs::path p = Write("a.ply",
                           "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\n"
                           "property float z\nproperty float nx\nproperty uchar red\nproperty uchar green\n"
                           "property uchar blue\nproperty uchar alpha\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n"
                           "0 0 0 0 255 0 51 255\n1 0 0 0 0 0 0 255\n1 1 0 0 0 0 0 255\n0 1 0.5 0 0 0 0 255\n"
                           "4 0 1 2 3\n");
  const TriangleMesh m = ReadMesh(p);
  ASSERT_EQ(m.NumVertices(), 4);
  ASSERT_EQ(m.NumFaces(), 2);
  ASSERT_TRUE(m.HasColors());
  EXPECT_FLOAT_EQ(m.colors(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(m.colors(0, 2), 0.2f);
  EXPECT_DOUBLE_EQ(m.vertices(3, 2), 0.5);
  EXPECT_EQ(m.faces.row(1), Eigen::RowVector3i(0, 2, 3));
}

TEST_F(MeshIoTest, PlyErrors) {
  TriangleMesh m = MakeBox({1, 1, 1});
  WriteMesh(dir_ / "box.ply", m);
  std::string bytes = ReadFileToString(dir_ / "box.ply");
  bytes.resize(bytes.size() - 7);
  EXPECT_NE(ErrorOf(Write("cut.ply", bytes)).find("cut.ply: truncated in element 'face'"), std::string::npos);
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_NE(ErrorOf(Write("idx.ply", header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"))
                .find("idx.ply: face 0 has vertex index 7 out of range"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write("bad.ply", header + "0 0 0\n1 zz 0\n")).find("malformed number 'zz'"), std::string::npos);
  EXPECT_NE(ErrorOf(Write("magic.ply", "solid\n")).find("not a PLY file"), std::string::npos);
  EXPECT_NE(ErrorOf(Write("nohead.ply", "ply\nformat ascii 1.0\n")).find("no end_header"), std::string::npos);
}

TEST_F(MeshIoTest, FailedWriteLeavesPreviousFileUntouched) {
  const fs::path p = dir_ / "keep.obj";
  WriteMesh(p, MakeBox({1, 1, 1}));
  const std::string before = ReadFileToString(p);
  TriangleMesh bad = MakeBox({2, 2, 2});
  bad.faces(0, 0) = 42;  // invalid: rejected before anything is written
  EXPECT_THROW(WriteMesh(p, bad), hoi::Error);
  bad = MakeBox({2, 2, 2});
  bad.vertices(1, 1) = std::nan("");
  EXPECT_THROW(WriteMesh(p, bad), hoi::Error);
  EXPECT_EQ(ReadFileToString(p), before);
  for (const auto& e : fs::directory_iterator(dir_)) EXPECT_EQ(e.path().filename(), "keep.obj");  // no temp files left
}

}  // namespace
}  // namespace hoi::mesh
