// Several processes on one store at once (both backends), and a server connection lost in the
// middle of a transaction (PostgreSQL).
#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <map>
#include <optional>
#include <utility>

#include "../src/store_internal.h"
#include "fake_dataset.h"
#include "hoi/core/error.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "store_backends.h"

namespace hoi::store {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

class ConcurrencyTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    HOI_SKIP_UNLESS_BACKEND(GetParam());
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
    testing::WriteDataset(dir_.path() / "data", "chair", 4);
    testing::WriteDataset(dir_.path() / "data", "lamp", 4);
    location_ = StoreLocation(GetParam(), dir_.path(), "s.hoidb");
    AnnotationStore::Open(location_.path(), {.create = true});
  }
  void TearDown() override { unsetenv("HOI_BLOB_CACHE"); }

  testing::TempDir dir_;
  StoreLocation location_;
};

INSTANTIATE_TEST_SUITE_P(Backends, ConcurrencyTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         BackendName);

// Four annotators' processes import the same folder at once, then take samples from the
// queue (ClaimNext) and annotate each one they get: every sample is imported once, claimed by
// one process only and annotated once.
TEST_P(ConcurrencyTest, FourProcessesImportingAndAnnotatingLoseAndDuplicateNothing) {
  InChildren(4, [&](int i) {
    auto st = AnnotationStore::Open(location_.path(), {.busy_timeout_ms = 30000});
    const ImportReport r = ImportDataset(st, dir_.path() / "data");
    HOI_CHECK(r.failed.empty(), "import failed for {}", r.failed.empty() ? "" : r.failed[0].sample);
    const std::string me = fmt::format("annotator{}", i);
    SampleFilter not_aligned;
    not_aligned.stage_absent = "fine";
    while (auto s = st.ClaimNext("align", me, std::chrono::hours(1), not_aligned)) {
      st.WriteTransaction([&] {
        st.AddPose(s->name, "fine", geometry::Sim3::Identity(), Author::Annotator(me));
        st.SetDecision(s->name, DecisionTarget::kHuman, Decision::kPass, me);
      });
      st.Release(s->name, "align", me);
    }
  });
  auto st = AnnotationStore::Open(location_.path());
  EXPECT_EQ(st.CountSamples(), 8);
  const StoreStatus status = st.Status();
  EXPECT_EQ(status.poses_per_stage.at("coarse"), 8);  // imported once each
  EXPECT_EQ(status.poses_per_stage.at("fine"), 8);    // annotated once each
  EXPECT_EQ(status.samples_per_stage.at("fine"), 8);
  EXPECT_EQ(status.decisions.at("human:pass"), 8);
  int claims = 0;
  std::map<std::string, int> imports;
  for (const AuditEntry& e : st.AuditLog()) {
    if (e.action == "claim_lease") ++claims;
    if (e.action == "add_sample") ++imports[e.sample];
  }
  EXPECT_EQ(claims, 8);
  EXPECT_EQ(imports.size(), 8u);
  for (const auto& [sample, n] : imports) EXPECT_EQ(n, 1) << sample;
  EXPECT_EQ(status.active_leases, 0);
}

// Two shards of one optimizer run write their poses and metrics at once.
TEST_P(ConcurrencyTest, TwoShardsOfOneRunWritingAtOnceLoseNothing) {
  {
    auto st = AnnotationStore::Open(location_.path());
    ASSERT_EQ(ImportDataset(st, dir_.path() / "data").imported, 8);
  }
  const nlohmann::json config{{"preset", "fast"}};
  InChildren(2, [&](int shard) {
    auto st = AnnotationStore::Open(location_.path(), {.busy_timeout_ms = 30000});
    const std::string run = st.BeginOrContinueRun("hoi-optimize", config, "test");
    const auto samples = st.ListSamples();
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (static_cast<int>(k % 2) != shard || !st.ClaimSampleForRun(run, samples[k].name)) continue;
      st.AddPose(samples[k].name, kStageOptimized, geometry::Sim3::Identity(), Author::Run(run));
      st.AddMetrics(run, {{run, samples[k].name, "optimized", "iou", 0.5 + 0.01 * static_cast<double>(k)}});
    }
  });
  auto st = AnnotationStore::Open(location_.path());
  ASSERT_EQ(st.Runs().size(), 1u);  // both shards continued the same run
  const auto metrics = st.Metrics(st.Runs()[0].id);
  ASSERT_EQ(metrics.size(), 8u);
  EXPECT_EQ(st.Status().poses_per_stage.at(kStageOptimized), 8);
  EXPECT_EQ(st.Status().samples_per_stage.at(kStageOptimized), 8);
}

// ClaimNext against another claimer whose writes land at exactly the points the claim's own
// statements cannot see: after its candidate is chosen and locked, and after it has read the
// filter and the leases again. PostgreSQL only: SQLite's writers serialize (a claim is one
// BEGIN IMMEDIATE transaction), so nothing can land inside it. The other claimer takes the
// sample by name (TryClaim), which needs no row lock; a queue claim would skip the locked row.
class ClaimInterleavingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    HOI_SKIP_WITHOUT_POSTGRES();
    setenv("HOI_BLOB_CACHE", (dir_.path() / "blob_cache").c_str(), 1);
    testing::WriteDataset(dir_.path() / "data", "chair", 3);
    location_ = StoreLocation(Backend::kPostgres, dir_.path());
    auto st = AnnotationStore::Open(location_.path(), {.create = true});
    ASSERT_EQ(ImportDataset(st, dir_.path() / "data").imported, 3);
    const auto samples = st.ListSamples();
    first_ = samples[0].name;
    second_ = samples[1].name;
    not_aligned_.stage_absent = "fine";
  }
  void TearDown() override {
    internal::SetClaimStepHookForTesting(nullptr);
    unsetenv("HOI_BLOB_CACHE");
  }
  // The claim_lease audit rows of `sample`, as annotator names.
  std::vector<std::string> Claimers(AnnotationStore& st, const std::string& sample) {
    std::vector<std::string> out;
    for (const AuditEntry& e : st.AuditLog()) {
      if (e.action == "claim_lease" && e.sample == sample) out.push_back(e.actor);
    }
    return out;
  }

  testing::TempDir dir_;
  StoreLocation location_;
  std::string first_, second_;
  SampleFilter not_aligned_;
};

// Between B's choice of the first sample and its claim, A leases it, saves its pose and
// releases it (A's whole cycle): B sees the pose and claims the second sample instead.
TEST_F(ClaimInterleavingTest, AWholeCycleAfterTheChoiceIsSeen) {
  auto a = AnnotationStore::Open(location_.path());
  auto b = AnnotationStore::Open(location_.path());
  int cycles = 0;
  internal::SetClaimStepHookForTesting([&](std::string_view step, const std::string& sample) {
    if (step != "candidate" || sample != first_ || cycles++ > 0) return;
    ASSERT_TRUE(a.TryClaim(first_, "align", "ann_a", std::chrono::hours(1)));
    a.AddPose(first_, "fine", geometry::Sim3::Identity(), Author::Annotator("ann_a"));
    ASSERT_TRUE(a.Release(first_, "align", "ann_a"));
  });
  const auto got = b.ClaimNext("align", "ann_b", std::chrono::hours(1), not_aligned_);
  ASSERT_EQ(cycles, 1);  // the interleaving happened
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->name, second_);
  EXPECT_EQ(Claimers(a, first_), std::vector<std::string>{"ann_a"});
  EXPECT_EQ(Claimers(a, second_), std::vector<std::string>{"ann_b"});
}

// A leases the first sample after B chose it, and saves and releases it only after B read the
// filter and the leases again: B's second reading saw A's lease, so B claims the second sample
// (a recheck of the filter alone passes, and the lease is gone by the time B would claim).
TEST_F(ClaimInterleavingTest, ALeaseTakenAfterTheChoiceIsSeenEvenWhenReleasedBeforeTheClaim) {
  auto a = AnnotationStore::Open(location_.path());
  auto b = AnnotationStore::Open(location_.path());
  bool leased = false;
  internal::SetClaimStepHookForTesting([&](std::string_view step, const std::string& sample) {
    if (sample != first_) return;
    if (step == "candidate" && !leased) {
      ASSERT_TRUE(a.TryClaim(first_, "align", "ann_a", std::chrono::hours(1)));
      leased = true;
    } else if (step == "rechecked" && leased) {
      a.AddPose(first_, "fine", geometry::Sim3::Identity(), Author::Annotator("ann_a"));
      ASSERT_TRUE(a.Release(first_, "align", "ann_a"));
    }
  });
  const auto got = b.ClaimNext("align", "ann_b", std::chrono::hours(1), not_aligned_);
  ASSERT_TRUE(leased);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->name, second_);
  EXPECT_EQ(Claimers(a, first_), std::vector<std::string>{"ann_a"});
}

class TerminatedConnectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    HOI_SKIP_WITHOUT_POSTGRES();
    location_ = StoreLocation(Backend::kPostgres, dir_.path());
    auto st = AnnotationStore::Open(location_.path(), {.create = true});
    SampleAssets a;
    a.image_width = 48;
    a.image_height = 32;
    a.content_hash = "h";
    st.AddSample("cat", "s1", a);
  }
  // Ends every other session of the test database from the server side.
  void TerminateSessions() {
    const std::size_t start = std::string("postgresql:///").size();
    const std::string db = location_.location().substr(start, location_.location().find('?') - start);
    ::hoi::testing::PostgresCluster::Get().Admin(
        "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity WHERE datname = '" + db +
        "' AND pid <> pg_backend_pid()");
  }
  // A pose `st` adds while another connection holds a write transaction fails with `message`,
  // and nothing of it is in the store.
  void ExpectWriteFailsWhileAnotherWrites(AnnotationStore& st, const std::string& message) {
    auto holder = AnnotationStore::Open(location_.path());
    holder.WriteTransaction([&] {
      try {
        st.AddPose("cat/s1", "fine", geometry::Sim3::Identity(), Author::Annotator("ann"));
        FAIL() << "expected an error";
      } catch (const Error& e) {
        EXPECT_THAT(e.what(), HasSubstr(message));
      }
    });
    EXPECT_TRUE(st.PoseHistory("cat/s1", "fine").empty());
  }
  // The process id of the newest server session of a store on the test's database.
  pid_t StoreBackend() {
    const std::size_t start = std::string("postgresql:///").size();
    const std::string db = location_.location().substr(start, location_.location().find('?') - start);
    const std::string pid = ::hoi::testing::PostgresCluster::Get().Admin(
        "SELECT pid FROM pg_stat_activity WHERE datname = '" + db +
        "' AND application_name = 'hoikit' ORDER BY backend_start DESC LIMIT 1");  // not one still closing
    return static_cast<pid_t>(std::stol(pid));
  }
  testing::TempDir dir_;
  StoreLocation location_;
};

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The server session stalls in the middle of a write transaction (its process stopped, as a
// server machine that hangs or a network that drops everything): the next statement fails
// within the reply timeout, set in the URL, naming the server and the timeout; nothing of the
// transaction reaches the store, and the same store object connects anew once the server answers.
TEST_F(TerminatedConnectionTest, StalledServerFailsWithinTheReplyTimeoutAndWritesNothing) {
  const std::string url = location_.location() + "&statement_timeout_ms=300&reply_timeout_ms=1500";
  auto st = AnnotationStore::Open(url);
  const std::string before = st.ContentDump();
  const pid_t backend = StoreBackend();
  std::optional<::hoi::testing::StalledProcesses> stalled;
  const auto t0 = std::chrono::steady_clock::now();
  double seconds = 0;
  try {
    st.WriteTransaction([&] {
      st.AddPose("cat/s1", "fine", geometry::Sim3::Identity(), Author::Annotator("ann"));
      stalled.emplace(std::vector<pid_t>{backend});
      st.SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "ann");
    });
    FAIL() << "expected an error";
  } catch (const Error& e) {
    seconds = SecondsSince(t0);
    EXPECT_THAT(e.what(), HasSubstr("store " + location_.location()));
    EXPECT_THAT(e.what(), HasSubstr("the server did not answer within 1500 ms"));
    EXPECT_THAT(e.what(), HasSubstr("nothing of it is in the store"));
  }
  EXPECT_GE(seconds, 1.4);              // it waited the reply timeout …
  EXPECT_LT(seconds, 5.0);              // … and not much more
  stalled.reset();                      // the server answers again
  EXPECT_EQ(st.ContentDump(), before);  // connected anew
  EXPECT_TRUE(AnnotationStore::Open(location_.path()).PoseHistory("cat/s1", "fine").empty());
  // The store writes again on its new connection.
  st.AddPose("cat/s1", "fine", geometry::Sim3::Identity(), Author::Annotator("ann"));
  EXPECT_EQ(AnnotationStore::Open(location_.path()).PoseHistory("cat/s1", "fine").size(), 1u);
}

// A stalled server for new connections: a loopback port whose connections the kernel accepts
// but nobody ever answers (as a server machine that hangs after the handshake). The test's own
// listener, not the shared cluster's postmaster: stopping that stalled every other test of this
// executable that CTest ran at the same time (one failed its Open in CI that way).
class SilentListener {
 public:
  SilentListener() : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;  // any free port
    socklen_t len = sizeof(addr);
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), len) != 0 || ::listen(fd_, 8) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      ADD_FAILURE() << "cannot listen on loopback: " << std::strerror(errno);
      return;
    }
    port_ = ntohs(addr.sin_port);
  }
  ~SilentListener() {
    if (fd_ >= 0) ::close(fd_);
  }
  SilentListener(const SilentListener&) = delete;
  SilentListener& operator=(const SilentListener&) = delete;
  int port() const { return port_; }

 private:
  int fd_;
  int port_ = 0;
};

// A stalled server (connections accepted, never answered) fails Open within the URL's
// connect_timeout, naming the server; the store's own URL parameters are checked.
TEST_F(TerminatedConnectionTest, StalledServerFailsOpenWithinTheConnectTimeout) {
  SilentListener silent;
  ASSERT_GT(silent.port(), 0);
  const std::string url = fmt::format("postgresql://hoi@127.0.0.1:{}/stalled?connect_timeout=2", silent.port());
  {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      AnnotationStore::Open(url);
      FAIL() << "expected an error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("store " + url + ": cannot connect to the server"));
      EXPECT_THAT(e.what(), HasSubstr("timeout"));
    }
    const double seconds = SecondsSince(t0);
    EXPECT_GE(seconds, 1.5);  // it waited for the server …
    EXPECT_LT(seconds, 6.0);  // … the connect timeout, not forever
  }
  try {
    AnnotationStore::Open(location_.location() + "&reply_timeout_ms=soon");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("reply_timeout_ms=\"soon\" is not a whole number of milliseconds"));
  }
  // The lock timeout from the URL: a writer waits 100 ms for another, not the options' 5 s.
  auto st = AnnotationStore::Open(location_.location() + "&busy_timeout_ms=100");
  ExpectWriteFailsWhileAnotherWrites(st, "lock timeout 100 ms");
}

TEST_F(TerminatedConnectionTest, MidTransactionFailsClearlyAndWritesNothing) {
  auto st = AnnotationStore::Open(location_.path());
  const std::string before = st.ContentDump();
  try {
    st.WriteTransaction([&] {
      st.AddPose("cat/s1", "fine", geometry::Sim3::Identity(), Author::Annotator("ann"));
      TerminateSessions();
      st.SetDecision("cat/s1", DecisionTarget::kHuman, Decision::kPass, "ann");
    });
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("lost the connection to the server"));
    EXPECT_THAT(e.what(), HasSubstr("nothing of it is in the store"));
    EXPECT_THAT(e.what(), HasSubstr(location_.location()));
  }
  // The store connects anew at its next operation; neither it nor another connection sees
  // anything of the transaction.
  EXPECT_EQ(st.ContentDump(), before);
  auto again = AnnotationStore::Open(location_.path());
  EXPECT_EQ(again.ContentDump(), before);
  EXPECT_TRUE(again.PoseHistory("cat/s1", "fine").empty());
}

TEST_F(TerminatedConnectionTest, UnreachableServerIsNamedAtOpen) {
  const std::string url = "postgresql://hoi@127.0.0.1:1/nowhere?connect_timeout=2";
  try {
    AnnotationStore::Open(url);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("store " + url + ": cannot connect to the server"));
  }
  // A password in the URL is not shown.
  try {
    AnnotationStore::Open("postgresql://hoi:secret@127.0.0.1:1/nowhere?connect_timeout=2");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), Not(HasSubstr("secret")));
    EXPECT_THAT(e.what(), HasSubstr("postgresql://hoi@127.0.0.1:1/nowhere"));
  }
}

TEST_F(TerminatedConnectionTest, StatementTimeoutIsNamed) {
  auto st = AnnotationStore::Open(location_.path(), {.statement_timeout_ms = 100});
  // A write that waits on another writer's lock longer than the statement timeout (the lock
  // timeout, 5 s, is longer) fails naming the statement timeout.
  ExpectWriteFailsWhileAnotherWrites(st, "statement timeout 100 ms");
}

}  // namespace
}  // namespace hoi::store
