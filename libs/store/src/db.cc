#include "db.h"

namespace hoi::store::internal {

std::unique_ptr<Cursor> Connection::Prepare(const std::string& sql) {
  auto it = cache_.find(sql);
  if (it != cache_.end()) {
    std::unique_ptr<Cursor> cursor = std::move(it->second);
    cache_.erase(it);
    return cursor;
  }
  return NewCursor(sql);
}

void Connection::Return(const std::string& sql, std::unique_ptr<Cursor> cursor) noexcept {
  try {
    cursor->Reset();
    if (cache_.size() < 256 && cache_.find(sql) == cache_.end()) cache_.emplace(sql, std::move(cursor));
  } catch (...) {
    // A statement that cannot be reset (a lost connection) is dropped.
  }
}

std::vector<std::string> Connection::ReferencedTables(const std::string& table) {
  std::set<std::string> out;
  for (const auto& [column, referenced] : ForeignKeys(table)) {
    if (referenced != table) out.insert(referenced);
  }
  return {out.begin(), out.end()};
}

bool IsPostgresUrl(std::string_view location) {
  return location.rfind("postgresql://", 0) == 0 || location.rfind("postgres://", 0) == 0;
}

std::string RedactUrl(const std::string& url) {
  const std::size_t scheme = url.find("://");
  if (scheme == std::string::npos) return url;
  const std::size_t start = scheme + 3;
  const std::size_t end = url.find_first_of("/?", start);
  const std::size_t at = url.rfind('@', end == std::string::npos ? std::string::npos : end);
  if (at == std::string::npos || at < start) return url;
  const std::size_t colon = url.find(':', start);
  if (colon == std::string::npos || colon > at) return url;
  return url.substr(0, colon) + url.substr(at);
}

}  // namespace hoi::store::internal
