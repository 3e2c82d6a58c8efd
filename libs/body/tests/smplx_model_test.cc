#include "hoi/body/smplx_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <map>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/npz.h"
#include "hoi/core/temp_dir.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace fs = std::filesystem;

namespace hoi::body {
namespace {

using hoi::testing::ErrorOf;

fs::path SmplxDir() { return hoi::testing::TestData("smplx"); }
const nlohmann::json& Cases() {
  static const nlohmann::json j = ReadJsonFile(SmplxDir() / "cases.json");
  return j;
}

const SmplxModel& Model(const std::string& which) {
  static std::map<std::string, SmplxModel> models;
  auto it = models.find(which);
  if (it == models.end()) {
    it = models.emplace(which, SmplxModel::Load(SmplxDir() / Cases()["model"][which].get<std::string>())).first;
  }
  return it->second;
}

double MaxAbsDiff(const Points& got, const nlohmann::json& expected) {
  EXPECT_EQ(static_cast<std::size_t>(got.rows()), expected.size());
  double m = 0;
  for (std::size_t i = 0; i < expected.size() && i < static_cast<std::size_t>(got.rows()); ++i) {
    for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(got(i, c) - expected[i][c].get<double>()));
  }
  return m;
}

class ReferenceCases : public ::testing::TestWithParam<std::string> {};

TEST_P(ReferenceCases, MatchesOfficialImplementation) {
  HOI_SKIP_WITHOUT_TEST_DATA(SmplxDir() / "cases.json");
  const SmplxModel& model = Model(GetParam());
  EXPECT_EQ(model.NumVertices(), 280);
  EXPECT_EQ(model.NumShapeColumns(), 300);
  EXPECT_EQ(model.NumExpressionColumns(), 100);
  EXPECT_EQ(model.Parents(), Cases()["parents"].get<std::vector<int>>());
  EXPECT_EQ(model.Parents(), SmplxParents());
  EXPECT_EQ(JointNames(), Cases()["joint_names"].get<std::vector<std::string>>());
  int checked = 0;
  for (const auto& c : Cases()["cases"]) {
    const auto& cfg = Cases()["configs"][c["config"].get<std::string>()];
    ForwardOptions opt;
    opt.use_pca = cfg["use_pca"].get<bool>();
    opt.flat_hand_mean = cfg["flat_hand_mean"].get<bool>();
    const SmplxParams params = ParamsFromJson(c["inputs"], c["name"].get<std::string>());
    const SmplxOutput out = model.Forward(params, opt);
    const std::string name = c["name"];
    EXPECT_LT(MaxAbsDiff(out.vertices, c["expected"]["vertices"]), 1e-6) << name;
    EXPECT_LT(MaxAbsDiff(out.joints, c["expected"]["joints"]), 1e-6) << name;
    EXPECT_LT(MaxAbsDiff(out.landmarks, c["expected"]["landmarks"]), 1e-6) << name;
    Points fp = out.full_pose;
    EXPECT_LT(MaxAbsDiff(fp, c["expected"]["full_pose"]), 1e-12) << name;
    EXPECT_TRUE(out.vertices.allFinite()) << name;
    ++checked;
  }
  EXPECT_EQ(checked, 18);
}

INSTANTIATE_TEST_SUITE_P(StoredAndDeflate, ReferenceCases, ::testing::Values("stored", "deflate"));

TEST(SmplxModel, JointTransformsMoveRestJointsToPosedJoints) {
  HOI_SKIP_WITHOUT_TEST_DATA(SmplxDir() / "cases.json");
  const SmplxModel& model = Model("stored");
  const auto& c = Cases()["cases"][3];  // a_typical
  SmplxParams p = ParamsFromJson(c["inputs"]);
  p.betas.setZero();
  p.expression.setZero();
  const SmplxOutput out = model.Forward(p);
  const Points rest = model.RestJoints();
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector3d moved = (out.joint_transforms[j] * rest.row(j).transpose().homogeneous()).head<3>();
    EXPECT_LT((moved - out.joints.row(j).transpose()).norm(), 1e-12) << j;
  }
}

TEST(SmplxModel, PoseBlendShapesCanBeSwitchedOff) {
  HOI_SKIP_WITHOUT_TEST_DATA(SmplxDir() / "cases.json");
  const SmplxModel& model = Model("stored");
  const SmplxParams p = ParamsFromJson(Cases()["cases"][3]["inputs"]);
  ForwardOptions with, without;
  without.pose_blend_shapes = false;
  const double diff = (model.Forward(p, with).vertices - model.Forward(p, without).vertices).cwiseAbs().maxCoeff();
  EXPECT_GT(diff, 1e-3);  // correctives move vertices by centimetres on this pose
  EXPECT_EQ(model.Forward(p, with).joints, model.Forward(p, without).joints);
}

TEST(SmplxModel, RejectsNonFiniteParametersNamingThem) {
  HOI_SKIP_WITHOUT_TEST_DATA(SmplxDir() / "cases.json");
  const SmplxModel& model = Model("stored");
  SmplxParams p;
  p.body_pose[17] = std::nan("");
  std::string e = ErrorOf([&] { model.Forward(p); });
  EXPECT_NE(e.find("'body_pose'[17]"), std::string::npos) << e;
  p = SmplxParams{};
  p.betas[2] = INFINITY;
  e = ErrorOf([&] { model.Forward(p); });
  EXPECT_NE(e.find("'betas'[2]"), std::string::npos) << e;
  p = SmplxParams{};
  p.transl.y() = -INFINITY;
  e = ErrorOf([&] { model.Forward(p); });
  EXPECT_NE(e.find("'transl'"), std::string::npos) << e;
  p = SmplxParams{};
  p.body_pose.resize(60);
  e = ErrorOf([&] { model.Forward(p); });
  EXPECT_NE(e.find("'body_pose' has 60 values"), std::string::npos) << e;
}

// Rewrites the reference model with one key removed or replaced.
fs::path ModifiedModel(const fs::path& dir, const std::string& drop, const std::string& replace_key = "",
                       NpyArray replacement = {}) {
  const NpzFile src = NpzFile::Read(SmplxDir() / "model_stored.npz");
  std::vector<std::pair<std::string, NpyArray>> arrays;
  for (const std::string& k : src.Keys()) {
    if (k == drop) continue;
    arrays.emplace_back(k, k == replace_key ? replacement : src.Get(k));
  }
  const fs::path out = dir / ("model_without_" + drop + ".npz");
  WriteNpz(out, arrays);
  return out;
}

TEST(SmplxModelLoad, ErrorsNameFileAndKey) {
  HOI_SKIP_WITHOUT_TEST_DATA(SmplxDir() / "cases.json");
  const ScopedTempDir tmp("hoi_body_test_load");
  const fs::path& dir = tmp.path();
  // Missing key.
  fs::path p = ModifiedModel(dir, "posedirs");
  std::string e = ErrorOf([&] { SmplxModel::Load(p); });
  EXPECT_NE(e.find(p.string()), std::string::npos) << e;
  EXPECT_NE(e.find("missing key 'posedirs'"), std::string::npos) << e;
  // Wrong shape.
  p = ModifiedModel(dir, "none", "J_regressor", NpyArray::FromDoubles({54, 280}, std::vector<double>(54 * 280, 0.0)));
  e = ErrorOf([&] { SmplxModel::Load(p); });
  EXPECT_NE(e.find("key 'J_regressor' has shape (54, 280), expected (55, 280)"), std::string::npos) << e;
  // Truncated archive.
  const std::string bytes = ReadFileToString(SmplxDir() / "model_deflate.npz");
  WriteFileAtomic(dir / "cut.npz", bytes.substr(0, bytes.size() * 2 / 3));
  e = ErrorOf([&] { SmplxModel::Load(dir / "cut.npz"); });
  EXPECT_NE(e.find("cut.npz: truncated or corrupt"), std::string::npos) << e;
  // Not a zip.
  WriteFileAtomic(dir / "cases_as.npz", ReadFileToString(SmplxDir() / "cases.json").substr(0, 1000));
  e = ErrorOf([&] { SmplxModel::Load(dir / "cases_as.npz"); });
  EXPECT_NE(e.find("cases_as.npz: not a zip archive"), std::string::npos) << e;
  // Missing file.
  e = ErrorOf([&] { SmplxModel::Load(dir / "nothing.npz"); });
  EXPECT_NE(e.find("nothing.npz"), std::string::npos) << e;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hoi::body
