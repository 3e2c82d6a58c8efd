// hoi-optimize --smplx-model on hoi-synth data: the synthetic human's left shoulder is
// perturbed by 0.3 rad in the sample's smplx parameters (h_mesh.obj keeps the true body). The
// run with corrections writes body_pose.json / human_optimized.obj (consistent with each
// other, the model's fingerprint); learn.body_pose=false keeps the perturbed body exactly; the
// run without a model writes no body outputs. MPJPE / MPVPE (libs/metrics) against the truth
// are printed. On these samples the corrections lower MPJPE but not MPVPE (see the closing
// report); the image-rendered arm test in libs/splat shows the MPVPE reduction.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "hoi/body/part_map_cache.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/file.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/body_pose.h"
#include "hoi/store/part_maps.h"
#include "hoi/testing/run_command.h"
#include "hoi/testing/temp_dirs.h"

namespace fs = std::filesystem;

namespace {

fs::path Root() { return hoi::testing::ProcessTempDir(); }

int Shell(const std::string& cmd) { return hoi::testing::RunLogged(cmd, Root() / "last.log"); }

std::string Log() { return hoi::ReadFileToString(Root() / "last.log"); }

constexpr int kLeftShoulderZ = 3 * 15 + 2;  // body_pose index of joint 16's z component

class BodyPoseCli : public ::testing::Test {
 protected:
  void TearDown() override { fs::remove_all(Root()); }
};

TEST_F(BodyPoseCli, PerturbedArmWithAndWithoutCorrections) {
  const fs::path ds = Root() / "dataset", db = Root() / "store.hoidb";
  ASSERT_EQ(Shell(fmt::format("{} --out {} --count 2 --seed 3", HOI_SYNTH_EXE, ds.string())), 0) << Log();
  const fs::path model_path = ds / "models" / "mannequin.npz";
  ASSERT_TRUE(fs::exists(model_path));
  // Perturb the left shoulder by 0.3 rad in every sample's parameters; keep the truth.
  std::map<std::string, nlohmann::json> truth;
  for (const auto& e : fs::recursive_directory_iterator(ds)) {
    if (e.path().filename() != "smplx_parameters.json") continue;
    nlohmann::json j = hoi::ReadJsonFile(e.path());
    const std::string name = fs::relative(e.path().parent_path(), ds).generic_string();
    truth[name] = j;
    nlohmann::json& pose =
        j["body_pose"].is_array() && j["body_pose"][0].is_array() ? j["body_pose"][0] : j["body_pose"];
    pose[kLeftShoulderZ] = pose[kLeftShoulderZ].get<double>() + 0.3;
    hoi::WriteJsonFile(e.path(), j);
  }
  ASSERT_EQ(truth.size(), 2u);
  ASSERT_EQ(Shell(fmt::format("{} init {}", HOI_STORE_EXE, db.string())), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} import {} {}", HOI_STORE_EXE, db.string(), ds.string())), 0) << Log();

  const std::string common = fmt::format(
      "env -u HOI_SMPLX_MODEL {} {} --from-stage coarse --set iterations.stage1=60 --set iterations.stage2=20 "
      "--set init.object_gaussians=1000 --set image_long_side=192 --set threads=2 --log-level warn",
      HOI_OPTIMIZE_EXE, db.string());
  const fs::path with = Root() / "with", without = Root() / "without", plain = Root() / "plain";
  ASSERT_EQ(Shell(fmt::format("{} --smplx-model {} --out {}", common, model_path.string(), with.string())), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} --smplx-model {} --set learn.body_pose=false --out {}", common, model_path.string(),
                              without.string())),
            0)
      << Log();
  // A missing model file is an error naming it, before any sample is touched.
  EXPECT_EQ(Shell(fmt::format("{} --smplx-model {} --out {}", common, (Root() / "missing.npz").string(),
                              (Root() / "bad").string())),
            1);
  EXPECT_NE(Log().find("missing.npz"), std::string::npos) << Log();
  EXPECT_FALSE(fs::exists(Root() / "bad"));
  // Without a model: the h_mesh.obj path, no body outputs.
  ASSERT_EQ(Shell(fmt::format("{} --out {}", common, plain.string())), 0) << Log();

  const hoi::body::SmplxModel model = hoi::body::SmplxModel::Load(model_path);
  {
    // The part map of --smplx-model was derived once and is kept in the store by the model's
    // fingerprint (the later runs read it from there).
    auto st = hoi::store::AnnotationStore::Open(db, {.readonly = true});
    const auto kept = hoi::store::StoredPartMap(st, model.Fingerprint());
    ASSERT_TRUE(kept.has_value());
    EXPECT_TRUE(hoi::body::IsPartMapOf(*kept, model));
    EXPECT_EQ(kept->part_of_vertex, hoi::body::BuildPartMap(model).part_of_vertex);
  }
  // With learn.body_pose=false the written parameters are the (perturbed) input ones.
  auto body_params_check = [&](const std::string& name, const fs::path& out) {
    const nlohmann::json j = hoi::ReadJsonFile(out / name / "body_pose.json");
    const hoi::body::SmplxParams p = hoi::body::ParamsFromJson(j.at("parameters"));
    const hoi::body::SmplxParams in = hoi::body::ParamsFromJson(j.at("initial_parameters"));
    EXPECT_EQ((p.body_pose - in.body_pose).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_NEAR(in.body_pose[kLeftShoulderZ] - hoi::body::ParamsFromJson(truth.at(name)).body_pose[kLeftShoulderZ], 0.3,
                1e-9);
  };
  double joints_with = 0, joints_without = 0;
  for (const auto& [name, params] : truth) {
    SCOPED_TRACE(name);
    const hoi::body::SmplxOutput gt = model.Forward(hoi::body::ParamsFromJson(params));
    auto errors = [&](const fs::path& out) {
      const nlohmann::json j = hoi::ReadJsonFile(out / name / "body_pose.json");
      EXPECT_EQ(j.at("model_fingerprint").get<std::string>(), model.Fingerprint());
      const hoi::body::SmplxOutput pred = model.Forward(hoi::body::ParamsFromJson(j.at("parameters")));
      // human_optimized.obj is that body (body frame).
      const hoi::mesh::TriangleMesh mesh = hoi::mesh::ReadMesh(out / name / "human_optimized.obj");
      EXPECT_LT((mesh.vertices - pred.vertices).cwiseAbs().maxCoeff(), 1e-5);
      return hoi::metrics::ComputeBodyPoseErrors(pred.joints, pred.vertices, gt.joints, gt.vertices);
    };
    const hoi::metrics::BodyPoseErrors e_with = errors(with), e_without = errors(without);
    std::printf("%s: MPVPE without corrections %.2f mm, with %.2f mm (MPJPE %.2f -> %.2f mm)\n", name.c_str(),
                e_without.mpvpe_mm, e_with.mpvpe_mm, e_without.mpjpe_mm, e_with.mpjpe_mm);
    // Without learning, the body is exactly the perturbed input: its error is the perturbation's.
    body_params_check(name, without);
    EXPECT_GT(e_without.mpvpe_mm, 5.0) << "the perturbation must show";
    EXPECT_NE(e_with.mpvpe_mm, e_without.mpvpe_mm) << "the corrections must move the body";
    EXPECT_LT(e_with.mpvpe_mm, 2.0 * e_without.mpvpe_mm) << "the corrections must stay moderate";
    joints_with += e_with.mpjpe_mm;
    joints_without += e_without.mpjpe_mm;
    EXPECT_FALSE(hoi::ReadJsonFile(without / name / "body_pose.json").at("learned").get<bool>());
    EXPECT_FALSE(fs::exists(plain / name / "body_pose.json"));
    EXPECT_FALSE(fs::exists(plain / name / "human_optimized.obj"));
    EXPECT_TRUE(fs::exists(plain / name / "result.json"));
  }
  EXPECT_LT(joints_with, joints_without) << "the arm's joints move toward the truth";
}

}  // namespace
