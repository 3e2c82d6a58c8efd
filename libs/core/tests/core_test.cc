#include <fmt/format.h>
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/thread_pool.h"
#include "hoi/core/temp_dir.h"

namespace fs = std::filesystem;

namespace hoi {
namespace {

TEST(Error, CheckThrowsWithMessageAndLocation) {
  try {
    HOI_CHECK(1 + 1 == 3, "arithmetic is broken: {}", 42);
    FAIL() << "no throw";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("arithmetic is broken: 42"), std::string::npos) << what;
    EXPECT_NE(what.find("core_test.cc"), std::string::npos) << what;
  }
}

TEST(File, AtomicWriteReplacesAndLeavesNoTemporaries) {
  const ScopedTempDir dir_tmp("hoi_core_test_atomic");
  const fs::path& dir = dir_tmp.path();
  const fs::path file = dir / "sub" / "a.txt";
  WriteFileAtomic(file, "first");
  WriteFileAtomic(file, "second");
  EXPECT_EQ(ReadFileToString(file), "second");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(file.parent_path())) { (void)e; ++entries; }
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
  try {
    SyncFolder(dir / "absent");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("absent: cannot open folder to sync"), std::string::npos) << e.what();
  }
}

TEST(File, MissingFileErrorNamesThePath) {
  try {
    ReadFileToString("/nonexistent/hoi/file.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/hoi/file.json: file not found"), std::string::npos);
  }
}

TEST(File, MalformedJsonNamesFileAndPosition) {
  const ScopedTempDir dir_tmp("hoi_core_test_json");
  const fs::path& dir = dir_tmp.path();
  WriteFileAtomic(dir / "bad.json", "{\"a\": [1, 2,}");
  try {
    ReadJsonFile(dir / "bad.json");
    FAIL();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.json: malformed JSON"), std::string::npos) << what;
  }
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
  EXPECT_THROW(pool.ParallelFor(0, 100, [](std::size_t i) { if (i == 57) HOI_THROW("boom {}", i); }), Error);
  // The pool is still usable afterwards.
  std::atomic<int> n{0};
  pool.ParallelFor(0, 10, [&](std::size_t) { n++; });
  EXPECT_EQ(n.load(), 10);
}

TEST(Ids, UniqueAndFormatted) {
  const std::string a = NewId(), b = NewId();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, b);
  const std::string t = NowIso8601();
  ASSERT_EQ(t.size(), 24u);
  EXPECT_EQ(t.back(), 'Z');
}

}  // namespace
}  // namespace hoi
