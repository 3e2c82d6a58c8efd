#pragma once
// The annotation store: samples and their assets, object poses per stage, filter decisions,
// edited masks, contact parts, HOI triplets, annotators, work leases, runs with per-sample
// metrics, and an audit log of every change. Two backends keep the same records with the same
// semantics: an SQLite file (one .hoidb per dataset; the embedded default) and a PostgreSQL
// database opened by a URL (`postgresql://user@host:port/dbname`, or
// `postgresql:///dbname?host=/socket/dir`) for a team on many machines.
//
// Concurrency: one database connection per AnnotationStore object; an object is not shared
// across threads (each thread or process opens its own). Every write is one transaction that
// also writes its audit_log row, rolled back on exception; writers run one at a time (SQLite:
// BEGIN IMMEDIATE, the file in WAL mode with foreign keys on; PostgreSQL: a transaction-level
// advisory lock), except lease claims, which on PostgreSQL lock the claimed rows themselves
// (SELECT … FOR UPDATE SKIP LOCKED) and run beside other writers. A write that waits longer
// than OpenOptions::busy_timeout_ms for another writer throws hoi::Error naming the store and
// "database is locked" (SQLite) or "lock timeout" (PostgreSQL); the store is then unchanged. A
// lost server connection, or a PostgreSQL server that does not answer in time (the statement
// timeout + 2 s, 5 min without one; the URL's reply_timeout_ms), fails the operation with a
// hoi::Error saying so; the unfinished transaction is not committed, and the next operation
// outside a transaction connects anew (schemas/README.md, "Timeouts of a PostgreSQL store").
//
// Poses: `object_from_canonical` maps one version of the sample's canonical object mesh
// (ObjectPose::mesh_version; version 1 is SampleAssets::object_mesh, later versions come from
// re-reconstruction, see ObjectMeshVersion; vertices in metres) to the posed object in the
// dataset's body frame (the frame of h_mesh.obj; camera frame = body frame + smplx cam_trans):
// posed = s·R·canonical + t. Load a version's mesh with LoadObjectMesh (object_meshes.h).
//
// Samples are addressed by name "<category>/<sample_id>"; an unknown name throws hoi::Error.
//
// Assets (schema 5): the store keeps every file a sample was imported from as a
// content-addressed blob (SHA-256, zlib) named by its path relative to dataset_root
// (AddSampleFile). Resolve() hands out a copy verified against its hash, so after import no
// tool reads the dataset folder: it may be edited or deleted and every tool gives the same
// answer.

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "hoi/geometry/sim3.h"

struct sqlite3;

namespace hoi::store {

namespace internal {
class Connection;
}

// Highest schema version (PRAGMA user_version) this build knows; migrations 1..kSchemaVersion
// are embedded from schemas/NNNN_*.sql at build time.
int SchemaVersion();

// Known stages (stages are free strings; these are the ones the tools write).
inline constexpr const char* kStageCoarse = "coarse";
inline constexpr const char* kStageBlender = "blender";
inline constexpr const char* kStageFine = "fine";
inline constexpr const char* kStageOptimized = "optimized";
inline constexpr const char* kStageGroundTruth = "ground_truth";
inline constexpr const char* kStageInput = "input";  // hoi-coarse's start pose (docs/coarse.md)

enum class DecisionTarget { kHuman, kObject };
enum class Decision { kPass, kDelete, kNeedsReconstruction };
// "human"/"object" and "pass"/"delete"/"needs_reconstruction"; parsing throws on other text.
std::string ToString(DecisionTarget target);
std::string ToString(Decision decision);
DecisionTarget ParseDecisionTarget(const std::string& text);
Decision ParseDecision(const std::string& text);

struct OpenOptions {
  bool create = false;         // create the file (and apply all migrations) when absent; for a
                               // PostgreSQL store: let an empty database become one
  bool readonly = false;       // open read-only (no migration; refuses an outdated schema)
  int busy_timeout_ms = 5000;  // how long a write waits for another writer
  // PostgreSQL: a statement that runs longer fails (hoi::Error naming the store and "statement
  // timeout"); 0: no limit. SQLite statements are not limited.
  int statement_timeout_ms = 0;
};

// Whether `location` names a PostgreSQL store: a libpq connection URI "postgresql://…" (or
// "postgres://…"); anything else is an SQLite file path.
bool IsPostgresLocation(std::string_view location);
// For a CLI's store argument (CLI11 ->check): "" when `location` is a PostgreSQL URL or an
// existing file; else "store <file>: no such file (create it with `hoi-store init <file>`)".
std::string StoreLocationError(const std::string& location);
// This machine's folder for one kind of a store's local files (kind "drafts": the apps' crash
// drafts; "cache": derived files such as decimated meshes): "<file>.<kind>" beside an SQLite
// file; for a PostgreSQL store $XDG_STATE_HOME/hoikit/<kind>/<the URL without its password,
// '/' and other non-name characters as '_'> ($XDG_STATE_HOME: ~/.local/state).
std::filesystem::path LocalDir(const std::string& location, const std::string& kind);

// Who made a change: an annotator name, or a run id (from BeginRun), or both.
struct Author {
  std::string annotator;
  std::string run_id;
  static Author Annotator(std::string name) { return {std::move(name), {}}; }
  static Author Run(std::string id) { return {{}, std::move(id)}; }
  // "annotator", "run:<id>" or "annotator (run:<id>)" — what the audit log records.
  std::string ToString() const;
};

// One stored queue ordering figure (AnnotationStore::QueueScores).
struct QueueScore {
  std::string basis;  // what the value was computed from; a mismatch means stale
  double value = 0;
  std::string computed_at;  // ISO 8601 UTC (set by PutQueueScores)
};

struct Sample {
  std::int64_t id = 0;
  std::string name;  // "<category>/<sample_id>", unique
  std::string category;
  std::string sample_id;   // folder name of the sample
  std::string created_at;  // ISO 8601 UTC
};

// Files of a sample, as paths relative to the store's dataset_root (generic '/' form);
// empty when absent. Camera and parameters are stored as JSON.
struct SampleAssets {
  std::string image;  // image.jpg
  std::string person_mask;
  std::string object_mask;
  std::string object_mask_refine;                   // optional
  std::string depth;                                // optional depth.png
  std::string human_mesh;                           // h_mesh.obj (body frame)
  std::string object_mesh;                          // the canonical object mesh (poses map it to body frame)
  std::string smplx_parameters_file;                // smplx_parameters.json (kept for export)
  int image_width = 0, image_height = 0;            // pixels
  nlohmann::json camera;                            // hoi::camera::CameraToJson
  nlohmann::json smplx_params;                      // the parameter file's content as read
  std::optional<std::array<double, 4>> object_box;  // [x1, y1, x2, y2] pixels
  std::optional<std::array<double, 4>> human_box;   // [x1, y1, x2, y2] pixels
  std::string content_hash;                         // hash of the imported files (re-import detection)
};

struct SampleFilter {
  std::optional<std::string> category;
  std::optional<std::string> stage_present;       // has at least one pose of this stage
  std::optional<std::string> stage_absent;        // has no pose of this stage
  std::optional<DecisionTarget> decision_target;  // with `decision`: latest decision of target
  std::optional<Decision> decision;               // without target: either target
  bool undecided = false;                         // no decision at all for decision_target
                                                  // (or for both targets when unset)
  std::string name_prefix;                        // name starts with this
  // true: only samples flagged "cannot annotate" (current flag); false: only unflagged ones.
  std::optional<bool> cannot_annotate;
  // Only samples whose latest object mesh version has no pose of this stage (e.g. "coarse":
  // a new reconstruction that hoi-coarse has not placed yet).
  std::optional<std::string> stage_absent_for_latest_mesh;
  // Only samples back in the filter queue for a new reconstruction: latest object mesh
  // version >= 2 and no current object decision.
  bool new_reconstruction = false;
  // Only samples whose latest human and latest object decisions are both "pass" (passed
  // filtering: the alignment queue).
  bool passed_filtering = false;
  int limit = -1;  // -1: all
};

struct ObjectPose {
  std::int64_t id = 0;
  std::string stage;
  geometry::Sim3 object_from_canonical;  // posed = s·R·canonical + t, metres, body frame
  Author author;
  std::string created_at;  // ISO 8601 UTC
  int mesh_version = 1;    // the object mesh version this pose places
};

// One version of a sample's canonical object mesh. Version 1 is the imported mesh (a file,
// `path`); later versions are new reconstructions kept in the store as OBJ text. Meshes of
// different versions need not share a frame, scale or vertex count: every pose names its own.
inline constexpr const char* kMeshSourceImport = "import";
inline constexpr const char* kMeshSourceReconstruction = "reconstruction";
struct ObjectMeshVersion {
  std::int64_t id = 0;
  int version = 0;           // 1, 2, … per sample
  std::string source;        // kMeshSourceImport, kMeshSourceReconstruction, …
  std::string path;          // relative to dataset_root; empty when the mesh is in the store
  std::string content_hash;  // "fnv1a64:…" of the mesh file as read; empty when unknown
  std::string source_file;   // the file it was read from (provenance); may be empty
  Author author;             // empty for an imported version 1 (the audit log's add_sample names the importer)
  std::string created_at;    // ISO 8601 UTC
};

// The reason recorded when a new object mesh version sends a sample back to the filter queue.
inline constexpr const char* kReasonNewReconstruction = "new reconstruction";

struct DecisionRecord {
  std::int64_t id = 0;
  DecisionTarget target = DecisionTarget::kHuman;
  Decision decision = Decision::kPass;
  std::string annotator;
  std::string created_at;
  // Set on a revoked decision (an undo, or RevokeDecisions with its reason); empty otherwise.
  std::string revoked_at;
  std::string revoked_by;
  std::string revoke_reason;  // empty for an undo
};

struct TemplateAssignment {  // template mesh for re-reconstruction of the object
  std::int64_t id = 0;
  std::string template_path;  // relative to dataset_root (or absolute when outside it)
  std::string annotator;
  std::string created_at;
  std::string revoked_at;  // set when undone (RevokeLastTemplate); empty otherwise
  std::string revoked_by;
  // The template file's bytes as the store keeps them (schema 11; AnnotationStore::ReadTemplate):
  // SHA-256, or empty for an assignment whose file was missing when the store was migrated.
  std::string template_sha256;
};

// An edited mask. `kind` is "object" or "person". The PNG lives in the store (png) or, for a
// version recorded before schema 11 whose file is one of the sample's kept files, as that file
// (path relative to dataset_root, Resolve()d); exactly one of the two is set.
// The mask's canvas may be larger than the photo (an object cut by the photo's border can be
// painted beyond it): its pixel (0, 0) lies at image pixel (offset_x, offset_y), offsets ≤ 0,
// and the canvas covers the whole photo. A canvas of the image's size has offsets 0.
// LoadCurrentMask (sample_masks.h) crops the canvas to the photo for the tools.
struct MaskVersion {
  std::int64_t id = 0;
  std::string kind;
  int version = 0;                // 1, 2, … per sample and kind (never reused, also after undo)
  std::vector<std::uint8_t> png;  // encoded image bytes (any format OpenCV reads)
  std::string path;
  std::string annotator;
  std::string created_at;
  int offset_x = 0, offset_y = 0;  // image pixel of the canvas's (0, 0); ≤ 0
  std::string revoked_at;          // set when undone (RevokeLastMaskVersion); empty otherwise
  std::string revoked_by;
};

// The alignment annotator's "cannot annotate" flag (object unrecognisable, reconstruction
// unusable, …) with the reason given.
struct CannotAnnotateFlag {
  std::int64_t id = 0;
  std::string reason;
  std::string annotator;
  std::string created_at;
  std::string revoked_at;  // set when cleared; empty otherwise
  std::string revoked_by;
};

struct ContactParts {
  std::int64_t id = 0;
  std::vector<int> part_ids;  // 34-part ids (see hoi/body/part_map.h), sorted, unique
  std::string part_map_version;
  Author author;
  std::string created_at;
};

struct HoiTriplet {  // (sample's human, verb, object)
  std::string verb;
  std::string object;
  std::string annotator;
  std::string created_at;
};

struct Lease {
  std::string sample;  // sample name
  std::string task;    // e.g. "filter", "align"
  std::string annotator;
  std::string expires_at;  // ISO 8601 UTC
};

struct Run {
  std::string id;
  std::string tool;
  nlohmann::json config;
  std::string version;
  std::string started_at, finished_at;  // finished_at empty while running
  // "running", "ok", "failed", or what FinishRun got; "interrupted" for a run still marked
  // running whose owner process is gone from this host (schema 5).
  std::string status;
  std::string owner_host;  // the process that began (or took over) the run
  std::int64_t owner_pid = 0;
};

struct MetricValue {
  std::string run_id;
  std::string sample;  // sample name
  std::string method;  // e.g. "coarse", "optimized", "gs+depth"
  std::string metric;  // e.g. "co2", "chamfer_cm"
  double value = 0;
};

struct AuditEntry {
  std::int64_t id = 0;
  std::string time;
  std::string actor;
  std::string action;  // e.g. "add_pose", "set_decision", "import_sample"
  std::string sample;  // empty when not about one sample
  nlohmann::json details;
};

struct StoreStatus {
  std::int64_t samples = 0;
  std::map<std::string, std::int64_t> samples_per_stage;  // stage → samples with a pose of it
  std::map<std::string, std::int64_t> poses_per_stage;    // stage → pose rows
  // "human:pass", "object:delete", … → samples whose LATEST decision is that; plus
  // "human:undecided" / "object:undecided".
  std::map<std::string, std::int64_t> decisions;
  std::map<std::string, std::int64_t> samples_per_category;
  std::int64_t samples_with_contacts = 0;
  std::int64_t samples_cannot_annotate = 0;  // with a current "cannot annotate" flag
  std::int64_t active_leases = 0;
  std::int64_t runs = 0;
  // Runs per tool and hoikit version (runs.version: hoi::Version() of the tool that ran),
  // sorted by tool then version; last_started_at = the latest run's start (ISO 8601 UTC).
  struct RunVersion {
    std::string tool, version, last_started_at;
    std::int64_t runs = 0;
  };
  std::vector<RunVersion> runs_per_version;
  std::int64_t annotators = 0;
};

class AnnotationStore {
 public:
  // Opens (OpenOptions::create: creates) the store and migrates it to SchemaVersion() in one
  // transaction — the one way every tool opens a store. `location`: an SQLite file path, or a
  // PostgreSQL URL (IsPostgresLocation; the database must exist, `createdb`). Throws hoi::Error
  // naming the file or URL (without its password) when it is missing (without create), not a
  // hoikit store, of a newer schema version than this build knows, or the server is unreachable.
  static AnnotationStore Open(const std::filesystem::path& location, const OpenOptions& options = {});

  AnnotationStore(AnnotationStore&&) noexcept;
  AnnotationStore& operator=(AnnotationStore&&) noexcept;
  AnnotationStore(const AnnotationStore&) = delete;
  AnnotationStore& operator=(const AnnotationStore&) = delete;
  ~AnnotationStore();
  // Another connection to the same store, opened as this one was (never creating it): for a
  // thread of its own (a connection is never shared across threads), e.g. RunHeartbeat.
  AnnotationStore Reopen() const;

  // The absolute file path, or the URL without its password (what messages name).
  const std::filesystem::path& path() const { return path_; }
  bool is_postgres() const;
  int schema_version() const;  // of the open store (SQLite: PRAGMA user_version)

  // Absolute folder that asset paths are relative to; empty until set (first import/init).
  std::string dataset_root() const;
  void SetDatasetRoot(const std::filesystem::path& root, const std::string& actor = "system");
  // The file to read for `relative`: for a file the store keeps (AddSampleFile), a copy of its
  // blob in the blob cache ($HOI_BLOB_CACHE, else $TMPDIR/hoikit-blobs-<uid>/<sha256>/<name>),
  // verified against the SHA-256 on every call (hoi::Error naming the sample and the asset on a
  // mismatch); else dataset_root / relative. An absolute path is returned unchanged.
  std::filesystem::path Resolve(const std::string& relative) const;

  // Runs `body` in one write transaction (serialized with the store's other writers; ROLLBACK
  // and rethrow on exception). Calls of the methods below inside `body` join it (savepoints), so several
  // changes commit together or not at all.
  void WriteTransaction(const std::function<void()>& body);

  // --- annotators ---
  // Creates the annotator when new; returns its id. Throws on an empty name.
  std::int64_t EnsureAnnotator(const std::string& name);
  std::vector<std::string> Annotators() const;

  // --- samples and assets ---
  // Adds a sample with its assets; throws when the name exists or category/sample_id is empty.
  Sample AddSample(const std::string& category, const std::string& sample_id, const SampleAssets& assets,
                   const std::string& actor = "import");
  std::optional<Sample> FindSample(const std::string& name) const;
  Sample GetSample(const std::string& name) const;  // throws when unknown
  SampleAssets GetAssets(const std::string& name) const;
  std::vector<Sample> ListSamples(const SampleFilter& filter = {}) const;  // by name
  std::int64_t CountSamples() const;

  // --- kept files (schema 5) ---
  // Keeps `bytes` as the file `relative` (relative to dataset_root) of `sample`: one blob per
  // distinct content (SHA-256 of the bytes), zlib-compressed when smaller. Keeping the same
  // path again with the same content is a no-op; with other content it throws.
  void AddSampleFile(const std::string& sample, const std::string& relative, std::string_view bytes);
  // The bytes of a kept file, verified (hoi::Error naming the store, sample and asset when the
  // blob does not decompress or its SHA-256 differs); nullopt when the store keeps no such file.
  std::optional<std::string> ReadSampleFile(const std::string& relative) const;
  // Kept files of a sample: path → SHA-256, by path.
  std::map<std::string, std::string> SampleFiles(const std::string& sample) const;
  struct FileProblem {
    std::string sample, path, reason;
  };
  // Every kept file's blob checked (present, decompresses, SHA-256), and the files a
  // migration could not pull in (missing from the dataset root then). Empty when all is sound.
  std::vector<FileProblem> VerifyFiles() const;

  // --- object poses (append-only) ---
  // Appends a pose of object mesh version `mesh_version` (0: the sample's latest version);
  // throws when the Sim3 is not valid (Sim3::IsValid), the stage is empty or the sample has
  // no such mesh version.
  std::int64_t AddPose(const std::string& sample, const std::string& stage, const geometry::Sim3& object_from_canonical,
                       const Author& author, int mesh_version = 0);
  // mesh_version 0: poses of any version; else only poses placing that version.
  std::optional<ObjectPose> LatestPose(const std::string& sample, const std::string& stage, int mesh_version = 0) const;
  std::vector<ObjectPose> PoseHistory(const std::string& sample, const std::string& stage,
                                      int mesh_version = 0) const;                 // oldest first
  std::map<std::string, ObjectPose> LatestPoses(const std::string& sample) const;  // per stage
  std::vector<std::string> Stages(const std::string& sample) const;                // sorted

  // --- object mesh versions (append-only) ---
  // Adds the next version (2, 3, …; 1 when the sample has none) with the mesh as OBJ text
  // (hoi::mesh::FormatObjText), checked to parse with >= 3 finite vertices and >= 1 face.
  // content_hash: of the file it was read from (empty: hash of obj_text). Returns the version.
  int AddObjectMeshVersion(const std::string& sample, const std::string& obj_text, const std::string& source,
                           const std::string& source_file, const std::string& content_hash, const Author& author);
  std::vector<ObjectMeshVersion> ObjectMeshVersions(const std::string& sample) const;  // oldest first
  std::optional<ObjectMeshVersion> LatestObjectMeshVersion(const std::string& sample) const;
  // The OBJ text of a version kept in the store; empty for a version stored as a file (path).
  // Throws when the sample has no such version.
  std::string ObjectMeshText(const std::string& sample, int version) const;

  // --- filter decisions (append-only; undo revokes the latest one) ---
  std::int64_t SetDecision(const std::string& sample, DecisionTarget target, Decision decision,
                           const std::string& annotator);
  std::optional<DecisionRecord> LatestDecision(const std::string& sample, DecisionTarget target) const;
  // Unrevoked decisions, oldest first; with_revoked: every decision, the revoked ones too (with
  // who revoked them, when and why: what an undo took back stays visible in the history).
  std::vector<DecisionRecord> DecisionHistory(const std::string& sample, DecisionTarget target,
                                              bool with_revoked = false) const;
  // Marks the latest unrevoked decision of `target` revoked (undo); false when there is none.
  // only_id ≠ 0: only when the latest is that decision (checked in the same transaction, so an
  // undo never takes back another annotator's later change); false otherwise.
  bool RevokeLastDecision(const std::string& sample, DecisionTarget target, const std::string& annotator,
                          std::int64_t only_id = 0);
  // Revokes every current decision of `target` (not an undo: `reason` is recorded with each,
  // e.g. kReasonNewReconstruction), so the sample is undecided for it again. Returns how many.
  int RevokeDecisions(const std::string& sample, DecisionTarget target, const std::string& reason,
                      const std::string& annotator);
  // Assigns the template mesh file `template_path` (Resolve()d: relative to dataset_root, or
  // absolute) and keeps its bytes in the store (schema 11), so a later export or re-reconstruction
  // does not need the file; throws naming it when it is not a readable file.
  std::int64_t AssignTemplate(const std::string& sample, const std::string& template_path,
                              const std::string& annotator);
  // The latest unrevoked assignment.
  std::optional<TemplateAssignment> LatestTemplate(const std::string& sample) const;
  // The kept bytes of an assignment's template file, verified (hoi::Error naming the sample and
  // the template when the blob is damaged, or when the store does not keep it).
  std::string ReadTemplate(const std::string& sample, const TemplateAssignment& t) const;
  // Marks the latest unrevoked assignment revoked (undo); false when there is none, or when
  // only_id ≠ 0 and the latest is another assignment.
  bool RevokeLastTemplate(const std::string& sample, const std::string& annotator, std::int64_t only_id = 0);

  // --- edited masks (versioned; undo revokes the latest version) ---
  // Stores encoded image bytes; returns the new version number (1, 2, …). The bytes must
  // decode (checked) to a canvas that, placed at image pixel (offset_x, offset_y), covers the
  // sample's image: offsets ≤ 0, offset + canvas size ≥ image size, and each side extends at
  // most one image width/height beyond the photo. Offsets 0 and the image's size: a plain mask.
  int AddMaskVersion(const std::string& sample, const std::string& kind, const std::vector<std::uint8_t>& png,
                     const std::string& annotator, int offset_x = 0, int offset_y = 0);
  // Keeps the bytes of a mask file (Resolve()d: relative to dataset_root, or absolute) as
  // AddMaskVersion does (schema 11: read once, here; the store does not point at the file).
  int AddMaskVersionFile(const std::string& sample, const std::string& kind, const std::string& path,
                         const std::string& annotator, int offset_x = 0, int offset_y = 0);
  // The latest unrevoked version.
  std::optional<MaskVersion> LatestMask(const std::string& sample, const std::string& kind) const;
  // Unrevoked versions, oldest first.
  std::vector<MaskVersion> MaskHistory(const std::string& sample, const std::string& kind) const;
  // Marks the latest unrevoked version of `kind` revoked (undo: the one before, or the
  // imported mask, is current again); false when there is none, or when only_version ≠ 0 and
  // the latest is another version.
  bool RevokeLastMaskVersion(const std::string& sample, const std::string& kind, const std::string& annotator,
                             int only_version = 0);

  // --- alignment: "cannot annotate" (one current flag per sample) ---
  // Flags the sample with a non-empty reason (throws on an empty one); a previous flag is
  // revoked in the same transaction. Returns the flag's id.
  std::int64_t SetCannotAnnotate(const std::string& sample, const std::string& reason, const std::string& annotator);
  // Revokes the current flag; false when there is none.
  bool ClearCannotAnnotate(const std::string& sample, const std::string& annotator);
  std::optional<CannotAnnotateFlag> CannotAnnotate(const std::string& sample) const;

  // --- the latest record of every sample at once (the apps' queues: one query per kind, not
  // one per sample; the same records the per-sample calls above return), by sample name ---
  std::map<std::string, DecisionRecord> LatestDecisions(DecisionTarget target) const;
  std::map<std::string, ObjectPose> LatestPosesOfStage(const std::string& stage) const;  // any mesh version
  std::map<std::string, CannotAnnotateFlag> CurrentCannotAnnotateFlags() const;
  std::map<std::string, int> LatestMeshVersions() const;                 // samples with a recorded mesh version
  std::set<std::string> SamplesWithMask(const std::string& kind) const;  // an unrevoked mask version of `kind`
  std::set<std::string> SamplesWithAnnotatedContacts() const;            // contacts by an annotator (no run)

  // --- the import's quick check (derived data; schemas/0006): a stat signature per sample ---
  std::map<std::string, std::string> ImportStatSignatures() const;  // by sample name
  // Adds or replaces signatures in one transaction (joins an open one); no audit row.
  void SetImportStatSignatures(const std::vector<std::pair<std::string, std::string>>& signatures);

  // --- queue ordering figures (derived data kept across launches; schemas/0006) ---
  // Not annotation records: a figure is replaced in place, writes no audit row, and is valid
  // only while its basis (a text naming what it was computed from) still matches.
  // The stored figures of `task` by sample name (one query).
  std::map<std::string, QueueScore> QueueScores(const std::string& task) const;
  // Adds or replaces figures of `task` in one transaction; throws on an unknown sample, an
  // empty task or a non-finite value.
  void PutQueueScores(const std::string& task, const std::vector<std::pair<std::string, QueueScore>>& scores);

  // --- contacts ---
  std::int64_t SetContactParts(const std::string& sample, std::vector<int> part_ids,
                               const std::string& part_map_version, const Author& author);
  std::optional<ContactParts> LatestContactParts(const std::string& sample) const;
  // The latest contact parts written by an annotator (author without a run id): the
  // reference for evaluation, never the parts an optimizer run predicted.
  std::optional<ContactParts> LatestAnnotatedContactParts(const std::string& sample) const;
  std::vector<ContactParts> ContactHistory(const std::string& sample) const;

  // --- HOI triplets (set semantics per sample) ---
  bool AddTriplet(const std::string& sample, const std::string& verb, const std::string& object,
                  const std::string& annotator);  // false when already present
  bool RemoveTriplet(const std::string& sample, const std::string& verb, const std::string& object,
                     const std::string& annotator);
  std::vector<HoiTriplet> Triplets(const std::string& sample) const;

  // --- work leases ---
  // Claims (sample, task) for `annotator` until now + duration. False when another annotator
  // holds an unexpired lease; an expired lease is taken over; the holder re-claiming renews.
  bool TryClaim(const std::string& sample, const std::string& task, const std::string& annotator,
                std::chrono::milliseconds duration);
  // Extends the annotator's own unexpired lease; false when it does not hold one.
  bool Renew(const std::string& sample, const std::string& task, const std::string& annotator,
             std::chrono::milliseconds duration);
  // Drops the annotator's lease; false when it held none.
  bool Release(const std::string& sample, const std::string& task, const std::string& annotator);
  std::optional<Lease> ActiveLease(const std::string& sample, const std::string& task) const;
  // Claims the first sample (by name) matching `filter` that nobody else holds for `task`.
  std::optional<Sample> ClaimNext(const std::string& task, const std::string& annotator,
                                  std::chrono::milliseconds duration, const SampleFilter& filter = {});

  // --- runs and metrics ---
  // Begins a run owned by this process (host name and PID).
  std::string BeginRun(const std::string& tool, const nlohmann::json& config, const std::string& version);
  // ContinueRun(*this, tool, config, version).id (runs.h): the latest run of `tool` of the same
  // RunIdentity (execution settings aside; taken over unless its owner lives), else a new one.
  // Processes started at once with the same configuration get the same run.
  std::string BeginOrContinueRun(const std::string& tool, const nlohmann::json& config, const std::string& version);
  // Claims `sample` for this process within the run: true when unclaimed, already ours, or
  // claimed by a process gone from this host (taken over); false when another live process
  // holds it. Two processes working on one run so split its samples.
  bool ClaimSampleForRun(const std::string& run_id, const std::string& sample);
  void FinishRun(const std::string& run_id, const std::string& status = "ok");
  std::optional<Run> GetRun(const std::string& run_id) const;
  std::vector<Run> Runs() const;
  // Adds or replaces the value of (run, sample, method, metric). Throws on NaN. One value is
  // one AddMetrics call (and one audit row): record a batch's values with AddMetrics.
  void AddMetric(const std::string& run_id, const std::string& sample, const std::string& method,
                 const std::string& metric, double value);
  // Adds or replaces many values of one run (MetricValue::run_id empty or `run_id`): checked
  // first (finite, named, known run and samples; nothing is written when one fails), then
  // inserted with one prepared statement in transactions of at most `batch` values (the
  // cost per value does not grow with the store; foreign-key checks, redundant after the
  // checks, are off for the batch), with ONE audit_log row "record_metrics"
  // stating the scope (values, samples, methods, metrics), written in the first transaction.
  // A process killed between two transactions leaves a prefix of the values and the run
  // "running" (FinishRun never came).
  static constexpr std::size_t kMetricBatch = 50000;
  void AddMetrics(const std::string& run_id, const std::vector<MetricValue>& values, std::size_t batch = kMetricBatch);
  std::vector<MetricValue> Metrics(const std::string& run_id) const;

  // --- audit and overview ---
  // Newest last; sample empty: all; limit -1: all.
  std::vector<AuditEntry> AuditLog(const std::string& sample = {}, int limit = -1) const;
  StoreStatus Status() const;
  // Deterministic text dump of every record table (all columns, ordered by primary key; not
  // the derived queue_scores and import_stat_signatures) — for
  // tests and diffs ("did this failed operation change anything?").
  std::string ContentDump() const;
  // Problems of the database itself: SQLite's PRAGMA integrity_check and foreign_key_check
  // findings, one line each; empty when sound (PostgreSQL enforces keys itself: always empty).
  std::vector<std::string> CheckDatabase() const;

  // The SQLite handle (nullptr for a PostgreSQL store); for tests; do not use in tools.
  sqlite3* raw_handle() const;
  // The backend connection (internal; libs/store and its tests).
  internal::Connection& connection() const;

 private:
  AnnotationStore(std::filesystem::path path, std::unique_ptr<internal::Connection> db);
  // serialized false: a lease claim's transaction (see Concurrency above).
  void WriteTransaction(const std::function<void()>& body, bool serialized);
  std::unique_ptr<internal::Connection> db_;
  std::filesystem::path path_;
  std::filesystem::path location_;  // as given to Open (a URL with its password): for Reopen
  OpenOptions options_;
  int transaction_depth_ = 0;
  friend struct StoreAccess;
};

// JSON of a Sim3: {"R": 3×3 rows, "t": [x,y,z] metres, "s": scale}; and back (throws naming
// `what` on missing keys, wrong shapes, non-finite values or an invalid similarity).
nlohmann::json Sim3ToJson(const geometry::Sim3& sim3);
geometry::Sim3 Sim3FromJson(const nlohmann::json& j, const std::string& what);

}  // namespace hoi::store
