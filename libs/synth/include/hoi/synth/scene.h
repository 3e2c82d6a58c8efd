#pragma once
// Synthetic HOI scenes in the Open3DHOI dataset layout (DESIGN.md), with ground truth.
//
// Each sample: the procedural mannequin (or a given SMPL-X model) in a random pose within
// human joint limits, touching, holding, carrying or sitting on a procedural object placed in
// contact (penetration <= 1 cm, checked with winding numbers both ways); a long-focal
// (OSX-like) or ordinary pinhole camera; a shaded photo over a textured background; person
// and object masks with mutual occlusion; a monocular-style depth map (unknown global scale,
// per-object bias, noise); the ground-truth object pose and a perturbed coarse pose.
// Deterministic: the same options give byte-identical files (own integer RNG).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hoi/core/progress.h"
#include "hoi/geometry/sim3.h"
#include "hoi/synth/realistic.h"

namespace hoi::synth {

enum class CameraKind {
  kOsx,       // long focal as OSX predicts it; human 20–30 m away; principal point at the
              // centre of the human box (not the image centre)
  kOrdinary,  // f ≈ image size, human 2.5–4.5 m away, principal point at the image centre
};

struct SynthOptions {
  int count = 20;
  std::uint64_t seed = 1;
  CameraKind camera = CameraKind::kOsx;
  int width = 640, height = 480;  // image size, pixels
  // SMPL-X .npz to pose; empty: write the mannequin to <out>/models/mannequin.npz and use it.
  std::filesystem::path model_path;
  int jobs = 0;           // samples generated in parallel; <= 0: all cores
  int max_attempts = 40;  // retries per sample for a valid scene
  // Annotator noise on the contact parts (NoisyContactParts), in [0, 1]. 0: the manifest's
  // contacts are the true parts only (annotator "hoi-synth"). > 0: a second, later row by the
  // annotator "hoi-synth-noisy" holds the noisy parts, which the optimizer then uses (the
  // latest annotated row); the evaluation keeps the truth with hoi-eval --contact-annotator
  // hoi-synth. Drawn from its own random stream: the scenes are identical for every value.
  double contact_noise = 0;
  // kIdeal: the inputs as above (exact masks, meshes, human, focal; a depth map with a global
  // scale, a small object bias and pixel noise). kRealistic: those inputs perturbed as a real
  // pipeline's would be (realistic.h, docs/synth.md); the ground truth is the same scene.
  Profile profile = Profile::kIdeal;
  RealisticOptions realistic;
};

struct SampleSummary {
  std::string category;     // object shape name ("box", "chair", …)
  std::string sample_id;    // folder name, "synth_0000", …
  std::string interaction;  // "hold", "carry", "sit_on", "touch"
  std::string verb, object;
  std::vector<std::string> contact_parts;
  std::vector<int> contact_part_ids;            // 34-part ids (hoi/body/part_map.h)
  std::vector<int> annotated_contact_part_ids;  // with contact_noise > 0: the noisy annotation
  // Exact ground-truth pose of the canonical (= coarse, obj_pcd_h_align.obj) mesh, body frame.
  geometry::Sim3 ground_truth_from_coarse;
  double max_penetration_m = 0;      // final placement, metres
  double perturb_translation_m = 0;  // coarse vs ground truth centroid shift, metres
  double perturb_rotation_deg = 0;
  double perturb_scale = 1;     // coarse size / true size
  double human_distance_m = 0;  // camera z of the human box centre
  double focal_px = 0;          // the true focal
  double given_focal_px = 0;    // the focal written to calibration.json (realistic: assumed)
};

// Writes options.count samples to out_dir/<category>/<sample_id>/ plus out_dir/models/ (the
// mannequin, the part map), out_dir/synth_manifest.json (generation summary) and
// out_dir/manifest.json (hoikit-manifest/1, read by hoi-store import: canonical mesh =
// obj_pcd_h_align.obj with poses coarse = identity and the exact ground_truth, the true
// contact parts and the HOI triplet). Each sample also gets annotation.json (contacts by
// name, triplet, generation truth). Throws hoi::Error on I/O errors
// or when a sample cannot be placed within max_attempts.
std::vector<SampleSummary> GenerateDataset(const std::filesystem::path& out_dir, const SynthOptions& options,
                                           const ProgressCallback& progress = {});

class Rng;
// An annotator's contact parts from the true ones (34-part ids): each true part is dropped,
// and each part adjacent to a true part (neighbours = body::PartNeighbours) but not itself
// true is added, independently with probability `noise`; when every part was dropped one true
// part (drawn at random) is kept. Sorted; deterministic in `rng`. Throws for noise outside
// [0, 1].
std::vector<int> NoisyContactParts(const std::vector<int>& truth, const std::vector<std::vector<int>>& neighbours,
                                   double noise, Rng& rng);

CameraKind ParseCameraKind(const std::string& text);  // "osx" | "ordinary"; throws otherwise

}  // namespace hoi::synth
