#pragma once
// The store tests' backends: each parameterised suite runs once on an SQLite file and once on a
// fresh database of the test binary's PostgreSQL cluster (hoi/testing/postgres.h).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "hoi/testing/postgres.h"

namespace hoi::store {

enum class Backend { kSqlite, kPostgres };

inline std::string BackendName(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::kSqlite ? "sqlite" : "postgres";
}

// A new, empty store location of `backend`: the file `dir`/`file`, or a new database (dropped
// with this object). Skips the test (GTEST_SKIP from the caller's SetUp) through `available`.
class StoreLocation {
 public:
  StoreLocation() = default;
  StoreLocation(Backend backend, const std::filesystem::path& dir, const std::string& file = "test.hoidb") {
    if (backend == Backend::kSqlite) {
      location_ = (dir / file).string();
      return;
    }
    auto& cluster = ::hoi::testing::PostgresCluster::Get();
    if (!cluster.available()) return;
    database_ = cluster.CreateDatabase();
    location_ = cluster.SocketUrl(database_);
  }
  StoreLocation(StoreLocation&& o) noexcept : location_(std::move(o.location_)), database_(std::move(o.database_)) {
    o.database_.clear();
  }
  StoreLocation& operator=(StoreLocation&& o) noexcept {
    std::swap(location_, o.location_);
    std::swap(database_, o.database_);
    return *this;
  }
  ~StoreLocation() {
    if (database_.empty()) return;
    try {
      ::hoi::testing::PostgresCluster::Get().DropDatabase(database_);
    } catch (const std::exception&) {
      // The cluster's end removes it anyway.
    }
  }
  bool available() const { return !location_.empty(); }
  const std::string& location() const { return location_; }
  std::filesystem::path path() const { return location_; }

 private:
  std::string location_, database_;
};

// Runs `body(i)` for i = 0 … n-1 in n child processes at once (each opens its own store
// connection: none may cross fork()); expects every child to succeed. A child's exception is
// printed with its number.
inline void InChildren(int n, const std::function<void(int)>& body) {
  std::vector<pid_t> children;
  for (int i = 0; i < n; ++i) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      int code = 0;
      try {
        body(i);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "child %d: %s\n", i, e.what());
        code = 1;
      }
      _exit(code);
    }
    children.push_back(pid);
  }
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
}

}  // namespace hoi::store

// Skips the test, with the reason, where no PostgreSQL cluster could be had.
#define HOI_SKIP_WITHOUT_POSTGRES()                                                           \
  do {                                                                                        \
    if (!::hoi::testing::PostgresCluster::Get().available()) {                                \
      GTEST_SKIP() << "PostgreSQL: " << ::hoi::testing::PostgresCluster::Get().skip_reason(); \
    }                                                                                         \
  } while (0)

// In SetUp of a suite parameterised by Backend: skips the PostgreSQL run without a cluster.
#define HOI_SKIP_UNLESS_BACKEND(backend)                                            \
  do {                                                                              \
    if ((backend) == ::hoi::store::Backend::kPostgres) HOI_SKIP_WITHOUT_POSTGRES(); \
  } while (0)
