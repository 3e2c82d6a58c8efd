#pragma once
// The re-reconstruction loop (Open3DHOI Fig. 3a): samples whose object reconstruction failed
// go out to an external inpainting + image-to-3D tool (e.g. InstantMesh; hoikit does not run
// it) and their new meshes come back as new object mesh versions.
//
// ExportForReconstruction writes, per sample, <category>/<sample_id>/ with
//   image.<ext>                 the photo (copied)
//   object_mask_canvas.png      the current object mask on its whole canvas (may extend beyond
//                               the photo; its pixel (0, 0) is image pixel `offset`)
//   object_mask.png             the same mask cropped to the photo
//   object_rgba.png             RGBA cut-out on the canvas: alpha 255 = object pixel with the
//                               photo's colour; alpha 128, RGB (255, 0, 255) = object area
//                               beyond the photo's border (nothing to copy: to inpaint);
//                               alpha 0, RGB 0 = background
//   object_out_of_frame.png     255 where the mask lies beyond the photo's border
//   template.<ext>              the assigned template mesh, when one is assigned and readable
// and recon_manifest.json (format "hoikit-recon/1") listing each sample with its files, box
// (image and canvas pixels), template, category, HOI triplets, object decision and where the
// new mesh is expected: <category>/<sample_id>/object_mesh.obj (or .ply) under the folder given
// to ImportObjectMeshes.
//
// ImportObjectMeshes reads those meshes (any orientation, scale and tessellation, as
// image-to-3D tools emit them) and, per sample, in one transaction: adds the mesh as the next
// object mesh version (source "reconstruction"), places it where the previous version's
// latest coarse pose (else input pose) had the object — a similarity registration of surface
// samples (geometry::RegisterSimilarityDetailed with PCA-axis starts) — as a pose of stage
// `input` of the new version (hoi-coarse's start pose), and revokes the sample's object
// decisions with the reason "new reconstruction" (undecided again, in the filter queue's
// "new reconstruction" filter). Bad meshes are refused per sample; the others go on.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"

namespace hoi::store {

inline constexpr const char* kReconManifestName = "recon_manifest.json";

struct ReconExportReport {
  std::vector<std::string> samples;  // exported, by name
  std::filesystem::path manifest;    // out_dir/recon_manifest.json
};

// samples empty: every sample whose latest object decision is needs_reconstruction. Writes
// into a temporary sibling folder renamed to out_dir at the end, so out_dir appears complete
// or not at all. Throws hoi::Error when out_dir exists and is not an empty folder (nothing is
// overwritten), when no sample is selected, on an unknown sample, or when a selected sample
// has no object mask or a missing photo (naming the sample and file).
ReconExportReport ExportForReconstruction(const AnnotationStore& store, const std::filesystem::path& out_dir,
                                          const std::vector<std::string>& samples = {});

struct ObjectImportOptions {
  std::string actor = "import-object";        // author of the versions, poses and revocations
  std::vector<std::string> samples;           // empty: those of DIR/recon_manifest.json, else every
                                              // DIR/<category>/<sample_id>/ holding a mesh
  std::int64_t max_file_bytes = 256ll << 20;  // a larger mesh file is refused
  int max_vertices = 2'000'000;
  int max_faces = 4'000'000;
  int registration_samples = 4000;  // surface samples per mesh for the placement
};

struct ObjectImportResult {
  std::string sample;
  int version = 0;                // the new mesh version
  std::string file;               // the mesh file read
  geometry::Sim3 input_pose;      // stage `input` of the new version (body frame)
  double registration_rms_m = 0;  // RMS surface distance to the previous placement, metres
  int previous_version = 0;
  std::string previous_stage;  // the previous version's pose it was placed on
};

struct ObjectImportReport {
  std::vector<ObjectImportResult> imported;
  std::vector<std::string> skipped;   // the mesh equals the latest version already (same hash)
  std::vector<ImportFailure> failed;  // file + reason per refused sample
};

// Throws hoi::Error only when `dir` is missing or a recon manifest there is unreadable.
ObjectImportReport ImportObjectMeshes(AnnotationStore& store, const std::filesystem::path& dir,
                                      const ObjectImportOptions& options = {});

}  // namespace hoi::store
