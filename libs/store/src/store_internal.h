#pragma once
// Internal: record-level inserts with given times (used by import of a manifest, so that an
// export → import round trip restores authors and times) and full histories for export.

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "db.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store::internal {

// The store's connection for its other source files (team.cc, …): a statement from the
// connection's cache; a sample's id (throws naming the store when unknown); an annotator's id,
// created with its audit row when new (inside a write transaction); one audit_log row.
Stmt Prepare(const AnnotationStore& store, const std::string& sql);
std::int64_t SampleIdOf(const AnnotationStore& store, const std::string& name);
std::int64_t AnnotatorIdOf(const AnnotationStore& store, const std::string& name, const std::string& actor);
void WriteAudit(const AnnotationStore& store, const std::string& actor, const std::string& action,
                std::optional<std::int64_t> sample_id, const nlohmann::json& details);

struct DecisionRow {
  DecisionTarget target;
  Decision decision;
  std::string annotator, created_at, revoked_at, revoked_by;
  std::string revoke_reason;  // empty for an undo
};

// All calls must run inside store.WriteTransaction; each writes an audit row "restore_*".
void RestorePose(AnnotationStore& store, const std::string& sample, const ObjectPose& pose, const std::string& actor);
void RestoreDecision(AnnotationStore& store, const std::string& sample, const DecisionRow& row,
                     const std::string& actor);
// A template's bytes, when given (an export's copy of the file), are kept (they must match
// t.template_sha256 when that is set); without them the record keeps t.template_sha256 only
// when this store has that blob, else it is not kept.
void RestoreTemplate(AnnotationStore& store, const std::string& sample, const TemplateAssignment& t,
                     const std::string& actor, std::optional<std::string_view> bytes = std::nullopt);
void RestoreMask(AnnotationStore& store, const std::string& sample, const MaskVersion& mask, const std::string& actor);
void RestoreContact(AnnotationStore& store, const std::string& sample, const ContactParts& c, const std::string& actor);
void RestoreCannotAnnotate(AnnotationStore& store, const std::string& sample, const CannotAnnotateFlag& f,
                           const std::string& actor);
void RestoreTriplet(AnnotationStore& store, const std::string& sample, const HoiTriplet& t, const std::string& actor);
// Inserts the run when its id is new; true when inserted.
bool RestoreRun(AnnotationStore& store, const Run& run, const std::string& actor);
void RestoreMetric(AnnotationStore& store, const MetricValue& m);

std::vector<DecisionRow> AllDecisions(const AnnotationStore& store, const std::string& sample);         // incl. revoked
std::vector<TemplateAssignment> AllTemplates(const AnnotationStore& store, const std::string& sample);  // incl. revoked
std::vector<MaskVersion> AllMasks(const AnnotationStore& store, const std::string& sample,
                                  const std::string& kind);  // incl. revoked, by version
std::vector<CannotAnnotateFlag> AllCannotAnnotate(const AnnotationStore& store,
                                                  const std::string& sample);  // incl. revoked
// Restores a mesh version with its number, author and time (version >= 2: obj_text required;
// version 1: only its record — source, hash, provenance, author, time — the file is AddSample's).
void RestoreObjectMeshVersion(AnnotationStore& store, const std::string& sample, const ObjectMeshVersion& v,
                              const std::string& obj_text, const std::string& actor);
// {"annotator": …, "run_id": …} with the empty ones left out (manifests, show).
nlohmann::json AuthorJson(const Author& author);

// Manifest support for object mesh versions (dataset_io.cc): writes every version's mesh to
// <dir>/object_meshes/object_mesh_v<N>.obj and returns the manifest's "mesh_versions" array;
// restores the versions of a manifest entry (files relative to `dir`), inside a transaction.
nlohmann::json ExportMeshVersions(const AnnotationStore& store, const std::string& sample,
                                  const std::filesystem::path& dir);
void RestoreMeshVersions(AnnotationStore& store, const std::string& sample, const nlohmann::json& entry,
                         const std::filesystem::path& dir, const std::string& actor);
// Latest pose per stage among the poses of one mesh version.
std::map<std::string, ObjectPose> LatestPosesOfVersion(const AnnotationStore& store, const std::string& sample,
                                                       int mesh_version);
std::vector<ObjectPose> AllPoses(const AnnotationStore& store, const std::string& sample);  // by id

// "fnv1a64:<16 hex digits>" of the bytes (the content hashes of files and mesh versions).
std::string HashBytes(std::string_view bytes);
// Fills the empty content hashes of file-based mesh versions whose file is readable (after the
// migration to schema 4). Inside a write transaction.
void FillMeshVersionHashes(AnnotationStore& store);
// Migration to schema 5: keeps every file of every sample (its asset paths, file-based mesh and
// mask versions, the rest of its folder) from the dataset root in the store; files missing
// there are listed in samples.missing_files (the sample stays).
void PullSampleFiles(AnnotationStore& store);
// Migration to schema 11: keeps the files of template assignments and of mask versions that
// still point at a file outside the kept sample files; one that cannot be read flags its sample
// (samples.missing_files), as PullSampleFiles does.
void PullTemplatesAndMaskFiles(AnnotationStore& store);
// Where Resolve() puts verified copies of kept files.
std::filesystem::path BlobCacheDir();
// This machine's host name; whether process `pid` of `host` is known to be gone: a process of
// this host by kill(pid, 0) answering ESRCH, one of another host by its heartbeat `beat_at`
// (run_heartbeats, schema 11) being older than RunStaleSeconds(); one of another host without a
// beat cannot be checked and is not gone.
std::string ThisHost();
bool ProcessGone(const std::string& host, std::int64_t pid, const std::string& beat_at);
// $HOI_RUN_STALE_SECONDS (a number > 0; anything else throws naming it), else 600.
double RunStaleSeconds();
// Writes this process's heartbeat for the run (now), inside the caller's transaction or its own.
void BeatRun(const AnnotationStore& store, const std::string& run_id);

// For tests of ClaimNext's interleavings: when set, called on the claiming thread inside the
// claim's transaction with the step reached ("candidate": the sample is chosen and its row
// locked; "rechecked": the filter and leases were read again) and the sample's name, so a test
// can let another connection write at exactly that point. Process-wide; set it only while no
// other thread claims. Empty (the default): nothing is called.
using ClaimStepHook = std::function<void(std::string_view step, const std::string& sample)>;
void SetClaimStepHookForTesting(ClaimStepHook hook);
void CallClaimStepHook(std::string_view step, const std::string& sample);

}  // namespace hoi::store::internal
