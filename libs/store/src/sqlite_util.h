#pragma once
// Thin RAII helpers over the SQLite C API used by the store (internal).

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "hoi/core/error.h"

namespace hoi::store::internal {

// A failure of the database itself (busy, locked, I/O, corrupt, constraint): a hoi::Error that
// import tells apart from a problem of one sample's input, which it reports and goes on.
class DatabaseError : public Error {
 public:
  using Error::Error;
};

// Throws "<store file>: <sqlite message> (<what>)": a DatabaseError for busy, locked, I/O,
// corrupt, full, read-only, permission and out-of-memory failures; a plain hoi::Error otherwise.
[[noreturn]] void ThrowSqlite(sqlite3* db, const std::string& store_path, int rc, const std::string& what);

// Executes one or more statements without results.
void Exec(sqlite3* db, const std::string& store_path, const std::string& sql);

// Prepared statements of one connection, reused by SQL text (a statement in use is not handed
// out twice; a second user gets a fresh one).
struct StmtCache {
  struct Entry {
    sqlite3_stmt* stmt = nullptr;
    bool in_use = false;
  };
  std::unordered_map<std::string, Entry> entries;
  StmtCache() = default;
  StmtCache(const StmtCache&) = delete;
  StmtCache& operator=(const StmtCache&) = delete;
  ~StmtCache();
};

class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& store_path, const std::string& sql, StmtCache* cache = nullptr);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Bind(int index, std::int64_t value);
  Stmt& Bind(int index, int value) { return Bind(index, static_cast<std::int64_t>(value)); }
  Stmt& Bind(int index, double value);
  Stmt& Bind(int index, const std::string& value);
  Stmt& Bind(int index, const char* value) { return Bind(index, std::string(value)); }
  Stmt& Bind(int index, const std::vector<std::uint8_t>& blob);
  Stmt& BindNull(int index);
  Stmt& BindOptional(int index, const std::optional<std::int64_t>& value);
  // Binds NULL for an empty string.
  Stmt& BindTextOrNull(int index, const std::string& value);

  // Steps once; true when a row is available, false when done. Throws on error.
  bool Step();
  // Steps to completion (for statements without results).
  void Run();
  void Reset();

  bool IsNull(int col) const;
  std::int64_t Int(int col) const;
  double Double(int col) const;
  std::string Text(int col) const;  // "" for NULL
  std::vector<std::uint8_t> Blob(int col) const;
  int ColumnCount() const;
  int ColumnType(int col) const;
  std::string ColumnName(int col) const;

 private:
  sqlite3* db_;
  std::string path_;
  std::string sql_;
  sqlite3_stmt* stmt_ = nullptr;
  StmtCache::Entry* entry_ = nullptr;  // set when borrowed from a cache
};

}  // namespace hoi::store::internal
