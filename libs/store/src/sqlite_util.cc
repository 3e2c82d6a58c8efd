#include "sqlite_util.h"

namespace hoi::store::internal {

void ThrowSqlite(sqlite3* db, const std::string& store_path, int rc, const std::string& what) {
  std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) {
    if (message.find("database is locked") == std::string::npos) message += " (database is locked)";
    message += "; another connection holds a write transaction longer than the busy timeout";
  }
  const std::string text = fmt::format("store {}: {} ({})", store_path, message, what);
  switch (rc & 0xff) {
    case SQLITE_BUSY: case SQLITE_LOCKED: case SQLITE_IOERR: case SQLITE_CORRUPT: case SQLITE_FULL:
    case SQLITE_READONLY: case SQLITE_CANTOPEN: case SQLITE_NOTADB: case SQLITE_NOMEM: case SQLITE_PERM:
      throw DatabaseError(text);
    default:
      throw Error(text);  // e.g. a constraint a record of bad input breaks
  }
}

void Exec(sqlite3* db, const std::string& store_path, const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    if (err) sqlite3_free(err);
    ThrowSqlite(db, store_path, rc, sql.size() > 80 ? sql.substr(0, 80) + "…" : sql);
  }
}

StmtCache::~StmtCache() {
  for (auto& [sql, e] : entries) sqlite3_finalize(e.stmt);
}

Stmt::Stmt(sqlite3* db, const std::string& store_path, const std::string& sql, StmtCache* cache)
    : db_(db), path_(store_path), sql_(sql) {
  if (cache) {
    auto it = cache->entries.find(sql);
    if (it != cache->entries.end() && !it->second.in_use) {
      entry_ = &it->second;
      entry_->in_use = true;
      stmt_ = entry_->stmt;
      return;
    }
  }
  const int rc = sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt_);
    ThrowSqlite(db_, path_, rc, "prepare: " + sql_);
  }
  if (cache && cache->entries.size() < 256 && cache->entries.find(sql) == cache->entries.end()) {
    entry_ = &cache->entries[sql];
    entry_->stmt = stmt_;
    entry_->in_use = true;
  }
}

Stmt::~Stmt() {
  if (entry_) {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    entry_->in_use = false;
  } else {
    sqlite3_finalize(stmt_);
  }
}

Stmt& Stmt::Bind(int index, std::int64_t value) {
  sqlite3_bind_int64(stmt_, index, value);
  return *this;
}
Stmt& Stmt::Bind(int index, double value) {
  sqlite3_bind_double(stmt_, index, value);
  return *this;
}
Stmt& Stmt::Bind(int index, const std::string& value) {
  sqlite3_bind_text(stmt_, index, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
  return *this;
}
Stmt& Stmt::Bind(int index, const std::vector<std::uint8_t>& blob) {
  sqlite3_bind_blob(stmt_, index, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
  return *this;
}
Stmt& Stmt::BindNull(int index) {
  sqlite3_bind_null(stmt_, index);
  return *this;
}
Stmt& Stmt::BindOptional(int index, const std::optional<std::int64_t>& value) {
  return value ? Bind(index, *value) : BindNull(index);
}
Stmt& Stmt::BindTextOrNull(int index, const std::string& value) {
  return value.empty() ? BindNull(index) : Bind(index, value);
}

bool Stmt::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  ThrowSqlite(db_, path_, rc, sql_);
}

void Stmt::Run() {
  while (Step()) {
  }
}

void Stmt::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

bool Stmt::IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
std::int64_t Stmt::Int(int col) const { return sqlite3_column_int64(stmt_, col); }
double Stmt::Double(int col) const { return sqlite3_column_double(stmt_, col); }
std::string Stmt::Text(int col) const {
  const auto* p = sqlite3_column_text(stmt_, col);
  if (!p) return {};
  return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)));
}
std::vector<std::uint8_t> Stmt::Blob(int col) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
  const int n = sqlite3_column_bytes(stmt_, col);
  if (!p || n <= 0) return {};
  return std::vector<std::uint8_t>(p, p + n);
}
int Stmt::ColumnCount() const { return sqlite3_column_count(stmt_); }
int Stmt::ColumnType(int col) const { return sqlite3_column_type(stmt_, col); }
std::string Stmt::ColumnName(int col) const { return sqlite3_column_name(stmt_, col); }

}  // namespace hoi::store::internal
