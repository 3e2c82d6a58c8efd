// A 2-task job array of scripts/slurm/optimize-sqlite-shards.sbatch on a single-node Slurm
// (scripts/slurm/local-cluster.sh), merged with hoi-store merge, gives the poses a
// single-process hoi-optimize gives.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "hoi/core/temp_dir.h"
#include "hoi/store/annotation_store.h"
#include "hoi/testing/run_command.h"

namespace hoi::store {
namespace {

namespace fs = std::filesystem;
using hoi::testing::RunCommand;

std::string Q(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
std::string Bin(const std::string& tool) { return std::string(HOI_BIN_DIR) + "/" + tool + "/" + tool; }
std::string Script(const std::string& name) { return std::string(HOI_SOURCE_DIR) + "/scripts/slurm/" + name; }

class SlurmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const testing::RunResult r = RunCommand("bash " + Q(Script("local-cluster.sh")) + " start " + Q(slurm_.string()));
    if (r.status == 77) GTEST_SKIP() << "Slurm: " << r.output;
    ASSERT_EQ(r.status, 0) << r.output;
    started_ = true;
    conf_ = "SLURM_CONF=" + Q((slurm_ / "slurm.conf").string()) + " ";
  }
  void TearDown() override {
    if (started_) RunCommand("bash " + Q(Script("local-cluster.sh")) + " stop " + Q(slurm_.string()));
  }
  ScopedTempDir dir_{"hoi_slurm_test"};
  fs::path slurm_ = dir_.path() / "slurm";
  bool started_ = false;
  std::string conf_;
};

TEST_F(SlurmTest, TwoTaskArrayOnSqliteShardsMergesToTheSingleProcessResult) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path d = dir_.path();
  const std::string base = (d / "store.hoidb").string(), single = (d / "single.hoidb").string();
  const std::string fast = " --part-map " + Q((d / "data/models/part_map.json").string()) +
                           " --set iterations.stage1=8 --set iterations.stage2=4";
  auto run = [](const std::string& cmd) {
    const testing::RunResult r = RunCommand(cmd);
    EXPECT_EQ(r.status, 0) << cmd << "\n" << r.output;
    return r.status == 0;
  };
  ASSERT_TRUE(run(Q(Bin("hoi-synth")) + " --out " + Q((d / "data").string()) + " --count 3 --seed 5"));
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " init " + Q(base)));
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " import " + Q(base) + " " + Q((d / "data").string())));
  ASSERT_TRUE(run(Q(Bin("hoi-coarse")) + " " + Q(base)));
  // The reference: one process over every sample, on a copy.
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " copy " + Q(base) + " " + Q(single)));
  ASSERT_TRUE(run(Q(Bin("hoi-optimize")) + " " + Q(single) + " --out " + Q((d / "out_single").string()) + fast));
  // The array: two tasks, each on its own shard store, then the merge into the store.
  // The recipe finds hoi-store and hoi-optimize on PATH (in the build tree they are in two folders).
  const std::string path = "PATH=" + Q(fs::path(Bin("hoi-store")).parent_path().string() + ":" +
                                       fs::path(Bin("hoi-optimize")).parent_path().string()) + ":\"$PATH\" ";
  const testing::RunResult sb = RunCommand(
      conf_ + path + "sbatch --wait --array=0-1 --output=" + Q((d / "slurm-%A_%a.out").string()) +
      " --export=ALL,HOI_STORE=" + Q(base) + ",HOI_SHARDS=" + Q((d / "shards").string()) + ",HOI_OUT=" +
      Q((d / "out_array").string()) + " " + Q(Script("optimize-sqlite-shards.sbatch")) + fast);
  std::string logs;
  for (int i = 0; i < 2; ++i) logs += RunCommand("cat " + Q((d / "slurm-").string()) + "*_" + std::to_string(i) + ".out").output;
  ASSERT_EQ(sb.status, 0) << sb.output << logs;
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " merge " + Q(base) + " " + Q((d / "shards/shard_0.hoidb").string()) + " " +
                  Q((d / "shards/shard_1.hoidb").string())));

  auto merged = AnnotationStore::Open(base);
  auto reference = AnnotationStore::Open(single);
  const auto samples = reference.ListSamples();
  ASSERT_EQ(samples.size(), 3u);
  double max_diff = 0;
  for (const Sample& s : samples) {
    const auto want = reference.LatestPose(s.name, kStageOptimized);
    const auto got = merged.LatestPose(s.name, kStageOptimized);
    ASSERT_TRUE(want.has_value() && got.has_value()) << s.name;
    EXPECT_EQ(merged.PoseHistory(s.name, kStageOptimized).size(), 1u) << s.name;  // optimized once
    const auto& a = want->object_from_canonical;
    const auto& b = got->object_from_canonical;
    max_diff = std::max({max_diff, (a.rotation - b.rotation).cwiseAbs().maxCoeff(),
                         (a.translation - b.translation).cwiseAbs().maxCoeff(), std::abs(a.scale - b.scale)});
  }
  EXPECT_EQ(max_diff, 0.0) << "the array's poses differ from the single process's";
  EXPECT_EQ(merged.Runs().size(), reference.Runs().size() + 1);  // one run per shard, the coarse run
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("slurm array of 2 tasks over 3 samples, merged: poses equal to the single process's "
              "(max |difference| %.3g), %.1f s in all\n", max_diff, seconds);
}

}  // namespace
}  // namespace hoi::store
