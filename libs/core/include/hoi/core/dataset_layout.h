#pragma once
// The dataset folder format (Open3DHOI's layout) written down once: what `hoi-store import`
// reads, and `hoi-store export` and `hoi-synth` write. A dataset folder holds one folder per
// sample, <root>/<category>/<sample_id>/, with the files named here; beside them an optional
// manifest.json (hoikit's records of an export or a synthetic dataset) and models/.
// DESIGN.md, "The dataset layout", says what each file holds (frames, units, shapes).
//
// Here in core (names and paths only, no readers) because synth, which writes the layout, sits
// below store, which imports and exports it.

#include <filesystem>
#include <string>

namespace hoi {

struct DatasetLayout {
  // Files of a sample folder.
  static constexpr const char* kImage = "image.jpg";  // the RGB photo (the name written)
  // Names of the photo import accepts, the first present taken.
  static constexpr const char* kImageNames[] = {"image.jpg", "image.jpeg", "image.png"};
  static constexpr const char* kPersonMask = "person_mask.png";
  static constexpr const char* kObjectMask = "object_mask.png";
  static constexpr const char* kObjectMaskRefine = "object_mask_refine.png";  // optional edited mask
  static constexpr const char* kDepth = "depth.png";                          // optional
  static constexpr const char* kBoxes = "box_annotation.json";                // optional
  static constexpr const char* kSmplxParameters = "smplx_parameters.json";
  static constexpr const char* kHumanMesh = "h_mesh.obj";  // optional
  // The object in its annotated pose: the released data's name, then the test data's.
  static constexpr const char* kObjectMesh = "object_mesh.obj";
  static constexpr const char* kObjectMeshAnnotated = "obj_annot1.obj";
  static constexpr const char* kCoarseObjectMesh = "obj_pcd_h_align.obj";      // the coarse pose
  static constexpr const char* kCanonicalObjectMesh = "object_canonical.obj";  // written by export
  static constexpr const char* kCalibration = "calibration.json";              // optional (else focal/princpt)
  static constexpr const char* kExtrinsic = "extrinsic.json";                  // optional
  // Files whose presence makes a folder a sample folder.
  static constexpr const char* kSampleMarkers[] = {
      kImageNames[0],    kImageNames[1],   kImageNames[2], kObjectMesh, kObjectMeshAnnotated,
      kCoarseObjectMesh, kSmplxParameters, kHumanMesh,     kObjectMask, kPersonMask};
  // The mask versions an export keeps, relative to the sample folder: "masks/object_mask_v3.png".
  static std::string MaskVersionFile(const std::string& kind, int version);
  // The object mesh versions an export keeps: "object_meshes/object_mesh_v2.obj".
  static std::string ObjectMeshVersionFile(int version);

  // hoi-synth's additions to a sample folder (import does not read them).
  static constexpr const char* kSynthAnnotation = "annotation.json";  // contacts, interaction, the truth
  static constexpr const char* kSynthTrueHumanMesh = "h_mesh_true.obj";
  static constexpr const char* kSynthTrueObjectMesh = "object_true.obj";

  // Files of the dataset folder.
  static constexpr const char* kManifest = "manifest.json";
  static constexpr const char* kManifestFormat = "hoikit-manifest/1";  // its "format"
  static constexpr const char* kSynthManifest = "synth_manifest.json";
  static constexpr const char* kModelsFolder = "models";
  static constexpr const char* kPartMapFile = "models/part_map.json";  // the part map of the dataset's body model

  // <root>/<category>/<sample_id>.
  static std::filesystem::path SampleDir(const std::filesystem::path& root, const std::string& category,
                                         const std::string& sample_id);
};

}  // namespace hoi
