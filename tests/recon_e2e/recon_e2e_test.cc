// The re-reconstruction loop on synthetic data: two samples marked needs_reconstruction (one
// with its mask painted beyond the photo's border) go out with export-recon, come back as
// remeshed, rotated and scaled meshes through import-object --coarse, and are checked: a new
// version 2, version 1 and its poses untouched (same figures), the new coarse pose as good as
// the coarse stage usually is, and both samples back in the filter queue as undecided.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hoi/core/file.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"
#include "hoi/testing/temp_dirs.h"

namespace fs = std::filesystem;
using hoi::geometry::Sim3;
using nlohmann::json;

namespace {

fs::path Root() { return hoi::testing::ProcessTempDir(); }

int Shell(const std::string& cmd, const std::string& log = "last.log") {
  fs::create_directories(Root());
  const int rc =
      std::system((cmd + " > " + (Root() / log).string() + " 2> " + (Root() / "stderr.log").string()).c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string Out(const std::string& log = "last.log") {
  return hoi::ReadFileToString(Root() / log) + hoi::ReadFileToString(Root() / "stderr.log");
}

// (sample, method) → metric values of a hoi-eval run.
std::map<std::pair<std::string, std::string>, json> EvalValues(const fs::path& out) {
  std::map<std::pair<std::string, std::string>, json> v;
  for (const auto& r : hoi::ReadJsonFile(out / "samples.json")) {
    v[{r.at("sample").get<std::string>(), r.at("method").get<std::string>()}] = r.at("values");
  }
  return v;
}

Eigen::Matrix3d Rotation(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180, axis.normalized()).toRotationMatrix();
}

struct PoseError {
  double translation_cm, scale, rotation_deg;
};

// Errors of `pred` against `gt`, both poses of the same canonical mesh.
PoseError Errors(const hoi::mesh::TriangleMesh& canonical, const Sim3& pred, const Sim3& gt) {
  const Eigen::Vector3d c = canonical.VertexCentroid();
  const Eigen::Matrix3d dr = pred.rotation * gt.rotation.transpose();
  const double cos = std::clamp((dr.trace() - 1) / 2, -1.0, 1.0);
  return {100 * (pred * c - gt * c).norm(), std::abs(pred.scale / gt.scale - 1), std::acos(cos) * 180 / M_PI};
}

}  // namespace

TEST(ReconE2E, ExportRebuildImportCoarse) {
  fs::remove_all(Root());
  const fs::path ds = Root() / "dataset", db = Root() / "store.hoidb", recon = Root() / "recon";
  ASSERT_EQ(Shell(fmt::format("{} --out {} --count 3 --seed 9", HOI_SYNTH_EXE, ds.string())), 0) << Out();
  ASSERT_EQ(Shell(fmt::format("{} init {}", HOI_STORE_EXE, db.string())), 0) << Out();
  ASSERT_EQ(Shell(fmt::format("{} import {} {}", HOI_STORE_EXE, db.string(), ds.string())), 0) << Out();
  ASSERT_EQ(Shell(fmt::format("{} {} --jobs 2", HOI_COARSE_EXE, db.string())), 0) << Out();
  const std::string eval = fmt::format("{} {} --methods coarse,input --no-record --jobs 2", HOI_EVAL_EXE, db.string());
  ASSERT_EQ(Shell(eval + " --out " + (Root() / "eval_before").string()), 0) << Out();

  std::vector<std::string> names;
  std::map<std::string, PoseError> v1_coarse_error;
  std::map<std::string, std::vector<hoi::store::ObjectPose>> v1_poses;
  std::map<std::string, Sim3> gt_v1;
  {
    auto store = hoi::store::AnnotationStore::Open(db);
    for (const auto& s : store.ListSamples()) names.push_back(s.name);
    ASSERT_EQ(names.size(), 3u);
    for (const auto& n : names) {
      EXPECT_EQ(store.ObjectMeshVersions(n).size(), 1u);
      gt_v1[n] = store.LatestPose(n, "ground_truth")->object_from_canonical;
      v1_poses[n] = store.PoseHistory(n, "coarse");
      const auto canonical = hoi::store::LoadObjectMesh(store, n, 1);
      v1_coarse_error[n] = Errors(canonical, v1_poses[n].back().object_from_canonical, gt_v1[n]);
    }
    // The filter: two objects need reconstruction, the third passes.
    store.SetDecision(names[0], hoi::store::DecisionTarget::kObject, hoi::store::Decision::kNeedsReconstruction, "ann");
    store.SetDecision(names[1], hoi::store::DecisionTarget::kObject, hoi::store::Decision::kPass, "ann");
    store.SetDecision(names[1], hoi::store::DecisionTarget::kObject, hoi::store::Decision::kNeedsReconstruction, "ann");
    store.SetDecision(names[2], hoi::store::DecisionTarget::kObject, hoi::store::Decision::kPass, "ann");
    // The first sample's mask gets painted 40 px beyond the photo's left border.
    const auto a = store.GetAssets(names[0]);
    const cv::Mat mask = hoi::store::RequireCurrentMask(store, names[0], a, "object");
    cv::Mat canvas = cv::Mat::zeros(a.image_height, a.image_width + 40, CV_8UC1);
    mask.copyTo(canvas(cv::Rect(40, 0, a.image_width, a.image_height)));
    const cv::Rect box = cv::boundingRect(mask);
    canvas(cv::Rect(0, box.y, 40, box.height)).setTo(255);  // beyond the border only: the photo's part is unchanged
    std::vector<std::uint8_t> png;
    cv::imencode(".png", canvas, png);
    store.AddMaskVersion(names[0], "object", png, "ann", -40, 0);
  }

  ASSERT_EQ(Shell(fmt::format("{} export-recon {} {}", HOI_STORE_EXE, db.string(), recon.string())), 0) << Out();
  const json manifest = hoi::ReadJsonFile(recon / "recon_manifest.json");
  ASSERT_EQ(manifest.at("samples").size(), 2u);
  EXPECT_EQ(manifest["samples"][0]["name"], names[0]);
  EXPECT_EQ(manifest["samples"][0]["mask_canvas"]["offset"], json({-40, 0}));
  EXPECT_GT(manifest["samples"][0]["mask_canvas"]["pixels_beyond_photo"].get<int>(), 40);
  EXPECT_EQ(manifest["samples"][1]["mask_canvas"]["pixels_beyond_photo"], 0);
  // Exporting again into the same folder is refused and changes nothing.
  EXPECT_EQ(Shell(fmt::format("{} export-recon {} {}", HOI_STORE_EXE, db.string(), recon.string())), 1);
  EXPECT_NE(Out().find("refusing to overwrite"), std::string::npos) << Out();

  // The "image-to-3D tool": a decimated mesh of the true shape in its own frame and scale.
  std::map<std::string, Sim3> tool_from_canonical;
  {
    auto store = hoi::store::AnnotationStore::Open(db);
    int k = 0;
    for (const auto& entry : manifest["samples"]) {
      const std::string n = entry["name"];
      const auto canonical = hoi::store::LoadObjectMesh(store, n, 1);
      const Sim3 t{Rotation(Eigen::Vector3d(1, 2 - k, 0.5), 70 + 40 * k), Eigen::Vector3d(0.3, -1.2, 2.0 + k), 3.5 - k};
      tool_from_canonical[n] = t;
      const auto remeshed = hoi::mesh::Decimate(canonical, canonical.NumVertices() / 2).Transformed(t);
      ASSERT_LT(remeshed.NumVertices(), canonical.NumVertices());
      hoi::mesh::WriteMesh(recon / entry["expected_mesh"].get<std::string>(), remeshed);
      ++k;
    }
  }
  ASSERT_EQ(Shell(fmt::format("{} import-object {} {} --coarse --actor recon-tool", HOI_STORE_EXE, db.string(),
                              recon.string())),
            0)
      << Out();
  const json report = json::parse(hoi::ReadFileToString(Root() / "last.log"));
  ASSERT_EQ(report["imported"].size(), 2u) << report.dump(2);
  EXPECT_EQ(report["coarse_exit_code"], 0);

  auto store = hoi::store::AnnotationStore::Open(db);
  for (int i = 0; i < 3; ++i) {
    const std::string& n = names[i];
    SCOPED_TRACE(n);
    const auto versions = store.ObjectMeshVersions(n);
    // Version 1 and its poses are kept as they were.
    const auto v1_now = store.PoseHistory(n, "coarse", 1);
    ASSERT_EQ(v1_now.size(), v1_poses[n].size());
    for (std::size_t j = 0; j < v1_now.size(); ++j) {
      EXPECT_EQ(v1_now[j].id, v1_poses[n][j].id);
      EXPECT_TRUE(v1_now[j].object_from_canonical.ToMatrix() == v1_poses[n][j].object_from_canonical.ToMatrix());
    }
    if (i == 2) {
      EXPECT_EQ(versions.size(), 1u);
      EXPECT_EQ(store.LatestDecision(n, hoi::store::DecisionTarget::kObject)->decision, hoi::store::Decision::kPass);
      continue;
    }
    ASSERT_EQ(versions.size(), 2u);
    EXPECT_EQ(versions[1].version, 2);
    EXPECT_EQ(versions[1].source, "reconstruction");
    EXPECT_EQ(versions[1].author.annotator, "recon-tool");
    // Back in the filter queue, undecided, for a new reconstruction.
    EXPECT_FALSE(store.LatestDecision(n, hoi::store::DecisionTarget::kObject).has_value());
    const auto audit = store.AuditLog(n);
    const auto revoke =
        std::find_if(audit.rbegin(), audit.rend(), [](const auto& e) { return e.action == "revoke_decisions"; });
    ASSERT_NE(revoke, audit.rend());
    EXPECT_EQ(revoke->details["reason"], "new reconstruction");
    EXPECT_EQ(revoke->details["count"], i == 0 ? 1 : 2);
    // The new version's coarse pose, by hoi-coarse, against the ground truth carried over to it.
    const auto coarse = store.LatestPose(n, "coarse");
    ASSERT_TRUE(coarse.has_value());
    EXPECT_EQ(coarse->mesh_version, 2);
    EXPECT_EQ(store.GetRun(coarse->author.run_id)->tool, "hoi-coarse");
    ASSERT_TRUE(store.LatestPose(n, "input", 2).has_value());
    const auto v2 = hoi::store::LoadObjectMesh(store, n, 2);
    const Sim3 gt_v2 = gt_v1[n] * tool_from_canonical[n].Inverse();
    const PoseError e2 = Errors(v2, coarse->object_from_canonical, gt_v2);
    const PoseError e1 = v1_coarse_error[n];
    std::cout << n << ": coarse v1 " << e1.translation_cm << " cm, scale " << e1.scale << ", " << e1.rotation_deg
              << " deg; coarse v2 " << e2.translation_cm << " cm, scale " << e2.scale << ", " << e2.rotation_deg
              << " deg\n";
    EXPECT_LT(e2.translation_cm, std::max(5.0, 1.5 * e1.translation_cm));
    EXPECT_LT(e2.scale, std::max(0.08, 1.5 * e1.scale));
  }
  std::vector<std::string> queue;
  hoi::store::SampleFilter new_reconstruction;
  new_reconstruction.new_reconstruction = true;
  for (const auto& s : store.ListSamples(new_reconstruction)) queue.push_back(s.name);
  EXPECT_EQ(queue, (std::vector<std::string>{names[0], names[1]}));

  // Version 1's poses evaluate to the same figures as before.
  ASSERT_EQ(Shell(eval + " --mesh-version 1 --out " + (Root() / "eval_v1").string()), 0) << Out();
  const auto before = EvalValues(Root() / "eval_before"), after = EvalValues(Root() / "eval_v1");
  ASSERT_EQ(before.size(), 6u);
  for (const auto& [key, values] : before) {
    ASSERT_TRUE(after.count(key)) << key.first << " " << key.second;
    EXPECT_EQ(after.at(key), values) << key.first << " " << key.second;
    EXPECT_TRUE(values.contains("chamfer_cm"));
  }
  // The latest coarse poses (version 2 for two samples) evaluate against the version-1 ground
  // truth by their posed meshes: no rotation, the rest close to the coarse figures.
  // Exit status 2: the rotations of the four cross-version records are not computed.
  ASSERT_EQ(Shell(eval + " --out " + (Root() / "eval_latest").string()), 2) << Out();
  EXPECT_NE(Out().find("4 metric groups not computed"), std::string::npos) << Out();
  const auto latest = EvalValues(Root() / "eval_latest");
  for (int i = 0; i < 2; ++i) {
    const json& v = latest.at({names[i], "coarse"});
    EXPECT_FALSE(v.contains("rotation_deg"));
    // Vertex centroids of differently tessellated meshes differ by a few cm by themselves.
    EXPECT_LT(v.at("translation_cm").get<double>(), 10.0);
    EXPECT_LT(v.at("chamfer_cm").get<double>(), 10.0);
  }
  EXPECT_TRUE(latest.at({names[2], "coarse"}).contains("rotation_deg"));

  // Nothing is stale any more; importing the same meshes again adds nothing.
  ASSERT_EQ(Shell(fmt::format("{} {} --stale", HOI_COARSE_EXE, db.string())), 0) << Out();
  ASSERT_EQ(Shell(fmt::format("{} import-object {} {}", HOI_STORE_EXE, db.string(), recon.string())), 0) << Out();
  EXPECT_EQ(json::parse(hoi::ReadFileToString(Root() / "last.log"))["skipped"].size(), 2u);
  EXPECT_EQ(hoi::store::AnnotationStore::Open(db).PoseHistory(names[0], "coarse", 2).size(), 1u);
  fs::remove_all(Root());
}
