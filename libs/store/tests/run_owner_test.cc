// Runs that tell the truth (schema 5): a run whose process died reads "interrupted" and is
// taken over when continued; processes on one run split its samples by per-sample claims.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/runs.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

namespace fs = std::filesystem;

// Both backends (RunOwnerTest.X/sqlite, RunOwnerTest.X/postgres).
class RunOwnerTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
    testing::WriteDataset(dir_.path() / "data", "chair", 2);
    location_ = StoreLocation(GetParam(), dir_.path(), "s.hoidb");
    path_ = location_.path();
    auto st = AnnotationStore::Open(path_, {.create = true});
    ASSERT_EQ(ImportDataset(st, dir_.path() / "data").imported, 2);
  }
  void TearDown() override { unsetenv("HOI_BLOB_CACHE"); }

  // Runs `body` in a child process (its own store connection); returns its pid. With
  // `wait`, waits until it has exited.
  pid_t InChild(const std::function<void(AnnotationStore&)>& body, bool wait, int ready_fd = -1) {
    const pid_t pid = fork();
    if (pid == 0) {
      int code = 0;
      try {
        auto st = AnnotationStore::Open(path_);
        body(st);
      } catch (...) {
        code = 1;
      }
      if (ready_fd >= 0) (void)!::write(ready_fd, "x", 1);
      if (!wait) ::pause();  // stays alive until killed
      _exit(code);
    }
    if (wait) {
      int status = 0;
      waitpid(pid, &status, 0);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    }
    return pid;
  }

  testing::TempDir dir_;
  StoreLocation location_;
  fs::path path_;
};

INSTANTIATE_TEST_SUITE_P(Backends, RunOwnerTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres), BackendName);

TEST_P(RunOwnerTest, RunOfADeadProcessReadsInterruptedAndIsTakenOverWhenContinued) {
  const nlohmann::json config{{"preset", "full"}};
  InChild([&](AnnotationStore& st) { st.BeginRun("hoi-eval", config, "0.1"); }, /*wait=*/true);
  auto st = AnnotationStore::Open(path_);
  ASSERT_EQ(st.Runs().size(), 1u);
  const store::Run dead = st.Runs()[0];
  EXPECT_EQ(dead.status, "interrupted");
  EXPECT_NE(dead.owner_pid, ::getpid());
  const std::string live = st.BeginRun("hoi-eval", {{"preset", "other"}}, "0.1");
  EXPECT_EQ(st.GetRun(live)->status, "running");
  EXPECT_EQ(st.GetRun(live)->owner_pid, ::getpid());
  // Continuing the dead run's configuration takes it over.
  const RunStart took = ContinueRun(st, "hoi-eval", config, "0.1", ContinueRuns::kInterrupted);
  EXPECT_EQ(took.id, dead.id);
  EXPECT_TRUE(took.taken_over);
  EXPECT_EQ(st.GetRun(dead.id)->status, "running");
  EXPECT_EQ(st.GetRun(dead.id)->owner_pid, ::getpid());
  EXPECT_EQ(st.Runs().size(), 2u);
  // A new configuration begins a new run; a finished run continued is running again (this
  // process owns it until FinishRun); with ContinueRuns::kInterrupted it is kept and a new run begun.
  const std::string fresh = st.BeginOrContinueRun("hoi-eval", {{"preset", "third"}}, "0.1");
  EXPECT_EQ(st.Runs().size(), 3u);
  st.FinishRun(fresh, "ok");
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the next run starts later (latest = by start time)
  const RunStart kept_start = ContinueRun(st, "hoi-eval", {{"preset", "third"}}, "0.1", ContinueRuns::kInterrupted);
  const std::string kept = kept_start.id;
  EXPECT_NE(kept, fresh);
  EXPECT_FALSE(kept_start.taken_over);
  EXPECT_EQ(st.GetRun(fresh)->status, "ok");
  EXPECT_EQ(st.BeginOrContinueRun("hoi-eval", {{"preset", "third"}}, "0.1"), kept);  // the latest of the two
  st.FinishRun(kept, "ok");
  const RunStart again = ContinueRun(st, "hoi-eval", {{"preset", "third"}}, "0.1");
  EXPECT_EQ(again.id, kept);
  EXPECT_FALSE(again.taken_over);
  EXPECT_EQ(st.GetRun(kept)->status, "running");
  EXPECT_TRUE(st.GetRun(kept)->finished_at.empty());
}

// Execution settings are not a run's identity: a continuation with other jobs/threads finds the
// run, and so does one of a run recorded before they moved under "execution" (a store's older
// runs: hoi-eval's top-level "jobs", hoi-optimize's "optimizer.threads").
TEST_P(RunOwnerTest, ExecutionSettingsAreNotPartOfTheRunIdentity) {
  auto st = AnnotationStore::Open(path_);
  const std::string eval_old = st.BeginRun("hoi-eval", {{"methods", {"coarse"}}, {"jobs", 1}}, "0.1");
  const std::string opt_old =
      st.BeginRun("hoi-optimize", {{"optimizer", {{"threads", 3}, {"iters", 9}}}, {"preset", "full"}}, "0.1");
  st.FinishRun(opt_old, "ok");
  const nlohmann::json eval_new = {{"methods", {"coarse"}}, {"execution", {{"jobs", 4}}}};
  const nlohmann::json opt_new = {{"optimizer", {{"iters", 9}}}, {"preset", "full"}, {"execution", {{"jobs", 2}}}};
  EXPECT_EQ(RunIdentity(eval_new), RunIdentity(st.GetRun(eval_old)->config));
  EXPECT_EQ(st.BeginOrContinueRun("hoi-optimize", opt_new, "0.1"), opt_old);
  EXPECT_EQ(st.GetRun(opt_old)->config, opt_new);  // the settings it continues with, for the record
  EXPECT_EQ(st.BeginOrContinueRun("hoi-optimize", opt_new, "0.1"), opt_old);
  // What the work is still counts: another iteration count is another run.
  nlohmann::json other = opt_new;
  other["optimizer"]["iters"] = 10;
  EXPECT_NE(st.BeginOrContinueRun("hoi-optimize", other, "0.1"), opt_old);
  EXPECT_EQ(st.Runs().size(), 3u);
}

TEST_P(RunOwnerTest, TwoProcessesOnOneRunSplitTheSamplesAndADeadClaimIsTakenOver) {
  auto st = AnnotationStore::Open(path_);
  const std::string run = st.BeginOrContinueRun("hoi-optimize", {{"preset", "full"}}, "0.1");
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t other = InChild(
      [&](AnnotationStore& s) {
        if (s.BeginOrContinueRun("hoi-optimize", {{"preset", "full"}}, "0.1") != run) throw Error("another run");
        if (!s.ClaimSampleForRun(run, "chair/s00")) throw Error("claim refused");
      },
      /*wait=*/false, fds[1]);
  char c = 0;
  ASSERT_EQ(::read(fds[0], &c, 1), 1);  // the child holds chair/s00 and stays alive
  EXPECT_FALSE(st.ClaimSampleForRun(run, "chair/s00"));
  EXPECT_TRUE(st.ClaimSampleForRun(run, "chair/s01"));
  EXPECT_TRUE(st.ClaimSampleForRun(run, "chair/s01"));  // ours already
  kill(other, SIGKILL);
  int status = 0;
  waitpid(other, &status, 0);
  EXPECT_TRUE(st.ClaimSampleForRun(run, "chair/s00"));  // its process is gone: taken over
  close(fds[0]);
  close(fds[1]);
}

// The run is finished by the last of its processes: one that ends while another still holds
// claims hands the run over (it stays running, owned by the other, and reads interrupted
// when that one dies too).
TEST_P(RunOwnerTest, RunIsFinishedByItsLastProcess) {
  auto st = AnnotationStore::Open(path_);
  const std::string run = st.BeginOrContinueRun("hoi-optimize", {{"preset", "full"}}, "0.1");
  ASSERT_TRUE(st.ClaimSampleForRun(run, "chair/s01"));
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t other = InChild(
      [&](AnnotationStore& s) {
        if (!s.ClaimSampleForRun(run, "chair/s00")) throw Error("claim refused");
      },
      /*wait=*/false, fds[1]);
  char c = 0;
  ASSERT_EQ(::read(fds[0], &c, 1), 1);
  EXPECT_FALSE(FinishRunPart(st, run, "ok"));
  EXPECT_EQ(st.GetRun(run)->status, "running");
  EXPECT_EQ(st.GetRun(run)->owner_pid, other);
  EXPECT_TRUE(st.GetRun(run)->finished_at.empty());
  kill(other, SIGKILL);
  int status = 0;
  waitpid(other, &status, 0);
  EXPECT_EQ(st.GetRun(run)->status, "interrupted");
  // The same configuration again takes it over; its last process finishes it.
  const RunStart again = ContinueRun(st, "hoi-optimize", {{"preset", "full"}}, "0.1");
  EXPECT_EQ(again.id, run);
  EXPECT_TRUE(again.taken_over);
  EXPECT_TRUE(st.ClaimSampleForRun(run, "chair/s00"));
  EXPECT_TRUE(FinishRunPart(st, run, "ok"));
  EXPECT_EQ(st.GetRun(run)->status, "ok");
  close(fds[0]);
  close(fds[1]);
}

}  // namespace
}  // namespace hoi::store
