// Runs that tell the truth, with the real tools (issue 12 point 6): two hoi-optimize processes
// started at once with the same command split the samples (each gets exactly one optimized
// pose); a resume with another --jobs continues the same run (execution settings are not part
// of a run's identity); a hoi-eval killed with SIGKILL leaves its run 'interrupted' (hoi-store
// status says so) and the same command run again takes the run over and completes it.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/store/annotation_store.h"
#include "hoi/testing/run_command.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

constexpr int kSamples = 4;

int Shell(const std::string& cmd, const fs::path& log) { return hoi::testing::RunLogged(cmd, log); }

// The run id a tool printed: hoi-optimize's last line, hoi-eval's "; run ID".
std::string RunIdIn(const std::string& out) {
  const auto at = out.rfind("; run ");
  if (at != std::string::npos) return out.substr(at + 6, out.find('\n', at) - at - 6);
  const auto end = out.find_last_not_of('\n');
  const auto start = out.rfind('\n', end);
  return out.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1) + 1);
}

class RunsCli : public ::testing::Test {
 protected:
  // One synthetic set and its imported store for the suite (hoi-synth takes most of the time);
  // each test works on a copy of the store.
  static void SetUpTestSuite() {
    suite_ = new hoi::ScopedTempDir("hoi_runs_cli_suite");
    const fs::path& d = suite_->path();
    const auto check = [&](const std::string& cmd, const char* log) {
      if (Shell(cmd, d / log) != 0) throw std::runtime_error(cmd + ": " + hoi::ReadFileToString(d / log));
    };
    check(fmt::format("{} --out {} --count {} --seed 11 --width 160 --height 120 --jobs 1", HOI_SYNTH_EXE,
                      (d / "ds").string(), kSamples),
          "synth.log");
    check(fmt::format("{} init {}", HOI_STORE_EXE, (d / "store.hoidb").string()), "init.log");
    check(fmt::format("{} import {} {}", HOI_STORE_EXE, (d / "store.hoidb").string(), (d / "ds").string()),
          "import.log");
  }
  static void TearDownTestSuite() {
    delete suite_;
    suite_ = nullptr;
  }
  void SetUp() override {
    for (const char* f : {"store.hoidb", "store.hoidb-wal"}) {  // (no -wal once its last connection closed)
      if (fs::exists(suite_->path() / f)) fs::copy_file(suite_->path() / f, dir_ / f);
    }
    auto st = hoi::store::AnnotationStore::Open(db_);
    for (const auto& s : st.ListSamples({})) names_.push_back(s.name);
    ASSERT_EQ(names_.size(), static_cast<std::size_t>(kSamples));
  }

  // hoi-optimize at a few iterations (about a second per sample); `extra` after the common options.
  std::string Optimize(const std::string& extra) const {
    return fmt::format(
        "env -u HOI_SMPLX_MODEL {} {} --part-map {} --set iterations.stage1=8 --set iterations.stage2=4 "
        "--set init.object_gaussians=300 --set image_long_side=96 --log-level info --out {} {}",
        HOI_OPTIMIZE_EXE, db_.string(), (suite_->path() / "ds" / "models" / "part_map.json").string(),
        (dir_ / "opt").string(), extra);
  }

  std::vector<hoi::store::Run> RunsOf(const std::string& tool) const {
    std::vector<hoi::store::Run> out;
    for (auto& r : hoi::store::AnnotationStore::Open(db_, {.readonly = true}).Runs())
      if (r.tool == tool) out.push_back(r);
    return out;
  }

  static inline hoi::ScopedTempDir* suite_ = nullptr;
  hoi::ScopedTempDir dir_{"hoi_runs_cli"};
  fs::path db_ = dir_ / "store.hoidb";
  std::vector<std::string> names_;
};

TEST_F(RunsCli, SameOptimizeCommandStartedTwiceAtOnceOptimizesEverySampleOnce) {
  const std::string cmd = Optimize("--jobs 1");
  const std::string both = fmt::format("({0} > {1} 2> {2} & {0} > {3} 2> {4} & wait)", cmd, (dir_ / "a.out").string(),
                                       (dir_ / "a.err").string(), (dir_ / "b.out").string(), (dir_ / "b.err").string());
  ASSERT_EQ(std::system(both.c_str()), 0)
      << hoi::ReadFileToString(dir_ / "a.err") << hoi::ReadFileToString(dir_ / "b.err");
  const std::string a = RunIdIn(hoi::ReadFileToString(dir_ / "a.out")),
                    b = RunIdIn(hoi::ReadFileToString(dir_ / "b.out"));
  EXPECT_EQ(a, b);  // one run, found or created in one transaction
  auto st = hoi::store::AnnotationStore::Open(db_, {.readonly = true});
  for (const auto& name : names_) {
    const auto poses = st.PoseHistory(name, "optimized");
    ASSERT_EQ(poses.size(), 1u) << name << " optimized " << poses.size() << " times";
    EXPECT_EQ(poses[0].author.run_id, a);
  }
  int timed = 0;
  for (const auto& m : st.Metrics(a)) timed += m.metric == "seconds";
  EXPECT_EQ(timed, kSamples);
  const auto runs = RunsOf("hoi-optimize");
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].status, "ok");
  // Each process skipped what the other did: found done at its start, or claimed by the other.
  const std::string logs = hoi::ReadFileToString(dir_ / "a.err") + hoi::ReadFileToString(dir_ / "b.err");
  int skipped = 0;
  for (const char* why : {"already done by run", "in progress by another process"})
    for (std::size_t at = 0; (at = logs.find(why, at)) != std::string::npos; ++at) ++skipped;
  EXPECT_EQ(skipped, kSamples);
}

TEST_F(RunsCli, ResumeWithAnotherJobsCountContinuesTheRun) {
  ASSERT_EQ(Shell(Optimize("--jobs 1 --sample " + names_[0]), dir_ / "first.log"), 0)
      << hoi::ReadFileToString(dir_ / "first.log");
  const std::string first = RunIdIn(hoi::ReadFileToString(dir_ / "first.log"));
  ASSERT_EQ(Shell(Optimize("--jobs 2"), dir_ / "second.log"), 0) << hoi::ReadFileToString(dir_ / "second.log");
  const std::string log = hoi::ReadFileToString(dir_ / "second.log");
  EXPECT_EQ(RunIdIn(log), first);
  EXPECT_THAT(log, HasSubstr(names_[0] + " already done by run " + first));
  ASSERT_EQ(RunsOf("hoi-optimize").size(), 1u);
  const auto run = RunsOf("hoi-optimize")[0];
  EXPECT_EQ(run.config["execution"]["jobs"], 2);  // the latest process's settings, kept for the record
  EXPECT_FALSE(run.config["optimizer"].contains("threads"));
  auto st = hoi::store::AnnotationStore::Open(db_, {.readonly = true});
  for (const auto& name : names_) EXPECT_EQ(st.PoseHistory(name, "optimized").size(), 1u) << name;
  // --fresh still begins a new run.
  ASSERT_EQ(Shell(Optimize("--jobs 2 --fresh --sample " + names_[1]), dir_ / "fresh.log"), 0);
  EXPECT_NE(RunIdIn(hoi::ReadFileToString(dir_ / "fresh.log")), first);
  EXPECT_EQ(RunsOf("hoi-optimize").size(), 2u);
}

TEST_F(RunsCli, KilledEvalReadsInterruptedAndTheSameCommandCompletesIt) {
  // Enough surface samples that the evaluation takes a few seconds, so it is killed mid-run.
  const std::string args = fmt::format("{} --methods coarse --chamfer-samples 15000 --human-samples 15000 --out {}",
                                       db_.string(), (dir_ / "eval").string());
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd =
        fmt::format("exec {} {} --jobs 1 > {} 2>&1", HOI_EVAL_EXE, args, (dir_ / "killed.log").string());
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_GT(pid, 0);
  // Wait until its run is recorded, then kill it.
  std::vector<hoi::store::Run> runs;
  for (int i = 0; i < 3000 && runs.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (fs::exists(db_)) runs = RunsOf("hoi-eval");
  }
  ASSERT_EQ(runs.size(), 1u);
  ASSERT_EQ(runs[0].status, "running") << "hoi-eval finished before it was killed";
  ASSERT_EQ(runs[0].owner_pid, pid);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::string id = runs[0].id;
  EXPECT_EQ(RunsOf("hoi-eval")[0].status, "interrupted");
  ASSERT_EQ(Shell(fmt::format("{} status {}", HOI_STORE_EXE, db_.string()), dir_ / "status.log"), 0);
  EXPECT_THAT(hoi::ReadFileToString(dir_ / "status.log"),
              HasSubstr(fmt::format("interrupted: hoi-eval {} (process {} on ", id, pid)));
  ASSERT_EQ(Shell(fmt::format("{} status --json {}", HOI_STORE_EXE, db_.string()), dir_ / "status.json"), 0);
  EXPECT_EQ(hoi::ReadJsonFile(dir_ / "status.json")["interrupted_runs"][0]["id"], id);
  ASSERT_EQ(Shell(fmt::format("{} list {} --runs", HOI_STORE_EXE, db_.string()), dir_ / "runs.log"), 0);
  EXPECT_THAT(hoi::ReadFileToString(dir_ / "runs.log"), HasSubstr(fmt::format("{}\thoi-eval\tinterrupted\t", id)));

  // The same command (with another --jobs) takes the run over and completes it.
  const int rc = Shell(fmt::format("{} {} --jobs 2 --log-level info", HOI_EVAL_EXE, args), dir_ / "rerun.log");
  const std::string log = hoi::ReadFileToString(dir_ / "rerun.log");
  EXPECT_TRUE(rc == 0 || rc == 2) << log;  // 2: a metric group not computed on a synthetic sample
  EXPECT_THAT(log, HasSubstr("run " + id));
  EXPECT_THAT(log, HasSubstr(fmt::format("takes over interrupted run {}", id)));
  runs = RunsOf("hoi-eval");
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_THAT(runs[0].status, ::testing::StartsWith("ok"));
  EXPECT_FALSE(runs[0].finished_at.empty());
  auto st = hoi::store::AnnotationStore::Open(db_, {.readonly = true});
  std::set<std::string> evaluated;
  for (const auto& m : st.Metrics(id))
    if (m.method == "coarse") evaluated.insert(m.sample);
  EXPECT_EQ(evaluated.size(), static_cast<std::size_t>(kSamples));
  EXPECT_EQ(hoi::ReadJsonFile(dir_ / "eval" / "summary.json")["run_id"], id);
}

}  // namespace
