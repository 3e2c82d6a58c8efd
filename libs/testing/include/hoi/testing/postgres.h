#pragma once
// The throw-away PostgreSQL cluster of a test binary (scripts/postgres-test-cluster.sh), and a
// fresh database per test.
//
// Under CTest, a binary registered with hoi_add_test(… POSTGRES) has a fixture that starts one
// cluster before its tests and stops it after them (state in
// $HOI_BINARY_DIR/test-postgres/<binary>); run by hand, the binary starts its own cluster at the
// first test that needs one and stops it at exit. Where the server binaries are absent the
// tests that need one skip with the script's message (HOI_SKIP_WITHOUT_POSTGRES, in
// libs/store/tests/store_backends.h). Needs libpq (linked through hoi::store) and the
// definitions HOI_BINARY_DIR and HOI_SOURCE_DIR (hoi_add_test gives both).
#include <libpq-fe.h>
#include <sys/types.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hoi/testing/run_command.h"

#ifndef HOI_BINARY_DIR
#error "hoi/testing/postgres.h needs HOI_BINARY_DIR (hoi_add_test defines it)"
#endif

namespace hoi::testing {

class PostgresCluster {
 public:
  // The cluster of this test binary (started on first use when CTest's fixture did not).
  static PostgresCluster& Get() {
    static PostgresCluster cluster;
    return cluster;
  }

  bool available() const { return !port_.empty(); }
  const std::string& skip_reason() const { return skip_; }
  const std::string& port() const { return port_; }
  const std::string& socket_dir() const { return dir_; }

  // URL of database `db` over the loopback port, or over the UNIX socket.
  std::string Url(const std::string& db) const { return "postgresql://hoi@127.0.0.1:" + port_ + "/" + db; }
  std::string SocketUrl(const std::string& db) const {
    return "postgresql:///" + db + "?host=" + dir_ + "&port=" + port_ + "&user=hoi";
  }

  // A new empty database (UTF-8; the cluster's C locale); returns its name.
  std::string CreateDatabase() {
    static std::atomic<int> counter{0};
    const std::string name = "hoi_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
    Admin("CREATE DATABASE " + name);
    return name;
  }
  void DropDatabase(const std::string& name) { Admin("DROP DATABASE IF EXISTS " + name + " WITH (FORCE)"); }

  // Runs SQL on the maintenance database "postgres"; throws std::runtime_error with the
  // server's message on failure. Returns the first value of the first row ("" when none).
  std::string Admin(const std::string& sql) const {
    PGconn* c = PQconnectdb((Url("postgres")).c_str());
    std::unique_ptr<PGconn, void (*)(PGconn*)> conn(c, PQfinish);
    if (PQstatus(c) != CONNECTION_OK) throw std::runtime_error(std::string("postgres: ") + PQerrorMessage(c));
    PGresult* r = PQexec(c, sql.c_str());
    std::unique_ptr<PGresult, void (*)(PGresult*)> res(r, PQclear);
    const ExecStatusType st = PQresultStatus(r);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
      throw std::runtime_error(std::string("postgres: ") + PQresultErrorMessage(r) + " (" + sql + ")");
    }
    if (st == PGRES_TUPLES_OK && PQntuples(r) > 0 && PQnfields(r) > 0) return PQgetvalue(r, 0, 0);
    return {};
  }

  PostgresCluster(const PostgresCluster&) = delete;
  PostgresCluster& operator=(const PostgresCluster&) = delete;
  ~PostgresCluster() {
    if (own_ && ::getpid() == creator_) RunCommand("bash '" + Script() + "' stop '" + state_.string() + "'");
  }

 private:
  PostgresCluster() {
    const std::string binary = std::filesystem::read_symlink("/proc/self/exe").filename().string();
    const std::filesystem::path fixture = std::filesystem::path(HOI_BINARY_DIR) / "test-postgres" / binary;
    if (Load(fixture) && Reachable()) return;
    if (!skip_.empty()) return;
    // No fixture (run outside CTest): a cluster of our own for this process.
    state_ = std::filesystem::temp_directory_path() / ("hoi-pg-state-" + std::to_string(::getpid()));
    const RunResult r = RunCommand("bash '" + Script() + "' start '" + state_.string() + "'");
    own_ = true;
    creator_ = ::getpid();
    if (r.status != 0) {
      skip_ = "could not start a PostgreSQL test cluster: " + r.output;
      return;
    }
    if (!Load(state_) || !Reachable()) {
      if (skip_.empty()) skip_ = "the PostgreSQL test cluster does not answer: " + r.output;
      port_.clear();
    }
  }

  static std::string Script() { return std::string(HOI_SOURCE_DIR) + "/scripts/postgres-test-cluster.sh"; }

  static std::string ReadLine(const std::filesystem::path& file) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    return line;
  }

  bool Load(const std::filesystem::path& state) {
    if (std::filesystem::exists(state / "skip")) {
      std::ifstream in(state / "skip");
      std::stringstream ss;
      ss << in.rdbuf();
      skip_ = ss.str();
      return false;
    }
    if (!std::filesystem::exists(state / "port")) return false;
    port_ = ReadLine(state / "port");
    dir_ = ReadLine(state / "dir");
    return true;
  }

  bool Reachable() {
    try {
      Admin("SELECT 1");
      return true;
    } catch (const std::exception&) {
      port_.clear();
      return false;
    }
  }

  std::string port_, dir_, skip_;
  std::filesystem::path state_;
  bool own_ = false;
  pid_t creator_ = 0;  // a forked child never stops its parent's cluster
};

// The cluster's postmaster and every process it started (the whole server), from /proc; empty
// when the cluster has no postmaster.pid.
inline std::vector<pid_t> ServerProcesses() {
  std::ifstream in(PostgresCluster::Get().socket_dir() + "/data/postmaster.pid");
  long postmaster = 0;
  in >> postmaster;
  std::vector<pid_t> out;
  if (postmaster <= 0) return out;
  out.push_back(static_cast<pid_t>(postmaster));
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // pid (comm) state ppid …: comm may hold spaces; the fields after its ')' are fixed.
    const std::size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 1));
    char state = 0;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == postmaster) out.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return out;
}

// Server processes stopped (SIGSTOP: they neither answer nor refuse, as a hung machine or a
// dropped network) while the object lives, continued (SIGCONT) at its end whatever the test's
// outcome, or at Resume(). E.g. StalledProcesses(ServerProcesses()) for the whole server, or
// one session's backend. Stop only what this test alone uses: a stopped postmaster stalls
// every test of the binary that CTest runs at the same time.
class StalledProcesses {
 public:
  explicit StalledProcesses(std::vector<pid_t> pids) : pids_(std::move(pids)) {
    for (pid_t p : pids_) {
      if (p > 0) ::kill(p, SIGSTOP);
    }
  }
  ~StalledProcesses() { Resume(); }
  StalledProcesses(const StalledProcesses&) = delete;
  StalledProcesses& operator=(const StalledProcesses&) = delete;
  void Resume() {
    for (pid_t p : pids_) {
      if (p > 0) ::kill(p, SIGCONT);
    }
    pids_.clear();
  }
  std::size_t size() const { return pids_.size(); }

 private:
  std::vector<pid_t> pids_;
};

}  // namespace hoi::testing
