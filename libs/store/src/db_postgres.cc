// The PostgreSQL backend of the store's connection (db.h), on libpq: everything
// PostgreSQL-specific the store needs, in one place.

#include <fmt/format.h>
#include <libpq-fe.h>
#include <poll.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "db.h"

namespace hoi::store::internal {
namespace {

// Type OIDs (server/catalog/pg_type_d.h, stable since PostgreSQL 7).
constexpr Oid kBoolOid = 16, kByteaOid = 17, kInt8Oid = 20, kInt2Oid = 21, kInt4Oid = 23, kOidOid = 26,
              kFloat4Oid = 700, kFloat8Oid = 701, kNumericOid = 1700;

// Key of the transaction-level advisory lock that serializes the store's writers ("hoikit").
constexpr const char* kWriterLock = "SELECT pg_advisory_xact_lock(114784820210804)";

// How much longer than the statement timeout a client waits for the server's answer (the
// network, and the server's own cancel of a statement past its timeout) unless told.
constexpr int kReplyMarginMs = 2000;
// How long a client waits for the server's answer without a statement timeout.
constexpr int kDefaultReplyMs = 5 * 60 * 1000;

std::string Shorten(const std::string& sql) { return sql.size() > 80 ? sql.substr(0, 80) + "…" : sql; }

std::string Trimmed(const char* message) {
  std::string m = message ? message : "";
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.pop_back();
  const std::size_t nl = m.find('\n');
  return nl == std::string::npos ? m : m.substr(0, nl);
}

// `?` placeholders as $1, $2, … (not inside quotes or comments); `count` gets their number.
std::string NumberPlaceholders(const std::string& sql, int* count) {
  std::string out;
  out.reserve(sql.size() + 16);
  int n = 0;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char c = sql[i];
    if (c == '\'' || c == '"') {
      const std::size_t end = sql.find(c, i + 1);
      const std::size_t stop = end == std::string::npos ? sql.size() : end + 1;
      out.append(sql, i, stop - i);
      i = stop - 1;
    } else if (c == '-' && i + 1 < sql.size() && sql[i + 1] == '-') {
      const std::size_t end = sql.find('\n', i);
      const std::size_t stop = end == std::string::npos ? sql.size() : end;
      out.append(sql, i, stop - i);
      i = stop - 1;
    } else if (c == '?') {
      out += fmt::format("${}", ++n);
    } else {
      out += c;
    }
  }
  *count = n;
  return out;
}

// The connection's settings: the store's options, overridden by the URL's own parameters
// (schemas/README.md, "Timeouts").
struct PgSettings {
  int busy_ms = 5000;          // lock_timeout: the longest wait for another writer's lock
  int statement_ms = 0;        // statement_timeout: the server cancels a longer statement; 0: none
  int reply_ms = 0;            // the longest wait for the server's answer; 0: none
  int connect_timeout_s = 10;  // libpq's connect_timeout (the URL's wins)
};

class PgConnection;

class PgCursor final : public Cursor {
 public:
  PgCursor(PgConnection& owner, const std::string& sql, int id);
  ~PgCursor() override;

  void BindInt(int i, std::int64_t v) override { Set(i, std::to_string(v), false); }
  void BindDouble(int i, double v) override {
    // Shortest text that reads back as the same double (PostgreSQL parses it exactly).
    Set(i, std::isfinite(v) ? fmt::format("{}", v) : (std::isnan(v) ? "NaN" : (v > 0 ? "Infinity" : "-Infinity")),
        false);
  }
  void BindText(int i, std::string_view v) override { Set(i, std::string(v), false); }
  void BindBlob(int i, const std::uint8_t* data, std::size_t size) override {
    Set(i, std::string(reinterpret_cast<const char*>(data), size), true);
  }
  void BindNull(int i) override {
    Check(i);
    null_[i - 1] = true;
  }
  bool Step() override;
  void Reset() override {
    PQclear(res_);
    res_ = nullptr;
    executed_ = false;
    std::fill(null_.begin(), null_.end(), true);
  }
  int ColumnCount() const override { return res_ ? PQnfields(res_) : 0; }
  std::string ColumnName(int col) const override { return PQfname(res_, col); }
  ValueType Type(int col) const override {
    if (PQgetisnull(res_, row_, col)) return ValueType::kNull;
    switch (PQftype(res_, col)) {
      case kBoolOid:
      case kInt2Oid:
      case kInt4Oid:
      case kInt8Oid:
      case kOidOid:
        return ValueType::kInteger;
      case kFloat4Oid:
      case kFloat8Oid:
      case kNumericOid:
        return ValueType::kReal;
      case kByteaOid:
        return ValueType::kBlob;
      default:
        return ValueType::kText;
    }
  }
  std::int64_t Int(int col) const override {
    if (PQgetisnull(res_, row_, col)) return 0;
    const char* v = PQgetvalue(res_, row_, col);
    if (PQftype(res_, col) == kBoolOid) return v[0] == 't' ? 1 : 0;
    if (PQftype(res_, col) == kFloat8Oid || PQftype(res_, col) == kNumericOid) {
      return static_cast<std::int64_t>(std::strtod(v, nullptr));
    }
    return std::strtoll(v, nullptr, 10);
  }
  double Double(int col) const override {
    if (PQgetisnull(res_, row_, col)) return 0;
    return std::strtod(PQgetvalue(res_, row_, col), nullptr);
  }
  std::string Text(int col) const override {
    if (PQgetisnull(res_, row_, col)) return {};
    if (PQftype(res_, col) == kByteaOid) {
      const auto b = Blob(col);
      return std::string(b.begin(), b.end());
    }
    return std::string(PQgetvalue(res_, row_, col), static_cast<std::size_t>(PQgetlength(res_, row_, col)));
  }
  std::vector<std::uint8_t> Blob(int col) const override;
  std::int64_t Changes() const override { return changes_; }

 private:
  void Check(int i) const;
  void Set(int i, std::string value, bool binary) {
    Check(i);
    values_[i - 1] = std::move(value);
    null_[i - 1] = false;
    binary_[i - 1] = binary ? 1 : 0;
  }

  PgConnection& owner_;
  std::string sql_, text_, stmt_name_;
  int generation_ = -1;  // of the server session the statement was prepared in
  std::vector<std::string> values_;
  std::vector<bool> null_;
  std::vector<int> binary_;
  PGresult* res_ = nullptr;
  bool executed_ = false;
  int row_ = -1;
  std::int64_t changes_ = 0;
};

class PgConnection final : public Connection {
 public:
  PgConnection(std::string name, std::string url, const PgSettings& settings, bool readonly)
      : Connection(std::move(name)), url_(std::move(url)), settings_(settings), readonly_(readonly) {
    Connect();
  }
  ~PgConnection() override {
    closing_ = true;  // the session's end drops its prepared statements: no DEALLOCATE each
    ClearCache();
    if (conn_) PQfinish(conn_);
  }
  Dialect dialect() const override { return Dialect::kPostgres; }

  // The server session: a new one when the last one was lost or dropped and no transaction is
  // open (a transaction never continues on another session); else throws naming the loss.
  PGconn* Session(const std::string& what) {
    if (conn_ && PQstatus(conn_) == CONNECTION_OK) return conn_;
    if (in_transaction_) {
      throw DatabaseError(
          fmt::format("store {}: the connection to the server was lost during this transaction "
                      "({}); nothing of the transaction is in the store",
                      name(), Shorten(what)));
    }
    if (conn_) PQfinish(std::exchange(conn_, nullptr));
    Connect();
    return conn_;
  }
  int generation() const { return generation_; }

  // Sends one command (`send` queues it on the session) and waits at most the reply timeout
  // for its results: the first failed result, else the last. A server that does not answer in
  // time (stalled, or unreachable over the network) loses the session: DatabaseError.
  template <typename Send>
  PGresult* Run(const std::string& what, Send send) {
    PGconn* conn = Session(what);
    if (!send(conn)) Fail(nullptr, what);
    const auto deadline = settings_.reply_ms > 0
                              ? std::chrono::steady_clock::now() + std::chrono::milliseconds(settings_.reply_ms)
                              : std::chrono::steady_clock::time_point::max();
    for (;;) {  // the command out
      const int f = PQflush(conn);
      if (f == 0) break;
      if (f < 0) Fail(nullptr, what);
      if (!Wait(conn, POLLOUT | POLLIN, deadline)) TimedOut(what);
      if (!PQconsumeInput(conn)) break;
    }
    PGresult* keep = nullptr;
    for (;;) {  // the answers in
      while (PQisBusy(conn)) {
        if (!Wait(conn, POLLIN, deadline)) {
          PQclear(keep);
          TimedOut(what);
        }
        if (!PQconsumeInput(conn)) break;  // lost: PQgetResult returns the error
      }
      PGresult* r = PQgetResult(conn);
      if (!r) break;
      if (keep && Failed(keep)) {
        PQclear(r);
      } else {
        PQclear(keep);
        keep = r;
      }
      if (PQstatus(conn) == CONNECTION_BAD) break;
    }
    return keep;
  }
  // Runs `what` through Run and throws for a failed result; returns the (successful) result.
  template <typename Send>
  PGresult* RunChecked(const std::string& what, Send send) {
    PGresult* res = Run(what, send);
    if (!res || Failed(res)) {
      try {
        Fail(res, what);
      } catch (...) {
        PQclear(res);
        throw;
      }
    }
    return res;
  }

  // Throws for a failed command: a DatabaseError for a lost connection, a lock or statement
  // timeout, a serialization failure or deadlock, and the server's resource and system errors;
  // a plain hoi::Error otherwise (e.g. a constraint a record of bad input breaks).
  [[noreturn]] void Fail(const PGresult* res, const std::string& what) const;

  void ExecScript(const std::string& sql) override {
    PQclear(RunChecked(sql, [&](PGconn* c) { return PQsendQuery(c, sql.c_str()) == 1; }));
  }
  void Begin(bool serialized) override {
    ExecScript("BEGIN");
    in_transaction_ = true;
    committing_ = false;
    if (serialized) ExecScript(kWriterLock);
  }
  void Commit() override {
    committing_ = true;
    ExecScript("COMMIT");
    committing_ = false;
    in_transaction_ = false;
  }
  void Rollback() noexcept override {
    in_transaction_ = false;
    committing_ = false;
    if (conn_ && PQstatus(conn_) == CONNECTION_OK && PQtransactionStatus(conn_) != PQTRANS_IDLE) {
      try {
        ExecScript("ROLLBACK");
      } catch (const std::exception&) {
        // The session is gone (dropped or lost): the server rolls the transaction back itself.
      }
    }
  }
  void RollbackToSavepoint(const std::string& sp) noexcept override {
    if (!conn_ || PQstatus(conn_) != CONNECTION_OK) return;
    try {
      ExecScript("ROLLBACK TO SAVEPOINT " + sp + "; RELEASE SAVEPOINT " + sp);
    } catch (const std::exception&) {
      // The enclosing transaction fails with the session.
    }
  }
  int SchemaVersion() override {
    Stmt s(*this, "SELECT to_regclass('hoi_schema_version') IS NOT NULL");
    s.Step();
    if (s.Int(0) == 0) return 0;
    Stmt v(*this, "SELECT coalesce(max(version), 0) FROM hoi_schema_version");
    v.Step();
    return static_cast<int>(v.Int(0));
  }
  void SetSchemaVersion(int version) override {
    ExecScript(
        fmt::format("CREATE TABLE IF NOT EXISTS hoi_schema_version (version INTEGER NOT NULL); "
                    "DELETE FROM hoi_schema_version; INSERT INTO hoi_schema_version (version) VALUES ({})",
                    version));
  }
  // schemas/README.md, "One migration history, two dialects": word by word, outside quotes and
  // comments.
  std::string TranslateMigration(const std::string& sql) const override {
    std::string out;
    std::vector<std::string> words;  // the words so far (upper case)
    auto prev = [&](std::size_t k) { return words.size() >= k ? words[words.size() - k] : std::string(); };
    for (std::size_t i = 0; i < sql.size();) {
      const char c = sql[i];
      if (c == '\'' || c == '"') {
        const std::size_t end = sql.find(c, i + 1);
        const std::size_t stop = end == std::string::npos ? sql.size() : end + 1;
        out.append(sql, i, stop - i);
        i = stop;
      } else if (c == '-' && i + 1 < sql.size() && sql[i + 1] == '-') {
        const std::size_t end = sql.find('\n', i);
        const std::size_t stop = end == std::string::npos ? sql.size() : end;
        out.append(sql, i, stop - i);
        i = stop;
      } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        std::size_t j = i;
        while (j < sql.size() && (std::isalnum(static_cast<unsigned char>(sql[j])) || sql[j] == '_')) ++j;
        const std::string word = sql.substr(i, j - i);
        std::string upper = word;
        for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        if (word == "INTEGER" && prev(1) == "ID" && sql.compare(j, 12, " PRIMARY KEY") == 0) {
          out += "BIGINT GENERATED BY DEFAULT AS IDENTITY";
        } else if (word == "INTEGER") {
          out += "BIGINT";
        } else if (word == "REAL") {
          out += "DOUBLE PRECISION";
        } else if (word == "BLOB") {
          out += "BYTEA";
        } else if (word == "TEXT" && prev(1) != "AS") {
          out += "TEXT COLLATE \"C\"";
        } else if (upper == "WITHOUT" && sql.compare(j, 6, " ROWID") == 0) {
          j += 6;
        } else {
          out += word;
        }
        words.push_back(upper);
        i = j;
      } else {
        out += c;
        ++i;
      }
    }
    return out;
  }
  std::vector<std::string> Tables() override {
    std::vector<std::string> out;
    Stmt s(*this,
           "SELECT tablename FROM pg_tables WHERE schemaname = current_schema() AND "
           "tablename <> 'hoi_schema_version'");
    while (s.Step()) out.push_back(s.Text(0));
    std::sort(out.begin(), out.end());
    return out;
  }
  std::vector<std::string> PrimaryKey(const std::string& table) override {
    Stmt s(*this,
           "SELECT a.attname FROM pg_index i JOIN pg_attribute a ON a.attrelid = i.indrelid AND "
           "a.attnum = ANY (i.indkey) WHERE i.indrelid = to_regclass(?) AND i.indisprimary "
           "ORDER BY array_position(i.indkey::int2[], a.attnum)");
    s.Bind(1, table);
    std::vector<std::string> out;
    while (s.Step()) out.push_back(s.Text(0));
    return out;
  }
  std::vector<std::pair<std::string, std::string>> ForeignKeys(const std::string& table) override {
    Stmt s(*this,
           "SELECT a.attname, c.relname FROM pg_constraint k JOIN pg_class c ON c.oid = k.confrelid "
           "JOIN pg_attribute a ON a.attrelid = k.conrelid AND a.attnum = k.conkey[1] "
           "WHERE k.contype = 'f' AND k.conrelid = to_regclass(?) AND array_length(k.conkey, 1) = 1 ORDER BY 1, 2");
    s.Bind(1, table);
    std::vector<std::pair<std::string, std::string>> out;
    while (s.Step()) out.emplace_back(s.Text(0), s.Text(1));
    return out;
  }
  const char* NullSafeEquals() const override { return " IS NOT DISTINCT FROM "; }
  void BeginSnapshot() override {
    ExecScript("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY");
    in_transaction_ = true;
  }
  // The server enforces every foreign key and check itself; nothing is left to find here.
  std::vector<std::string> CheckIntegrity() override { return {}; }
  void SetForeignKeyChecks(bool) override {}
  const char* ClaimLockClause() const override { return " FOR NO KEY UPDATE OF s SKIP LOCKED"; }
  void AfterExplicitIds(const std::string& table) override {
    if (PrimaryKey(table) != std::vector<std::string>{"id"}) return;
    std::string sequence;
    {
      Stmt s(*this, "SELECT pg_get_serial_sequence(?, 'id')");
      s.Bind(1, table);
      if (s.Step()) sequence = s.Text(0);
    }
    if (sequence.empty()) return;  // a key the store names itself (runs)
    Stmt s(*this, fmt::format("SELECT setval(?, coalesce(max(id), 0) + 1, false) FROM \"{}\"", table));
    s.Bind(1, sequence);
    s.Run();
  }
  void Configure(bool) override {}

 protected:
  std::unique_ptr<Cursor> NewCursor(const std::string& sql) override {
    return std::make_unique<PgCursor>(*this, sql, next_statement_++);
  }

 private:
  friend class PgCursor;

  // A new server session with the store's settings (lock, statement timeouts; read-only).
  void Connect() {
    const std::string timeout = std::to_string(settings_.connect_timeout_s);
    // Defaults first: what the URL says overrides them. TCP keepalives find a peer that is gone
    // (its machine or the network down) on an idle connection; tcp_user_timeout one that stops
    // acknowledging what was sent. Ignored on a UNIX socket.
    const char* keys[] = {"connect_timeout",
                          "application_name",
                          "keepalives",
                          "keepalives_idle",
                          "keepalives_interval",
                          "keepalives_count",
                          "tcp_user_timeout",
                          "dbname",
                          nullptr};
    const char* values[] = {timeout.c_str(), "hoikit", "1", "30", "10", "3", "30000", url_.c_str(), nullptr};
    PGconn* conn = PQconnectdbParams(keys, values, 1);
    if (!conn) HOI_THROW("store {}: cannot connect: out of memory", name());
    if (PQstatus(conn) != CONNECTION_OK) {
      const std::string message = Trimmed(PQerrorMessage(conn));
      PQfinish(conn);
      throw DatabaseError(fmt::format("store {}: cannot connect to the server: {}", name(), message));
    }
    PQsetNoticeProcessor(
        conn, [](void*, const char*) {}, nullptr);
    // Non-blocking: a command is written as far as the socket takes it, and Run waits for the
    // rest within the reply timeout (a stalled server never blocks a write).
    if (PQsetnonblocking(conn, 1) != 0) {
      const std::string message = Trimmed(PQerrorMessage(conn));
      PQfinish(conn);
      throw DatabaseError(fmt::format("store {}: cannot set up the connection: {}", name(), message));
    }
    conn_ = conn;
    ++generation_;
    in_transaction_ = false;
    ExecScript(
        fmt::format("SET lock_timeout = {}; SET statement_timeout = {}; SET client_min_messages = warning; "
                    "SET default_transaction_read_only = {}",
                    std::max(1, settings_.busy_ms), std::max(0, settings_.statement_ms), readonly_ ? "on" : "off"));
  }

  static bool Failed(const PGresult* r) {
    const ExecStatusType st = PQresultStatus(r);
    return st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK;
  }

  // Waits until the session's socket is ready for `events` or the deadline passes (false).
  static bool Wait(PGconn* conn, short events, std::chrono::steady_clock::time_point deadline) {
    const int fd = PQsocket(conn);
    if (fd < 0) return true;  // lost: the caller's next libpq call reports it
    for (;;) {
      int wait_ms = -1;
      if (deadline != std::chrono::steady_clock::time_point::max()) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return false;
        wait_ms = static_cast<int>(std::min<std::int64_t>(left.count() + 1, 1 << 30));
      }
      pollfd p{fd, events, 0};
      const int n = ::poll(&p, 1, wait_ms);
      if (n > 0) return true;
      if (n == 0) return false;
      if (errno != EINTR) return true;  // the next libpq call reports the socket's problem
    }
  }

  // The server did not answer within the reply timeout: the session is closed (whatever the
  // server was doing for it is rolled back when it gets to read again; a COMMIT already sent
  // may still complete), and the store says which.
  [[noreturn]] void TimedOut(const std::string& what) {
    PQfinish(std::exchange(conn_, nullptr));
    const char* outcome =
        committing_ ? "whether the transaction was committed is unknown: check the store before redoing the change"
        : in_transaction_ ? "the unfinished transaction was not committed (the server rolls it back): nothing of it "
                            "is in the store"
                          : "the statement may still take effect when the server resumes";
    throw DatabaseError(fmt::format(
        "store {}: the server did not answer within {} ms (stalled, overloaded or unreachable over the network) "
        "during {}; the connection was closed and the next operation connects anew; {}",
        name(), settings_.reply_ms, Shorten(what), outcome));
  }

  std::string url_;
  PgSettings settings_;
  bool readonly_ = false;
  PGconn* conn_ = nullptr;
  int generation_ = 0;
  bool in_transaction_ = false, committing_ = false, closing_ = false;
  int next_statement_ = 0;
};

PgCursor::PgCursor(PgConnection& owner, const std::string& sql, int id)
    : owner_(owner), sql_(sql), stmt_name_(fmt::format("hoi_{}", id)) {
  int n = 0;
  text_ = NumberPlaceholders(sql, &n);
  values_.resize(static_cast<std::size_t>(n));
  null_.assign(static_cast<std::size_t>(n), true);
  binary_.assign(static_cast<std::size_t>(n), 0);
}

PgCursor::~PgCursor() {
  PQclear(res_);
  // The server keeps a prepared statement for the session: drop it (not possible inside a
  // failed transaction; the session's end drops it then).
  PGconn* conn = owner_.conn_;
  if (!owner_.closing_ && generation_ == owner_.generation() && conn && PQstatus(conn) == CONNECTION_OK &&
      PQtransactionStatus(conn) != PQTRANS_INERROR) {
    try {
      owner_.ExecScript("DEALLOCATE " + stmt_name_);
    } catch (const std::exception&) {
      // The session is gone, and its statements with it.
    }
  }
}

bool PgCursor::Step() {
  if (!executed_) {
    owner_.Session(sql_);
    if (generation_ != owner_.generation()) {  // prepared in this session, once
      PQclear(owner_.RunChecked("prepare: " + sql_, [&](PGconn* c) {
        return PQsendPrepare(c, stmt_name_.c_str(), text_.c_str(), static_cast<int>(values_.size()), nullptr) == 1;
      }));
      generation_ = owner_.generation();
    }
    const int n = static_cast<int>(values_.size());
    std::vector<const char*> values(n);
    std::vector<int> lengths(n), formats(n);
    for (int k = 0; k < n; ++k) {
      values[k] = null_[k] ? nullptr : values_[k].data();
      lengths[k] = static_cast<int>(values_[k].size());
      formats[k] = binary_[k];
    }
    PQclear(res_);
    res_ = nullptr;
    res_ = owner_.RunChecked(sql_, [&](PGconn* c) {
      return PQsendQueryPrepared(c, stmt_name_.c_str(), n, values.data(), lengths.data(), formats.data(), 0) == 1;
    });
    const char* tuples = PQcmdTuples(res_);
    changes_ = tuples && *tuples ? std::strtoll(tuples, nullptr, 10) : 0;
    executed_ = true;
    row_ = -1;
  }
  ++row_;
  return row_ < PQntuples(res_);
}

std::vector<std::uint8_t> PgCursor::Blob(int col) const {
  if (PQgetisnull(res_, row_, col)) return {};
  const auto* v = reinterpret_cast<const unsigned char*>(PQgetvalue(res_, row_, col));
  if (PQftype(res_, col) != kByteaOid) return std::vector<std::uint8_t>(v, v + PQgetlength(res_, row_, col));
  std::size_t n = 0;
  unsigned char* bytes = PQunescapeBytea(v, &n);
  HOI_CHECK(bytes != nullptr, "store {}: out of memory reading a blob", owner_.name());
  std::vector<std::uint8_t> out(bytes, bytes + n);
  PQfreemem(bytes);
  return out;
}

void PgCursor::Check(int i) const {
  HOI_CHECK(i >= 1 && i <= static_cast<int>(values_.size()), "store {}: parameter {} of {} out of range ({})",
            owner_.name(), i, values_.size(), Shorten(sql_));
}

void PgConnection::Fail(const PGresult* res, const std::string& what) const {
  const char* state_field = res ? PQresultErrorField(res, PG_DIAG_SQLSTATE) : nullptr;
  const std::string state = state_field ? state_field : "";
  std::string message =
      Trimmed(res && PQresultErrorMessage(res)[0] ? PQresultErrorMessage(res) : (conn_ ? PQerrorMessage(conn_) : ""));
  const std::string cls = state.substr(0, 2);
  const bool lost = !conn_ || PQstatus(conn_) == CONNECTION_BAD || cls == "08" || state == "57P01" ||
                    state == "57P02" || state == "57P03";
  if (lost) {
    throw DatabaseError(fmt::format(
        "store {}: lost the connection to the server ({}) during {}; {}", name(), message, Shorten(what),
        committing_ ? "whether the transaction was committed is unknown: check the store before redoing the change"
        : in_transaction_ ? "the unfinished transaction was not committed (the server rolls it back): nothing of "
                            "it is in the store"
                          : "the next operation connects anew"));
  }
  if (state == "55P03") {
    throw DatabaseError(fmt::format(
        "store {}: {} (lock timeout {} ms: another connection holds a write transaction longer than the busy "
        "timeout) ({})",
        name(), message, settings_.busy_ms, Shorten(what)));
  }
  if (state == "57014") {
    throw DatabaseError(fmt::format("store {}: {} (statement timeout {} ms) ({})", name(), message,
                                    settings_.statement_ms, Shorten(what)));
  }
  const std::string text = fmt::format("store {}: {} ({})", name(), message, Shorten(what));
  if (cls == "40" || cls == "53" || cls == "57" || cls == "58" || cls == "XX" || state == "25006") {
    throw DatabaseError(text);
  }
  throw Error(text);
}

// The URL with the store's own query parameters (busy_timeout_ms, statement_timeout_ms,
// reply_timeout_ms) taken out into `settings`; libpq's own (connect_timeout, keepalives…) stay.
std::string TakeStoreParameters(const std::string& url, const std::string& name, PgSettings& settings) {
  const std::size_t q = url.find('?');
  if (q == std::string::npos) return url;
  std::string kept;
  std::size_t start = q + 1;
  while (start <= url.size()) {
    std::size_t end = url.find('&', start);
    if (end == std::string::npos) end = url.size();
    const std::string pair = url.substr(start, end - start);
    const std::size_t eq = pair.find('=');
    const std::string key = pair.substr(0, eq);
    int* target = key == "busy_timeout_ms"        ? &settings.busy_ms
                  : key == "statement_timeout_ms" ? &settings.statement_ms
                  : key == "reply_timeout_ms"     ? &settings.reply_ms
                                                  : nullptr;
    if (target) {
      const std::string value = eq == std::string::npos ? "" : pair.substr(eq + 1);
      char* stop = nullptr;
      const long v = std::strtol(value.c_str(), &stop, 10);
      if (value.empty() || *stop != '\0' || v < 0 || v > (1L << 30)) {
        HOI_THROW("store {}: {}={:?} is not a whole number of milliseconds (0 or more)", name, key, value);
      }
      *target = static_cast<int>(v);
    } else if (key == "connect_timeout") {
      const std::string value = eq == std::string::npos ? "" : pair.substr(eq + 1);
      settings.connect_timeout_s = std::atoi(value.c_str());
      kept += (kept.empty() ? "" : "&") + pair;
    } else if (!pair.empty()) {
      kept += (kept.empty() ? "" : "&") + pair;
    }
    start = end + 1;
  }
  return kept.empty() ? url.substr(0, q) : url.substr(0, q + 1) + kept;
}

}  // namespace

std::unique_ptr<Connection> OpenPostgres(const std::string& url, const ConnectOptions& options) {
  const std::string name = RedactUrl(url);
  PgSettings settings;
  settings.busy_ms = std::max(0, options.busy_timeout_ms);
  settings.statement_ms = std::max(0, options.statement_timeout_ms);
  settings.reply_ms = options.reply_timeout_ms;
  settings.connect_timeout_s = options.connect_timeout_s;
  const std::string libpq_url = TakeStoreParameters(url, name, settings);  // the URL's say first
  if (settings.reply_ms < 0) {
    // The statement timeout and a margin for the network and the server's own cancel (a
    // statement past its timeout answers "statement timeout" before this passes).
    settings.reply_ms = settings.statement_ms > 0 ? settings.statement_ms + kReplyMarginMs : kDefaultReplyMs;
  }
  if (settings.connect_timeout_s < 0) {
    settings.connect_timeout_s =
        settings.statement_ms > 0 ? std::clamp((settings.statement_ms + 999) / 1000, 2, 10) : 10;
  }
  return std::make_unique<PgConnection>(name, libpq_url, settings, options.readonly);
}

}  // namespace hoi::store::internal
