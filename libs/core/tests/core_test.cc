#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/temp_dir.h"
#include "hoi/core/thread_pool.h"
#include "hoi/testing/errors.h"

namespace fs = std::filesystem;

namespace hoi {
namespace {

TEST(Error, CheckThrowsWithMessageAndLocation) {
  const std::string what = hoi::testing::ErrorOf([] { HOI_CHECK(1 + 1 == 3, "arithmetic is broken: {}", 42); });
  EXPECT_THAT(what, ::testing::HasSubstr("arithmetic is broken: 42"));
  EXPECT_THAT(what, ::testing::HasSubstr("core_test.cc"));
}

TEST(File, AtomicWriteReplacesAndLeavesNoTemporaries) {
  const ScopedTempDir dir_tmp("hoi_core_test_atomic");
  const fs::path& dir = dir_tmp.path();
  const fs::path file = dir / "sub" / "a.txt";
  WriteFileAtomic(file, "first");
  WriteFileAtomic(file, "second");
  EXPECT_EQ(ReadFileToString(file), "second");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(file.parent_path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

TEST(File, UnsyncedAtomicWriteStillRenamesIntoPlaceAndFolderSyncNamesErrors) {
  const ScopedTempDir dir_tmp("hoi_core_test_atomic_nosync");
  const fs::path& dir = dir_tmp.path();
  const AtomicWriteOptions no_sync{.sync = false};
  for (int i = 0; i < 20; ++i) WriteFileAtomic(dir / fmt::format("f{}.json", i), fmt::format("{}", i), no_sync);
  WriteFileAtomic(dir / "f3.json", "replaced", no_sync);
  SyncFolder(dir);
  EXPECT_EQ(ReadFileToString(dir / "f3.json"), "replaced");
  EXPECT_EQ(ReadFileToString(dir / "f19.json"), "19");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
    ++entries;
  }
  EXPECT_EQ(entries, 20);
  // A write that cannot happen (the parent is a file) leaves the old content and says where.
  WriteFileAtomic(dir / "blocker", "x", no_sync);
  EXPECT_THROW(WriteFileAtomic(dir / "blocker" / "a.json", "y", no_sync), Error);
  EXPECT_EQ(ReadFileToString(dir / "blocker"), "x");
  EXPECT_THAT(hoi::testing::ErrorOf([&] { SyncFolder(dir / "absent"); }),
              ::testing::HasSubstr("absent: cannot open folder to sync"));
}

TEST(File, MissingFileErrorNamesThePath) {
  EXPECT_THAT(hoi::testing::ErrorOf([&] { ReadFileToString("/nonexistent/hoi/file.json"); }),
              ::testing::HasSubstr("/nonexistent/hoi/file.json: file not found"));
}

TEST(File, MalformedJsonNamesFileAndPosition) {
  const ScopedTempDir dir_tmp("hoi_core_test_json");
  const fs::path& dir = dir_tmp.path();
  WriteFileAtomic(dir / "bad.json", "{\"a\": [1, 2,}");
  EXPECT_THAT(hoi::testing::ErrorOf([&] { ReadJsonFile(dir / "bad.json"); }),
              ::testing::HasSubstr("bad.json: malformed JSON"));
  fs::remove_all(dir);
}

TEST(File, RelativePathRejectsOutsideRoot) {
  EXPECT_EQ(RelativePath("/a/b/c/d.obj", "/a/b"), "c/d.obj");
  EXPECT_THROW(RelativePath("/a/x/d.obj", "/a/b"), Error);
}

TEST(ThreadPool, ParallelForVisitsEveryIndexOnce) {
  ThreadPool pool(3);
  std::vector<std::atomic<int>> hits(1000);
  pool.ParallelFor(0, hits.size(), [&](std::size_t i) { hits[i]++; });
  for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
}

TEST(ThreadPool, ExceptionsPropagate) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.ParallelFor(0, 100,
                                [](std::size_t i) {
                                  if (i == 57) HOI_THROW("boom {}", i);
                                }),
               Error);
  // The pool is still usable afterwards.
  std::atomic<int> n{0};
  pool.ParallelFor(0, 10, [&](std::size_t) { n++; });
  EXPECT_EQ(n.load(), 10);
}

TEST(ThreadPool, NumThreadsCountsTheCallingThread) {
  EXPECT_EQ(ThreadPool(1).NumThreads(), 1);
  EXPECT_EQ(ThreadPool(3).NumThreads(), 3);
  EXPECT_EQ(ThreadPool(0).NumThreads(), ResolveThreadCount(0));
  // Three threads take part in a long enough loop: two workers and the caller.
  ThreadPool pool(3);
  std::mutex m;
  std::set<std::thread::id> seen;
  std::atomic<int> arrived{0};
  pool.ParallelFor(0, 3, [&](std::size_t) {
    {
      std::lock_guard lock(m);
      seen.insert(std::this_thread::get_id());
    }
    // Hold each index until all three are being worked on, so no thread can take two.
    ++arrived;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (arrived.load() < 3 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  });
  EXPECT_EQ(seen.size(), 3u);
  EXPECT_TRUE(seen.count(std::this_thread::get_id()));
}

TEST(ThreadPool, NestedCallOnTheSamePoolRunsInlineOnTheOuterThread) {
  ThreadPool pool(2);
  std::atomic<long> sum{0};
  std::atomic<int> inner_elsewhere{0};
  pool.ParallelFor(0, 8, [&](std::size_t i) {
    EXPECT_TRUE(InsideTaskOf(pool));
    const auto outer = std::this_thread::get_id();
    std::vector<std::size_t> order;
    pool.ParallelFor(0, 100, [&](std::size_t j) {
      if (std::this_thread::get_id() != outer) ++inner_elsewhere;
      order.push_back(j);  // safe only because the nested loop is sequential
      sum += static_cast<long>(i * 100 + j);
    });
    std::vector<std::size_t> expected(100);
    for (std::size_t j = 0; j < 100; ++j) expected[j] = j;
    EXPECT_EQ(order, expected);
  });
  EXPECT_EQ(inner_elsewhere.load(), 0);
  EXPECT_EQ(sum.load(), 799 * 800 / 2);
  EXPECT_FALSE(InsideTaskOf(pool));
}

TEST(ThreadPool, ACallOnAnotherPoolFromATaskIsNotNested) {
  ThreadPool a(2), b(2);
  std::atomic<int> checks{0};
  a.ParallelFor(0, 4, [&](std::size_t) {
    EXPECT_TRUE(InsideTaskOf(a));
    EXPECT_FALSE(InsideTaskOf(b));
    b.ParallelFor(0, 4, [&](std::size_t) {
      EXPECT_TRUE(InsideTaskOf(b));
      ++checks;
    });
  });
  EXPECT_EQ(checks.load(), 16);
}

TEST(ThreadPool, ChunkedParallelForCoversTheRangeInGrainSizedChunks) {
  ThreadPool pool(3);
  std::mutex m;
  std::vector<std::pair<std::size_t, std::size_t>> chunks;
  std::vector<std::atomic<int>> hits(1001);
  ParallelFor(&pool, hits.size(), 100, [&](std::size_t b, std::size_t e) {
    {
      std::lock_guard lock(m);
      chunks.emplace_back(b, e);
    }
    for (std::size_t i = b; i < e; ++i) hits[i]++;
  });
  for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
  std::sort(chunks.begin(), chunks.end());
  ASSERT_EQ(chunks.size(), 11u);
  for (std::size_t c = 0; c < 10; ++c) EXPECT_EQ(chunks[c], std::make_pair(c * 100, c * 100 + 100));
  EXPECT_EQ(chunks[10], (std::pair<std::size_t, std::size_t>(1000, 1001)));
  // Without a pool, with one thread, or nested in the pool's own task: one inline call.
  for (ThreadPool* p : {static_cast<ThreadPool*>(nullptr), &pool}) {
    std::vector<std::pair<std::size_t, std::size_t>> calls;
    const auto record = [&](std::size_t b, std::size_t e) { calls.emplace_back(b, e); };
    if (p == nullptr) {
      ParallelFor(p, 500, 100, record);
    } else {
      p->ParallelFor(0, 1, [&](std::size_t) { ParallelFor(p, 500, 100, record); });
    }
    ASSERT_EQ(calls.size(), 1u);
    EXPECT_EQ(calls[0], (std::pair<std::size_t, std::size_t>(0, 500)));
  }
  ThreadPool one(1);
  int calls_one = 0;
  ParallelFor(&one, 500, 100, [&](std::size_t, std::size_t) { ++calls_one; });
  EXPECT_EQ(calls_one, 1);
}

TEST(ThreadPool, PoolForThreadsMapsTheOptionValues) {
  std::optional<ThreadPool> owned;
  EXPECT_EQ(PoolForThreads(0, owned), &DefaultThreadPool());
  EXPECT_FALSE(owned.has_value());
  EXPECT_EQ(PoolForThreads(1, owned), nullptr);
  ThreadPool* three = PoolForThreads(3, owned);
  ASSERT_TRUE(owned.has_value());
  EXPECT_EQ(three, &*owned);
  EXPECT_EQ(three->NumThreads(), 3);
}

TEST(Ids, UniqueAndFormatted) {
  const std::string a = NewId(), b = NewId();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, b);
  const std::string t = NowIso8601();
  ASSERT_EQ(t.size(), 24u);
  EXPECT_EQ(t.back(), 'Z');
}

TEST(Ids, Iso8601OfAGivenTimeComparesAsTheTimes) {
  using std::chrono::milliseconds;
  using std::chrono::system_clock;
  EXPECT_EQ(Iso8601(system_clock::time_point(milliseconds(1797135400123))), "2026-12-13T04:16:40.123Z");
  EXPECT_EQ(Iso8601(system_clock::time_point(milliseconds(0))), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(Iso8601(system_clock::time_point(milliseconds(-1))), "1969-12-31T23:59:59.999Z");
  // Fixed width: the text order is the time order (run heartbeats are compared so).
  EXPECT_LT(Iso8601(system_clock::time_point(milliseconds(1797135400123))),
            Iso8601(system_clock::time_point(milliseconds(1797135400124))));
  EXPECT_LT(Iso8601(system_clock::time_point(milliseconds(999))),
            Iso8601(system_clock::time_point(milliseconds(1000))));
}

}  // namespace
}  // namespace hoi
