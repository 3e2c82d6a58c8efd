// hoi-synth output imports cleanly into a store, hoi-coarse writes its stage with a run, and
// the CLI is deterministic.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "hoi/core/file.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"
#include "hoi/testing/present.h"
#include "hoi/testing/run_command.h"
#include "hoi/testing/temp_dirs.h"

namespace fs = std::filesystem;

namespace {

using hoi::testing::Present;

fs::path Root() { return hoi::testing::ProcessTempDir(); }

fs::path Tmp(const std::string& name) {
  const fs::path p = Root() / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

int Shell(const std::string& cmd) { return hoi::testing::RunLogged(cmd, Root() / "last.log"); }

std::string Log() { return hoi::ReadFileToString(Root() / "last.log"); }

std::map<std::string, std::string> Files(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).generic_string()] = hoi::ReadFileToString(e.path());
  return out;
}

double CentroidError(const hoi::mesh::TriangleMesh& canonical, const hoi::geometry::Sim3& a,
                     const hoi::geometry::Sim3& b) {
  const Eigen::Vector3d c = canonical.VertexCentroid();
  return (a * c - b * c).norm();
}

}  // namespace

TEST(SynthE2E, GenerateImportCoarse) {
  const fs::path ds = Tmp("dataset"), db = Tmp("store.hoidb");
  ASSERT_EQ(Shell(fmt::format("{} --out {} --count 3 --seed 9", HOI_SYNTH_EXE, ds.string())), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} init {}", HOI_STORE_EXE, db.string())), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} import {} {}", HOI_STORE_EXE, db.string(), ds.string())), 0) << Log();
  {
    auto store = hoi::store::AnnotationStore::Open(db);
    EXPECT_EQ(store.CountSamples(), 3);
    const auto status = store.Status();
    EXPECT_EQ(status.samples_per_stage.at("coarse"), 3);
    EXPECT_EQ(status.samples_per_stage.at("ground_truth"), 3);
    EXPECT_EQ(status.samples_with_contacts, 3);
    for (const auto& s : store.ListSamples()) {
      SCOPED_TRACE(s.name);
      const auto a = store.GetAssets(s.name);
      EXPECT_FALSE(a.depth.empty());
      EXPECT_FALSE(a.human_mesh.empty());
      EXPECT_EQ(a.image_width, 640);
      ASSERT_TRUE(store.LatestContactParts(s.name).has_value());
      EXPECT_FALSE(Present(store.LatestContactParts(s.name)).part_ids.empty());
      ASSERT_EQ(store.Triplets(s.name).size(), 1u);
      EXPECT_EQ(store.Triplets(s.name)[0].object, s.category);
    }
  }
  // Re-import is idempotent.
  ASSERT_EQ(Shell(fmt::format("{} import {} {}", HOI_STORE_EXE, db.string(), ds.string())), 0) << Log();
  EXPECT_EQ(hoi::store::AnnotationStore::Open(db).CountSamples(), 3);

  ASSERT_EQ(Shell(fmt::format("{} {} --jobs 2", HOI_COARSE_EXE, db.string())), 0) << Log();
  auto store = hoi::store::AnnotationStore::Open(db);
  int improved = 0;
  for (const auto& s : store.ListSamples()) {
    SCOPED_TRACE(s.name);
    const auto history = store.PoseHistory(s.name, "coarse");
    ASSERT_EQ(history.size(), 2u);
    EXPECT_FALSE(history.back().author.run_id.empty());
    const auto input = store.LatestPose(s.name, "input");
    ASSERT_TRUE(input.has_value());
    EXPECT_TRUE(input->object_from_canonical.ToMatrix().isApprox(history.front().object_from_canonical.ToMatrix()));
    const auto run = store.GetRun(history.back().author.run_id);
    ASSERT_TRUE(run.has_value());
    EXPECT_EQ(run->tool, "hoi-coarse");
    EXPECT_EQ(run->status, "ok");
    const auto canonical = hoi::mesh::ReadMesh(store.Resolve(store.GetAssets(s.name).object_mesh));
    const auto gt = Present(store.LatestPose(s.name, "ground_truth")).object_from_canonical;
    if (CentroidError(canonical, history.back().object_from_canonical, gt) <
        CentroidError(canonical, input->object_from_canonical, gt))
      ++improved;
  }
  EXPECT_GE(improved, 2);

  // A sample whose depth map is damaged in the store (its blob no longer matches its SHA-256)
  // fails alone, named, with exit code 3; the others go on.
  const auto first = store.ListSamples().front().name;
  const std::string damage =
      fmt::format("UPDATE blobs SET data = X'00' WHERE sha256 = (SELECT sha256 FROM sample_files WHERE path = '{}')",
                  store.GetAssets(first).depth);
  fs::remove(store.Resolve(store.GetAssets(first).depth));  // its verified copy in the blob cache
  ASSERT_EQ(sqlite3_exec(store.raw_handle(), damage.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(Shell(fmt::format("{} {}", HOI_COARSE_EXE, db.string())), 3) << Log();
  EXPECT_NE(Log().find(first), std::string::npos) << Log();
  fs::remove_all(Root());
}

TEST(SynthE2E, CliIsDeterministic) {
  const fs::path a = Tmp("a"), b = Tmp("b"), c = Tmp("c");
  const std::string args = " --count 2 --seed 4 --width 256 --height 192";
  ASSERT_EQ(Shell(fmt::format("{} --out {}{} --jobs 2", HOI_SYNTH_EXE, a.string(), args)), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} --out {}{} --jobs 1", HOI_SYNTH_EXE, b.string(), args)), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} --out {} --count 2 --seed 5 --width 256 --height 192", HOI_SYNTH_EXE, c.string())), 0)
      << Log();
  const auto fa = Files(a), fb = Files(b), fc = Files(c);
  EXPECT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(fb.count(name) && fb.at(name) == bytes) << name;
  EXPECT_NE(fa.at("manifest.json"), fc.at("manifest.json"));
  fs::remove_all(Root());
}

// --profile realistic from the command line: a --realistic size lands in synth_manifest.json
// and changes the inputs; an unknown name or a --realistic without the profile is refused with
// a message naming it, and nothing is written.
TEST(SynthE2E, RealisticProfileFromTheCommandLine) {
  const fs::path a = Tmp("real_a"), b = Tmp("real_b"), bad = Tmp("real_bad");
  const std::string args = " --count 1 --seed 4 --width 256 --height 192 --profile realistic";
  ASSERT_EQ(Shell(fmt::format("{} --out {}{}", HOI_SYNTH_EXE, a.string(), args)), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} --out {}{} --realistic depth_warp=0.02", HOI_SYNTH_EXE, b.string(), args)), 0)
      << Log();
  const auto ma = hoi::ReadJsonFile(a / "synth_manifest.json"), mb = hoi::ReadJsonFile(b / "synth_manifest.json");
  EXPECT_EQ(ma["profile"], "realistic");
  EXPECT_DOUBLE_EQ(ma["realistic"]["depth_warp"].get<double>(), 0.004);
  EXPECT_DOUBLE_EQ(mb["realistic"]["depth_warp"].get<double>(), 0.02);
  const std::string sample = ma["samples"][0]["name"].get<std::string>();
  EXPECT_NE(hoi::ReadFileToString(a / sample / "depth.png"), hoi::ReadFileToString(b / sample / "depth.png"));
  EXPECT_EQ(hoi::ReadFileToString(a / sample / "image.jpg"), hoi::ReadFileToString(b / sample / "image.jpg"));
  EXPECT_NE(Shell(fmt::format("{} --out {}{} --realistic depth_wrap=0.02", HOI_SYNTH_EXE, bad.string(), args)), 0);
  EXPECT_NE(Log().find("unknown parameter 'depth_wrap'"), std::string::npos) << Log();
  EXPECT_FALSE(fs::exists(bad / "synth_manifest.json"));
  EXPECT_EQ(Shell(fmt::format("{} --out {} --count 1 --realistic depth_warp=0.02", HOI_SYNTH_EXE, bad.string())), 2);
  EXPECT_NE(Log().find("--realistic needs --profile realistic"), std::string::npos) << Log();
  fs::remove_all(Root());
}
