// Runs that tell the truth (schema 5): a run whose process died reads "interrupted" and is
// taken over when continued; processes on one run split its samples by per-sample claims.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fake_dataset.h"
#include "store_backends.h"
#include "hoi/core/error.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"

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

INSTANTIATE_TEST_SUITE_P(Backends, RunOwnerTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         BackendName);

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
  EXPECT_EQ(st.BeginOrContinueRun("hoi-eval", config, "0.1"), dead.id);
  EXPECT_EQ(st.GetRun(dead.id)->status, "running");
  EXPECT_EQ(st.GetRun(dead.id)->owner_pid, ::getpid());
  EXPECT_EQ(st.Runs().size(), 2u);
  // A new configuration begins a new run; a finished run stays finished when continued.
  const std::string fresh = st.BeginOrContinueRun("hoi-eval", {{"preset", "third"}}, "0.1");
  EXPECT_EQ(st.Runs().size(), 3u);
  st.FinishRun(fresh, "ok");
  EXPECT_EQ(st.BeginOrContinueRun("hoi-eval", {{"preset", "third"}}, "0.1"), fresh);
  EXPECT_EQ(st.GetRun(fresh)->status, "ok");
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

}  // namespace
}  // namespace hoi::store
