// 2-task job arrays of the recipes in scripts/slurm/ on a single-node Slurm
// (scripts/slurm/local-cluster.sh) give what single processes give: per-shard SQLite stores
// merged with hoi-store merge, and a PostgreSQL store written by both tasks at once, then
// evaluated by a job.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "hoi/core/temp_dir.h"
#include "hoi/store/annotation_store.h"
#include "hoi/testing/postgres.h"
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
  // The store the array works on, the single process's copy, and the optimizer's short options.
  const fs::path d_ = dir_.path();
  const std::string base_ = (d_ / "store.hoidb").string(), single_ = (d_ / "single.hoidb").string();
  const std::string fast_ = " --part-map " + Q((d_ / "data/models/part_map.json").string()) +
                            " --set iterations.stage1=8 --set iterations.stage2=4";
  bool started_ = false;
  std::string conf_;
};

// max |difference| of the optimized poses of `got` and `want` over want's samples (each
// optimized once in `got`); fails the test for a sample without one.
double MaxPoseDifference(const AnnotationStore& want, const AnnotationStore& got) {
  double max_diff = 0;
  for (const Sample& s : want.ListSamples()) {
    const auto a = want.LatestPose(s.name, kStageOptimized);
    const auto b = got.LatestPose(s.name, kStageOptimized);
    EXPECT_TRUE(a.has_value() && b.has_value()) << s.name;
    if (!a || !b) return 1e9;
    EXPECT_EQ(got.PoseHistory(s.name, kStageOptimized).size(), 1u) << s.name;  // optimized once
    const auto& x = a->object_from_canonical;
    const auto& y = b->object_from_canonical;
    max_diff = std::max({max_diff, (x.rotation - y.rotation).cwiseAbs().maxCoeff(),
                         (x.translation - y.translation).cwiseAbs().maxCoeff(), std::abs(x.scale - y.scale)});
  }
  return max_diff;
}

// The synthetic set (3 samples) imported into `base` with coarse poses, and the reference: one
// process of hoi-optimize over every sample, on the copy `single`.
void MakeStoreAndSingleProcessReference(const fs::path& d, const std::string& base, const std::string& single,
                                        const std::string& fast) {
  auto run = [](const std::string& cmd) {
    const testing::RunResult r = RunCommand(cmd);
    EXPECT_EQ(r.status, 0) << cmd << "\n" << r.output;
    return r.status == 0;
  };
  ASSERT_TRUE(run(Q(Bin("hoi-synth")) + " --out " + Q((d / "data").string()) + " --count 3 --seed 5"));
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " init " + Q(base)));
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " import " + Q(base) + " " + Q((d / "data").string())));
  ASSERT_TRUE(run(Q(Bin("hoi-coarse")) + " " + Q(base)));
  ASSERT_TRUE(run(Q(Bin("hoi-store")) + " copy " + Q(base) + " " + Q(single)));
  ASSERT_TRUE(run(Q(Bin("hoi-optimize")) + " " + Q(single) + " --out " + Q((d / "out_single").string()) + fast));
}

// The recipes find the tools on PATH (in the build tree each is in a folder of its own).
std::string ToolsOnPath() {
  std::string dirs;
  for (const char* tool : {"hoi-store", "hoi-optimize", "hoi-eval"}) {
    dirs += fs::path(Bin(tool)).parent_path().string() + ":";
  }
  return "PATH=" + Q(dirs) + "\"$PATH\" ";
}

// The Slurm logs of job array tasks 0 and 1 (or of a single job) in `d`.
std::string SlurmLogs(const fs::path& d, const std::string& prefix) {
  return RunCommand("cat " + Q((d / prefix).string()) + "*.out").output;
}

TEST_F(SlurmTest, TwoTaskArrayOnSqliteShardsMergesToTheSingleProcessResult) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path& d = d_;
  const std::string &base = base_, &single = single_, &fast = fast_;
  ASSERT_NO_FATAL_FAILURE(MakeStoreAndSingleProcessReference(d, base, single, fast));
  // The array: two tasks, each on its own shard store, then the merge into the store.
  const testing::RunResult sb =
      RunCommand(conf_ + ToolsOnPath() + "sbatch --wait --array=0-1 --output=" + Q((d / "slurm-%A_%a.out").string()) +
                 " --export=ALL,HOI_STORE=" + Q(base) + ",HOI_SHARDS=" + Q((d / "shards").string()) +
                 ",HOI_OUT=" + Q((d / "out_array").string()) + " " + Q(Script("optimize-sqlite-shards.sbatch")) + fast);
  ASSERT_EQ(sb.status, 0) << sb.output << SlurmLogs(d, "slurm-");
  const testing::RunResult merge =
      RunCommand(Q(Bin("hoi-store")) + " merge " + Q(base) + " " + Q((d / "shards/shard_0.hoidb").string()) + " " +
                 Q((d / "shards/shard_1.hoidb").string()));
  ASSERT_EQ(merge.status, 0) << merge.output;

  auto merged = AnnotationStore::Open(base);
  auto reference = AnnotationStore::Open(single);
  ASSERT_EQ(reference.ListSamples().size(), 3u);
  const double max_diff = MaxPoseDifference(reference, merged);
  EXPECT_EQ(max_diff, 0.0) << "the array's poses differ from the single process's";
  EXPECT_EQ(merged.Runs().size(), reference.Runs().size() + 1);  // one run per shard, the coarse run
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "slurm array of 2 tasks over 3 samples, merged: poses equal to the single process's "
      "(max |difference| %.3g), %.1f s in all\n",
      max_diff, seconds);
}

// scripts/slurm/optimize-postgres.sbatch as a 2-task array writing straight into a PostgreSQL
// store, then scripts/slurm/eval.sbatch over it: the poses and every metric value equal those of
// one process of hoi-optimize and hoi-eval on an SQLite copy.
TEST_F(SlurmTest, TwoTaskArrayOverPostgresThenEvalEqualsTheSingleProcessResult) {
  auto& cluster = ::hoi::testing::PostgresCluster::Get();
  if (!cluster.available()) GTEST_SKIP() << "PostgreSQL: " << cluster.skip_reason();
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path& d = d_;
  const std::string &base = base_, &single = single_, &fast = fast_;
  ASSERT_NO_FATAL_FAILURE(MakeStoreAndSingleProcessReference(d, base, single, fast));
  const testing::RunResult eval_single =
      RunCommand(Q(Bin("hoi-eval")) + " " + Q(single) + " --out " + Q((d / "eval_single").string()));
  ASSERT_EQ(eval_single.status, 0) << eval_single.output;
  // The team's store on the server (over loopback TCP, as the nodes of a cluster reach it).
  const std::string url = cluster.Url(cluster.CreateDatabase());
  const testing::RunResult copy = RunCommand(Q(Bin("hoi-store")) + " copy " + Q(base) + " " + Q(url));
  ASSERT_EQ(copy.status, 0) << copy.output;

  const testing::RunResult array =
      RunCommand(conf_ + ToolsOnPath() + "sbatch --wait --array=0-1 --output=" + Q((d / "opt-%A_%a.out").string()) +
                 " --export=ALL,HOI_STORE=" + Q(url) + ",HOI_OUT=" + Q((d / "out_array").string()) + " " +
                 Q(Script("optimize-postgres.sbatch")) + fast);
  ASSERT_EQ(array.status, 0) << array.output << SlurmLogs(d, "opt-");
  const testing::RunResult eval =
      RunCommand(conf_ + ToolsOnPath() + "sbatch --wait --output=" + Q((d / "eval-%j.out").string()) +
                 " --export=ALL,HOI_STORE=" + Q(url) + ",HOI_OUT=" + Q((d / "eval_array").string()) + " " +
                 Q(Script("eval.sbatch")));
  ASSERT_EQ(eval.status, 0) << eval.output << SlurmLogs(d, "eval-");

  auto server = AnnotationStore::Open(url);
  auto reference = AnnotationStore::Open(single);
  ASSERT_EQ(reference.ListSamples().size(), 3u);
  const double max_diff = MaxPoseDifference(reference, server);
  EXPECT_EQ(max_diff, 0.0) << "the array's poses differ from the single process's";
  // Both tasks continued one optimizer run; the evaluations agree value for value.
  auto runs_of = [](const AnnotationStore& st, const std::string& tool) {
    std::vector<std::string> out;
    for (const ::hoi::store::Run& r : st.Runs()) {
      if (r.tool == tool) out.push_back(r.id);
    }
    return out;
  };
  EXPECT_EQ(runs_of(server, "hoi-optimize").size(), 1u);
  const auto eval_runs = runs_of(server, "hoi-eval"), reference_eval = runs_of(reference, "hoi-eval");
  ASSERT_EQ(eval_runs.size(), 1u);
  ASSERT_EQ(reference_eval.size(), 1u);
  std::map<std::string, double> want, got;
  for (const auto& m : reference.Metrics(reference_eval[0])) want[m.sample + " " + m.method + " " + m.metric] = m.value;
  for (const auto& m : server.Metrics(eval_runs[0])) got[m.sample + " " + m.method + " " + m.metric] = m.value;
  ASSERT_GT(want.size(), 10u);
  EXPECT_EQ(got, want) << "hoi-eval over the array's store differs from the single process's";
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "slurm array of 2 tasks over 3 samples into PostgreSQL, then hoi-eval as a job: poses equal to the "
      "single process's (max |difference| %.3g), %zu metric values equal, %.1f s in all\n",
      max_diff, want.size(), seconds);
}

}  // namespace
}  // namespace hoi::store
