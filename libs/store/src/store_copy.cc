#include "hoi/store/store_copy.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <set>

#include "db.h"
#include "hoi/core/error.h"

namespace hoi::store {
namespace {

using internal::Stmt;
using internal::ValueType;

// Tables of `c` in an order where every table comes after the tables it refers to.
std::vector<std::string> TablesInKeyOrder(internal::Connection& c) {
  const std::vector<std::string> tables = c.Tables();
  std::vector<std::string> out;
  std::set<std::string> placed;
  std::map<std::string, std::vector<std::string>> refs;
  for (const auto& t : tables) refs[t] = c.ReferencedTables(t);
  while (out.size() < tables.size()) {
    bool progress = false;
    for (const auto& t : tables) {
      if (placed.count(t)) continue;
      const auto& r = refs[t];
      if (std::all_of(r.begin(), r.end(), [&](const std::string& x) { return placed.count(x) || !refs.count(x); })) {
        out.push_back(t);
        placed.insert(t);
        progress = true;
      }
    }
    HOI_CHECK(progress, "store {}: the tables' foreign keys form a cycle", c.name());
  }
  return out;
}

std::string Quoted(const std::string& name) { return "\"" + name + "\""; }

std::string OrderBy(internal::Connection& c, const std::string& table) {
  std::string order;
  for (const auto& col : c.PrimaryKey(table)) order += (order.empty() ? "" : ", ") + Quoted(col);
  return order.empty() ? "" : " ORDER BY " + order;
}

// The copy of one row's value from `s` into parameter `k` of `ins`.
void BindValue(Stmt& ins, int k, const Stmt& s, int col) {
  switch (s.Type(col)) {
    case ValueType::kNull: ins.BindNull(k); break;
    case ValueType::kInteger: ins.Bind(k, s.Int(col)); break;
    case ValueType::kReal: ins.Bind(k, s.Double(col)); break;
    case ValueType::kBlob: ins.Bind(k, s.Blob(col)); break;
    case ValueType::kText: ins.Bind(k, s.Text(col)); break;
  }
}

}  // namespace

CopyReport CopyStore(const AnnotationStore& src, AnnotationStore& dst) {
  internal::Connection& from = src.connection();
  internal::Connection& to = dst.connection();
  const std::string what = fmt::format("copy {} → {}", from.name(), to.name());
  HOI_CHECK(from.name() != to.name(), "{}: a store cannot be copied onto itself", what);
  HOI_CHECK(src.schema_version() == SchemaVersion() && dst.schema_version() == SchemaVersion(),
            "{}: both stores must be of schema version {} (source {}, destination {}); open each writable once "
            "to migrate it", what, SchemaVersion(), src.schema_version(), dst.schema_version());
  CopyReport report;
  from.BeginSnapshot();
  struct EndSnapshot {
    internal::Connection& c;
    ~EndSnapshot() { c.Rollback(); }
  } end_snapshot{from};
  const std::vector<std::string> tables = TablesInKeyOrder(from);
  dst.WriteTransaction([&] {
    // The destination holds nothing but what creating it wrote.
    for (const auto& t : to.Tables()) {
      if (t == "meta") continue;
      Stmt s(to, t == "audit_log" ? "SELECT count(*) FROM audit_log WHERE action <> 'migrate'"
                                  : "SELECT count(*) FROM " + Quoted(t));
      s.Step();
      HOI_CHECK(s.Int(0) == 0, "{}: the destination is not empty ({} rows in {}); copy into a new store", what,
                s.Int(0), t);
    }
    Stmt(to, "DELETE FROM audit_log").Run();
    Stmt(to, "DELETE FROM meta").Run();
    const std::vector<std::string> dst_tables = to.Tables();
    for (const auto& t : tables) {
      HOI_CHECK(std::find(dst_tables.begin(), dst_tables.end(), t) != dst_tables.end(),
                "{}: the destination has no table {}", what, t);
      Stmt s(from, "SELECT * FROM " + Quoted(t) + OrderBy(from, t));
      std::optional<Stmt> ins;
      std::int64_t rows = 0;
      while (s.Step()) {
        if (!ins) {
          std::string cols, marks;
          for (int c = 0; c < s.ColumnCount(); ++c) {
            cols += (c ? ", " : "") + Quoted(s.ColumnName(c));
            marks += c ? ", ?" : "?";
          }
          ins.emplace(to, "INSERT INTO " + Quoted(t) + " (" + cols + ") VALUES (" + marks + ")");
        }
        for (int c = 0; c < s.ColumnCount(); ++c) BindValue(*ins, c + 1, s, c);
        ins->Run();
        ins->Reset();
        ++rows;
      }
      to.AfterExplicitIds(t);
      report.rows[t] = rows;
      report.total += rows;
    }
  });
  return report;
}

}  // namespace hoi::store
