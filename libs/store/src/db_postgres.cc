// The PostgreSQL backend of the store's connection (db.h), on libpq: everything
// PostgreSQL-specific the store needs, in one place.

#include <libpq-fe.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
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

class PgConnection;

// Throws for a failed command: a DatabaseError for a lost connection, a lock or statement
// timeout, a serialization failure or deadlock, and the server's resource and system errors;
// a plain hoi::Error otherwise (e.g. a constraint a record of bad input breaks).
[[noreturn]] void ThrowPg(PGconn* conn, const std::string& name, const PGresult* res, const std::string& what,
                          int busy_timeout_ms, int statement_timeout_ms);

class PgCursor final : public Cursor {
 public:
  PgCursor(PGconn* conn, const std::string& name, const std::string& sql, int id, int busy_ms, int statement_ms)
      : conn_(conn), name_(name), sql_(sql), busy_ms_(busy_ms), statement_ms_(statement_ms) {
    int n = 0;
    const std::string text = NumberPlaceholders(sql, &n);
    stmt_name_ = fmt::format("hoi_{}", id);
    PGresult* res = PQprepare(conn_, stmt_name_.c_str(), text.c_str(), n, nullptr);
    if (PQresultStatus(res) != PGRES_COMMAND_OK) {
      try {
        ThrowPg(conn_, name_, res, "prepare: " + sql_, busy_ms_, statement_ms_);
      } catch (...) {
        PQclear(res);
        throw;
      }
    }
    PQclear(res);
    values_.resize(static_cast<std::size_t>(n));
    null_.assign(static_cast<std::size_t>(n), true);
    binary_.assign(static_cast<std::size_t>(n), 0);
  }
  ~PgCursor() override {
    PQclear(res_);
    // The server keeps a prepared statement for the session: drop it (not possible inside a
    // failed transaction; the session's end drops it then).
    if (PQstatus(conn_) == CONNECTION_OK && PQtransactionStatus(conn_) != PQTRANS_INERROR) {
      PQclear(PQexec(conn_, ("DEALLOCATE " + stmt_name_).c_str()));
    }
  }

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
  bool Step() override {
    if (!executed_) {
      const int n = static_cast<int>(values_.size());
      std::vector<const char*> values(n);
      std::vector<int> lengths(n), formats(n);
      for (int k = 0; k < n; ++k) {
        values[k] = null_[k] ? nullptr : values_[k].data();
        lengths[k] = static_cast<int>(values_[k].size());
        formats[k] = binary_[k];
      }
      PQclear(res_);
      res_ = PQexecPrepared(conn_, stmt_name_.c_str(), n, values.data(), lengths.data(), formats.data(), 0);
      const ExecStatusType st = PQresultStatus(res_);
      if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
        PGresult* res = std::exchange(res_, nullptr);
        try {
          ThrowPg(conn_, name_, res, sql_, busy_ms_, statement_ms_);
        } catch (...) {
          PQclear(res);
          throw;
        }
      }
      const char* tuples = PQcmdTuples(res_);
      changes_ = tuples && *tuples ? std::strtoll(tuples, nullptr, 10) : 0;
      executed_ = true;
      row_ = -1;
    }
    ++row_;
    return row_ < PQntuples(res_);
  }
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
      case kBoolOid: case kInt2Oid: case kInt4Oid: case kInt8Oid: case kOidOid: return ValueType::kInteger;
      case kFloat4Oid: case kFloat8Oid: case kNumericOid: return ValueType::kReal;
      case kByteaOid: return ValueType::kBlob;
      default: return ValueType::kText;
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
  std::vector<std::uint8_t> Blob(int col) const override {
    if (PQgetisnull(res_, row_, col)) return {};
    const auto* v = reinterpret_cast<const unsigned char*>(PQgetvalue(res_, row_, col));
    if (PQftype(res_, col) != kByteaOid) return std::vector<std::uint8_t>(v, v + PQgetlength(res_, row_, col));
    std::size_t n = 0;
    unsigned char* bytes = PQunescapeBytea(v, &n);
    HOI_CHECK(bytes != nullptr, "store {}: out of memory reading a blob", name_);
    std::vector<std::uint8_t> out(bytes, bytes + n);
    PQfreemem(bytes);
    return out;
  }
  std::int64_t Changes() const override { return changes_; }

 private:
  void Check(int i) const {
    HOI_CHECK(i >= 1 && i <= static_cast<int>(values_.size()), "store {}: parameter {} of {} out of range ({})",
              name_, i, values_.size(), Shorten(sql_));
  }
  void Set(int i, std::string value, bool binary) {
    Check(i);
    values_[i - 1] = std::move(value);
    null_[i - 1] = false;
    binary_[i - 1] = binary ? 1 : 0;
  }

  PGconn* conn_;
  const std::string& name_;
  std::string sql_, stmt_name_;
  int busy_ms_, statement_ms_;
  std::vector<std::string> values_;
  std::vector<bool> null_;
  std::vector<int> binary_;
  PGresult* res_ = nullptr;
  bool executed_ = false;
  int row_ = -1;
  std::int64_t changes_ = 0;
};

void ThrowPg(PGconn* conn, const std::string& name, const PGresult* res, const std::string& what, int busy_timeout_ms,
             int statement_timeout_ms) {
  const char* state_field = res ? PQresultErrorField(res, PG_DIAG_SQLSTATE) : nullptr;
  const std::string state = state_field ? state_field : "";
  std::string message = Trimmed(res && PQresultErrorMessage(res)[0] ? PQresultErrorMessage(res) : PQerrorMessage(conn));
  const std::string cls = state.substr(0, 2);
  const bool lost = PQstatus(conn) == CONNECTION_BAD || cls == "08" || state == "57P01" || state == "57P02" ||
                    state == "57P03";
  const bool committing = what.rfind("COMMIT", 0) == 0;
  if (lost) {
    throw DatabaseError(fmt::format(
        "store {}: lost the connection to the server ({}) during {}; {}", name, message, Shorten(what),
        committing ? "whether the transaction was committed is unknown: check the store before redoing the change"
                   : "the unfinished transaction was not committed (the server rolls it back): nothing of it is "
                     "in the store"));
  }
  if (state == "55P03") {
    throw DatabaseError(fmt::format(
        "store {}: {} (lock timeout {} ms: another connection holds a write transaction longer than the busy "
        "timeout) ({})", name, message, busy_timeout_ms, Shorten(what)));
  }
  if (state == "57014") {
    throw DatabaseError(fmt::format("store {}: {} (statement timeout {} ms) ({})", name, message,
                                    statement_timeout_ms, Shorten(what)));
  }
  const std::string text = fmt::format("store {}: {} ({})", name, message, Shorten(what));
  if (cls == "40" || cls == "53" || cls == "57" || cls == "58" || cls == "XX" || state == "25006") {
    throw DatabaseError(text);
  }
  throw Error(text);
}

class PgConnection final : public Connection {
 public:
  PgConnection(std::string name, PGconn* conn, int busy_ms, int statement_ms)
      : Connection(std::move(name)), conn_(conn), busy_ms_(busy_ms), statement_ms_(statement_ms) {}
  ~PgConnection() override {
    ClearCache();
    PQfinish(conn_);
  }
  Dialect dialect() const override { return Dialect::kPostgres; }

  void ExecScript(const std::string& sql) override {
    PGresult* res = PQexec(conn_, sql.c_str());
    const ExecStatusType st = PQresultStatus(res);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
      try {
        ThrowPg(conn_, name(), res, sql, busy_ms_, statement_ms_);
      } catch (...) {
        PQclear(res);
        throw;
      }
    }
    PQclear(res);
  }
  void Begin(bool serialized) override {
    ExecScript("BEGIN");
    if (serialized) ExecScript(kWriterLock);
  }
  void Commit() override { ExecScript("COMMIT"); }
  void Rollback() noexcept override {
    if (PQstatus(conn_) == CONNECTION_OK && PQtransactionStatus(conn_) != PQTRANS_IDLE) {
      PQclear(PQexec(conn_, "ROLLBACK"));
    }
  }
  void RollbackToSavepoint(const std::string& sp) noexcept override {
    if (PQstatus(conn_) != CONNECTION_OK) return;
    PQclear(PQexec(conn_, ("ROLLBACK TO SAVEPOINT " + sp + "; RELEASE SAVEPOINT " + sp).c_str()));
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
    ExecScript(fmt::format(
        "CREATE TABLE IF NOT EXISTS hoi_schema_version (version INTEGER NOT NULL); "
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
    Stmt s(*this, "SELECT tablename FROM pg_tables WHERE schemaname = current_schema() AND "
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
  void BeginSnapshot() override { ExecScript("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"); }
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
    return std::make_unique<PgCursor>(conn_, name(), sql, next_statement_++, busy_ms_, statement_ms_);
  }

 private:
  PGconn* conn_;
  int busy_ms_, statement_ms_;
  int next_statement_ = 0;
};

}  // namespace

std::unique_ptr<Connection> OpenPostgres(const std::string& url, const ConnectOptions& options) {
  const std::string name = RedactUrl(url);
  // Defaults first: what the URL says overrides them.
  const char* keys[] = {"connect_timeout", "application_name", "dbname", nullptr};
  const char* values[] = {"10", "hoikit", url.c_str(), nullptr};
  PGconn* conn = PQconnectdbParams(keys, values, 1);
  if (!conn) HOI_THROW("store {}: cannot connect: out of memory", name);
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string message = Trimmed(PQerrorMessage(conn));
    PQfinish(conn);
    throw DatabaseError(fmt::format("store {}: cannot connect to the server: {}", name, message));
  }
  PQsetNoticeProcessor(conn, [](void*, const char*) {}, nullptr);
  auto connection = std::make_unique<PgConnection>(name, conn, std::max(0, options.busy_timeout_ms),
                                                   std::max(0, options.statement_timeout_ms));
  connection->ExecScript(fmt::format(
      "SET lock_timeout = {}; SET statement_timeout = {}; SET client_min_messages = warning; "
      "SET default_transaction_read_only = {}",
      std::max(1, options.busy_timeout_ms), std::max(0, options.statement_timeout_ms),
      options.readonly ? "on" : "off"));
  return connection;
}

}  // namespace hoi::store::internal
