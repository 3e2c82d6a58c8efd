#include "hoi/store/store_copy.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <set>

#include "db.h"
#include "hoi/core/error.h"
#include "hoi/core/ids.h"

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
    case ValueType::kNull:
      ins.BindNull(k);
      break;
    case ValueType::kInteger:
      ins.Bind(k, s.Int(col));
      break;
    case ValueType::kReal:
      ins.Bind(k, s.Double(col));
      break;
    case ValueType::kBlob:
      ins.Bind(k, s.Blob(col));
      break;
    case ValueType::kText:
      ins.Bind(k, s.Text(col));
      break;
  }
}

// Reading `src` for writing into `dst` (copy, merge): checks that they are two stores of this
// build's schema version and holds one snapshot of `src` while it lives.
class SourceSnapshot {
 public:
  SourceSnapshot(const AnnotationStore& src, const AnnotationStore& dst, const std::string& what)
      : from_(src.connection()) {
    HOI_CHECK(src.connection().name() != dst.connection().name(), "{}: the source and the destination are one store",
              what);
    HOI_CHECK(src.schema_version() == SchemaVersion() && dst.schema_version() == SchemaVersion(),
              "{}: both stores must be of schema version {} (source {}, destination {}); open each writable once "
              "to migrate it",
              what, SchemaVersion(), src.schema_version(), dst.schema_version());
    from_.BeginSnapshot();
  }
  ~SourceSnapshot() { from_.Rollback(); }
  SourceSnapshot(const SourceSnapshot&) = delete;
  SourceSnapshot& operator=(const SourceSnapshot&) = delete;

 private:
  internal::Connection& from_;
};

}  // namespace

CopyReport CopyStore(const AnnotationStore& src, AnnotationStore& dst) {
  internal::Connection& from = src.connection();
  internal::Connection& to = dst.connection();
  const std::string what = fmt::format("copy {} → {}", from.name(), to.name());
  const SourceSnapshot snapshot(src, dst, what);
  CopyReport report;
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

namespace {

// One value of a row, comparable across backends.
struct Value {
  ValueType type = ValueType::kNull;
  std::int64_t i = 0;
  double d = 0;
  std::string bytes;  // text or blob
  bool operator==(const Value& o) const {
    if (type != o.type) return false;
    switch (type) {
      case ValueType::kNull:
        return true;
      case ValueType::kInteger:
        return i == o.i;
      case ValueType::kReal:
        return d == o.d;
      default:
        return bytes == o.bytes;
    }
  }
  std::string Show() const {
    switch (type) {
      case ValueType::kNull:
        return "NULL";
      case ValueType::kInteger:
        return std::to_string(i);
      case ValueType::kReal:
        return fmt::format("{}", d);
      case ValueType::kBlob:
        return fmt::format("<{} bytes>", bytes.size());
      default:
        return bytes.size() > 60 ? bytes.substr(0, 60) + "…" : bytes;
    }
  }
};

Value Read(const Stmt& s, int col) {
  Value v;
  v.type = s.Type(col);
  switch (v.type) {
    case ValueType::kInteger:
      v.i = s.Int(col);
      break;
    case ValueType::kReal:
      v.d = s.Double(col);
      break;
    case ValueType::kText:
      v.bytes = s.Text(col);
      break;
    case ValueType::kBlob: {
      const auto b = s.Blob(col);
      v.bytes.assign(b.begin(), b.end());
      break;
    }
    default:
      break;
  }
  return v;
}

void Bind(Stmt& s, int k, const Value& v) {
  switch (v.type) {
    case ValueType::kNull:
      s.BindNull(k);
      break;
    case ValueType::kInteger:
      s.Bind(k, v.i);
      break;
    case ValueType::kReal:
      s.Bind(k, v.d);
      break;
    case ValueType::kText:
      s.Bind(k, v.bytes);
      break;
    case ValueType::kBlob:
      s.Bind(k, std::vector<std::uint8_t>(v.bytes.begin(), v.bytes.end()));
      break;
  }
}

// How rows of a table are matched (see MergeStore); empty: by all values but the id and the
// revocation.
const std::map<std::string, std::vector<std::string>>& MergeKeys() {
  static const std::map<std::string, std::vector<std::string>> keys{
      {"samples", {"name"}},
      {"annotators", {"name"}},
      {"runs", {"id"}},
      {"blobs", {"sha256"}},
      {"sample_files", {"path"}},
      {"sample_assets", {"sample_id"}},
      {"mask_versions", {"sample_id", "kind", "version"}},
      {"object_mesh_versions", {"sample_id", "version"}},
      {"hoi_triplets", {"sample_id", "verb", "object"}},
      {"leases", {"sample_id", "task"}},
      {"part_maps", {"fingerprint"}},
      {"metrics", {"run_id", "sample_id", "method", "metric"}},
      {"run_claims", {"run_id", "sample_id"}},
      {"run_heartbeats", {"run_id", "owner_host", "owner_pid"}},
  };
  return keys;
}

bool IsRevocation(const std::string& col) {
  return col == "revoked_at" || col == "revoked_by" || col == "revoke_reason";
}

// Maps ids of rows of `table` (samples, annotators) in one store to the other by name.
class IdMap {
 public:
  IdMap(internal::Connection& from, internal::Connection& to, std::string table)
      : from_(from), to_(to), table_(std::move(table)) {}
  // The destination id of source row `id`; nullopt when the destination has no such name.
  std::optional<std::int64_t> Get(std::int64_t id) {
    if (auto it = map_.find(id); it != map_.end()) return it->second;
    Stmt n(from_, "SELECT name FROM " + table_ + " WHERE id = ?");
    n.Bind(1, id);
    if (!n.Step()) return std::nullopt;
    Stmt d(to_, "SELECT id FROM " + table_ + " WHERE name = ?");
    d.Bind(1, n.Text(0));
    if (!d.Step()) return std::nullopt;
    return map_[id] = d.Int(0);
  }
  std::string Name(std::int64_t id) {
    Stmt n(from_, "SELECT name FROM " + table_ + " WHERE id = ?");
    n.Bind(1, id);
    return n.Step() ? n.Text(0) : std::to_string(id);
  }

 private:
  internal::Connection& from_;
  internal::Connection& to_;
  std::string table_;
  std::map<std::int64_t, std::int64_t> map_;
};

// The tables whose record ids a review's result_ref names (team.h ResultRef), by label.
const std::map<std::string, std::string>& ResultRefTables() {
  static const std::map<std::string, std::string> tables{{"pose", "object_poses"},      {"flag", "cannot_annotate"},
                                                         {"human", "decisions"},        {"object", "decisions"},
                                                         {"contacts", "contact_parts"}, {"mask", "mask_versions"}};
  return tables;
}

// `ref` ("pose:12" or "human:3,object:4,…") with each record id mapped to the destination's
// by `ids` (table → source id → destination id); the first unmapped record as `missing`.
std::string TranslateResultRef(const std::string& ref,
                               const std::map<std::string, std::map<std::int64_t, std::int64_t>>& ids,
                               std::string& missing) {
  std::string out;
  std::size_t start = 0;
  while (start <= ref.size()) {
    const std::size_t end = std::min(ref.find(',', start), ref.size());
    const std::string part = ref.substr(start, end - start);
    const std::size_t colon = part.find(':');
    const auto table =
        colon == std::string::npos ? ResultRefTables().end() : ResultRefTables().find(part.substr(0, colon));
    std::int64_t id = -1;
    if (table != ResultRefTables().end()) {
      try {
        std::size_t used = 0;
        id = std::stoll(part.substr(colon + 1), &used);
        if (used != part.size() - colon - 1) id = -1;
      } catch (const std::exception&) {
        id = -1;
      }
    }
    if (id < 0) {
      missing = fmt::format("result_ref '{}' has an entry '{}' that names no record", ref, part);
      return ref;
    }
    const auto by_table = ids.find(table->second);
    if (by_table == ids.end() || by_table->second.count(id) == 0) {
      missing = fmt::format("result_ref {} is not in the destination (the reviewed record was not merged)", part);
      return ref;
    }
    out += fmt::format("{}{}:{}", out.empty() ? "" : ",", part.substr(0, colon), by_table->second.at(id));
    start = end + 1;
  }
  return out;
}

}  // namespace

MergeReport MergeStore(AnnotationStore& dst, const AnnotationStore& src) {
  internal::Connection& from = src.connection();
  internal::Connection& to = dst.connection();
  const std::string what = fmt::format("merge {} into {}", from.name(), to.name());
  const SourceSnapshot snapshot(src, dst, what);
  MergeReport report;
  const std::vector<std::string> dst_tables = to.Tables();
  dst.WriteTransaction([&] {
    std::map<std::string, IdMap> ids;
    ids.emplace("samples", IdMap(from, to, "samples"));
    ids.emplace("annotators", IdMap(from, to, "annotators"));
    // Source → destination ids of the records a review's result_ref names, for every such row
    // merged or already there; reviews go last so that all of them are known.
    std::map<std::string, std::map<std::int64_t, std::int64_t>> record_ids;
    std::vector<std::string> tables = TablesInKeyOrder(from);
    if (auto r = std::find(tables.begin(), tables.end(), "reviews"); r != tables.end()) {
      std::rotate(r, r + 1, tables.end());
    }
    for (const auto& t : tables) {
      if (t == "meta" || t == "queue_scores" || t == "import_stat_signatures") continue;
      HOI_CHECK(std::find(dst_tables.begin(), dst_tables.end(), t) != dst_tables.end(),
                "{}: the destination has no table {}", what, t);
      std::map<std::string, std::string> fk;  // column → samples/annotators
      for (const auto& [col, ref] : from.ForeignKeys(t)) {
        if (ids.count(ref)) fk[col] = ref;
      }
      const auto key_it = MergeKeys().find(t);
      Stmt s(from, "SELECT * FROM " + Quoted(t) + OrderBy(from, t));
      std::vector<std::string> cols;
      int id_col = -1;
      std::int64_t added = 0;
      bool names_records = false;
      for (const auto& [label, table] : ResultRefTables()) names_records = names_records || table == t;
      while (s.Step()) {
        if (cols.empty()) {
          for (int c = 0; c < s.ColumnCount(); ++c) {
            cols.push_back(s.ColumnName(c));
            if (cols.back() == "id" && t != "runs") id_col = c;
          }
        }
        // The row with its references translated to the destination's ids.
        std::vector<Value> row;
        std::string missing;
        for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
          Value v = Read(s, c);
          if (auto f = fk.find(cols[c]); f != fk.end() && v.type == ValueType::kInteger) {
            const auto mapped = ids.at(f->second).Get(v.i);
            if (!mapped)
              missing = fmt::format("{} {} is not in the destination", f->second, ids.at(f->second).Name(v.i));
            v.i = mapped.value_or(0);
          }
          if (t == "reviews" && cols[c] == "result_ref" && v.type == ValueType::kText && missing.empty()) {
            v.bytes = TranslateResultRef(v.bytes, record_ids, missing);
          }
          row.push_back(std::move(v));
        }
        const auto same_record = [&](std::int64_t dst_id) {
          if (names_records && id_col >= 0) record_ids[t][row[id_col].i] = dst_id;
        };
        std::vector<int> key;
        if (key_it != MergeKeys().end()) {
          for (const auto& k : key_it->second) {
            key.push_back(static_cast<int>(std::find(cols.begin(), cols.end(), k) - cols.begin()));
          }
        } else {
          for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
            if (c != id_col && !IsRevocation(cols[c])) key.push_back(c);
          }
        }
        std::string key_text;
        for (int c : key) {
          key_text += (key_text.empty() ? "" : " ") + cols[c] + "=" +
                      (fk.count(cols[c]) ? ids.at(fk.at(cols[c])).Name(Read(s, c).i) : row[c].Show());
        }
        if (!missing.empty()) {
          report.conflicts.push_back({t, key_text, missing});
          continue;
        }
        // The destination's row of the same key.
        std::string sql = "SELECT ";
        for (std::size_t c = 0; c < cols.size(); ++c) sql += (c ? ", " : "") + Quoted(cols[c]);
        sql += " FROM " + Quoted(t) + " WHERE TRUE";
        for (int c : key) sql += " AND " + Quoted(cols[c]) + to.NullSafeEquals() + "?";
        Stmt d(to, sql + " LIMIT 1");
        for (std::size_t k = 0; k < key.size(); ++k) Bind(d, static_cast<int>(k + 1), row[key[k]]);
        if (d.Step()) {
          if (t == "blobs" || t == "run_heartbeats") {
            // A blob is its SHA-256's content however it is packed (schema 11 packs meshes);
            // a heartbeat only says a process lived: the destination's is kept.
            ++report.unchanged;
            continue;
          }
          if (t == "annotators") {
            // One person by name: first seen in two stores is no conflict; the earlier time is kept.
            const int created = static_cast<int>(std::find(cols.begin(), cols.end(), "created_at") - cols.begin());
            if (created < static_cast<int>(cols.size()) && row[created].type == ValueType::kText &&
                Read(d, created).type == ValueType::kText && row[created].bytes < Read(d, created).bytes) {
              Stmt u(to, "UPDATE annotators SET created_at = ? WHERE id = ?");
              u.Bind(1, row[created].bytes).Bind(2, Read(d, id_col).i);
              u.Run();
            }
            ++report.unchanged;
            continue;
          }
          std::string differs;
          bool only_revocation = true;
          for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
            if (c == id_col) continue;
            const Value mine = Read(d, c);
            if (mine == row[c]) continue;
            if (!IsRevocation(cols[c])) only_revocation = false;
            differs += fmt::format("{}{}: {} here, {} in the source", differs.empty() ? "" : "; ", cols[c], mine.Show(),
                                   row[c].Show());
          }
          if (differs.empty()) {
            if (id_col >= 0) same_record(d.Int(id_col));
            ++report.unchanged;
            continue;
          }
          const int revoked_at = static_cast<int>(std::find(cols.begin(), cols.end(), "revoked_at") - cols.begin());
          if (only_revocation && revoked_at < static_cast<int>(cols.size()) &&
              Read(d, revoked_at).type != ValueType::kNull && row[revoked_at].type == ValueType::kNull) {
            if (id_col >= 0) same_record(d.Int(id_col));
            ++report.unchanged;  // revoked here since: a revocation is never taken back
            continue;
          }
          if (only_revocation && id_col >= 0 && revoked_at < static_cast<int>(cols.size()) &&
              Read(d, revoked_at).type == ValueType::kNull && row[revoked_at].type != ValueType::kNull) {
            std::string set;
            std::vector<int> set_cols;
            for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
              if (IsRevocation(cols[c])) {
                set += (set.empty() ? "" : ", ") + Quoted(cols[c]) + " = ?";
                set_cols.push_back(c);
              }
            }
            Stmt u(to, "UPDATE " + Quoted(t) + " SET " + set + " WHERE id = ?");
            int k = 1;
            for (int c : set_cols) Bind(u, k++, row[c]);
            u.Bind(k, d.Int(id_col));
            u.Run();
            same_record(d.Int(id_col));
            ++report.revoked;
            continue;
          }
          report.conflicts.push_back({t, key_text, differs});
          continue;
        }
        std::string names, marks;
        std::vector<int> insert_cols;
        for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
          if (c == id_col) continue;
          names += (names.empty() ? "" : ", ") + Quoted(cols[c]);
          marks += marks.empty() ? "?" : ", ?";
          insert_cols.push_back(c);
        }
        const bool returning = names_records && id_col >= 0;
        Stmt ins(to, "INSERT INTO " + Quoted(t) + " (" + names + ") VALUES (" + marks + ")" +
                         (returning ? " RETURNING id" : ""));
        int k = 1;
        for (int c : insert_cols) Bind(ins, k++, row[c]);
        if (returning) {
          HOI_CHECK(ins.Step(), "{}: inserting into {} returned no id", what, t);
          same_record(ins.Int(0));
        }
        ins.Run();
        ++added;
      }
      if (added) report.added[t] = added;
    }
    if (!report.added.empty() || report.revoked) {
      Stmt audit(to,
                 "INSERT INTO audit_log(time, actor, action, sample_id, details_json) VALUES (?, ?, "
                 "'merge_store', NULL, ?)");
      audit.Bind(1, NowIso8601()).Bind(2, "hoi-store merge");
      audit.Bind(3, nlohmann::json{{"source", from.name()},
                                   {"added", report.added},
                                   {"revoked", report.revoked},
                                   {"conflicts", report.conflicts.size()}}
                        .dump());
      audit.Run();
    }
  });
  return report;
}

}  // namespace hoi::store
