#include "hoi/store/annotation_store.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string_view>
#include <tuple>
#include <unordered_map>

#include "db.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/hash.h"
#include "hoi/core/ids.h"
#include "hoi/core/json.h"
#include "hoi/core/sha256.h"
#include "hoi/image/image.h"
#include "hoi/mesh/obj_pack.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/embedded_migrations.h"
#include "hoi/store/runs.h"
#include "store_internal.h"

namespace hoi::store {

using internal::Stmt;

namespace internal {
// Adds or replaces one metric value (AddMetrics, RestoreMetric).
constexpr const char* kUpsertMetric =
    "INSERT INTO metrics(run_id, sample_id, method, metric, value) VALUES (?,?,?,?,?) "
    "ON CONFLICT (run_id, sample_id, method, metric) DO UPDATE SET value = excluded.value";
// Adds or replaces `rows` metric values in one statement (AddMetrics); no key twice.
std::string UpsertMetricsSql(std::size_t rows) {
  std::string sql = "INSERT INTO metrics(run_id, sample_id, method, metric, value) VALUES ";
  for (std::size_t r = 0; r < rows; ++r) sql += r == 0 ? "(?,?,?,?,?)" : ",(?,?,?,?,?)";
  return sql + " ON CONFLICT (run_id, sample_id, method, metric) DO UPDATE SET value = excluded.value";
}
}  // namespace internal

namespace {

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string IsoFromMs(std::int64_t ms) {
  const std::time_t t = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                     tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000));
}

std::string BoxToJson(const std::optional<std::array<double, 4>>& box) {
  if (!box) return {};
  return nlohmann::json(*box).dump();
}

std::optional<std::array<double, 4>> BoxFromJson(const std::string& text) {
  if (text.empty()) return std::nullopt;
  const auto j = nlohmann::json::parse(text);
  return j.get<std::array<double, 4>>();
}

constexpr const char* kPoseColumns =
    "p.id, p.stage, p.r00, p.r01, p.r02, p.r10, p.r11, p.r12, p.r20, p.r21, p.r22, p.tx, p.ty, p.tz, "
    "p.scale, a.name, p.run_id, p.created_at, p.mesh_version";

ObjectPose PoseFromRow(const Stmt& s) {
  ObjectPose pose;
  pose.id = s.Int(0);
  pose.stage = s.Text(1);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.object_from_canonical.rotation(r, c) = s.Double(2 + 3 * r + c);
  }
  pose.object_from_canonical.translation = {s.Double(11), s.Double(12), s.Double(13)};
  pose.object_from_canonical.scale = s.Double(14);
  pose.author.annotator = s.Text(15);
  pose.author.run_id = s.Text(16);
  pose.created_at = s.Text(17);
  pose.mesh_version = static_cast<int>(s.Int(18));
  return pose;
}

// The id an INSERT … RETURNING id returns.
std::int64_t InsertedId(Stmt& s) {
  HOI_CHECK(s.Step(), "store: an INSERT returned no id");
  const std::int64_t id = s.Int(0);
  s.Run();
  return id;
}

// Runs an INSERT/UPDATE/DELETE; the rows it changed.
std::int64_t Changed(Stmt& s) {
  s.Run();
  return s.Changes();
}

std::vector<int> PartsFromJson(const std::string& text) { return nlohmann::json::parse(text).get<std::vector<int>>(); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Opening and migrations

bool IsPostgresLocation(std::string_view location) { return internal::IsPostgresUrl(location); }

std::string StoreLocationError(const std::string& location) {
  if (internal::IsPostgresUrl(location) || std::filesystem::exists(location)) return {};
  return fmt::format("store {}: no such file (create it with `hoi-store init {}`)", location, location);
}

std::filesystem::path LocalDir(const std::string& location, const std::string& kind) {
  if (!internal::IsPostgresUrl(location)) return location + "." + kind;
  std::string flat = internal::RedactUrl(location);
  for (char& ch : flat) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '-') ch = '_';
  }
  const char* state = std::getenv("XDG_STATE_HOME");
  const char* home = std::getenv("HOME");
  const std::filesystem::path base = state && *state ? std::filesystem::path(state)
                                     : home && *home ? std::filesystem::path(home) / ".local/state"
                                                     : std::filesystem::temp_directory_path();
  return base / "hoikit" / kind / flat;
}

AnnotationStore::AnnotationStore(std::filesystem::path path, std::unique_ptr<internal::Connection> db)
    : db_(std::move(db)), path_(std::move(path)) {}

AnnotationStore::AnnotationStore(AnnotationStore&& other) noexcept
    : db_(std::move(other.db_)),
      path_(std::move(other.path_)),
      location_(std::move(other.location_)),
      options_(other.options_),
      transaction_depth_(std::exchange(other.transaction_depth_, 0)) {}

AnnotationStore& AnnotationStore::operator=(AnnotationStore&& other) noexcept {
  if (this != &other) {
    db_ = std::move(other.db_);
    path_ = std::move(other.path_);
    location_ = std::move(other.location_);
    options_ = other.options_;
    transaction_depth_ = std::exchange(other.transaction_depth_, 0);
  }
  return *this;
}

AnnotationStore::~AnnotationStore() = default;

sqlite3* AnnotationStore::raw_handle() const { return db_ ? static_cast<sqlite3*>(db_->sqlite_handle()) : nullptr; }

internal::Connection& AnnotationStore::connection() const {
  HOI_CHECK(db_ != nullptr, "store: use of a moved-from AnnotationStore");
  return *db_;
}

bool AnnotationStore::is_postgres() const { return connection().dialect() == internal::Dialect::kPostgres; }

AnnotationStore AnnotationStore::Open(const std::filesystem::path& location, const OpenOptions& options) {
  HOI_CHECK(!location.empty(), "store path is empty");
  const bool postgres = internal::IsPostgresUrl(location.string());
  HOI_CHECK(!(options.readonly && options.create), "store {}: cannot create a read-only store",
            postgres ? internal::RedactUrl(location.string()) : location.string());
  internal::ConnectOptions connect;
  connect.create = options.create;
  connect.readonly = options.readonly;
  connect.busy_timeout_ms = options.busy_timeout_ms;
  connect.statement_timeout_ms = options.statement_timeout_ms;
  std::unique_ptr<internal::Connection> db;
  std::filesystem::path shown;
  const char* kind = "an SQLite database";
  const char* empty_kind = "an empty SQLite file";
  if (postgres) {
    db = internal::OpenPostgres(location.string(), connect);
    shown = db->name();
    kind = "a PostgreSQL database";
    empty_kind = "an empty PostgreSQL database";
  } else {
    const bool exists = std::filesystem::exists(location);
    if (!exists && !options.create) {
      HOI_THROW("store {}: no such file (create it with `hoi-store init {}`)", location.string(), location.string());
    }
    if (!exists && location.has_parent_path()) {
      std::error_code ec;
      std::filesystem::create_directories(location.parent_path(), ec);
    }
    db = internal::OpenSqlite(location, connect);
    shown = std::filesystem::absolute(location);
  }
  const std::string p = db->name();
  AnnotationStore store(shown, std::move(db));
  store.location_ = location;
  store.options_ = options;
  store.options_.create = false;
  internal::Connection& c = *store.db_;

  int version = 0;
  std::vector<std::string> tables;
  try {
    version = c.SchemaVersion();
    tables = c.Tables();
  } catch (const Error& e) {
    if (postgres && dynamic_cast<const internal::DatabaseError*>(&e)) throw;  // the server failed, not the store
    HOI_THROW("store {}: not a hoikit store ({} says: {})", p, postgres ? "PostgreSQL" : "SQLite", e.what());
  }
  // A hoikit store has schema version >= 1 and its meta and samples tables; a database without
  // tables becomes one only through `create` (hoi-store init); anything else is refused as it is.
  const bool ours = version >= 1 && std::find(tables.begin(), tables.end(), "meta") != tables.end() &&
                    std::find(tables.begin(), tables.end(), "samples") != tables.end();
  if (!ours) {
    if (!tables.empty()) {
      std::string names;
      for (std::size_t i = 0; i < tables.size() && i < 5; ++i) names += (i ? ", " : "") + tables[i];
      if (tables.size() > 5) names += ", …";
      HOI_THROW(
          "store {}: not a hoikit store ({} of schema version {} with other tables: {}); "
          "left unchanged",
          p, kind, version, names);
    }
    if (!options.create) {
      HOI_THROW("store {}: not a hoikit store ({}); create a store with `hoi-store init {}`", p, empty_kind, p);
    }
  }
  const int known = SchemaVersion();
  if (version > known) {
    HOI_THROW(
        "store {}: schema version {} is newer than this build of hoikit knows ({}); "
        "use a newer hoi-store",
        p, version, known);
  }
  if (options.readonly) {
    c.Configure(false);
    HOI_CHECK(version == known, "store {}: schema version {} needs migrating to {}; open it writable once", p, version,
              known);
    return store;
  }
  c.Configure(true);
  if (version < known) {
    store.WriteTransaction([&] {
      // Re-read inside the write lock: another process may have migrated meanwhile.
      const int current = c.SchemaVersion();
      HOI_CHECK(current <= known, "store {}: schema version {} is newer than this build knows ({})", p, current, known);
      if (current == known) return;
      const std::string now = NowIso8601();
      for (const auto& m : internal::kEmbeddedMigrations) {
        if (m.version <= current) continue;
        try {
          c.ExecScript(c.TranslateMigration(m.sql));
        } catch (const Error& e) {
          HOI_THROW("store {}: migration {} failed: {}", p, m.name, e.what());
        }
        c.SetSchemaVersion(m.version);
      }
      Stmt meta(c, "INSERT INTO meta(key, value) VALUES (?, ?) ON CONFLICT (key) DO UPDATE SET value = excluded.value");
      if (current == 0) {
        meta.Bind(1, "created_at").Bind(2, now).Run();
        meta.Reset();
      }
      meta.Bind(1, "hoikit_version").Bind(2, Version()).Run();
      Stmt audit(c,
                 "INSERT INTO audit_log(time, actor, action, sample_id, details_json) VALUES (?, 'system', "
                 "'migrate', NULL, ?)");
      audit.Bind(1, now).Bind(2, nlohmann::json{{"from", current}, {"to", known}}.dump()).Run();
      if (current < 4 && known >= 4) internal::FillMeshVersionHashes(store);
      if (current < 5 && known >= 5) internal::PullSampleFiles(store);
      if (current < 11 && known >= 11) internal::PullTemplatesAndMaskFiles(store);
    });
  }
  return store;
}

AnnotationStore AnnotationStore::Reopen() const {
  HOI_CHECK(db_ != nullptr, "store: use of a moved-from AnnotationStore");
  return Open(location_, options_);
}

std::vector<std::string> AnnotationStore::CheckDatabase() const { return connection().CheckIntegrity(); }

int AnnotationStore::schema_version() const { return connection().SchemaVersion(); }

// ---------------------------------------------------------------------------------------------
// Internal helpers with access to the connection.

struct StoreAccess {
  const AnnotationStore& store;
  std::string path;
  explicit StoreAccess(const AnnotationStore& s) : store(s), path(s.path_.string()) {}
  internal::Connection& db() const { return store.connection(); }
  Stmt Prepare(const std::string& sql) const { return Stmt(store.connection(), sql); }

  std::int64_t SampleId(const std::string& name) const {
    Stmt s = Prepare("SELECT id FROM samples WHERE name = ?");
    s.Bind(1, name);
    if (!s.Step()) HOI_THROW("store {}: unknown sample '{}'", path, name);
    return s.Int(0);
  }

  void Audit(const std::string& actor, const std::string& action, std::optional<std::int64_t> sample_id,
             const nlohmann::json& details) const {
    Stmt s = Prepare("INSERT INTO audit_log(time, actor, action, sample_id, details_json) VALUES (?, ?, ?, ?, ?)");
    s.Bind(1, NowIso8601()).Bind(2, actor.empty() ? std::string("unknown") : actor).Bind(3, action);
    s.BindOptional(4, sample_id).Bind(5, details.dump());
    s.Run();
  }

  // Blobs (schema 5): whether the store has one; its file's bytes, verified (hoi::Error naming
  // `what` when it is missing, damaged or its SHA-256 differs).
  bool HasBlob(const std::string& sha) const;
  std::string ReadBlob(const std::string& sha, const std::string& what) const;

  std::int64_t AnnotatorIdInTxn(const std::string& name, const std::string& actor) const {
    HOI_CHECK(!name.empty(), "store {}: annotator name is empty", path);
    {
      Stmt s = Prepare("SELECT id FROM annotators WHERE name = ?");
      s.Bind(1, name);
      if (s.Step()) return s.Int(0);
    }
    // ON CONFLICT: a lease claim (not serialized with other writers on PostgreSQL) may add the
    // same name at once; the loser reads the winner's row.
    Stmt ins = Prepare(
        "INSERT INTO annotators(name, created_at) VALUES (?, ?) ON CONFLICT (name) DO NOTHING "
        "RETURNING id");
    ins.Bind(1, name).Bind(2, NowIso8601());
    if (!ins.Step()) {
      Stmt s = Prepare("SELECT id FROM annotators WHERE name = ?");
      s.Bind(1, name);
      HOI_CHECK(s.Step(), "store {}: annotator '{}' vanished while being added", path, name);
      return s.Int(0);
    }
    const std::int64_t id = ins.Int(0);
    ins.Run();
    Audit(actor.empty() ? name : actor, "add_annotator", std::nullopt, {{"name", name}});
    return id;
  }

  // annotator id (or NULL) and run id (or NULL) of an author; at least one must be set.
  std::pair<std::optional<std::int64_t>, std::string> AuthorIds(const Author& author) const {
    HOI_CHECK(!author.annotator.empty() || !author.run_id.empty(),
              "store {}: a change needs an author (annotator or run id)", path);
    std::optional<std::int64_t> annotator;
    if (!author.annotator.empty()) annotator = AnnotatorIdInTxn(author.annotator, author.ToString());
    if (!author.run_id.empty()) {
      Stmt s = Prepare("SELECT 1 FROM runs WHERE id = ?");
      s.Bind(1, author.run_id);
      HOI_CHECK(s.Step(), "store {}: unknown run id '{}'", path, author.run_id);
    }
    return {annotator, author.run_id};
  }

  // The sample's latest object mesh version (1 when none is recorded).
  int LatestMeshVersion(std::int64_t sample_id) const {
    Stmt s = Prepare("SELECT coalesce(max(version), 1) FROM object_mesh_versions WHERE sample_id = ?");
    s.Bind(1, sample_id);
    s.Step();
    return static_cast<int>(s.Int(0));
  }
  // `version` (0: the latest) after checking that the sample has it.
  int CheckedMeshVersion(std::int64_t sample_id, const std::string& sample, int version) const {
    if (version == 0) return LatestMeshVersion(sample_id);
    HOI_CHECK(version >= 1, "store {}: object mesh version {} of sample '{}' is not >= 1", path, version, sample);
    Stmt s = Prepare("SELECT count(*), coalesce(max(version), 0) FROM object_mesh_versions WHERE sample_id = ?");
    s.Bind(1, sample_id);
    s.Step();
    const bool has_rows = s.Int(0) > 0;
    HOI_CHECK(has_rows ? version <= s.Int(1) : version == 1,
              "store {}: sample '{}' has no object mesh version {} (latest: {})", path, sample, version,
              has_rows ? s.Int(1) : 1);
    return version;
  }

  std::pair<int, int> ImageSize(std::int64_t sample_id) const {
    Stmt s = Prepare("SELECT image_width, image_height FROM sample_assets WHERE sample_id = ?");
    s.Bind(1, sample_id);
    if (!s.Step()) return {0, 0};
    return {static_cast<int>(s.Int(0)), static_cast<int>(s.Int(1))};
  }
};

// Writes the blob of `bytes` into `blobs` (SHA-256 `sha`, not there yet; `name`, e.g. a .obj
// path, picks the compact form): the smallest of the bytes, deflated, or deflated OBJ columns.
static void InsertBlob(const StoreAccess& a, const std::string& sha, std::string_view bytes, const std::string& name);

namespace internal {
Stmt Prepare(const AnnotationStore& store, const std::string& sql) { return StoreAccess(store).Prepare(sql); }
std::int64_t SampleIdOf(const AnnotationStore& store, const std::string& name) {
  return StoreAccess(store).SampleId(name);
}
std::int64_t AnnotatorIdOf(const AnnotationStore& store, const std::string& name, const std::string& actor) {
  return StoreAccess(store).AnnotatorIdInTxn(name, actor);
}
void WriteAudit(const AnnotationStore& store, const std::string& actor, const std::string& action,
                std::optional<std::int64_t> sample_id, const nlohmann::json& details) {
  StoreAccess(store).Audit(actor, action, sample_id, details);
}
}  // namespace internal

void AnnotationStore::WriteTransaction(const std::function<void()>& body) { WriteTransaction(body, true); }

void AnnotationStore::WriteTransaction(const std::function<void()>& body, bool serialized) {
  internal::Connection& c = connection();
  if (transaction_depth_ == 0) {
    try {
      c.Begin(serialized);
    } catch (...) {
      c.Rollback();  // a BEGIN whose writer lock timed out
      throw;
    }
    ++transaction_depth_;
    try {
      body();
      c.Commit();
      --transaction_depth_;
    } catch (...) {
      --transaction_depth_;
      c.Rollback();
      throw;
    }
  } else {
    const std::string sp = fmt::format("hoi_sp{}", transaction_depth_);
    c.Savepoint(sp);
    ++transaction_depth_;
    try {
      body();
      c.ReleaseSavepoint(sp);
      --transaction_depth_;
    } catch (...) {
      --transaction_depth_;
      c.RollbackToSavepoint(sp);
      throw;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Meta

std::string AnnotationStore::dataset_root() const {
  StoreAccess a(*this);
  Stmt s = a.Prepare("SELECT value FROM meta WHERE key = 'dataset_root'");
  return s.Step() ? s.Text(0) : std::string();
}

void AnnotationStore::SetDatasetRoot(const std::filesystem::path& root, const std::string& actor) {
  const std::string abs = std::filesystem::absolute(root).lexically_normal().generic_string();
  std::string normalized = abs;
  while (normalized.size() > 1 && normalized.back() == '/') normalized.pop_back();
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::string old = dataset_root();
    if (old == normalized) return;
    a.Prepare(
         "INSERT INTO meta(key, value) VALUES ('dataset_root', ?) ON CONFLICT (key) DO UPDATE SET "
         "value = excluded.value")
        .Bind(1, normalized)
        .Run();
    a.Audit(actor, "set_dataset_root", std::nullopt, {{"from", old}, {"to", normalized}});
  });
}

std::filesystem::path AnnotationStore::Resolve(const std::string& relative) const {
  if (relative.empty()) return {};
  std::filesystem::path rel(relative);
  if (rel.is_absolute()) return rel;
  std::string sha;
  {
    StoreAccess a(*this);
    Stmt s = a.Prepare("SELECT sha256 FROM sample_files WHERE path = ?");
    s.Bind(1, relative);
    if (s.Step()) sha = s.Text(0);
  }
  if (!sha.empty()) {
    // The verified copy in the content-addressed cache (re-verified on every call).
    const std::filesystem::path cached = internal::BlobCacheDir() / sha / rel.filename();
    std::error_code ec;
    if (std::filesystem::is_regular_file(cached, ec) && Sha256Hex(ReadFileToString(cached)) == sha) return cached;
    const std::optional<std::string> bytes = ReadSampleFile(relative);
    WriteFileAtomic(cached, *bytes);
    return cached;
  }
  const std::string root = dataset_root();
  HOI_CHECK(!root.empty(), "store {}: no dataset root set; cannot resolve '{}'", path_.string(), relative);
  return std::filesystem::path(root) / rel;
}

// ---------------------------------------------------------------------------------------------
// Annotators

std::int64_t AnnotationStore::EnsureAnnotator(const std::string& name) {
  std::int64_t id = 0;
  WriteTransaction([&] { id = StoreAccess(*this).AnnotatorIdInTxn(name, name); });
  return id;
}

std::vector<std::string> AnnotationStore::Annotators() const {
  Stmt s = StoreAccess(*this).Prepare("SELECT name FROM annotators ORDER BY name");
  std::vector<std::string> out;
  while (s.Step()) out.push_back(s.Text(0));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Samples

Sample AnnotationStore::AddSample(const std::string& category, const std::string& sample_id, const SampleAssets& assets,
                                  const std::string& actor) {
  const std::string p = path_.string();
  HOI_CHECK(!category.empty() && !sample_id.empty(), "store {}: sample needs a category and an id", p);
  HOI_CHECK(category.find('/') == std::string::npos && sample_id.find('/') == std::string::npos,
            "store {}: category '{}' and sample id '{}' must not contain '/'", p, category, sample_id);
  Sample sample;
  sample.name = category + "/" + sample_id;
  sample.category = category;
  sample.sample_id = sample_id;
  sample.created_at = NowIso8601();
  WriteTransaction([&] {
    StoreAccess a(*this);
    {
      Stmt s = a.Prepare("SELECT 1 FROM samples WHERE name = ?");
      s.Bind(1, sample.name);
      HOI_CHECK(!s.Step(), "store {}: sample '{}' already exists", p, sample.name);
    }
    sample.id = InsertedId(
        a.Prepare("INSERT INTO samples(name, category, sample_id, created_at) VALUES (?, ?, ?, ?) RETURNING id")
            .Bind(1, sample.name)
            .Bind(2, category)
            .Bind(3, sample_id)
            .Bind(4, sample.created_at));
    Stmt s = a.Prepare(
        "INSERT INTO sample_assets(sample_id, image, person_mask, object_mask, object_mask_refine, depth, "
        "human_mesh, object_mesh, smplx_parameters_file, image_width, image_height, camera_json, smplx_json, "
        "object_box_json, human_box_json, content_hash) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    s.Bind(1, sample.id).BindTextOrNull(2, assets.image).BindTextOrNull(3, assets.person_mask);
    s.BindTextOrNull(4, assets.object_mask).BindTextOrNull(5, assets.object_mask_refine);
    s.BindTextOrNull(6, assets.depth).BindTextOrNull(7, assets.human_mesh).BindTextOrNull(8, assets.object_mesh);
    s.BindTextOrNull(9, assets.smplx_parameters_file).Bind(10, assets.image_width).Bind(11, assets.image_height);
    s.BindTextOrNull(12, assets.camera.is_null() ? std::string() : assets.camera.dump());
    s.BindTextOrNull(13, assets.smplx_params.is_null() ? std::string() : assets.smplx_params.dump());
    s.BindTextOrNull(14, BoxToJson(assets.object_box)).BindTextOrNull(15, BoxToJson(assets.human_box));
    s.Bind(16, assets.content_hash);
    s.Run();
    a.Audit(actor, "add_sample", sample.id,
            {{"name", sample.name}, {"object_mesh", assets.object_mesh}, {"content_hash", assets.content_hash}});
    if (!assets.object_mesh.empty()) {
      // Version 1 of the object mesh: the imported file.
      std::string hash;
      const std::string root = dataset_root();
      const std::filesystem::path file = std::filesystem::path(assets.object_mesh).is_absolute() || root.empty()
                                             ? std::filesystem::path(assets.object_mesh)
                                             : std::filesystem::path(root) / assets.object_mesh;
      if (std::filesystem::is_regular_file(file)) hash = internal::HashBytes(ReadFileToString(file));
      // No author row: the add_sample audit entry names who imported it.
      a.Prepare(
           "INSERT INTO object_mesh_versions(sample_id, version, source, path, content_hash, source_file, "
           "created_at) VALUES (?, 1, ?, ?, ?, ?, ?)")
          .Bind(1, sample.id)
          .Bind(2, kMeshSourceImport)
          .Bind(3, assets.object_mesh)
          .Bind(4, hash)
          .Bind(5, assets.object_mesh)
          .Bind(6, sample.created_at)
          .Run();
    }
  });
  return sample;
}

std::optional<Sample> AnnotationStore::FindSample(const std::string& name) const {
  Stmt s = StoreAccess(*this).Prepare("SELECT id, name, category, sample_id, created_at FROM samples WHERE name = ?");
  s.Bind(1, name);
  if (!s.Step()) return std::nullopt;
  return Sample{s.Int(0), s.Text(1), s.Text(2), s.Text(3), s.Text(4)};
}

Sample AnnotationStore::GetSample(const std::string& name) const {
  auto s = FindSample(name);
  HOI_CHECK(s.has_value(), "store {}: unknown sample '{}'", path_.string(), name);
  return *s;
}

SampleAssets AnnotationStore::GetAssets(const std::string& name) const {
  StoreAccess a(*this);
  const std::int64_t id = a.SampleId(name);
  Stmt s = a.Prepare(
      "SELECT image, person_mask, object_mask, object_mask_refine, depth, human_mesh, object_mesh, "
      "smplx_parameters_file, image_width, image_height, camera_json, smplx_json, object_box_json, "
      "human_box_json, content_hash FROM sample_assets WHERE sample_id = ?");
  s.Bind(1, id);
  SampleAssets out;
  if (!s.Step()) return out;
  out.image = s.Text(0);
  out.person_mask = s.Text(1);
  out.object_mask = s.Text(2);
  out.object_mask_refine = s.Text(3);
  out.depth = s.Text(4);
  out.human_mesh = s.Text(5);
  out.object_mesh = s.Text(6);
  out.smplx_parameters_file = s.Text(7);
  out.image_width = static_cast<int>(s.Int(8));
  out.image_height = static_cast<int>(s.Int(9));
  if (!s.IsNull(10)) out.camera = nlohmann::json::parse(s.Text(10));
  if (!s.IsNull(11)) out.smplx_params = nlohmann::json::parse(s.Text(11));
  out.object_box = BoxFromJson(s.Text(12));
  out.human_box = BoxFromJson(s.Text(13));
  out.content_hash = s.Text(14);
  return out;
}

namespace {
// SELECT of the samples `s` matching `filter` (without ORDER BY and LIMIT) and the texts its
// `?` take, in order.
std::pair<std::string, std::vector<std::string>> SampleFilterSql(const SampleFilter& filter) {
  std::string sql = "SELECT s.id, s.name, s.category, s.sample_id, s.created_at FROM samples s WHERE TRUE";
  // Latest unrevoked decision of a target for s.
  auto latest = [](const char* target) {
    return fmt::format(
        "(SELECT d.decision FROM decisions d WHERE d.sample_id = s.id AND d.target = '{}' AND "
        "d.revoked_at IS NULL ORDER BY d.id DESC LIMIT 1)",
        target);
  };
  std::vector<std::string> binds;
  if (filter.category) {
    sql += " AND s.category = ?";
    binds.push_back(*filter.category);
  }
  if (!filter.name_prefix.empty()) {
    sql += " AND substr(s.name, 1, ?) = ?";
    binds.push_back(std::to_string(filter.name_prefix.size()));
    binds.push_back(filter.name_prefix);
  }
  if (filter.stage_present) {
    sql += " AND EXISTS (SELECT 1 FROM object_poses p WHERE p.sample_id = s.id AND p.stage = ?)";
    binds.push_back(*filter.stage_present);
  }
  if (filter.stage_absent) {
    sql += " AND NOT EXISTS (SELECT 1 FROM object_poses p WHERE p.sample_id = s.id AND p.stage = ?)";
    binds.push_back(*filter.stage_absent);
  }
  if (filter.decision) {
    const std::string d = ToString(*filter.decision);
    if (filter.decision_target) {
      sql += " AND " + latest(ToString(*filter.decision_target).c_str()) + " = ?";
      binds.push_back(d);
    } else {
      sql += " AND (" + latest("human") + " = ? OR " + latest("object") + " = ?)";
      binds.push_back(d);
      binds.push_back(d);
    }
  }
  if (filter.passed_filtering) sql += " AND " + latest("human") + " = 'pass' AND " + latest("object") + " = 'pass'";
  if (filter.cannot_annotate) {
    sql += std::string(*filter.cannot_annotate ? " AND EXISTS" : " AND NOT EXISTS") +
           " (SELECT 1 FROM cannot_annotate c WHERE c.sample_id = s.id AND c.revoked_at IS NULL)";
  }
  // The sample's latest object mesh version (1 when it has none recorded).
  const std::string latest_mesh =
      "coalesce((SELECT max(v.version) FROM object_mesh_versions v WHERE v.sample_id = s.id), 1)";
  if (filter.stage_absent_for_latest_mesh) {
    sql +=
        " AND NOT EXISTS (SELECT 1 FROM object_poses p WHERE p.sample_id = s.id AND p.stage = ? AND "
        "p.mesh_version = " +
        latest_mesh + ")";
    binds.push_back(*filter.stage_absent_for_latest_mesh);
  }
  if (filter.new_reconstruction) {
    sql += " AND " + latest_mesh + " >= 2 AND " + latest("object") + " IS NULL";
  }
  if (filter.undecided) {
    if (filter.decision_target) {
      sql += " AND " + latest(ToString(*filter.decision_target).c_str()) + " IS NULL";
    } else {
      sql += " AND " + latest("human") + " IS NULL AND " + latest("object") + " IS NULL";
    }
  }
  return {sql, binds};
}
}  // namespace

std::vector<Sample> AnnotationStore::ListSamples(const SampleFilter& filter) const {
  auto [sql, binds] = SampleFilterSql(filter);
  sql += " ORDER BY s.name";
  if (filter.limit >= 0) sql += fmt::format(" LIMIT {}", filter.limit);
  Stmt s = StoreAccess(*this).Prepare(sql);
  for (std::size_t i = 0; i < binds.size(); ++i) s.Bind(static_cast<int>(i + 1), binds[i]);
  std::vector<Sample> out;
  while (s.Step()) out.push_back(Sample{s.Int(0), s.Text(1), s.Text(2), s.Text(3), s.Text(4)});
  return out;
}

std::int64_t AnnotationStore::CountSamples() const {
  Stmt s = StoreAccess(*this).Prepare("SELECT count(*) FROM samples");
  s.Step();
  return s.Int(0);
}

// ---------------------------------------------------------------------------------------------
// Poses

std::int64_t AnnotationStore::AddPose(const std::string& sample, const std::string& stage, const geometry::Sim3& pose,
                                      const Author& author, int mesh_version) {
  const std::string p = path_.string();
  HOI_CHECK(!stage.empty(), "store {}: pose stage is empty (sample '{}')", p, sample);
  HOI_CHECK(pose.IsValid(),
            "store {}: invalid similarity for sample '{}' stage '{}' (non-finite, scale <= 0 "
            "or rotation not orthonormal)",
            p, sample, stage);
  std::int64_t id = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const int version = a.CheckedMeshVersion(sid, sample, mesh_version);
    auto [annotator, run] = a.AuthorIds(author);
    Stmt s = a.Prepare(
        "INSERT INTO object_poses(sample_id, stage, r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz, "
        "scale, annotator_id, run_id, created_at, mesh_version) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?) "
        "RETURNING id");
    s.Bind(1, sid).Bind(2, stage);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) s.Bind(3 + 3 * r + c, pose.rotation(r, c));
    }
    s.Bind(12, pose.translation.x()).Bind(13, pose.translation.y()).Bind(14, pose.translation.z());
    s.Bind(15, pose.scale).BindOptional(16, annotator).BindTextOrNull(17, run).Bind(18, NowIso8601());
    s.Bind(19, version);
    s.Step();
    id = s.Int(0);
    s.Run();
    nlohmann::json details = Sim3ToJson(pose);
    details["stage"] = stage;
    details["pose_id"] = id;
    details["mesh_version"] = version;
    a.Audit(author.ToString(), "add_pose", sid, details);
  });
  return id;
}

std::optional<ObjectPose> AnnotationStore::LatestPose(const std::string& sample, const std::string& stage,
                                                      int mesh_version) const {
  StoreAccess a(*this);
  Stmt s =
      a.Prepare(fmt::format("SELECT {} FROM object_poses p JOIN samples sm ON sm.id = p.sample_id "
                            "LEFT JOIN annotators a ON a.id = p.annotator_id WHERE sm.name = ? AND p.stage = ? "
                            "AND (? = 0 OR p.mesh_version = ?) ORDER BY p.id DESC LIMIT 1",
                            kPoseColumns));
  s.Bind(1, sample).Bind(2, stage).Bind(3, mesh_version).Bind(4, mesh_version);
  if (s.Step()) return PoseFromRow(s);
  a.SampleId(sample);  // throws for an unknown sample
  return std::nullopt;
}

std::vector<ObjectPose> AnnotationStore::PoseHistory(const std::string& sample, const std::string& stage,
                                                     int mesh_version) const {
  StoreAccess a(*this);
  const std::int64_t sid = a.SampleId(sample);
  Stmt s =
      a.Prepare(fmt::format("SELECT {} FROM object_poses p LEFT JOIN annotators a ON a.id = p.annotator_id "
                            "WHERE p.sample_id = ? AND p.stage = ? AND (? = 0 OR p.mesh_version = ?) ORDER BY p.id",
                            kPoseColumns));
  s.Bind(1, sid).Bind(2, stage).Bind(3, mesh_version).Bind(4, mesh_version);
  std::vector<ObjectPose> out;
  while (s.Step()) out.push_back(PoseFromRow(s));
  return out;
}

std::map<std::string, ObjectPose> AnnotationStore::LatestPoses(const std::string& sample) const {
  StoreAccess a(*this);
  const std::int64_t sid = a.SampleId(sample);
  Stmt s =
      a.Prepare(fmt::format("SELECT {} FROM object_poses p LEFT JOIN annotators a ON a.id = p.annotator_id "
                            "WHERE p.sample_id = ? ORDER BY p.id",
                            kPoseColumns));
  s.Bind(1, sid);
  std::map<std::string, ObjectPose> out;
  while (s.Step()) {
    ObjectPose pose = PoseFromRow(s);
    out[pose.stage] = pose;
  }
  return out;
}

std::vector<std::string> AnnotationStore::Stages(const std::string& sample) const {
  StoreAccess a(*this);
  const std::int64_t sid = a.SampleId(sample);
  Stmt s = a.Prepare("SELECT DISTINCT stage FROM object_poses WHERE sample_id = ? ORDER BY stage");
  s.Bind(1, sid);
  std::vector<std::string> out;
  while (s.Step()) out.push_back(s.Text(0));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Object mesh versions

namespace {
constexpr const char* kMeshVersionSelect =
    "SELECT v.id, v.version, v.source, coalesce(v.path, ''), v.content_hash, coalesce(v.source_file, ''), "
    "coalesce(a.name, ''), coalesce(v.run_id, ''), v.created_at FROM object_mesh_versions v "
    "LEFT JOIN annotators a ON a.id = v.annotator_id WHERE v.sample_id = ? ";
ObjectMeshVersion MeshVersionFromRow(const Stmt& s) {
  ObjectMeshVersion v;
  v.id = s.Int(0);
  v.version = static_cast<int>(s.Int(1));
  v.source = s.Text(2);
  v.path = s.Text(3);
  v.content_hash = s.Text(4);
  v.source_file = s.Text(5);
  v.author.annotator = s.Text(6);
  v.author.run_id = s.Text(7);
  v.created_at = s.Text(8);
  return v;
}

// Checks that OBJ text parses into a usable mesh; throws naming `what`.
void CheckObjText(const std::string& obj_text, const std::string& what) {
  const mesh::TriangleMesh m = mesh::ParseObjText(obj_text, what);
  m.Validate(what);
  HOI_CHECK(m.NumVertices() >= 3 && m.NumFaces() >= 1, "{}: mesh has {} vertices and {} faces", what, m.NumVertices(),
            m.NumFaces());
}

void InsertMeshVersion(StoreAccess& a, std::int64_t sid, int version, const ObjectMeshVersion& v,
                       const std::string& obj_text, const std::string& created_at) {
  auto [annotator, run] = a.AuthorIds(v.author);
  Stmt s = a.Prepare(
      "INSERT INTO object_mesh_versions(sample_id, version, source, path, mesh, content_hash, source_file, "
      "annotator_id, run_id, created_at) VALUES (?,?,?,NULL,?,?,?,?,?,?)");
  s.Bind(1, sid).Bind(2, version).Bind(3, v.source);
  s.Bind(4, std::vector<std::uint8_t>(obj_text.begin(), obj_text.end()));
  s.Bind(5, v.content_hash.empty() ? internal::HashBytes(obj_text) : v.content_hash);
  s.BindTextOrNull(6, v.source_file).BindOptional(7, annotator).BindTextOrNull(8, run).Bind(9, created_at);
  s.Run();
}
}  // namespace

int AnnotationStore::AddObjectMeshVersion(const std::string& sample, const std::string& obj_text,
                                          const std::string& source, const std::string& source_file,
                                          const std::string& content_hash, const Author& author) {
  const std::string p = path_.string();
  HOI_CHECK(!source.empty(), "store {}: object mesh version of sample '{}' needs a source", p, sample);
  CheckObjText(obj_text, fmt::format("new object mesh of sample '{}'{}", sample,
                                     source_file.empty() ? "" : " (" + source_file + ")"));
  int version = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    Stmt m = a.Prepare("SELECT coalesce(max(version), 0) FROM object_mesh_versions WHERE sample_id = ?");
    m.Bind(1, sid);
    m.Step();
    version = static_cast<int>(m.Int(0)) + 1;
    ObjectMeshVersion v;
    v.source = source;
    v.source_file = source_file;
    v.content_hash = content_hash;
    v.author = author;
    InsertMeshVersion(a, sid, version, v, obj_text, NowIso8601());
    a.Audit(author.ToString(), "add_object_mesh_version", sid,
            {{"version", version},
             {"source", source},
             {"source_file", source_file},
             {"bytes", obj_text.size()},
             {"content_hash", content_hash.empty() ? internal::HashBytes(obj_text) : content_hash}});
  });
  return version;
}

std::vector<ObjectMeshVersion> AnnotationStore::ObjectMeshVersions(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kMeshVersionSelect) + "ORDER BY v.version");
  s.Bind(1, a.SampleId(sample));
  std::vector<ObjectMeshVersion> out;
  while (s.Step()) out.push_back(MeshVersionFromRow(s));
  return out;
}

std::optional<ObjectMeshVersion> AnnotationStore::LatestObjectMeshVersion(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kMeshVersionSelect) + "ORDER BY v.version DESC LIMIT 1");
  s.Bind(1, a.SampleId(sample));
  if (!s.Step()) return std::nullopt;
  return MeshVersionFromRow(s);
}

std::string AnnotationStore::ObjectMeshText(const std::string& sample, int version) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare("SELECT mesh FROM object_mesh_versions WHERE sample_id = ? AND version = ?");
  s.Bind(1, a.SampleId(sample)).Bind(2, version);
  HOI_CHECK(s.Step(), "store {}: sample '{}' has no object mesh version {}", path_.string(), sample, version);
  const std::vector<std::uint8_t> bytes = s.Blob(0);
  return std::string(bytes.begin(), bytes.end());
}

// ---------------------------------------------------------------------------------------------
// Decisions and templates

namespace {
// Revokes the newest unrevoked row of `table` for the sample (and `where`, bound from
// `binds` after the sample id); returns its id, or 0 when there is none — or when `expected`
// is nonzero and the row's `expected_column` differs (the caller's row is no longer the latest).
std::int64_t RevokeLatestRow(StoreAccess& a, const std::string& table, std::int64_t sid, const std::string& where,
                             const std::vector<std::string>& binds, std::int64_t annotator_id,
                             const char* expected_column = "id", std::int64_t expected = 0) {
  Stmt s = a.Prepare(
      fmt::format("SELECT id, {} FROM {} WHERE sample_id = ? AND revoked_at IS NULL{} ORDER BY id DESC LIMIT 1",
                  expected_column, table, where));
  s.Bind(1, sid);
  for (std::size_t i = 0; i < binds.size(); ++i) s.Bind(static_cast<int>(i + 2), binds[i]);
  if (!s.Step()) return 0;
  if (expected != 0 && s.Int(1) != expected) return 0;
  const std::int64_t id = s.Int(0);
  a.Prepare(fmt::format("UPDATE {} SET revoked_at = ?, revoked_by = ? WHERE id = ?", table))
      .Bind(1, NowIso8601())
      .Bind(2, annotator_id)
      .Bind(3, id)
      .Run();
  return id;
}
}  // namespace

std::int64_t AnnotationStore::SetDecision(const std::string& sample, DecisionTarget target, Decision decision,
                                          const std::string& annotator) {
  std::int64_t id = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    id = InsertedId(a.Prepare("INSERT INTO decisions(sample_id, target, decision, annotator_id, created_at) VALUES "
                              "(?,?,?,?,?) RETURNING id")
                        .Bind(1, sid)
                        .Bind(2, ToString(target))
                        .Bind(3, ToString(decision))
                        .Bind(4, aid)
                        .Bind(5, NowIso8601()));
    a.Audit(annotator, "set_decision", sid,
            {{"target", ToString(target)}, {"decision", ToString(decision)}, {"decision_id", id}});
  });
  return id;
}

namespace {
DecisionRecord DecisionFromRow(const Stmt& s) {
  DecisionRecord d;
  d.id = s.Int(0);
  d.target = ParseDecisionTarget(s.Text(1));
  d.decision = ParseDecision(s.Text(2));
  d.annotator = s.Text(3);
  d.created_at = s.Text(4);
  return d;
}
constexpr const char* kDecisionSelect =
    "SELECT d.id, d.target, d.decision, a.name, d.created_at FROM decisions d JOIN annotators a ON "
    "a.id = d.annotator_id WHERE d.sample_id = ? AND d.target = ? AND d.revoked_at IS NULL ";
// The same columns and then the revocation's (5: revoked_at, 6: by whom, 7: reason), every row.
constexpr const char* kDecisionSelectWithRevoked =
    "SELECT d.id, d.target, d.decision, a.name, d.created_at, coalesce(d.revoked_at, ''), coalesce(r.name, ''), "
    "coalesce(d.revoke_reason, '') FROM decisions d JOIN annotators a ON a.id = d.annotator_id "
    "LEFT JOIN annotators r ON r.id = d.revoked_by WHERE d.sample_id = ? AND d.target = ? ";
}  // namespace

std::optional<DecisionRecord> AnnotationStore::LatestDecision(const std::string& sample, DecisionTarget target) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kDecisionSelect) + "ORDER BY d.id DESC LIMIT 1");
  s.Bind(1, a.SampleId(sample)).Bind(2, ToString(target));
  if (!s.Step()) return std::nullopt;
  return DecisionFromRow(s);
}

std::vector<DecisionRecord> AnnotationStore::DecisionHistory(const std::string& sample, DecisionTarget target,
                                                             bool with_revoked) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(with_revoked ? kDecisionSelectWithRevoked : kDecisionSelect) + "ORDER BY d.id");
  s.Bind(1, a.SampleId(sample)).Bind(2, ToString(target));
  std::vector<DecisionRecord> out;
  while (s.Step()) {
    DecisionRecord& d = out.emplace_back(DecisionFromRow(s));
    if (with_revoked) d.revoked_at = s.Text(5), d.revoked_by = s.Text(6), d.revoke_reason = s.Text(7);
  }
  return out;
}

bool AnnotationStore::RevokeLastDecision(const std::string& sample, DecisionTarget target, const std::string& annotator,
                                         std::int64_t only_id) {
  bool revoked = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    const std::int64_t did =
        RevokeLatestRow(a, "decisions", sid, " AND target = ?", {ToString(target)}, aid, "id", only_id);
    if (did == 0) return;
    a.Audit(annotator, "revoke_decision", sid, {{"target", ToString(target)}, {"decision_id", did}});
    revoked = true;
  });
  return revoked;
}

int AnnotationStore::RevokeDecisions(const std::string& sample, DecisionTarget target, const std::string& reason,
                                     const std::string& annotator) {
  HOI_CHECK(!reason.empty(), "store {}: revoking decisions of sample '{}' needs a reason", path_.string(), sample);
  int count = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    count = static_cast<int>(Changed(
        a.Prepare("UPDATE decisions SET revoked_at = ?, revoked_by = ?, revoke_reason = ? WHERE sample_id = ? AND "
                  "target = ? AND revoked_at IS NULL")
            .Bind(1, NowIso8601())
            .Bind(2, aid)
            .Bind(3, reason)
            .Bind(4, sid)
            .Bind(5, ToString(target))));
    a.Audit(annotator, "revoke_decisions", sid, {{"target", ToString(target)}, {"reason", reason}, {"count", count}});
  });
  return count;
}

std::int64_t AnnotationStore::AssignTemplate(const std::string& sample, const std::string& template_path,
                                             const std::string& annotator) {
  HOI_CHECK(!template_path.empty(), "store {}: template path is empty (sample '{}')", path_.string(), sample);
  // The store keeps the template's bytes (schema 11): read once, here.
  const std::filesystem::path file = Resolve(template_path);
  std::error_code ec;
  HOI_CHECK(std::filesystem::is_regular_file(file, ec), "store {}: template {} for sample '{}' is not a file",
            path_.string(), file.string(), sample);
  const std::string bytes = ReadFileToString(file);
  const std::string sha = Sha256Hex(bytes);
  std::int64_t id = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    if (!a.HasBlob(sha)) InsertBlob(a, sha, bytes, template_path);
    id = InsertedId(a.Prepare("INSERT INTO template_assignments(sample_id, template_path, annotator_id, created_at, "
                              "template_sha256) VALUES (?,?,?,?,?) RETURNING id")
                        .Bind(1, sid)
                        .Bind(2, template_path)
                        .Bind(3, aid)
                        .Bind(4, NowIso8601())
                        .Bind(5, sha));
    a.Audit(annotator, "assign_template", sid, {{"template_path", template_path}, {"sha256", sha}});
  });
  return id;
}

namespace {
constexpr const char* kTemplateSelect =
    "SELECT t.id, t.template_path, a.name, t.created_at, coalesce(t.revoked_at, ''), coalesce(r.name, ''), "
    "coalesce(t.template_sha256, '') FROM template_assignments t JOIN annotators a ON a.id = t.annotator_id "
    "LEFT JOIN annotators r ON r.id = t.revoked_by WHERE t.sample_id = ? ";
TemplateAssignment TemplateFromRow(const Stmt& s) {
  return TemplateAssignment{s.Int(0), s.Text(1), s.Text(2), s.Text(3), s.Text(4), s.Text(5), s.Text(6)};
}

}  // namespace

std::optional<TemplateAssignment> AnnotationStore::LatestTemplate(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kTemplateSelect) + "AND t.revoked_at IS NULL ORDER BY t.id DESC LIMIT 1");
  s.Bind(1, a.SampleId(sample));
  if (!s.Step()) return std::nullopt;
  return TemplateFromRow(s);
}

std::string AnnotationStore::ReadTemplate(const std::string& sample, const TemplateAssignment& t) const {
  const std::string what = fmt::format("store {}: sample '{}' template {}", path_.string(), sample, t.template_path);
  HOI_CHECK(!t.template_sha256.empty(),
            "{}: not kept in the store (its file was missing when the store was migrated to schema 11)", what);
  return StoreAccess(*this).ReadBlob(t.template_sha256, what);
}

bool AnnotationStore::RevokeLastTemplate(const std::string& sample, const std::string& annotator,
                                         std::int64_t only_id) {
  bool revoked = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    const std::int64_t id = RevokeLatestRow(a, "template_assignments", sid, "", {}, aid, "id", only_id);
    if (id == 0) return;
    a.Audit(annotator, "revoke_template", sid, {{"template_id", id}});
    revoked = true;
  });
  return revoked;
}

// ---------------------------------------------------------------------------------------------
// Masks

namespace {
void CheckMaskKind(const std::string& p, const std::string& kind) {
  HOI_CHECK(kind == "object" || kind == "person", "store {}: mask kind '{}' is not 'object' or 'person'", p, kind);
}

// Checks that a w×h canvas at image pixel (ox, oy) covers the sample's image and extends at
// most one image width/height beyond each side (nothing to check without an image size).
void CheckMaskCanvas(const std::string& p, const std::string& sample, const std::string& kind, int w, int h, int ox,
                     int oy, int image_w, int image_h) {
  if (image_w <= 0 || image_h <= 0) return;
  if (ox == 0 && oy == 0 && (w != image_w || h != image_h)) {
    image::CheckSameSize(cv::Mat(h, w, CV_8UC1), image_w, image_h, fmt::format("{} mask of sample '{}'", kind, sample));
  }
  HOI_CHECK(ox <= 0 && oy <= 0 && ox + w >= image_w && oy + h >= image_h,
            "store {}: {} mask of sample '{}': a {}x{} canvas at offset ({}, {}) does not cover the {}x{} image", p,
            kind, sample, w, h, ox, oy, image_w, image_h);
  HOI_CHECK(-ox <= image_w && -oy <= image_h && ox + w <= 2 * image_w && oy + h <= 2 * image_h,
            "store {}: {} mask of sample '{}': a {}x{} canvas at offset ({}, {}) extends more than the image's "
            "own size ({}x{}) beyond its border",
            p, kind, sample, w, h, ox, oy, image_w, image_h);
}

int AddMaskRow(AnnotationStore& store, const std::string& sample, const std::string& kind,
               const std::vector<std::uint8_t>* png, const std::string* file, const std::string& annotator,
               int offset_x, int offset_y) {
  int version = 0;
  store.WriteTransaction([&] {
    StoreAccess a(store);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    Stmt m = a.Prepare("SELECT coalesce(max(version), 0) FROM mask_versions WHERE sample_id = ? AND kind = ?");
    m.Bind(1, sid).Bind(2, kind);
    m.Step();
    version = static_cast<int>(m.Int(0)) + 1;
    Stmt s = a.Prepare(
        "INSERT INTO mask_versions(sample_id, kind, version, png, path, annotator_id, created_at, offset_x, offset_y) "
        "VALUES (?,?,?,?,?,?,?,?,?)");
    s.Bind(1, sid).Bind(2, kind).Bind(3, version);
    if (png) {
      s.Bind(4, *png).BindNull(5);
    } else {
      s.BindNull(4).Bind(5, *file);
    }
    s.Bind(6, aid)
        .Bind(7, NowIso8601())
        .Bind(8, static_cast<std::int64_t>(offset_x))
        .Bind(9, static_cast<std::int64_t>(offset_y));
    s.Run();
    nlohmann::json details{{"kind", kind}, {"version", version}};
    if (offset_x != 0 || offset_y != 0) details["offset"] = {offset_x, offset_y};
    if (png) details["bytes"] = png->size();
    if (file) details["path"] = *file;
    a.Audit(annotator, "add_mask_version", sid, details);
  });
  return version;
}
}  // namespace

int AnnotationStore::AddMaskVersion(const std::string& sample, const std::string& kind,
                                    const std::vector<std::uint8_t>& png, const std::string& annotator, int offset_x,
                                    int offset_y) {
  const std::string p = path_.string();
  CheckMaskKind(p, kind);
  HOI_CHECK(!png.empty(), "store {}: empty mask image for sample '{}'", p, sample);
  const auto [w, h] = StoreAccess(*this).ImageSize(StoreAccess(*this).SampleId(sample));
  // The canvas is checked from the header before decoding (a hostile header claims any size).
  if (const auto header = image::HeaderImageSize(png)) {
    CheckMaskCanvas(p, sample, kind, header->width, header->height, offset_x, offset_y, w, h);
  }
  cv::Mat decoded = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
  HOI_CHECK(!decoded.empty(), "store {}: {} mask for sample '{}' does not decode as an image", p, kind, sample);
  CheckMaskCanvas(p, sample, kind, decoded.cols, decoded.rows, offset_x, offset_y, w, h);
  return AddMaskRow(*this, sample, kind, &png, nullptr, annotator, offset_x, offset_y);
}

int AnnotationStore::AddMaskVersionFile(const std::string& sample, const std::string& kind, const std::string& file,
                                        const std::string& annotator, int offset_x, int offset_y) {
  // The store keeps the mask's bytes (schema 11), read once, here; the checks are AddMaskVersion's.
  const std::filesystem::path path = Resolve(file);
  std::error_code ec;
  HOI_CHECK(std::filesystem::is_regular_file(path, ec), "store {}: {} mask {} for sample '{}' is not a file",
            path_.string(), kind, path.string(), sample);
  return AddMaskVersion(sample, kind, ReadFileToBytes(path), annotator, offset_x, offset_y);
}

namespace {
constexpr const char* kMaskSelect =
    "SELECT m.id, m.kind, m.version, m.png, m.path, a.name, m.created_at, m.offset_x, m.offset_y, "
    "coalesce(m.revoked_at, ''), coalesce(r.name, '') FROM mask_versions m JOIN annotators a "
    "ON a.id = m.annotator_id LEFT JOIN annotators r ON r.id = m.revoked_by WHERE m.sample_id = ? AND m.kind = ? ";
MaskVersion MaskFromRow(const Stmt& s) {
  MaskVersion m;
  m.id = s.Int(0);
  m.kind = s.Text(1);
  m.version = static_cast<int>(s.Int(2));
  m.png = s.Blob(3);
  m.path = s.Text(4);
  m.annotator = s.Text(5);
  m.created_at = s.Text(6);
  m.offset_x = static_cast<int>(s.Int(7));
  m.offset_y = static_cast<int>(s.Int(8));
  m.revoked_at = s.Text(9);
  m.revoked_by = s.Text(10);
  return m;
}
}  // namespace

std::optional<MaskVersion> AnnotationStore::LatestMask(const std::string& sample, const std::string& kind) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kMaskSelect) + "AND m.revoked_at IS NULL ORDER BY m.version DESC LIMIT 1");
  s.Bind(1, a.SampleId(sample)).Bind(2, kind);
  if (!s.Step()) return std::nullopt;
  return MaskFromRow(s);
}

std::vector<MaskVersion> AnnotationStore::MaskHistory(const std::string& sample, const std::string& kind) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kMaskSelect) + "AND m.revoked_at IS NULL ORDER BY m.version");
  s.Bind(1, a.SampleId(sample)).Bind(2, kind);
  std::vector<MaskVersion> out;
  while (s.Step()) out.push_back(MaskFromRow(s));
  return out;
}

bool AnnotationStore::RevokeLastMaskVersion(const std::string& sample, const std::string& kind,
                                            const std::string& annotator, int only_version) {
  CheckMaskKind(path_.string(), kind);
  bool revoked = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    const std::int64_t id =
        RevokeLatestRow(a, "mask_versions", sid, " AND kind = ?", {kind}, aid, "version", only_version);
    if (id == 0) return;
    a.Audit(annotator, "revoke_mask_version", sid, {{"kind", kind}, {"mask_id", id}});
    revoked = true;
  });
  return revoked;
}

// ---------------------------------------------------------------------------------------------
// Alignment: cannot annotate

std::int64_t AnnotationStore::SetCannotAnnotate(const std::string& sample, const std::string& reason,
                                                const std::string& annotator) {
  HOI_CHECK(reason.find_first_not_of(" \t\r\n") != std::string::npos,
            "store {}: a 'cannot annotate' flag needs a reason (sample '{}')", path_.string(), sample);
  std::int64_t id = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    RevokeLatestRow(a, "cannot_annotate", sid, "", {}, aid);
    id = InsertedId(
        a.Prepare(
             "INSERT INTO cannot_annotate(sample_id, reason, annotator_id, created_at) VALUES (?,?,?,?) RETURNING id")
            .Bind(1, sid)
            .Bind(2, reason)
            .Bind(3, aid)
            .Bind(4, NowIso8601()));
    a.Audit(annotator, "set_cannot_annotate", sid, {{"reason", reason}, {"flag_id", id}});
  });
  return id;
}

bool AnnotationStore::ClearCannotAnnotate(const std::string& sample, const std::string& annotator) {
  bool cleared = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    const std::int64_t id = RevokeLatestRow(a, "cannot_annotate", sid, "", {}, aid);
    if (id == 0) return;
    a.Audit(annotator, "clear_cannot_annotate", sid, {{"flag_id", id}});
    cleared = true;
  });
  return cleared;
}

namespace {
constexpr const char* kFlagSelect =
    "SELECT c.id, c.reason, a.name, c.created_at, coalesce(c.revoked_at, ''), coalesce(r.name, '') "
    "FROM cannot_annotate c JOIN annotators a ON a.id = c.annotator_id "
    "LEFT JOIN annotators r ON r.id = c.revoked_by WHERE c.sample_id = ? ";
CannotAnnotateFlag FlagFromRow(const Stmt& s) {
  return CannotAnnotateFlag{s.Int(0), s.Text(1), s.Text(2), s.Text(3), s.Text(4), s.Text(5)};
}
}  // namespace

std::optional<CannotAnnotateFlag> AnnotationStore::CannotAnnotate(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kFlagSelect) + "AND c.revoked_at IS NULL ORDER BY c.id DESC LIMIT 1");
  s.Bind(1, a.SampleId(sample));
  if (!s.Step()) return std::nullopt;
  return FlagFromRow(s);
}

// ---------------------------------------------------------------------------------------------
// The latest record of every sample at once

std::map<std::string, DecisionRecord> AnnotationStore::LatestDecisions(DecisionTarget target) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT d.id, d.target, d.decision, a.name, d.created_at, sm.name FROM decisions d "
      "JOIN (SELECT max(id) AS id FROM decisions WHERE target = ? AND revoked_at IS NULL GROUP BY sample_id) l "
      "ON l.id = d.id JOIN annotators a ON a.id = d.annotator_id JOIN samples sm ON sm.id = d.sample_id");
  s.Bind(1, ToString(target));
  std::map<std::string, DecisionRecord> out;
  while (s.Step()) out.emplace(s.Text(5), DecisionFromRow(s));
  return out;
}

std::map<std::string, ObjectPose> AnnotationStore::LatestPosesOfStage(const std::string& stage) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      fmt::format("SELECT {}, sm.name FROM object_poses p "
                  "JOIN (SELECT max(id) AS id FROM object_poses WHERE stage = ? GROUP BY sample_id) l ON l.id = p.id "
                  "JOIN samples sm ON sm.id = p.sample_id LEFT JOIN annotators a ON a.id = p.annotator_id",
                  kPoseColumns));
  s.Bind(1, stage);
  std::map<std::string, ObjectPose> out;
  while (s.Step()) out.emplace(s.Text(19), PoseFromRow(s));
  return out;
}

std::map<std::string, CannotAnnotateFlag> AnnotationStore::CurrentCannotAnnotateFlags() const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT c.id, c.reason, a.name, c.created_at, coalesce(c.revoked_at, ''), coalesce(r.name, ''), sm.name "
      "FROM cannot_annotate c "
      "JOIN (SELECT max(id) AS id FROM cannot_annotate WHERE revoked_at IS NULL GROUP BY sample_id) l ON l.id = c.id "
      "JOIN annotators a ON a.id = c.annotator_id LEFT JOIN annotators r ON r.id = c.revoked_by "
      "JOIN samples sm ON sm.id = c.sample_id");
  std::map<std::string, CannotAnnotateFlag> out;
  while (s.Step()) out.emplace(s.Text(6), FlagFromRow(s));
  return out;
}

std::map<std::string, int> AnnotationStore::LatestMeshVersions() const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT sm.name, max(v.version) FROM object_mesh_versions v JOIN samples sm ON sm.id = v.sample_id "
      "GROUP BY sm.name");
  std::map<std::string, int> out;
  while (s.Step()) out.emplace(s.Text(0), static_cast<int>(s.Int(1)));
  return out;
}

std::set<std::string> AnnotationStore::SamplesWithMask(const std::string& kind) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT DISTINCT sm.name FROM mask_versions m JOIN samples sm ON sm.id = m.sample_id "
      "WHERE m.kind = ? AND m.revoked_at IS NULL");
  s.Bind(1, kind);
  std::set<std::string> out;
  while (s.Step()) out.insert(s.Text(0));
  return out;
}

std::set<std::string> AnnotationStore::SamplesWithAnnotatedContacts() const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT DISTINCT sm.name FROM contact_parts c JOIN samples sm ON sm.id = c.sample_id WHERE c.run_id IS NULL");
  std::set<std::string> out;
  while (s.Step()) out.insert(s.Text(0));
  return out;
}

// ---------------------------------------------------------------------------------------------
// The import's quick check (derived data: no audit row)

std::map<std::string, std::string> AnnotationStore::ImportStatSignatures() const {
  StoreAccess a(*this);
  Stmt s = a.Prepare("SELECT s.name, i.signature FROM import_stat_signatures i JOIN samples s ON s.id = i.sample_id");
  std::map<std::string, std::string> out;
  while (s.Step()) out.emplace(s.Text(0), s.Text(1));
  return out;
}

void AnnotationStore::SetImportStatSignatures(const std::vector<std::pair<std::string, std::string>>& signatures) {
  if (signatures.empty()) return;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::string now = NowIso8601();
    for (const auto& [sample, signature] : signatures) {
      a.Prepare(
           "INSERT INTO import_stat_signatures(sample_id, signature, recorded_at) VALUES (?,?,?) "
           "ON CONFLICT (sample_id) DO UPDATE SET signature = excluded.signature, recorded_at = excluded.recorded_at")
          .Bind(1, a.SampleId(sample))
          .Bind(2, signature)
          .Bind(3, now)
          .Run();
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Queue ordering figures (derived data: no audit row)

std::map<std::string, QueueScore> AnnotationStore::QueueScores(const std::string& task) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT s.name, q.basis, q.value, q.computed_at FROM queue_scores q JOIN samples s ON s.id = q.sample_id "
      "WHERE q.task = ?");
  s.Bind(1, task);
  std::map<std::string, QueueScore> out;
  while (s.Step()) out[s.Text(0)] = QueueScore{s.Text(1), s.Double(2), s.Text(3)};
  return out;
}

void AnnotationStore::PutQueueScores(const std::string& task,
                                     const std::vector<std::pair<std::string, QueueScore>>& scores) {
  HOI_CHECK(!task.empty(), "store {}: a queue score needs a task", path_.string());
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::string now = NowIso8601();
    for (const auto& [sample, score] : scores) {
      HOI_CHECK(std::isfinite(score.value), "store {}: queue score of '{}' ({}) is not finite", path_.string(), sample,
                task);
      a.Prepare(
           "INSERT INTO queue_scores(sample_id, task, basis, value, computed_at) VALUES (?,?,?,?,?) "
           "ON CONFLICT (task, sample_id) DO UPDATE SET basis = excluded.basis, value = excluded.value, "
           "computed_at = excluded.computed_at")
          .Bind(1, a.SampleId(sample))
          .Bind(2, task)
          .Bind(3, score.basis)
          .Bind(4, score.value)
          .Bind(5, now)
          .Run();
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Contacts

std::int64_t AnnotationStore::SetContactParts(const std::string& sample, std::vector<int> part_ids,
                                              const std::string& part_map_version, const Author& author) {
  const std::string p = path_.string();
  std::sort(part_ids.begin(), part_ids.end());
  part_ids.erase(std::unique(part_ids.begin(), part_ids.end()), part_ids.end());
  for (int id : part_ids) {
    HOI_CHECK(id >= 0 && id < 34, "store {}: contact part id {} of sample '{}' is outside [0, 34)", p, id, sample);
  }
  HOI_CHECK(!part_map_version.empty(), "store {}: contact parts of sample '{}' need a part-map version", p, sample);
  std::int64_t row = 0;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    auto [annotator, run] = a.AuthorIds(author);
    row = InsertedId(
        a.Prepare(
             "INSERT INTO contact_parts(sample_id, parts_json, part_map_version, annotator_id, run_id, created_at) "
             "VALUES (?,?,?,?,?,?) RETURNING id")
            .Bind(1, sid)
            .Bind(2, nlohmann::json(part_ids).dump())
            .Bind(3, part_map_version)
            .BindOptional(4, annotator)
            .BindTextOrNull(5, run)
            .Bind(6, NowIso8601()));
    a.Audit(author.ToString(), "set_contact_parts", sid, {{"parts", part_ids}, {"part_map_version", part_map_version}});
  });
  return row;
}

namespace {
constexpr const char* kContactSelect =
    "SELECT c.id, c.parts_json, c.part_map_version, a.name, c.run_id, c.created_at FROM contact_parts c LEFT JOIN "
    "annotators a ON a.id = c.annotator_id WHERE c.sample_id = ? ";
ContactParts ContactFromRow(const Stmt& s) {
  ContactParts c;
  c.id = s.Int(0);
  c.part_ids = PartsFromJson(s.Text(1));
  c.part_map_version = s.Text(2);
  c.author.annotator = s.Text(3);
  c.author.run_id = s.Text(4);
  c.created_at = s.Text(5);
  return c;
}
}  // namespace

std::optional<ContactParts> AnnotationStore::LatestContactParts(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kContactSelect) + "ORDER BY c.id DESC LIMIT 1");
  s.Bind(1, a.SampleId(sample));
  if (!s.Step()) return std::nullopt;
  return ContactFromRow(s);
}

std::optional<ContactParts> AnnotationStore::LatestAnnotatedContactParts(const std::string& sample) const {
  std::vector<ContactParts> history = ContactHistory(sample);
  for (auto it = history.rbegin(); it != history.rend(); ++it) {
    if (it->author.run_id.empty()) return std::move(*it);
  }
  return std::nullopt;
}

std::vector<ContactParts> AnnotationStore::ContactHistory(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(std::string(kContactSelect) + "ORDER BY c.id");
  s.Bind(1, a.SampleId(sample));
  std::vector<ContactParts> out;
  while (s.Step()) out.push_back(ContactFromRow(s));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Triplets

bool AnnotationStore::AddTriplet(const std::string& sample, const std::string& verb, const std::string& object,
                                 const std::string& annotator) {
  HOI_CHECK(!verb.empty() && !object.empty(), "store {}: HOI triplet of sample '{}' needs a verb and an object",
            path_.string(), sample);
  bool added = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    Stmt s = a.Prepare("SELECT 1 FROM hoi_triplets WHERE sample_id = ? AND verb = ? AND object = ?");
    s.Bind(1, sid).Bind(2, verb).Bind(3, object);
    if (s.Step()) return;
    const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
    a.Prepare("INSERT INTO hoi_triplets(sample_id, verb, object, annotator_id, created_at) VALUES (?,?,?,?,?)")
        .Bind(1, sid)
        .Bind(2, verb)
        .Bind(3, object)
        .Bind(4, aid)
        .Bind(5, NowIso8601())
        .Run();
    a.Audit(annotator, "add_triplet", sid, {{"verb", verb}, {"object", object}});
    added = true;
  });
  return added;
}

bool AnnotationStore::RemoveTriplet(const std::string& sample, const std::string& verb, const std::string& object,
                                    const std::string& annotator) {
  bool removed = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t changed =
        Changed(a.Prepare("DELETE FROM hoi_triplets WHERE sample_id = ? AND verb = ? AND object = ?")
                    .Bind(1, sid)
                    .Bind(2, verb)
                    .Bind(3, object));
    if (changed == 0) return;
    a.Audit(annotator, "remove_triplet", sid, {{"verb", verb}, {"object", object}});
    removed = true;
  });
  return removed;
}

std::vector<HoiTriplet> AnnotationStore::Triplets(const std::string& sample) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT t.verb, t.object, a.name, t.created_at FROM hoi_triplets t JOIN annotators a ON a.id = t.annotator_id "
      "WHERE t.sample_id = ? ORDER BY t.verb, t.object");
  s.Bind(1, a.SampleId(sample));
  std::vector<HoiTriplet> out;
  while (s.Step()) out.push_back(HoiTriplet{s.Text(0), s.Text(1), s.Text(2), s.Text(3)});
  return out;
}

// ---------------------------------------------------------------------------------------------
// Leases

namespace {
// Claims (sample, task) for annotator `aid` in the open transaction: inserts the lease, or
// updates it when it has expired or is already the annotator's. False when another annotator
// holds an unexpired lease — decided by the upsert's WHERE on the lease row itself, so also
// under concurrent claimers that do not serialize (PostgreSQL lease transactions).
bool ClaimLease(StoreAccess& a, std::int64_t sid, const std::string& task, const std::string& annotator,
                std::int64_t aid, std::chrono::milliseconds duration) {
  const std::int64_t now = NowMs();
  std::string previous;
  {
    Stmt s = a.Prepare(
        "SELECT l.expires_at_ms, a.name FROM leases l JOIN annotators a ON a.id = l.annotator_id "
        "WHERE l.sample_id = ? AND l.task = ?");
    s.Bind(1, sid).Bind(2, task);
    if (s.Step()) {
      if (s.Int(0) > now && s.Text(1) != annotator) return false;  // held by someone else
      previous = s.Text(1);
    }
  }
  const std::int64_t expires = now + duration.count();
  const std::int64_t changed = Changed(
      a.Prepare(
           "INSERT INTO leases(sample_id, task, annotator_id, claimed_at, expires_at, expires_at_ms) "
           "VALUES (?,?,?,?,?,?) ON CONFLICT (sample_id, task) DO UPDATE SET annotator_id = excluded.annotator_id, "
           "claimed_at = excluded.claimed_at, expires_at = excluded.expires_at, "
           "expires_at_ms = excluded.expires_at_ms "
           "WHERE leases.expires_at_ms <= ? OR leases.annotator_id = excluded.annotator_id")
          .Bind(1, sid)
          .Bind(2, task)
          .Bind(3, aid)
          .Bind(4, IsoFromMs(now))
          .Bind(5, IsoFromMs(expires))
          .Bind(6, expires)
          .Bind(7, now));
  if (changed == 0) return false;  // another claimer was first
  nlohmann::json details{{"task", task}, {"expires_at", IsoFromMs(expires)}};
  if (!previous.empty() && previous != annotator) details["took_over_expired_from"] = previous;
  a.Audit(annotator, "claim_lease", sid, details);
  return true;
}
}  // namespace

bool AnnotationStore::TryClaim(const std::string& sample, const std::string& task, const std::string& annotator,
                               std::chrono::milliseconds duration) {
  HOI_CHECK(!task.empty(), "store {}: lease task is empty", path_.string());
  HOI_CHECK(duration.count() > 0, "store {}: lease duration must be positive", path_.string());
  bool claimed = false;
  WriteTransaction(
      [&] {
        StoreAccess a(*this);
        const std::int64_t sid = a.SampleId(sample);
        const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
        claimed = ClaimLease(a, sid, task, annotator, aid, duration);
      },
      false);
  return claimed;
}

bool AnnotationStore::Renew(const std::string& sample, const std::string& task, const std::string& annotator,
                            std::chrono::milliseconds duration) {
  bool renewed = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t now = NowMs();
    const std::int64_t expires = now + duration.count();
    const std::int64_t changed =
        Changed(a.Prepare("UPDATE leases SET expires_at = ?, expires_at_ms = ? WHERE sample_id = ? AND task = ? AND "
                          "expires_at_ms > ? AND annotator_id = (SELECT id FROM annotators WHERE name = ?)")
                    .Bind(1, IsoFromMs(expires))
                    .Bind(2, expires)
                    .Bind(3, sid)
                    .Bind(4, task)
                    .Bind(5, now)
                    .Bind(6, annotator));
    if (changed == 0) return;
    a.Audit(annotator, "renew_lease", sid, {{"task", task}, {"expires_at", IsoFromMs(expires)}});
    renewed = true;
  });
  return renewed;
}

bool AnnotationStore::Release(const std::string& sample, const std::string& task, const std::string& annotator) {
  bool released = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sid = a.SampleId(sample);
    const std::int64_t changed =
        Changed(a.Prepare("DELETE FROM leases WHERE sample_id = ? AND task = ? AND annotator_id = "
                          "(SELECT id FROM annotators WHERE name = ?)")
                    .Bind(1, sid)
                    .Bind(2, task)
                    .Bind(3, annotator));
    if (changed == 0) return;
    a.Audit(annotator, "release_lease", sid, {{"task", task}});
    released = true;
  });
  return released;
}

std::optional<Lease> AnnotationStore::ActiveLease(const std::string& sample, const std::string& task) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT a.name, l.expires_at FROM leases l JOIN annotators a ON a.id = l.annotator_id "
      "WHERE l.sample_id = ? AND l.task = ? AND l.expires_at_ms > ?");
  s.Bind(1, a.SampleId(sample)).Bind(2, task).Bind(3, NowMs());
  if (!s.Step()) return std::nullopt;
  return Lease{sample, task, s.Text(0), s.Text(1)};
}

std::optional<Sample> AnnotationStore::ClaimNext(const std::string& task, const std::string& annotator,
                                                 std::chrono::milliseconds duration, const SampleFilter& filter) {
  HOI_CHECK(!task.empty(), "store {}: lease task is empty", path_.string());
  HOI_CHECK(duration.count() > 0, "store {}: lease duration must be positive", path_.string());
  std::optional<Sample> out;
  WriteTransaction(
      [&] {
        StoreAccess a(*this);
        const std::int64_t aid = a.AnnotatorIdInTxn(annotator, annotator);
        // The first matching sample nobody else holds, locked (PostgreSQL: a sample another
        // claimer has locked is skipped, not waited for); one that another claimer leased
        // meanwhile is passed over and the next one tried.
        std::vector<std::int64_t> passed;
        while (true) {
          auto [sql, binds] = SampleFilterSql(filter);
          sql +=
              " AND NOT EXISTS (SELECT 1 FROM leases l WHERE l.sample_id = s.id AND l.task = ? AND "
              "l.expires_at_ms > ? AND l.annotator_id <> ?)";
          for (std::int64_t id : passed) sql += fmt::format(" AND s.id <> {}", id);
          sql += std::string(" ORDER BY s.name LIMIT 1") + db_->ClaimLockClause();
          Sample candidate;
          {
            Stmt s = a.Prepare(sql);
            int k = 1;
            for (const std::string& b : binds) s.Bind(k++, b);
            s.Bind(k, task).Bind(k + 1, NowMs()).Bind(k + 2, aid);
            if (!s.Step()) return;
            candidate = Sample{s.Int(0), s.Text(1), s.Text(2), s.Text(3), s.Text(4)};
          }
          internal::CallClaimStepHook("candidate", candidate.name);
          // The filter and the other claimers' leases again, in one statement of its own now
          // that the row is locked. Under PostgreSQL's READ COMMITTED the locking SELECT
          // rechecks only the sample's own row, so another claimer may have leased the sample,
          // committed its pose and released the lease after that SELECT began; one statement
          // sees either that lease or that pose (the pose is committed before the release), and
          // no other queue claim can lease the sample while this transaction holds its row.
          // Without the recheck such a sample is claimed a second time.
          {
            auto [again_sql, again_binds] = SampleFilterSql(filter);
            again_sql +=
                " AND s.id = ? AND NOT EXISTS (SELECT 1 FROM leases l WHERE l.sample_id = s.id AND "
                "l.task = ? AND l.expires_at_ms > ? AND l.annotator_id <> ?)";
            Stmt again = a.Prepare(again_sql);
            int k = 1;
            for (const std::string& b : again_binds) again.Bind(k++, b);
            again.Bind(k, candidate.id).Bind(k + 1, task).Bind(k + 2, NowMs()).Bind(k + 3, aid);
            if (!again.Step()) {
              passed.push_back(candidate.id);
              continue;
            }
          }
          internal::CallClaimStepHook("rechecked", candidate.name);
          if (ClaimLease(a, candidate.id, task, annotator, aid, duration)) {
            out = candidate;
            return;
          }
          passed.push_back(candidate.id);
        }
      },
      false);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Runs and metrics

std::string AnnotationStore::BeginRun(const std::string& tool, const nlohmann::json& config,
                                      const std::string& version) {
  HOI_CHECK(!tool.empty(), "store {}: run tool name is empty", path_.string());
  const std::string id = NewId();
  WriteTransaction([&] {
    StoreAccess a(*this);
    a.Prepare(
         "INSERT INTO runs(id, tool, config_json, version, started_at, status, owner_host, owner_pid) "
         "VALUES (?,?,?,?,?, 'running', ?, ?)")
        .Bind(1, id)
        .Bind(2, tool)
        .Bind(3, config.dump())
        .Bind(4, version)
        .Bind(5, NowIso8601())
        .Bind(6, internal::ThisHost())
        .Bind(7, static_cast<std::int64_t>(::getpid()))
        .Run();
    internal::BeatRun(*this, id);
    a.Audit("run:" + id, "begin_run", std::nullopt, {{"tool", tool}, {"version", version}});
  });
  return id;
}

void AnnotationStore::FinishRun(const std::string& run_id, const std::string& status) {
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t changed = Changed(a.Prepare("UPDATE runs SET finished_at = ?, status = ? WHERE id = ?")
                                             .Bind(1, NowIso8601())
                                             .Bind(2, status)
                                             .Bind(3, run_id));
    HOI_CHECK(changed == 1, "store {}: unknown run id '{}'", path_.string(), run_id);
    a.Prepare("DELETE FROM run_heartbeats WHERE run_id = ?").Bind(1, run_id).Run();  // beats matter while it runs
    a.Audit("run:" + run_id, "finish_run", std::nullopt, {{"status", status}});
  });
}

namespace {
internal::ClaimStepHook& ClaimStepHookSlot() {
  static internal::ClaimStepHook hook;
  return hook;
}
}  // namespace

void internal::SetClaimStepHookForTesting(ClaimStepHook hook) { ClaimStepHookSlot() = std::move(hook); }

void internal::CallClaimStepHook(std::string_view step, const std::string& sample) {
  if (const ClaimStepHook& hook = ClaimStepHookSlot()) hook(step, sample);
}

std::string internal::ThisHost() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "localhost";
  return name;
}

double internal::RunStaleSeconds() {
  if (const char* env = std::getenv("HOI_RUN_STALE_SECONDS"); env && *env) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    HOI_CHECK(end && *end == '\0' && std::isfinite(v) && v > 0,
              "HOI_RUN_STALE_SECONDS is '{}'; it must be a number of seconds > 0", env);
    return v;
  }
  return 600;
}

bool internal::ProcessGone(const std::string& host, std::int64_t pid, const std::string& beat_at) {
  if (pid <= 0) return false;
  if (host == ThisHost()) return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
  // Another machine's process: gone when its heartbeat is older than the stale limit.
  if (beat_at.empty()) return false;  // it never wrote one: cannot tell
  const auto stale =
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::duration<double>(RunStaleSeconds()));
  return beat_at < Iso8601(std::chrono::system_clock::now() - stale);
}

void internal::BeatRun(const AnnotationStore& store, const std::string& run_id) {
  StoreAccess(store)
      .Prepare(
          "INSERT INTO run_heartbeats(run_id, owner_host, owner_pid, beat_at) VALUES (?, ?, ?, ?) "
          "ON CONFLICT (run_id, owner_host, owner_pid) DO UPDATE SET beat_at = excluded.beat_at")
      .Bind(1, run_id)
      .Bind(2, ThisHost())
      .Bind(3, static_cast<std::int64_t>(::getpid()))
      .Bind(4, NowIso8601())
      .Run();
}

namespace {
Run RunFromRow(const Stmt& s) {
  Run r;
  r.id = s.Text(0);
  r.tool = s.Text(1);
  r.config = nlohmann::json::parse(s.Text(2));
  r.version = s.Text(3);
  r.started_at = s.Text(4);
  r.finished_at = s.Text(5);
  r.status = s.Text(6);
  r.owner_host = s.Text(7);
  r.owner_pid = s.IsNull(8) ? 0 : s.Int(8);
  if (r.status == "running" && internal::ProcessGone(r.owner_host, r.owner_pid, s.Text(9))) r.status = "interrupted";
  return r;
}
}  // namespace

nlohmann::json RunIdentity(const nlohmann::json& config) {
  nlohmann::json id = config;
  if (!id.is_object()) return id;
  id.erase("execution");
  id.erase("jobs");  // hoi-eval before execution settings moved under "execution"
  if (const auto o = id.find("optimizer"); o != id.end() && o->is_object()) o->erase("threads");  // hoi-optimize
  return id;
}

RunStart ContinueRun(AnnotationStore& store, const std::string& tool, const nlohmann::json& config,
                     const std::string& version, ContinueRuns which) {
  RunStart out;
  const nlohmann::json identity = RunIdentity(config);
  store.WriteTransaction([&] {
    StoreAccess a(store);
    std::optional<Run> found;
    out.taken_over = false;
    {
      Stmt s = a.Prepare(
          "SELECT id, tool, config_json, version, started_at, finished_at, status, owner_host, owner_pid, "
          "(SELECT beat_at FROM run_heartbeats h WHERE h.run_id = runs.id AND h.owner_host = runs.owner_host "
          "AND h.owner_pid = runs.owner_pid) FROM runs "
          "WHERE tool = ? ORDER BY started_at, id");
      s.Bind(1, tool);
      while (s.Step()) {
        Run r = RunFromRow(s);
        if (RunIdentity(r.config) == identity) found = std::move(r);
      }
    }
    if (!found || (which == ContinueRuns::kInterrupted && found->status != "interrupted")) {
      out.id = store.BeginRun(tool, config, version);
      return;
    }
    out.id = found->id;
    internal::BeatRun(store, out.id);
    if (found->status == "running") return;  // its live owner goes on; this process joins it
    a.Prepare(
         "UPDATE runs SET status = 'running', finished_at = NULL, owner_host = ?, owner_pid = ?, "
         "config_json = ? WHERE id = ?")
        .Bind(1, internal::ThisHost())
        .Bind(2, static_cast<std::int64_t>(::getpid()))
        .Bind(3, config.dump())
        .Bind(4, out.id)
        .Run();
    out.taken_over = found->status == "interrupted";
    a.Audit("run:" + out.id, out.taken_over ? "take_over_run" : "continue_run", std::nullopt,
            {{"from_status", found->status},
             {"from_host", found->owner_host},
             {"from_pid", found->owner_pid},
             {"pid", ::getpid()}});
  });
  return out;
}

nlohmann::json RunToJson(const Run& r) {
  return {{"id", r.id},
          {"tool", r.tool},
          {"version", r.version},
          {"status", r.status},
          {"started_at", r.started_at},
          {"finished_at", r.finished_at},
          {"owner_host", r.owner_host},
          {"owner_pid", r.owner_pid},
          {"config", r.config}};
}

std::vector<Run> InterruptedRuns(const AnnotationStore& store) {
  std::vector<Run> out;
  for (Run& r : store.Runs())
    if (r.status == "interrupted") out.push_back(std::move(r));
  return out;
}

bool FinishRunPart(AnnotationStore& store, const std::string& run_id, const std::string& status) {
  bool finished = false;
  store.WriteTransaction([&] {
    StoreAccess a(store);
    const std::string host = internal::ThisHost();
    const std::int64_t pid = ::getpid();
    for (const char* table : {"run_claims", "run_heartbeats"}) {
      a.Prepare(fmt::format("DELETE FROM {} WHERE run_id = ? AND owner_host = ? AND owner_pid = ?", table))
          .Bind(1, run_id)
          .Bind(2, host)
          .Bind(3, pid)
          .Run();
    }
    std::optional<std::pair<std::string, std::int64_t>> other;
    {
      Stmt s = a.Prepare(
          "SELECT DISTINCT c.owner_host, c.owner_pid, h.beat_at FROM run_claims c LEFT JOIN run_heartbeats h "
          "ON h.run_id = c.run_id AND h.owner_host = c.owner_host AND h.owner_pid = c.owner_pid WHERE c.run_id = ? "
          "ORDER BY c.owner_host, c.owner_pid");
      s.Bind(1, run_id);
      while (!other && s.Step()) {
        if (!internal::ProcessGone(s.Text(0), s.Int(1), s.Text(2))) other.emplace(s.Text(0), s.Int(1));
      }
    }
    if (!other) {
      store.FinishRun(run_id, status);
      finished = true;
      return;
    }
    a.Prepare("UPDATE runs SET owner_host = ?, owner_pid = ? WHERE id = ?")
        .Bind(1, other->first)
        .Bind(2, other->second)
        .Bind(3, run_id)
        .Run();
    a.Audit("run:" + run_id, "finish_run_part", std::nullopt,
            {{"status", status}, {"pid", pid}, {"owner_host", other->first}, {"owner_pid", other->second}});
  });
  return finished;
}

std::string AnnotationStore::BeginOrContinueRun(const std::string& tool, const nlohmann::json& config,
                                                const std::string& version) {
  return ContinueRun(*this, tool, config, version).id;
}

bool AnnotationStore::ClaimSampleForRun(const std::string& run_id, const std::string& sample) {
  bool mine = false;
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t sample_id = a.SampleId(sample);
    const std::string host = internal::ThisHost();
    const std::int64_t pid = ::getpid();
    internal::BeatRun(*this, run_id);  // a claim is a sign of life too
    Stmt s = a.Prepare(
        "SELECT c.owner_host, c.owner_pid, h.beat_at FROM run_claims c LEFT JOIN run_heartbeats h "
        "ON h.run_id = c.run_id AND h.owner_host = c.owner_host AND h.owner_pid = c.owner_pid "
        "WHERE c.run_id = ? AND c.sample_id = ?");
    s.Bind(1, run_id).Bind(2, sample_id);
    if (s.Step()) {
      const std::string owner_host = s.Text(0);
      const std::int64_t owner_pid = s.Int(1);
      const std::string beat_at = s.Text(2);
      s.Reset();
      if (owner_host == host && owner_pid == pid) {
        mine = true;
        return;
      }
      if (!internal::ProcessGone(owner_host, owner_pid, beat_at)) return;
      a.Prepare(
           "UPDATE run_claims SET owner_host = ?, owner_pid = ?, claimed_at = ? WHERE run_id = ? AND sample_id = ?")
          .Bind(1, host)
          .Bind(2, pid)
          .Bind(3, NowIso8601())
          .Bind(4, run_id)
          .Bind(5, sample_id)
          .Run();
    } else {
      s.Reset();
      a.Prepare("INSERT INTO run_claims(run_id, sample_id, owner_host, owner_pid, claimed_at) VALUES (?, ?, ?, ?, ?)")
          .Bind(1, run_id)
          .Bind(2, sample_id)
          .Bind(3, host)
          .Bind(4, pid)
          .Bind(5, NowIso8601())
          .Run();
    }
    mine = true;
  });
  return mine;
}

std::optional<Run> AnnotationStore::GetRun(const std::string& run_id) const {
  Stmt s = StoreAccess(*this).Prepare(
      "SELECT id, tool, config_json, version, started_at, finished_at, status, owner_host, owner_pid, "
      "(SELECT beat_at FROM run_heartbeats h WHERE h.run_id = runs.id AND h.owner_host = runs.owner_host "
      "AND h.owner_pid = runs.owner_pid) FROM runs "
      "WHERE id = ?");
  s.Bind(1, run_id);
  if (!s.Step()) return std::nullopt;
  return RunFromRow(s);
}

std::vector<Run> AnnotationStore::Runs() const {
  Stmt s = StoreAccess(*this).Prepare(
      "SELECT id, tool, config_json, version, started_at, finished_at, status, owner_host, owner_pid, "
      "(SELECT beat_at FROM run_heartbeats h WHERE h.run_id = runs.id AND h.owner_host = runs.owner_host "
      "AND h.owner_pid = runs.owner_pid) FROM runs "
      "ORDER BY started_at, id");
  std::vector<Run> out;
  while (s.Step()) out.push_back(RunFromRow(s));
  return out;
}

void AnnotationStore::AddMetric(const std::string& run_id, const std::string& sample, const std::string& method,
                                const std::string& metric, double value) {
  AddMetrics(run_id, {MetricValue{run_id, sample, method, metric, value}});
}

void AnnotationStore::AddMetrics(const std::string& run_id, const std::vector<MetricValue>& values, std::size_t batch) {
  const std::string p = path_.string();
  HOI_CHECK(batch > 0, "store {}: metric batch size must be positive", p);
  for (const auto& v : values) {
    HOI_CHECK(v.run_id.empty() || v.run_id == run_id, "store {}: a value of run '{}' given for run '{}'", p, v.run_id,
              run_id);
    HOI_CHECK(std::isfinite(v.value), "store {}: metric '{}' of sample '{}' (run {}) is not finite", p, v.metric,
              v.sample, run_id);
    HOI_CHECK(!v.metric.empty(), "store {}: metric name is empty", p);
  }
  if (values.empty()) return;
  StoreAccess a(*this);
  {
    Stmt r = a.Prepare("SELECT 1 FROM runs WHERE id = ?");
    r.Bind(1, run_id);
    HOI_CHECK(r.Step(), "store {}: unknown run id '{}'", p, run_id);
  }
  // Sample ids once per sample (throws on an unknown one before anything is written).
  std::unordered_map<std::string, std::int64_t> ids;
  std::set<std::string> methods, metrics;
  for (const auto& v : values) {
    if (!ids.count(v.sample)) ids.emplace(v.sample, a.SampleId(v.sample));
    methods.insert(v.method);
    metrics.insert(v.metric);
  }
  const std::size_t batches = (values.size() + batch - 1) / batch;
  // The run and every sample were checked above (and neither is ever deleted), so the per-row
  // foreign-key lookups are redundant: off for the batch when not inside an outer transaction
  // (the pragma is a no-op inside one), on again afterwards whatever happens.
  const bool fk_off = transaction_depth_ == 0;
  if (fk_off) db_->SetForeignKeyChecks(false);
  struct FkGuard {
    internal::Connection& db;
    bool active;
    ~FkGuard() {
      if (active) db.SetForeignKeyChecks(true);
    }
  } fk_guard{*db_, fk_off};
  for (std::size_t b = 0; b < batches; ++b) {
    WriteTransaction([&] {
      if (b == 0) {
        a.Audit("run:" + run_id, "record_metrics", std::nullopt,
                {{"values", values.size()},
                 {"samples", ids.size()},
                 {"methods", methods},
                 {"metrics", metrics},
                 {"transactions", batches}});
      }
      // Rows go in up to kRowsPerInsert to a statement (one statement's work instead of that
      // many). A statement may not touch one key twice (PostgreSQL refuses, in SQLite the order
      // would be the statement's), so a chunk that holds a key twice goes row by row, in order.
      constexpr std::size_t kRowsPerInsert = 64;
      const std::size_t begin = b * batch, end = std::min(values.size(), (b + 1) * batch);
      for (std::size_t i = begin; i < end;) {
        const std::size_t rows = std::min(kRowsPerInsert, end - i);
        std::set<std::tuple<std::int64_t, std::string_view, std::string_view>> keys;
        for (std::size_t r = 0; r < rows; ++r) {
          const MetricValue& v = values[i + r];
          keys.emplace(ids.at(v.sample), v.method, v.metric);
        }
        const std::size_t per_statement = keys.size() == rows ? rows : 1;
        for (std::size_t done = 0; done < rows; done += per_statement) {
          Stmt ins = a.Prepare(internal::UpsertMetricsSql(per_statement));
          for (std::size_t r = 0; r < per_statement; ++r, ++i) {
            const MetricValue& v = values[i];
            const int k = static_cast<int>(1 + 5 * r);
            ins.Bind(k, run_id).Bind(k + 1, ids.at(v.sample)).Bind(k + 2, v.method).Bind(k + 3, v.metric);
            ins.Bind(k + 4, v.value);
          }
          ins.Run();
        }
      }
    });
  }
}

std::vector<MetricValue> AnnotationStore::Metrics(const std::string& run_id) const {
  Stmt s = StoreAccess(*this).Prepare(
      "SELECT m.run_id, s.name, m.method, m.metric, m.value FROM metrics m JOIN samples s ON s.id = m.sample_id "
      "WHERE m.run_id = ? ORDER BY s.name, m.method, m.metric");
  s.Bind(1, run_id);
  std::vector<MetricValue> out;
  while (s.Step()) out.push_back(MetricValue{s.Text(0), s.Text(1), s.Text(2), s.Text(3), s.Double(4)});
  return out;
}

// ---------------------------------------------------------------------------------------------
// Audit, status, dump

std::vector<AuditEntry> AnnotationStore::AuditLog(const std::string& sample, int limit) const {
  StoreAccess a(*this);
  std::string sql =
      "SELECT l.id, l.time, l.actor, l.action, coalesce(s.name, ''), l.details_json FROM audit_log l "
      "LEFT JOIN samples s ON s.id = l.sample_id";
  if (!sample.empty()) sql += " WHERE l.sample_id = ?";
  sql += " ORDER BY l.id DESC";
  if (limit >= 0) sql += fmt::format(" LIMIT {}", limit);
  Stmt s = a.Prepare(sql);
  if (!sample.empty()) s.Bind(1, a.SampleId(sample));
  std::vector<AuditEntry> out;
  while (s.Step()) {
    out.push_back(AuditEntry{s.Int(0), s.Text(1), s.Text(2), s.Text(3), s.Text(4), nlohmann::json::parse(s.Text(5))});
  }
  std::reverse(out.begin(), out.end());
  return out;
}

StoreStatus AnnotationStore::Status() const {
  StoreAccess a(*this);
  StoreStatus st;
  auto scalar = [&](const char* sql) {
    Stmt s = a.Prepare(sql);
    s.Step();
    return s.Int(0);
  };
  st.samples = scalar("SELECT count(*) FROM samples");
  {
    Stmt s = a.Prepare("SELECT stage, count(DISTINCT sample_id), count(*) FROM object_poses GROUP BY stage");
    while (s.Step()) {
      st.samples_per_stage[s.Text(0)] = s.Int(1);
      st.poses_per_stage[s.Text(0)] = s.Int(2);
    }
  }
  {
    Stmt s = a.Prepare("SELECT category, count(*) FROM samples GROUP BY category");
    while (s.Step()) st.samples_per_category[s.Text(0)] = s.Int(1);
  }
  for (const char* target : {"human", "object"}) {
    Stmt s = a.Prepare(fmt::format(
        "SELECT coalesce((SELECT d.decision FROM decisions d WHERE d.sample_id = s.id AND d.target = '{}' AND "
        "d.revoked_at IS NULL ORDER BY d.id DESC LIMIT 1), 'undecided') AS latest, count(*) FROM samples s "
        "GROUP BY latest",
        target));
    while (s.Step()) st.decisions[std::string(target) + ":" + s.Text(0)] = s.Int(1);
  }
  st.samples_with_contacts = scalar("SELECT count(DISTINCT sample_id) FROM contact_parts");
  st.samples_cannot_annotate = scalar("SELECT count(DISTINCT sample_id) FROM cannot_annotate WHERE revoked_at IS NULL");
  {
    Stmt s = a.Prepare("SELECT count(*) FROM leases WHERE expires_at_ms > ?");
    s.Bind(1, NowMs());
    s.Step();
    st.active_leases = s.Int(0);
  }
  st.runs = scalar("SELECT count(*) FROM runs");
  {
    Stmt s = a.Prepare(
        "SELECT tool, version, count(*), max(started_at) FROM runs GROUP BY tool, version "
        "ORDER BY tool, version");
    while (s.Step()) st.runs_per_version.push_back({s.Text(0), s.Text(1), s.Text(3), s.Int(2)});
  }
  st.annotators = scalar("SELECT count(*) FROM annotators");
  return st;
}

// ---------------------------------------------------------------------------------------------
// Asset blobs (schema 5)

namespace {

// zlib level 6 of `bytes`.
std::vector<std::uint8_t> Deflate(std::string_view bytes) {
  uLongf n = compressBound(static_cast<uLong>(bytes.size()));
  std::vector<std::uint8_t> out(n);
  const int rc =
      compress2(out.data(), &n, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uLong>(bytes.size()), 6);
  HOI_CHECK(rc == Z_OK, "zlib compress failed ({})", rc);
  out.resize(n);
  return out;
}

// zlib's output of `data` into at most `max_size` bytes; throws naming `what` when it does not
// inflate (or to more). exact: it must give exactly max_size bytes.
std::string Uncompress(const std::vector<std::uint8_t>& data, std::int64_t max_size, bool exact,
                       const std::string& what) {
  HOI_CHECK(max_size >= 0 && max_size < (std::int64_t{1} << 34), "{}: blob size {} is not plausible", what, max_size);
  std::string out(static_cast<std::size_t>(max_size), '\0');
  uLongf n = static_cast<uLongf>(max_size);
  const int rc = uncompress(reinterpret_cast<Bytef*>(out.data()), &n, data.data(), static_cast<uLong>(data.size()));
  if (rc != Z_OK || (exact && n != static_cast<uLongf>(max_size))) {
    HOI_THROW("{}: blob does not decompress to its {} bytes (zlib {}); the store is damaged", what, max_size, rc);
  }
  out.resize(n);
  return out;
}

// The file's bytes of a blob row (data, codec, transform, size of the file); throws naming
// `what` when they cannot be had. The caller checks the SHA-256.
std::string DecodeBlob(const std::vector<std::uint8_t>& data, const std::string& codec, const std::string& transform,
                       std::int64_t size, const std::string& what) {
  HOI_CHECK(codec == "zlib" || codec == "none", "{}: unknown blob codec '{}'", what, codec);
  HOI_CHECK(transform.empty() || transform == "obj-columns", "{}: unknown blob transform '{}'", what, transform);
  // A transformed form is never longer than the file (EncodeBlob keeps it only then).
  std::string bytes =
      codec == "none" ? std::string(data.begin(), data.end()) : Uncompress(data, size, transform.empty(), what);
  if (!transform.empty()) bytes = mesh::UnpackObjText(bytes, what);
  HOI_CHECK(static_cast<std::int64_t>(bytes.size()) == size,
            "{}: blob gives {} bytes, not its {}; the store is damaged", what, bytes.size(), size);
  return bytes;
}

struct EncodedBlob {
  std::string codec = "none", transform;  // transform empty: the bytes themselves
  std::vector<std::uint8_t> data;
};

// The smallest of: the bytes, deflated, and (for OBJ text) deflated columns (PackObjText), the
// last only when it unpacks to the same bytes.
EncodedBlob EncodeBlob(std::string_view bytes, const std::string& name) {
  EncodedBlob out;
  out.data.assign(bytes.begin(), bytes.end());
  if (std::vector<std::uint8_t> z = Deflate(bytes); z.size() < out.data.size()) {
    out.codec = "zlib";
    out.data = std::move(z);
  }
  std::string ext = std::filesystem::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".obj") return out;
  const std::optional<std::string> packed = mesh::PackObjText(bytes);
  if (!packed || packed->size() > bytes.size() || mesh::UnpackObjText(*packed, name) != bytes) return out;
  if (std::vector<std::uint8_t> z = Deflate(*packed); z.size() < out.data.size()) {
    out = EncodedBlob{"zlib", "obj-columns", std::move(z)};
  }
  return out;
}

}  // namespace

static void InsertBlob(const StoreAccess& a, const std::string& sha, std::string_view bytes, const std::string& name) {
  EncodedBlob b = EncodeBlob(bytes, name);
  a.Prepare("INSERT INTO blobs(sha256, size, codec, data, transform) VALUES (?, ?, ?, ?, ?)")
      .Bind(1, sha)
      .Bind(2, static_cast<std::int64_t>(bytes.size()))
      .Bind(3, b.codec)
      .Bind(4, b.data)
      .BindTextOrNull(5, b.transform)
      .Run();
}

bool StoreAccess::HasBlob(const std::string& sha) const {
  Stmt s = Prepare("SELECT 1 FROM blobs WHERE sha256 = ?");
  s.Bind(1, sha);
  return s.Step();
}

std::string StoreAccess::ReadBlob(const std::string& sha, const std::string& what) const {
  Stmt s = Prepare("SELECT size, codec, data, coalesce(transform, '') FROM blobs WHERE sha256 = ?");
  s.Bind(1, sha);
  HOI_CHECK(s.Step(), "{}: its blob {} is missing from the store", what, sha);
  std::string bytes = DecodeBlob(s.Blob(2), s.Text(1), s.Text(3), s.Int(0), what);
  const std::string found = Sha256Hex(bytes);
  HOI_CHECK(found == sha, "{}: blob is corrupt (SHA-256 {} expected, {} found)", what, sha, found);
  return bytes;
}

namespace {}  // namespace

std::filesystem::path internal::BlobCacheDir() {
  if (const char* env = std::getenv("HOI_BLOB_CACHE"); env && *env) return env;
  const char* tmp = std::getenv("TMPDIR");
  return std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / fmt::format("hoikit-blobs-{}", ::getuid());
}

void AnnotationStore::AddSampleFile(const std::string& sample, const std::string& relative, std::string_view bytes) {
  HOI_CHECK(!relative.empty() && !std::filesystem::path(relative).is_absolute(),
            "store {}: sample file path '{}' must be relative to the dataset root", path_.string(), relative);
  const std::string sha = Sha256Hex(bytes);
  WriteTransaction([&] {
    StoreAccess a(*this);
    const std::int64_t id = a.SampleId(sample);
    {
      Stmt s = a.Prepare("SELECT sample_id, sha256 FROM sample_files WHERE path = ?");
      s.Bind(1, relative);
      if (s.Step()) {
        HOI_CHECK(s.Int(0) == id && s.Text(1) == sha, "store {}: file '{}' is already kept with other content",
                  path_.string(), relative);
        return;
      }
    }
    if (!a.HasBlob(sha)) InsertBlob(a, sha, bytes, relative);
    a.Prepare("INSERT INTO sample_files(sample_id, path, sha256) VALUES (?, ?, ?)")
        .Bind(1, id)
        .Bind(2, relative)
        .Bind(3, sha)
        .Run();
  });
}

std::optional<std::string> AnnotationStore::ReadSampleFile(const std::string& relative) const {
  StoreAccess a(*this);
  Stmt s = a.Prepare(
      "SELECT samples.name, sample_files.sha256 FROM sample_files JOIN samples ON samples.id = sample_files.sample_id "
      "WHERE sample_files.path = ?");
  s.Bind(1, relative);
  if (!s.Step()) return std::nullopt;
  return a.ReadBlob(s.Text(1), fmt::format("store {}: sample '{}' asset {}", path_.string(), s.Text(0), relative));
}

std::map<std::string, std::string> AnnotationStore::SampleFiles(const std::string& sample) const {
  StoreAccess a(*this);
  const std::int64_t id = a.SampleId(sample);
  std::map<std::string, std::string> out;
  Stmt s = a.Prepare("SELECT path, sha256 FROM sample_files WHERE sample_id = ? ORDER BY path");
  s.Bind(1, id);
  while (s.Step()) out[s.Text(0)] = s.Text(1);
  return out;
}

std::vector<AnnotationStore::FileProblem> AnnotationStore::VerifyFiles() const {
  StoreAccess a(*this);
  // Every kept file and every kept template (schema 11): sample, path, SHA-256.
  std::vector<std::array<std::string, 3>> kept;
  {
    Stmt s = a.Prepare(
        "SELECT samples.name, sample_files.path, sample_files.sha256 FROM sample_files "
        "JOIN samples ON samples.id = sample_files.sample_id ORDER BY samples.name, sample_files.path");
    while (s.Step()) kept.push_back({s.Text(0), s.Text(1), s.Text(2)});
  }
  {
    Stmt s = a.Prepare(
        "SELECT samples.name, t.template_path, t.template_sha256 FROM template_assignments t "
        "JOIN samples ON samples.id = t.sample_id WHERE t.template_sha256 IS NOT NULL ORDER BY samples.name, t.id");
    while (s.Step()) kept.push_back({s.Text(0), "template " + s.Text(1), s.Text(2)});
  }
  std::vector<FileProblem> out;
  for (const auto& [sample, path, sha] : kept) {
    FileProblem p{sample, path, ""};
    if (!a.HasBlob(sha)) {
      p.reason = "its blob is missing from the store";
    } else {
      try {
        a.ReadBlob(sha, "blob");
      } catch (const Error& e) {
        p.reason = e.what();
      }
    }
    if (!p.reason.empty()) out.push_back(std::move(p));
  }
  Stmt m = a.Prepare("SELECT name, missing_files FROM samples WHERE missing_files IS NOT NULL ORDER BY name");
  while (m.Step()) {
    for (const auto& f : nlohmann::json::parse(m.Text(1))) {
      out.push_back({m.Text(0), f.get<std::string>(),
                     "missing from the dataset root when the store was migrated (to schema 5: a sample file; to "
                     "schema 11: a template or mask file); not kept in the store"});
    }
  }
  return out;
}

std::string AnnotationStore::ContentDump() const {
  StoreAccess a(*this);
  internal::Connection& c = connection();
  std::string out = fmt::format("user_version {}\n", schema_version());
  for (const auto& table : c.Tables()) {
    // Derived data that is replaced in place (queue figures, the import's stat signatures) is
    // not content: recomputing it changes no record.
    if (table == "queue_scores" || table == "import_stat_signatures") continue;
    out += "== " + table + "\n";
    // Primary-key order (the same on both backends; every record table has a key).
    std::string order;
    for (const std::string& col : c.PrimaryKey(table)) order += (order.empty() ? "\"" : ", \"") + col + "\"";
    Stmt s = a.Prepare("SELECT * FROM \"" + table + "\"" + (order.empty() ? "" : " ORDER BY " + order));
    while (s.Step()) {
      for (int col = 0; col < s.ColumnCount(); ++col) {
        if (col) out += " | ";
        out += s.ColumnName(col) + "=";
        switch (s.Type(col)) {
          case internal::ValueType::kNull:
            out += "NULL";
            break;
          case internal::ValueType::kInteger:
            out += std::to_string(s.Int(col));
            break;
          case internal::ValueType::kReal:
            out += fmt::format("{:.17g}", s.Double(col));
            break;
          case internal::ValueType::kBlob: {
            const auto b = s.Blob(col);
            out += fmt::format("blob[{}:{:016x}]", b.size(), Fnv1a64(b.data(), b.size()));
            break;
          }
          default:
            out += s.Text(col);
        }
      }
      out += "\n";
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

nlohmann::json Sim3ToJson(const geometry::Sim3& sim3) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) r.push_back({sim3.rotation(i, 0), sim3.rotation(i, 1), sim3.rotation(i, 2)});
  return {{"R", r}, {"t", {sim3.translation.x(), sim3.translation.y(), sim3.translation.z()}}, {"s", sim3.scale}};
}

geometry::Sim3 Sim3FromJson(const nlohmann::json& j, const std::string& what) {
  HOI_CHECK(j.is_object() && j.contains("R") && j.contains("t") && j.contains("s"),
            "{}: a pose needs keys R (3×3), t (3) and s", what);
  const JsonView pose(j, what);
  geometry::Sim3 out;
  out.rotation = ReadMatrix<3, 3>(pose.At("R"));
  out.translation = ReadVector<3>(pose.At("t"));
  out.scale = ReadFinite(pose.At("s"));
  HOI_CHECK(out.IsValid(), "{}: not a valid similarity (s <= 0 or R not a rotation)", what);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Internal restore / history functions (manifest import and export).

namespace internal {

std::string HashBytes(std::string_view bytes) {
  return fmt::format("fnv1a64:{:016x}", Fnv1a64(bytes.data(), bytes.size()));
}

void FillMeshVersionHashes(AnnotationStore& store) {
  StoreAccess a(store);
  const std::string root = store.dataset_root();
  std::vector<std::pair<std::int64_t, std::string>> rows;
  {
    Stmt s = a.Prepare("SELECT id, path FROM object_mesh_versions WHERE content_hash = '' AND path IS NOT NULL");
    while (s.Step()) rows.emplace_back(s.Int(0), s.Text(1));
  }
  for (const auto& [id, rel] : rows) {
    const std::filesystem::path file = std::filesystem::path(rel).is_absolute() || root.empty()
                                           ? std::filesystem::path(rel)
                                           : std::filesystem::path(root) / rel;
    if (!std::filesystem::is_regular_file(file)) continue;  // stays '' (unknown)
    a.Prepare("UPDATE object_mesh_versions SET content_hash = ? WHERE id = ?")
        .Bind(1, HashBytes(ReadFileToString(file)))
        .Bind(2, id)
        .Run();
  }
}

void PullSampleFiles(AnnotationStore& store) {
  StoreAccess a(store);
  const std::string root = store.dataset_root();
  std::vector<std::pair<std::int64_t, std::string>> samples;
  {
    Stmt s = a.Prepare("SELECT id, name FROM samples ORDER BY id");
    while (s.Step()) samples.emplace_back(s.Int(0), s.Text(1));
  }
  for (const auto& [id, name] : samples) {
    const SampleAssets assets = store.GetAssets(name);
    std::set<std::string> files;
    for (const std::string* rel :
         {&assets.image, &assets.person_mask, &assets.object_mask, &assets.object_mask_refine, &assets.depth,
          &assets.human_mesh, &assets.object_mesh, &assets.smplx_parameters_file}) {
      if (!rel->empty() && !std::filesystem::path(*rel).is_absolute()) files.insert(*rel);
    }
    {
      Stmt s = a.Prepare("SELECT path FROM object_mesh_versions WHERE sample_id = ? AND path IS NOT NULL");
      s.Bind(1, id);
      while (s.Step()) {
        if (!std::filesystem::path(s.Text(0)).is_absolute()) files.insert(s.Text(0));
      }
    }
    {
      Stmt s = a.Prepare("SELECT path FROM mask_versions WHERE sample_id = ? AND path IS NOT NULL");
      s.Bind(1, id);
      while (s.Step()) {
        if (!s.Text(0).empty() && !std::filesystem::path(s.Text(0)).is_absolute()) files.insert(s.Text(0));
      }
    }
    // The rest of the sample folder, as an import would keep it.
    std::error_code ec;
    if (!assets.image.empty() && !root.empty()) {
      const std::filesystem::path dir = std::filesystem::path(assets.image).parent_path();
      for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(root) / dir, ec)) {
        if (e.is_regular_file(ec)) files.insert((dir / e.path().filename()).generic_string());
      }
    }
    nlohmann::json missing = nlohmann::json::array();
    for (const std::string& rel : files) {
      const std::filesystem::path file = std::filesystem::path(root) / rel;
      if (root.empty() || !std::filesystem::is_regular_file(file, ec)) {
        missing.push_back(rel);
        continue;
      }
      store.AddSampleFile(name, rel, ReadFileToString(file));
    }
    if (!missing.empty()) {
      a.Prepare("UPDATE samples SET missing_files = ? WHERE id = ?").Bind(1, missing.dump()).Bind(2, id).Run();
      a.Audit("system", "migrate_missing_files", id, {{"files", missing}});
    }
  }
}

void PullTemplatesAndMaskFiles(AnnotationStore& store) {
  StoreAccess a(store);
  std::map<std::int64_t, std::vector<std::string>> missing;  // sample id → files not found
  // The bytes of `path` as the store resolves it (a kept sample file, else under the dataset root
  // or absolute); nullopt when there is no such file.
  const auto read = [&](const std::string& path) -> std::optional<std::string> {
    try {
      const std::filesystem::path file = store.Resolve(path);
      std::error_code ec;
      if (!file.empty() && std::filesystem::is_regular_file(file, ec)) return ReadFileToString(file);
    } catch (const Error&) {
    }
    return std::nullopt;
  };
  // Each row (id, sample id, path) of `sql` whose file can be read is handed to `keep` with the
  // bytes; the others are listed as missing for their sample.
  const auto pull =
      [&](const char* sql,
          const std::function<void(std::int64_t, std::int64_t, const std::string&, const std::string&)>& keep) {
        std::vector<std::tuple<std::int64_t, std::int64_t, std::string>> rows;
        {
          Stmt s = a.Prepare(sql);
          while (s.Step()) rows.emplace_back(s.Int(0), s.Int(1), s.Text(2));
        }
        for (const auto& [id, sample_id, path] : rows) {
          if (const std::optional<std::string> bytes = read(path)) {
            keep(id, sample_id, path, *bytes);
          } else {
            missing[sample_id].push_back(path);
          }
        }
      };
  pull("SELECT id, sample_id, template_path FROM template_assignments WHERE template_sha256 IS NULL ORDER BY id",
       [&](std::int64_t id, std::int64_t, const std::string& path, const std::string& bytes) {
         const std::string sha = Sha256Hex(bytes);
         if (!a.HasBlob(sha)) InsertBlob(a, sha, bytes, path);
         a.Prepare("UPDATE template_assignments SET template_sha256 = ? WHERE id = ?").Bind(1, sha).Bind(2, id).Run();
       });
  pull(
      "SELECT id, sample_id, path FROM mask_versions WHERE png IS NULL AND path IS NOT NULL "
      "AND path NOT IN (SELECT path FROM sample_files) ORDER BY id",
      [&](std::int64_t id, std::int64_t sample_id, const std::string& path, const std::string& bytes) {
        a.Prepare("UPDATE mask_versions SET png = ?, path = NULL WHERE id = ?")
            .Bind(1, std::vector<std::uint8_t>(bytes.begin(), bytes.end()))
            .Bind(2, id)
            .Run();
        a.Audit("system", "migrate_mask_file", sample_id, {{"mask_version_id", id}, {"path", path}});
      });
  for (const auto& [sample_id, files] : missing) {
    nlohmann::json list = nlohmann::json::array();
    {
      Stmt s = a.Prepare("SELECT missing_files FROM samples WHERE id = ?");
      s.Bind(1, sample_id);
      if (s.Step() && !s.IsNull(0)) list = nlohmann::json::parse(s.Text(0));
    }
    for (const std::string& f : files) list.push_back(f);
    a.Prepare("UPDATE samples SET missing_files = ? WHERE id = ?").Bind(1, list.dump()).Bind(2, sample_id).Run();
    a.Audit("system", "migrate_missing_files", sample_id, {{"files", files}});
  }
}

void RestoreObjectMeshVersion(AnnotationStore& store, const std::string& sample, const ObjectMeshVersion& v,
                              const std::string& obj_text, const std::string& actor) {
  StoreAccess a(store);
  const std::int64_t sid = a.SampleId(sample);
  if (v.version == 1) {
    // Version 1 is the re-imported file (AddSample); keep the original's record of it.
    const bool no_author = v.author.annotator.empty() && v.author.run_id.empty();
    std::optional<std::int64_t> annotator;
    std::string run;
    if (!no_author) std::tie(annotator, run) = a.AuthorIds(v.author);
    a.Prepare(
         "UPDATE object_mesh_versions SET source = ?, content_hash = ?, source_file = ?, annotator_id = ?, "
         "run_id = ?, created_at = ? WHERE sample_id = ? AND version = 1")
        .Bind(1, v.source.empty() ? std::string(kMeshSourceImport) : v.source)
        .Bind(2, v.content_hash)
        .BindTextOrNull(3, v.source_file)
        .BindOptional(4, annotator)
        .BindTextOrNull(5, run)
        .Bind(6, v.created_at.empty() ? NowIso8601() : v.created_at)
        .Bind(7, sid)
        .Run();
    a.Audit(actor, "restore_object_mesh_version", sid, {{"version", 1}});
    return;
  }
  HOI_CHECK(v.version == a.LatestMeshVersion(sid) + 1,
            "store {}: restored object mesh version {} of '{}' does not "
            "follow version {}",
            a.path, v.version, sample, a.LatestMeshVersion(sid));
  CheckObjText(obj_text, fmt::format("restored object mesh v{} of sample '{}'", v.version, sample));
  ObjectMeshVersion row = v;
  if (row.author.annotator.empty() && row.author.run_id.empty()) row.author.annotator = actor;
  if (row.source.empty()) row.source = kMeshSourceReconstruction;
  InsertMeshVersion(a, sid, v.version, row, obj_text, v.created_at.empty() ? NowIso8601() : v.created_at);
  a.Audit(actor, "restore_object_mesh_version", sid, {{"version", v.version}, {"source", row.source}});
}

void RestorePose(AnnotationStore& store, const std::string& sample, const ObjectPose& pose, const std::string& actor) {
  StoreAccess a(store);
  HOI_CHECK(!pose.stage.empty() && pose.object_from_canonical.IsValid(),
            "store {}: invalid restored pose of sample '{}'", a.path, sample);
  const std::int64_t sid = a.SampleId(sample);
  auto [annotator, run] = a.AuthorIds(pose.author);
  const int version = a.CheckedMeshVersion(sid, sample, pose.mesh_version);
  Stmt s = a.Prepare(
      "INSERT INTO object_poses(sample_id, stage, r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz, "
      "scale, annotator_id, run_id, created_at, mesh_version) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  const auto& p = pose.object_from_canonical;
  s.Bind(1, sid).Bind(2, pose.stage);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s.Bind(3 + 3 * r + c, p.rotation(r, c));
  }
  s.Bind(12, p.translation.x()).Bind(13, p.translation.y()).Bind(14, p.translation.z()).Bind(15, p.scale);
  s.BindOptional(16, annotator).BindTextOrNull(17, run);
  s.Bind(18, pose.created_at.empty() ? NowIso8601() : pose.created_at).Bind(19, version);
  s.Run();
  nlohmann::json details = Sim3ToJson(p);
  details["stage"] = pose.stage;
  details["author"] = pose.author.ToString();
  a.Audit(actor, "restore_pose", sid, details);
}

void RestoreDecision(AnnotationStore& store, const std::string& sample, const DecisionRow& row,
                     const std::string& actor) {
  StoreAccess a(store);
  const std::int64_t sid = a.SampleId(sample);
  const std::int64_t aid = a.AnnotatorIdInTxn(row.annotator, actor);
  std::optional<std::int64_t> revoked_by;
  if (!row.revoked_by.empty()) revoked_by = a.AnnotatorIdInTxn(row.revoked_by, actor);
  a.Prepare(
       "INSERT INTO decisions(sample_id, target, decision, annotator_id, created_at, revoked_at, revoked_by, "
       "revoke_reason) VALUES (?,?,?,?,?,?,?,?)")
      .Bind(1, sid)
      .Bind(2, ToString(row.target))
      .Bind(3, ToString(row.decision))
      .Bind(4, aid)
      .Bind(5, row.created_at.empty() ? NowIso8601() : row.created_at)
      .BindTextOrNull(6, row.revoked_at)
      .BindOptional(7, revoked_by)
      .BindTextOrNull(8, row.revoke_reason)
      .Run();
  a.Audit(actor, "restore_decision", sid,
          {{"target", ToString(row.target)}, {"decision", ToString(row.decision)}, {"annotator", row.annotator}});
}

namespace {
std::optional<std::int64_t> RevokerId(StoreAccess& a, const std::string& revoked_at, const std::string& revoked_by,
                                      const std::string& actor) {
  if (revoked_at.empty()) return std::nullopt;
  return a.AnnotatorIdInTxn(revoked_by.empty() ? actor : revoked_by, actor);
}
}  // namespace

void RestoreTemplate(AnnotationStore& store, const std::string& sample, const TemplateAssignment& t,
                     const std::string& actor, std::optional<std::string_view> bytes) {
  StoreAccess a(store);
  const std::int64_t sid = a.SampleId(sample);
  const std::int64_t aid = a.AnnotatorIdInTxn(t.annotator, actor);
  std::string sha = t.template_sha256;
  if (bytes) {
    sha = Sha256Hex(*bytes);
    HOI_CHECK(t.template_sha256.empty() || t.template_sha256 == sha,
              "store {}: template {} of '{}' has SHA-256 {}, not the {} its record names", a.path, t.template_path,
              sample, sha, t.template_sha256);
    if (!a.HasBlob(sha)) InsertBlob(a, sha, *bytes, t.template_path);
  } else if (!sha.empty() && !a.HasBlob(sha)) {
    sha.clear();  // the bytes did not come along: the record stays, not kept
  }
  a.Prepare(
       "INSERT INTO template_assignments(sample_id, template_path, annotator_id, created_at, revoked_at, "
       "revoked_by, template_sha256) VALUES (?,?,?,?,?,?,?)")
      .Bind(1, sid)
      .Bind(2, t.template_path)
      .Bind(3, aid)
      .Bind(4, t.created_at.empty() ? NowIso8601() : t.created_at)
      .BindTextOrNull(5, t.revoked_at)
      .BindOptional(6, RevokerId(a, t.revoked_at, t.revoked_by, actor))
      .BindTextOrNull(7, sha)
      .Run();
  a.Audit(actor, "restore_template", sid, {{"template_path", t.template_path}, {"sha256", sha}});
}

void RestoreMask(AnnotationStore& store, const std::string& sample, const MaskVersion& m, const std::string& actor) {
  StoreAccess a(store);
  CheckMaskKind(a.path, m.kind);
  HOI_CHECK(!m.png.empty(), "store {}: restored {} mask v{} of '{}' has no bytes", a.path, m.kind, m.version, sample);
  const std::int64_t sid = a.SampleId(sample);
  const std::int64_t aid = a.AnnotatorIdInTxn(m.annotator, actor);
  a.Prepare(
       "INSERT INTO mask_versions(sample_id, kind, version, png, path, annotator_id, created_at, offset_x, "
       "offset_y, revoked_at, revoked_by) VALUES (?,?,?,?,NULL,?,?,?,?,?,?)")
      .Bind(1, sid)
      .Bind(2, m.kind)
      .Bind(3, m.version)
      .Bind(4, m.png)
      .Bind(5, aid)
      .Bind(6, m.created_at.empty() ? NowIso8601() : m.created_at)
      .Bind(7, static_cast<std::int64_t>(m.offset_x))
      .Bind(8, static_cast<std::int64_t>(m.offset_y))
      .BindTextOrNull(9, m.revoked_at)
      .BindOptional(10, RevokerId(a, m.revoked_at, m.revoked_by, actor))
      .Run();
  a.Audit(actor, "restore_mask_version", sid, {{"kind", m.kind}, {"version", m.version}});
}

void RestoreContact(AnnotationStore& store, const std::string& sample, const ContactParts& c,
                    const std::string& actor) {
  StoreAccess a(store);
  const std::int64_t sid = a.SampleId(sample);
  for (int id : c.part_ids) {
    HOI_CHECK(id >= 0 && id < 34, "store {}: contact part id {} of sample '{}' is outside [0, 34)", a.path, id, sample);
  }
  auto [annotator, run] = a.AuthorIds(c.author);
  a.Prepare(
       "INSERT INTO contact_parts(sample_id, parts_json, part_map_version, annotator_id, run_id, created_at) "
       "VALUES (?,?,?,?,?,?)")
      .Bind(1, sid)
      .Bind(2, nlohmann::json(c.part_ids).dump())
      .Bind(3, c.part_map_version)
      .BindOptional(4, annotator)
      .BindTextOrNull(5, run)
      .Bind(6, c.created_at.empty() ? NowIso8601() : c.created_at)
      .Run();
  a.Audit(actor, "restore_contact_parts", sid, {{"parts", c.part_ids}});
}

void RestoreTriplet(AnnotationStore& store, const std::string& sample, const HoiTriplet& t, const std::string& actor) {
  StoreAccess a(store);
  const std::int64_t sid = a.SampleId(sample);
  const std::int64_t aid = a.AnnotatorIdInTxn(t.annotator, actor);
  a.Prepare(
       "INSERT INTO hoi_triplets(sample_id, verb, object, annotator_id, created_at) VALUES (?,?,?,?,?) "
       "ON CONFLICT DO NOTHING")
      .Bind(1, sid)
      .Bind(2, t.verb)
      .Bind(3, t.object)
      .Bind(4, aid)
      .Bind(5, t.created_at.empty() ? NowIso8601() : t.created_at)
      .Run();
  a.Audit(actor, "restore_triplet", sid, {{"verb", t.verb}, {"object", t.object}});
}

bool RestoreRun(AnnotationStore& store, const Run& run, const std::string& actor) {
  StoreAccess a(store);
  Stmt s = a.Prepare("SELECT 1 FROM runs WHERE id = ?");
  s.Bind(1, run.id);
  if (s.Step()) return false;
  a.Prepare("INSERT INTO runs(id, tool, config_json, version, started_at, finished_at, status) VALUES (?,?,?,?,?,?,?)")
      .Bind(1, run.id)
      .Bind(2, run.tool)
      .Bind(3, run.config.dump())
      .Bind(4, run.version)
      .Bind(5, run.started_at)
      .BindTextOrNull(6, run.finished_at)
      .Bind(7, run.status)
      .Run();
  a.Audit(actor, "restore_run", std::nullopt, {{"run_id", run.id}, {"tool", run.tool}});
  return true;
}

void RestoreMetric(AnnotationStore& store, const MetricValue& m) {
  StoreAccess a(store);
  HOI_CHECK(std::isfinite(m.value), "store {}: restored metric '{}' is not finite", a.path, m.metric);
  const std::int64_t sid = a.SampleId(m.sample);
  a.Prepare(internal::kUpsertMetric)
      .Bind(1, m.run_id)
      .Bind(2, sid)
      .Bind(3, m.method)
      .Bind(4, m.metric)
      .Bind(5, m.value)
      .Run();
}

std::vector<DecisionRow> AllDecisions(const AnnotationStore& store, const std::string& sample) {
  StoreAccess a(store);
  Stmt s = a.Prepare(
      "SELECT d.target, d.decision, a.name, d.created_at, d.revoked_at, coalesce(r.name, ''), "
      "coalesce(d.revoke_reason, '') FROM decisions d "
      "JOIN annotators a ON a.id = d.annotator_id LEFT JOIN annotators r ON r.id = d.revoked_by "
      "WHERE d.sample_id = ? ORDER BY d.id");
  s.Bind(1, a.SampleId(sample));
  std::vector<DecisionRow> out;
  while (s.Step()) {
    out.push_back(DecisionRow{ParseDecisionTarget(s.Text(0)), ParseDecision(s.Text(1)), s.Text(2), s.Text(3), s.Text(4),
                              s.Text(5), s.Text(6)});
  }
  return out;
}

std::vector<TemplateAssignment> AllTemplates(const AnnotationStore& store, const std::string& sample) {
  StoreAccess a(store);
  Stmt s = a.Prepare(std::string(kTemplateSelect) + "ORDER BY t.id");
  s.Bind(1, a.SampleId(sample));
  std::vector<TemplateAssignment> out;
  while (s.Step()) out.push_back(TemplateFromRow(s));
  return out;
}

std::vector<MaskVersion> AllMasks(const AnnotationStore& store, const std::string& sample, const std::string& kind) {
  StoreAccess a(store);
  Stmt s = a.Prepare(std::string(kMaskSelect) + "ORDER BY m.version");
  s.Bind(1, a.SampleId(sample)).Bind(2, kind);
  std::vector<MaskVersion> out;
  while (s.Step()) out.push_back(MaskFromRow(s));
  return out;
}

std::vector<CannotAnnotateFlag> AllCannotAnnotate(const AnnotationStore& store, const std::string& sample) {
  StoreAccess a(store);
  Stmt s = a.Prepare(std::string(kFlagSelect) + "ORDER BY c.id");
  s.Bind(1, a.SampleId(sample));
  std::vector<CannotAnnotateFlag> out;
  while (s.Step()) out.push_back(FlagFromRow(s));
  return out;
}

void RestoreCannotAnnotate(AnnotationStore& store, const std::string& sample, const CannotAnnotateFlag& f,
                           const std::string& actor) {
  StoreAccess a(store);
  HOI_CHECK(!f.reason.empty(), "store {}: restored 'cannot annotate' flag of '{}' has no reason", a.path, sample);
  const std::int64_t sid = a.SampleId(sample);
  const std::int64_t aid = a.AnnotatorIdInTxn(f.annotator.empty() ? actor : f.annotator, actor);
  a.Prepare(
       "INSERT INTO cannot_annotate(sample_id, reason, annotator_id, created_at, revoked_at, revoked_by) "
       "VALUES (?,?,?,?,?,?)")
      .Bind(1, sid)
      .Bind(2, f.reason)
      .Bind(3, aid)
      .Bind(4, f.created_at.empty() ? NowIso8601() : f.created_at)
      .BindTextOrNull(5, f.revoked_at)
      .BindOptional(6, RevokerId(a, f.revoked_at, f.revoked_by, actor))
      .Run();
  a.Audit(actor, "restore_cannot_annotate", sid, {{"reason", f.reason}});
}

std::vector<ObjectPose> AllPoses(const AnnotationStore& store, const std::string& sample) {
  StoreAccess a(store);
  Stmt s = a.Prepare(
      fmt::format("SELECT {} FROM object_poses p LEFT JOIN annotators a ON a.id = p.annotator_id WHERE p.sample_id = ? "
                  "ORDER BY p.id",
                  kPoseColumns));
  s.Bind(1, a.SampleId(sample));
  std::vector<ObjectPose> out;
  while (s.Step()) out.push_back(PoseFromRow(s));
  return out;
}

}  // namespace internal

}  // namespace hoi::store
