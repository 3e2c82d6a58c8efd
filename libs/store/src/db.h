#pragma once
// The store's database connection, neutral to the backend (internal). The store speaks one
// SQL to both backends: `?` placeholders, `INSERT … ON CONFLICT … DO UPDATE/NOTHING`,
// `INSERT … RETURNING id`, `SAVEPOINT`/`RELEASE SAVEPOINT`/`ROLLBACK TO SAVEPOINT`, TRUE,
// coalesce/count/max/substr — all of which SQLite (>= 3.35) and PostgreSQL both understand.
// What differs between the dialects (opening, write locking, the schema version, the table
// catalogue, integrity checks, the migrations' column types, placeholders, errors) lives in
// one place per backend: db_sqlite.cc and db_postgres.cc.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "hoi/core/error.h"

namespace hoi::store::internal {

// A failure of the database itself (busy, locked, timed out, I/O, corrupt, full, read-only,
// connection lost): a hoi::Error that import tells apart from a problem of one sample's input,
// which it reports and goes on.
class DatabaseError : public Error {
 public:
  using Error::Error;
};

enum class Dialect { kSqlite, kPostgres };
enum class ValueType { kNull, kInteger, kReal, kText, kBlob };

// One prepared statement of a backend.
class Cursor {
 public:
  virtual ~Cursor() = default;
  virtual void BindInt(int index, std::int64_t value) = 0;  // 1-based, as the `?` are numbered
  virtual void BindDouble(int index, double value) = 0;
  virtual void BindText(int index, std::string_view value) = 0;
  virtual void BindBlob(int index, const std::uint8_t* data, std::size_t size) = 0;
  virtual void BindNull(int index) = 0;
  // Executes on the first call; true while a row is available. Throws on error.
  virtual bool Step() = 0;
  virtual void Reset() = 0;  // back to before the first Step, bindings cleared
  virtual int ColumnCount() const = 0;
  virtual std::string ColumnName(int col) const = 0;
  virtual ValueType Type(int col) const = 0;  // of the current row's value
  virtual std::int64_t Int(int col) const = 0;
  virtual double Double(int col) const = 0;
  virtual std::string Text(int col) const = 0;  // "" for NULL; a blob's bytes as they are
  virtual std::vector<std::uint8_t> Blob(int col) const = 0;
  // Rows changed by the statement's last execution (INSERT/UPDATE/DELETE).
  virtual std::int64_t Changes() const = 0;
};

struct ConnectOptions {
  bool create = false;
  bool readonly = false;
  int busy_timeout_ms = 5000;    // how long a write waits for another writer's lock
  int statement_timeout_ms = 0;  // PostgreSQL: a statement running longer fails; 0: no limit
  // PostgreSQL: the longest wait for the server's answer to one statement (a server silent
  // longer is stalled or unreachable: the operation fails and the connection is closed); -1: the
  // statement timeout + 2 s, or 5 min without a statement timeout; 0: no limit.
  int reply_timeout_ms = -1;
  // PostgreSQL: the longest wait for a connection; -1: 10 s, or the statement timeout when that
  // is shorter (at least 2 s, libpq's least).
  int connect_timeout_s = -1;
};

class Connection {
 public:
  virtual ~Connection() = default;
  virtual Dialect dialect() const = 0;
  // What messages name: the file path, or the URL without its password.
  const std::string& name() const { return name_; }

  // A statement for `sql` (with `?` placeholders): a cached one when free, else a new one;
  // Return() hands it back to the cache (reset) for the next user of the same text.
  std::unique_ptr<Cursor> Prepare(const std::string& sql);
  void Return(const std::string& sql, std::unique_ptr<Cursor> cursor) noexcept;
  // Statements without parameters or results, several separated by ';'.
  virtual void ExecScript(const std::string& sql) = 0;

  // A write transaction. serialized: writers of the store run one at a time (SQLite: BEGIN
  // IMMEDIATE; PostgreSQL: BEGIN and a transaction-level advisory lock, waiting at most the
  // busy timeout) — what every read-modify-write of the store relies on. Not serialized
  // (PostgreSQL only; SQLite always serializes): the transaction takes row locks itself
  // (lease claims: SELECT … FOR UPDATE SKIP LOCKED) and runs beside other writers.
  virtual void Begin(bool serialized) = 0;
  virtual void Commit() = 0;
  virtual void Rollback() noexcept = 0;  // best effort; never throws
  void Savepoint(const std::string& name) { ExecScript("SAVEPOINT " + name); }
  void ReleaseSavepoint(const std::string& name) { ExecScript("RELEASE SAVEPOINT " + name); }
  virtual void RollbackToSavepoint(const std::string& name) noexcept = 0;

  // The schema version (SQLite: PRAGMA user_version; PostgreSQL: table hoi_schema_version).
  virtual int SchemaVersion() = 0;
  virtual void SetSchemaVersion(int version) = 0;  // inside the migrating transaction
  // The migration text for this dialect (schemas/README.md): SQLite runs the file as it is.
  virtual std::string TranslateMigration(const std::string& sql) const = 0;
  // The store's tables (not the backend's own bookkeeping), sorted; primary-key columns in
  // key order (empty when the table has none).
  virtual std::vector<std::string> Tables() = 0;
  virtual std::vector<std::string> PrimaryKey(const std::string& table) = 0;
  // The foreign keys of `table`: (column, referenced table), one per single-column key.
  virtual std::vector<std::pair<std::string, std::string>> ForeignKeys(const std::string& table) = 0;
  // The tables `table` refers to by foreign keys (without itself), sorted.
  std::vector<std::string> ReferencedTables(const std::string& table);
  // The null-safe equality operator: SQLite " IS ", PostgreSQL " IS NOT DISTINCT FROM ".
  virtual const char* NullSafeEquals() const = 0;
  // A read-only transaction that sees one snapshot of the store until Rollback() (a copy of
  // a store in use is consistent).
  virtual void BeginSnapshot() = 0;
  // Problems of the database itself, one line each; empty when sound.
  virtual std::vector<std::string> CheckIntegrity() = 0;
  // SQLite: per-row foreign-key checks off/on outside a transaction (a bulk insert whose
  // references were checked first). PostgreSQL keeps its checks: a no-op.
  virtual void SetForeignKeyChecks(bool on) = 0;
  // Appended to a SELECT over samples `s` that picks a sample to claim: PostgreSQL
  // " FOR NO KEY UPDATE OF s SKIP LOCKED" (claimers skip each other's candidates); SQLite "".
  virtual const char* ClaimLockClause() const = 0;
  // After rows with explicit ids were inserted into `table` (copy, merge): the next generated
  // id follows the largest one (PostgreSQL identity sequences; SQLite does this itself).
  virtual void AfterExplicitIds(const std::string& table) = 0;
  // After the store was recognised as one: SQLite turns foreign keys on and, when writable,
  // WAL mode (synchronous NORMAL); PostgreSQL has nothing to do.
  virtual void Configure(bool writable) = 0;
  // The SQLite handle (tests reach into the file with it); nullptr for other backends.
  virtual void* sqlite_handle() const { return nullptr; }

 protected:
  explicit Connection(std::string name) : name_(std::move(name)) {}
  virtual std::unique_ptr<Cursor> NewCursor(const std::string& sql) = 0;
  void ClearCache() { cache_.clear(); }  // derived destructors: before the handle closes

 private:
  std::string name_;
  std::unordered_map<std::string, std::unique_ptr<Cursor>> cache_;
};

// "postgresql://…" or "postgres://…" (a libpq connection URI): a PostgreSQL store; anything
// else is an SQLite file path.
bool IsPostgresUrl(std::string_view location);
// The URL without the password of its user info (what messages may show).
std::string RedactUrl(const std::string& url);

// Opens the backend `location` names. SQLite: the file (created when absent with
// options.create); PostgreSQL: connects (the database must exist; options.create lets an empty
// one become a store). Throws hoi::Error naming the location. A PostgreSQL URL's query
// parameters busy_timeout_ms, statement_timeout_ms and reply_timeout_ms override the options'
// (libpq never sees them); its connect_timeout (seconds) and keepalive parameters override the
// defaults (connect_timeout from the options; keepalives after 30 s idle, every 10 s, 3 lost;
// tcp_user_timeout 30 s). schemas/README.md, "Timeouts of a PostgreSQL store", has the table. A PostgreSQL connection
// whose session was lost or closed (a reply timeout) connects anew at its next statement outside a transaction; within
// one, every statement fails until Rollback().
std::unique_ptr<Connection> OpenSqlite(const std::filesystem::path& path, const ConnectOptions& options);
std::unique_ptr<Connection> OpenPostgres(const std::string& url, const ConnectOptions& options);

// A statement of a connection, with bindings by `?` index (1-based) and typed column reads
// (0-based).
class Stmt {
 public:
  Stmt(Connection& connection, const std::string& sql)
      : connection_(&connection), sql_(sql), cursor_(connection.Prepare(sql)) {}
  ~Stmt() {
    if (cursor_) connection_->Return(sql_, std::move(cursor_));
  }
  Stmt(Stmt&&) noexcept = default;
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Bind(int index, std::int64_t value) {
    cursor_->BindInt(index, value);
    return *this;
  }
  Stmt& Bind(int index, int value) { return Bind(index, static_cast<std::int64_t>(value)); }
  Stmt& Bind(int index, double value) {
    cursor_->BindDouble(index, value);
    return *this;
  }
  Stmt& Bind(int index, const std::string& value) {
    cursor_->BindText(index, value);
    return *this;
  }
  Stmt& Bind(int index, const char* value) {
    cursor_->BindText(index, value);
    return *this;
  }
  Stmt& Bind(int index, const std::vector<std::uint8_t>& blob) {
    cursor_->BindBlob(index, blob.data(), blob.size());
    return *this;
  }
  Stmt& BindNull(int index) {
    cursor_->BindNull(index);
    return *this;
  }
  Stmt& BindOptional(int index, const std::optional<std::int64_t>& value) {
    return value ? Bind(index, *value) : BindNull(index);
  }
  // Binds NULL for an empty string.
  Stmt& BindTextOrNull(int index, const std::string& value) {
    return value.empty() ? BindNull(index) : Bind(index, value);
  }

  bool Step() { return cursor_->Step(); }  // true when a row is available
  void Run() {
    while (Step()) {
    }
  }  // to completion (statements without results)
  void Reset() { cursor_->Reset(); }
  std::int64_t Changes() const { return cursor_->Changes(); }

  bool IsNull(int col) const { return cursor_->Type(col) == ValueType::kNull; }
  std::int64_t Int(int col) const { return cursor_->Int(col); }
  double Double(int col) const { return cursor_->Double(col); }
  std::string Text(int col) const { return cursor_->Text(col); }
  std::vector<std::uint8_t> Blob(int col) const { return cursor_->Blob(col); }
  int ColumnCount() const { return cursor_->ColumnCount(); }
  ValueType Type(int col) const { return cursor_->Type(col); }
  std::string ColumnName(int col) const { return cursor_->ColumnName(col); }

 private:
  Connection* connection_;
  std::string sql_;
  std::unique_ptr<Cursor> cursor_;
};

}  // namespace hoi::store::internal
