#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace fs = std::filesystem;

namespace hoi::body {
namespace {

using hoi::testing::ErrorOf;

nlohmann::json Row(int n, double start) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < n; ++i) r.push_back(start + 0.01 * i);
  return r;
}

TEST(Params, ReadsListWrappedAndFlatVariants) {
  nlohmann::json wrapped = {
      {"root_pose", {Row(3, 0.1)}},   {"body_pose", {Row(63, 0.2)}}, {"lhand_pose", {Row(45, 0.3)}},
      {"rhand_pose", {Row(45, 0.4)}}, {"jaw_pose", {Row(3, 0.5)}},   {"shape", {Row(10, 0.6)}},
      {"expr", {Row(10, 0.7)}},       {"cam_trans", Row(3, 28.0)},   {"focal", {10000.0, 10000.0}}};
  nlohmann::json flat = {{"root_pose", Row(3, 0.1)},   {"body_pose", Row(63, 0.2)}, {"lhand_pose", Row(45, 0.3)},
                         {"rhand_pose", Row(45, 0.4)}, {"jaw_pose", Row(3, 0.5)},   {"shape", Row(10, 0.6)},
                         {"exp", Row(10, 0.7)},        {"transl", Row(3, 1.0)}};
  const SmplxParams a = ParamsFromJson(wrapped), b = ParamsFromJson(flat);
  EXPECT_EQ(a.body_pose, b.body_pose);
  EXPECT_DOUBLE_EQ(a.body_pose[62], 0.2 + 0.62);
  EXPECT_EQ(a.expression, b.expression);  // `exp` read as `expr`
  EXPECT_EQ(a.betas.size(), 10);
  EXPECT_TRUE(a.transl.isZero());  // cam_trans is not transl
  EXPECT_DOUBLE_EQ(b.transl.y(), 1.01);
  EXPECT_TRUE(a.leye_pose.isZero());
  EXPECT_DOUBLE_EQ(CamTranslation(wrapped).z(), 28.02);
  EXPECT_TRUE(CamTranslation(flat).isZero());
  // Round trip through the dataset layout.
  const nlohmann::json back = ParamsToJson(b, CamTranslation(wrapped));
  const SmplxParams c = ParamsFromJson(back);
  EXPECT_EQ(c.body_pose, b.body_pose);
  EXPECT_EQ(c.rhand_pose, b.rhand_pose);
  EXPECT_EQ(c.transl, b.transl);
  EXPECT_EQ(CamTranslation(back), CamTranslation(wrapped));
  EXPECT_TRUE(back["body_pose"].is_array() && back["body_pose"][0].is_array());  // (1, 63)
}

TEST(Params, ErrorsNameTheFileAndKey) {
  nlohmann::json j = {{"root_pose", Row(3, 0)}, {"body_pose", Row(60, 0)}};
  std::string e = ErrorOf([&] { ParamsFromJson(j, "p.json"); });
  EXPECT_NE(e.find("p.json: /body_pose: has 60 values, expected 63"), std::string::npos) << e;
  j = {{"body_pose", Row(63, 0)}};
  e = ErrorOf([&] { ParamsFromJson(j, "p.json"); });
  EXPECT_NE(e.find("p.json: missing key 'root_pose'"), std::string::npos) << e;
  j = {{"root_pose", {0.0, nullptr, 0.0}}, {"body_pose", Row(63, 0)}};
  e = ErrorOf([&] { ParamsFromJson(j, "p.json"); });
  EXPECT_NE(e.find("p.json: /root_pose/1: not a finite number (NaN/Infinity are refused), got null"), std::string::npos)
      << e;
  j = {{"root_pose", Row(3, 0)}, {"body_pose", Row(63, 0)}, {"shape", "tall"}};
  e = ErrorOf([&] { ParamsFromJson(j, "p.json"); });
  EXPECT_NE(e.find("p.json: /shape: expected a number, got string \"tall\""), std::string::npos) << e;
}

TEST(ResolveModelPath, FlagThenEnvironmentThenError) {
  ::setenv("HOI_SMPLX_MODEL", "/env/model.npz", 1);
  EXPECT_EQ(ResolveModelPath("/flag/model.npz"), fs::path("/flag/model.npz"));
  EXPECT_EQ(ResolveModelPath(""), fs::path("/env/model.npz"));
  ::unsetenv("HOI_SMPLX_MODEL");
  const std::string e = ErrorOf([] { ResolveModelPath(""); });
  EXPECT_NE(e.find("--smplx-model"), std::string::npos) << e;
  EXPECT_NE(e.find("HOI_SMPLX_MODEL"), std::string::npos) << e;
}

TEST(BackFacing, CubeSeenFromAbove) {
  // Outward-oriented unit cube; vertex i has coordinates (i & 1, (i >> 1) & 1, (i >> 2) & 1).
  mesh::TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.vertices.row(i) << (i & 1), ((i >> 1) & 1), ((i >> 2) & 1);
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3,  // z = 0, normal -z
      4, 5, 6, 5, 7, 6,         // z = 1, normal +z
      0, 1, 4, 1, 5, 4,         // y = 0, normal -y
      2, 6, 3, 3, 6, 7,         // y = 1, normal +y
      0, 4, 2, 2, 4, 6,         // x = 0, normal -x
      1, 3, 5, 3, 7, 5;         // x = 1, normal +x
  const std::vector<bool> back = BackFacingVertices(m, Eigen::Vector3d(0.5, 0.5, 100));
  EXPECT_EQ(back, (std::vector<bool>{true, true, true, true, false, false, false, false}));
  const std::vector<bool> from_left = BackFacingVertices(m, Eigen::Vector3d(-100, 0.5, 0.5));
  EXPECT_EQ(from_left, (std::vector<bool>{false, true, false, true, false, true, false, true}));
}

TEST(BackFacing, SheepSampleMatchesTheExpectedCount) {
  const fs::path dir = hoi::testing::TestData("open3dhoi/sheep");
  HOI_SKIP_WITHOUT_TEST_DATA(dir / "h_mesh.obj");
  const mesh::TriangleMesh m = mesh::ReadMesh(dir / "h_mesh.obj");
  ASSERT_EQ(m.NumVertices(), 10475);
  const Eigen::Vector3d cam_trans = CamTranslation(ReadJsonFile(dir / "smplx_parameters.json"));
  const std::vector<bool> back = BackFacingVertices(m, -cam_trans);
  const auto n = std::count(back.begin(), back.end(), true);
  EXPECT_GT(n, 4000);
  EXPECT_LT(n, 5000);
}

}  // namespace
}  // namespace hoi::body
