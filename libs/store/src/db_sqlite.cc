// The SQLite backend of the store's connection (db.h): everything SQLite-specific the store
// needs, in one place.

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <map>
#include <set>

#include "db.h"

namespace hoi::store::internal {
namespace {

// Throws "store <file>: <sqlite message> (<what>)": a DatabaseError for busy, locked, I/O,
// corrupt, full, read-only, permission and out-of-memory failures; a plain hoi::Error otherwise.
[[noreturn]] void ThrowSqlite(sqlite3* db, const std::string& store_path, int rc, const std::string& what) {
  std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) {
    if (message.find("database is locked") == std::string::npos) message += " (database is locked)";
    message += "; another connection holds a write transaction longer than the busy timeout";
  }
  const std::string text = fmt::format("store {}: {} ({})", store_path, message, what);
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_IOERR:
    case SQLITE_CORRUPT:
    case SQLITE_FULL:
    case SQLITE_READONLY:
    case SQLITE_CANTOPEN:
    case SQLITE_NOTADB:
    case SQLITE_NOMEM:
    case SQLITE_PERM:
      throw DatabaseError(text);
    default:
      throw Error(text);  // e.g. a constraint a record of bad input breaks
  }
}

std::string Shorten(const std::string& sql) { return sql.size() > 80 ? sql.substr(0, 80) + "…" : sql; }

class SqliteCursor final : public Cursor {
 public:
  SqliteCursor(sqlite3* db, const std::string& name, const std::string& sql) : db_(db), name_(name), sql_(sql) {
    const int rc = sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &stmt_, nullptr);
    if (rc != SQLITE_OK) {
      sqlite3_finalize(stmt_);
      ThrowSqlite(db_, name_, rc, "prepare: " + sql_);
    }
  }
  ~SqliteCursor() override { sqlite3_finalize(stmt_); }

  void BindInt(int i, std::int64_t v) override { sqlite3_bind_int64(stmt_, i, v); }
  void BindDouble(int i, double v) override { sqlite3_bind_double(stmt_, i, v); }
  void BindText(int i, std::string_view v) override {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void BindBlob(int i, const std::uint8_t* data, std::size_t size) override {
    sqlite3_bind_blob(stmt_, i, size ? data : reinterpret_cast<const std::uint8_t*>(""), static_cast<int>(size),
                      SQLITE_TRANSIENT);
  }
  void BindNull(int i) override { sqlite3_bind_null(stmt_, i); }
  bool Step() override {
    const int rc = sqlite3_step(stmt_);
    changes_ = sqlite3_changes(db_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    ThrowSqlite(db_, name_, rc, sql_);
  }
  void Reset() override {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  int ColumnCount() const override { return sqlite3_column_count(stmt_); }
  std::string ColumnName(int col) const override { return sqlite3_column_name(stmt_, col); }
  ValueType Type(int col) const override {
    switch (sqlite3_column_type(stmt_, col)) {
      case SQLITE_NULL:
        return ValueType::kNull;
      case SQLITE_INTEGER:
        return ValueType::kInteger;
      case SQLITE_FLOAT:
        return ValueType::kReal;
      case SQLITE_BLOB:
        return ValueType::kBlob;
      default:
        return ValueType::kText;
    }
  }
  std::int64_t Int(int col) const override { return sqlite3_column_int64(stmt_, col); }
  double Double(int col) const override { return sqlite3_column_double(stmt_, col); }
  std::string Text(int col) const override {
    const auto* p = sqlite3_column_text(stmt_, col);
    if (!p) return {};
    return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)));
  }
  std::vector<std::uint8_t> Blob(int col) const override {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    const int n = sqlite3_column_bytes(stmt_, col);
    if (!p || n <= 0) return {};
    return std::vector<std::uint8_t>(p, p + n);
  }
  std::int64_t Changes() const override { return changes_; }

 private:
  sqlite3* db_;
  const std::string& name_;
  std::string sql_;
  sqlite3_stmt* stmt_ = nullptr;
  std::int64_t changes_ = 0;
};

class SqliteConnection final : public Connection {
 public:
  SqliteConnection(std::string name, sqlite3* db) : Connection(std::move(name)), db_(db) {}
  ~SqliteConnection() override {
    ClearCache();
    sqlite3_close_v2(db_);
  }
  Dialect dialect() const override { return Dialect::kSqlite; }

  void ExecScript(const std::string& sql) override {
    char* err = nullptr;
    const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
    if (rc != SQLITE_OK) {
      if (err) sqlite3_free(err);
      ThrowSqlite(db_, name(), rc, Shorten(sql));
    }
  }
  void Begin(bool) override { ExecScript("BEGIN IMMEDIATE"); }
  void Commit() override { ExecScript("COMMIT"); }
  void Rollback() noexcept override {
    if (!sqlite3_get_autocommit(db_)) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void RollbackToSavepoint(const std::string& sp) noexcept override {
    sqlite3_exec(db_, ("ROLLBACK TO SAVEPOINT " + sp + "; RELEASE SAVEPOINT " + sp).c_str(), nullptr, nullptr, nullptr);
  }
  int SchemaVersion() override {
    SqliteCursor s(db_, name(), "PRAGMA user_version");
    s.Step();
    return static_cast<int>(s.Int(0));
  }
  void SetSchemaVersion(int version) override { ExecScript(fmt::format("PRAGMA user_version = {}", version)); }
  std::string TranslateMigration(const std::string& sql) const override { return sql; }
  std::vector<std::string> Tables() override {
    std::vector<std::string> out;
    SqliteCursor s(db_, name(),
                   "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name");
    while (s.Step()) out.push_back(s.Text(0));
    return out;
  }
  std::vector<std::string> PrimaryKey(const std::string& table) override {
    std::map<std::int64_t, std::string> pk;
    SqliteCursor s(db_, name(), "SELECT name, pk FROM pragma_table_info(?)");
    s.BindText(1, table);
    while (s.Step()) {
      if (s.Int(1) > 0) pk[s.Int(1)] = s.Text(0);
    }
    std::vector<std::string> out;
    for (auto& [k, col] : pk) out.push_back(col);
    return out;
  }
  std::vector<std::pair<std::string, std::string>> ForeignKeys(const std::string& table) override {
    std::vector<std::pair<std::string, std::string>> out;
    SqliteCursor s(db_, name(), "SELECT \"from\", \"table\" FROM pragma_foreign_key_list(?)");
    s.BindText(1, table);
    while (s.Step()) out.emplace_back(s.Text(0), s.Text(1));
    return out;
  }
  const char* NullSafeEquals() const override { return " IS "; }
  void BeginSnapshot() override { ExecScript("BEGIN DEFERRED"); }
  std::vector<std::string> CheckIntegrity() override {
    std::vector<std::string> out;
    {
      SqliteCursor s(db_, name(), "PRAGMA integrity_check");
      while (s.Step()) {
        if (s.Text(0) != "ok") out.push_back("integrity_check: " + s.Text(0));
      }
    }
    SqliteCursor s(db_, name(), "PRAGMA foreign_key_check");
    while (s.Step()) {
      out.push_back(fmt::format("foreign_key_check: table {} row {} refers to a missing row of {}", s.Text(0),
                                s.Type(1) == ValueType::kNull ? std::string("?") : std::to_string(s.Int(1)),
                                s.Text(2)));
    }
    return out;
  }
  void SetForeignKeyChecks(bool on) override {
    if (on) {
      sqlite3_exec(db_, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr);
    } else {
      ExecScript("PRAGMA foreign_keys = OFF");
    }
  }
  const char* ClaimLockClause() const override { return ""; }
  void AfterExplicitIds(const std::string&) override {}
  void Configure(bool writable) override {
    ExecScript("PRAGMA foreign_keys = ON");
    if (!writable) return;
    {
      SqliteCursor s(db_, name(), "PRAGMA journal_mode = WAL");
      s.Step();
    }
    ExecScript("PRAGMA synchronous = NORMAL");
  }
  void* sqlite_handle() const override { return db_; }

 protected:
  std::unique_ptr<Cursor> NewCursor(const std::string& sql) override {
    return std::make_unique<SqliteCursor>(db_, name(), sql);
  }

 private:
  sqlite3* db_;
};

}  // namespace

std::unique_ptr<Connection> OpenSqlite(const std::filesystem::path& path, const ConnectOptions& options) {
  const std::string p = path.string();
  sqlite3* db = nullptr;
  int flags = options.readonly ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  flags |= SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(p.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    if (db) sqlite3_close_v2(db);
    HOI_THROW("store {}: cannot open: {}", p, msg);
  }
  sqlite3_busy_timeout(db, std::max(0, options.busy_timeout_ms));
  sqlite3_extended_result_codes(db, 0);
  return std::make_unique<SqliteConnection>(p, db);
}

}  // namespace hoi::store::internal
