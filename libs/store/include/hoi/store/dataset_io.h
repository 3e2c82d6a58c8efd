#pragma once
// Import and export of dataset folders (DESIGN.md "The dataset layout").
//
// Import keeps every file of a sample in the store (AnnotationStore::AddSampleFile, schema 5):
// the sample folder's files and its asset paths; nothing reads the dataset folder afterwards.
// Import finds sample folders (a folder holding image.jpg/image.png) under dataset_dir:
//   <category>/<sample_id>/…   released or optimizer layout → name "<category>/<sample_id>";
//   <sample_id>/…  or dataset_dir itself a sample → category ImportOptions::default_category.
// An object is stored once: a canonical mesh file plus one Sim3 pose per stage. The canonical
// mesh is (in order) the file a manifest.json names, obj_pcd_h_align.obj (coarse pose =
// identity), or object_mesh.obj / obj_annot1.obj (ground_truth pose = identity). When both a
// coarse and an annotated copy exist (vertex order may differ), the annotated one becomes the
// `ground_truth` pose recovered with geometry::RegisterSimilarity.
// Every sample is validated completely first (meshes readable and finite, masks readable and
// of the image's size, JSON well-formed, no NaN/Inf) and then written in one transaction:
// it imports whole or not at all. A bad sample is reported (file + reason) and the others go
// on. Re-import is idempotent: a sample already present with the same content hash is skipped.
// Every input is refused per sample, naming the file and the reason (the rest of the batch
// goes on): a file or sample folder whose real location (symbolic links followed) lies outside
// the dataset folder; a category or sample folder name that is not UTF-8 or holds control
// characters; a path from manifest.json (canonical_mesh, mesh_versions[].file, masks[].file)
// that is absolute, has a '..' component or leaves the dataset folder; a file over
// ImportOptions::max_file_bytes; an image whose header declares more than max_image_pixels
// (refused before decoding); JSON nested deeper than max_json_depth. Names and reasons in the
// report are valid UTF-8 (other bytes and control characters as \xNN, hoi::EscapeBytes).
// Only database failures (locked, I/O, corrupt) stop the import.
//
// Export writes the same layout (<category>/<sample_id>/…) with the latest object mesh
// version's meshes posed per stage (object_mesh.obj ← its latest ground_truth, else fine;
// obj_pcd_h_align.obj ← its latest coarse; object_canonical.obj ← its canonical mesh), every
// mesh version as object_meshes/object_mesh_v<N>.obj, the other files copied, and
// manifest.json (schemas/manifest.schema.json) with decisions, contacts, triplets, templates,
// mask versions, mesh versions and every pose per stage (R, t, s, mesh version, author, time).
// Importing an export restores the store (mesh version 1 is the re-imported file, authored by
// the importer; versions >= 2 keep their authors and times).

#include <filesystem>
#include <string>
#include <vector>

#include "hoi/core/file.h"
#include "hoi/core/progress.h"
#include "hoi/image/image.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store {

// Largest file of a sample that import reads: 100 MB (a real sample's largest file, the posed
// SMPL-X mesh, is about 1.5 MB).
inline constexpr std::uint64_t kDefaultMaxFileBytes = 100'000'000;

struct ImportOptions {
  std::string default_category = "unknown";  // for samples not inside a category folder
  std::string actor = "import";              // audit-log actor and author of imported poses
  double depth_metres_per_unit = 0.001;      // depth.png encoding (checked readable only)
  CancelToken cancel;                        // stops between samples
  // Input limits (hoi-store import --max-file-mb / --max-image-pixels; docs/limits.md).
  std::uint64_t max_file_bytes = kDefaultMaxFileBytes;     // any one file of a sample
  std::int64_t max_image_pixels = image::kMaxImagePixels;  // width × height an image declares
  int max_json_depth = kMaxJsonDepth;                      // nesting of arrays/objects
  // Re-import: a sample already in the store whose files have the (relative path, size,
  // modification time) recorded at its import is skipped without reading a byte. true: read
  // and hash every file anyway (hoi-store import --rehash), e.g. after an edit that kept sizes
  // and times.
  bool rehash = false;
};

struct ImportFailure {
  std::string sample;  // "<category>/<sample_id>" (or the folder when no name could be made)
  std::string file;    // the offending file (absolute), or the sample folder
  std::string reason;  // sample, file and reason are valid UTF-8 (hoi::EscapeBytes)
};

struct ImportReport {
  int imported = 0;
  int skipped = 0;          // already present with the same content
  int skipped_by_stat = 0;  // of those: recognised by path, size and time alone (nothing read)
  std::vector<ImportFailure> failed;
  std::vector<std::string> imported_names;
};

// Sets the store's dataset_root when unset (to dataset_dir, or its parent when dataset_dir is
// itself a sample folder). Throws hoi::Error when dataset_dir is missing or lies outside an
// existing dataset_root; per-sample problems go into the report instead.
ImportReport ImportDataset(AnnotationStore& store, const std::filesystem::path& dataset_dir,
                           const ImportOptions& options = {}, const ProgressCallback& progress = {});

struct ExportReport {
  int exported = 0;
  std::filesystem::path manifest;  // out_dir/manifest.json
};

struct ExportOptions {
  // Replace a previous export in out_dir: only the files its manifest.json lists ("files");
  // other files there are kept.
  bool force = false;
};

// Writes every sample (or those matching `filter`) into a fresh folder beside out_dir and
// renames it into place, so out_dir appears complete or not at all (on failure nothing
// changes). Refuses (hoi::Error, nothing written) an out_dir that lies inside the store's
// dataset folder or contains it, and a non-empty out_dir unless options.force and it holds a
// previous export. manifest.json lists every file written ("files"). Throws hoi::Error naming
// the file on a missing source asset.
ExportReport ExportDataset(const AnnotationStore& store, const std::filesystem::path& out_dir,
                           const SampleFilter& filter = {}, const ProgressCallback& progress = {},
                           const ExportOptions& options = {});

struct VerifyProblem {
  std::string sample;  // empty for a problem of the database file
  std::string file;    // the asset (path relative to the dataset root), or the store file
  std::string reason;
};
// Checks the store: SQLite integrity and foreign keys (CheckDatabase), every kept file's blob
// (present, decompresses, SHA-256 matches; AnnotationStore::VerifyFiles), files a migration
// could not pull in, and that every asset a sample names is kept. Never reads the dataset
// folder. Empty when all is sound.
std::vector<VerifyProblem> VerifyStore(const AnnotationStore& store, const ProgressCallback& progress = {});

// Everything about one sample as JSON (schemas/store_show.schema.json): assets, camera,
// boxes, latest pose per stage and its history (R, t, s), decisions, template, masks,
// contacts, triplets, leases, metrics.
nlohmann::json SampleToJson(const AnnotationStore& store, const std::string& sample);
nlohmann::json StatusToJson(const StoreStatus& status);

}  // namespace hoi::store
