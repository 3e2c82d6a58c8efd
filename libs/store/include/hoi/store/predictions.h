#pragma once
// Predictions of another method, read from files (schemas/predictions.schema.json): object
// poses as JSON or JSONL (`R` 3×3, `t` 3, `s`; or a 4×4 `T`), or a folder of posed object
// meshes in the dataset layout (<category>/<sample>/object_mesh.obj|.ply) whose pose is
// recovered by similarity registration against the store's canonical mesh; optionally the
// predicted 34-part contact set or per-vertex contact labels, and the predicted human as SMPL-X
// parameters in the dataset's key layout. Every pose is converted to the store's convention
// (object_from_canonical in the body frame) so hoi-eval scores it like a stage of the store,
// and `hoi-store import-predictions` keeps it as one. Bad entries are refused one by one with
// the file (and line) and the reason; a broken file as a whole throws hoi::Error naming it.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hoi/body/smplx_model.h"
#include "hoi/geometry/sim3.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store {

enum class PredictionFrame { kBody, kCamera };
// "body" / "camera"; throws on anything else (`what` names the source).
PredictionFrame ParsePredictionFrame(const std::string& s, const std::string& what);

// camera frame ← body frame of a sample: extrinsic ∘ (+cam_trans), as a Sim3 (s = 1).
// nullopt when the sample has no camera.
std::optional<geometry::Sim3> CamFromBody(const SampleAssets& assets, const std::string& sample);

// A predicted human: SMPL-X parameters with the keys of the dataset's smplx_parameters.json
// (root_pose, body_pose 63, lhand_pose/rhand_pose 45 axis-angle values each, jaw_pose, shape,
// expr, optional leye_pose, reye_pose, transl; values flat or wrapped as [[...]]) and its
// cam_trans. Placed like the dataset's human: frame body — SmplxModel::Forward(params) plus
// (cam_trans − the sample's cam_trans) is the body frame (cam_trans absent: the sample's, so
// the forward pass itself is in the body frame); frame camera — Forward(params) + cam_trans
// (absent: 0) is the camera frame (HumanBodyFromPrediction).
struct HumanPrediction {
  body::SmplxParams params;
  std::optional<Eigen::Vector3d> cam_trans;  // metres
  nlohmann::json given;                      // the "smplx" object as given (what the store keeps)
};

struct PredictionEntry {
  std::string sample;                              // "<category>/<sample_id>"
  std::string source;                              // "file:line" or the mesh file
  PredictionFrame frame = PredictionFrame::kBody;  // as given in the file
  // posed = s·R·canonical + t, metres, BODY frame (converted when the file used the camera
  // frame); nullopt for an entry that predicts contacts only.
  std::optional<geometry::Sim3> object_from_canonical;
  int mesh_version = 0;                           // the object mesh version the pose places (0: the latest)
  std::optional<double> registration_rms_m;       // posed-mesh entries: residual of the registration
  std::optional<std::vector<int>> contact_parts;  // predicted 34-part ids (sorted, unique)
  // Per-vertex contact labels, one per vertex of the sample's human mesh (h_mesh.obj): true =
  // contact (the file's 0/1 labels, or probabilities in [0, 1] with >= 0.5 as contact). The
  // vertex count is checked by ValidatePredictions and at evaluation.
  std::optional<std::vector<bool>> contact_vertices;
  std::optional<HumanPrediction> human;  // "smplx"
};

// Body frame ← frame of the forward pass of `human` (SmplxModel::Forward of human.params, whose
// transl is already included) for `sample`, by the rules of HumanPrediction: a translation for
// frame body, cam_from_body⁻¹ ∘ (+cam_trans) for frame camera. Throws hoi::Error when frame camera
// is asked of a sample without a camera.
geometry::Sim3 HumanBodyFromPrediction(const SampleAssets& assets, const std::string& sample,
                                       const HumanPrediction& human, PredictionFrame frame);

struct PredictionProblem {
  std::string sample;   // empty when the entry names no sample
  std::string source;   // file[:line]
  std::string message;  // e.g. "R is not orthonormal (‖RRᵀ − I‖ = 0.2)"
};

struct PredictionOptions {
  // Posed-mesh folders only (JSON files state their frame): the frame of the meshes.
  PredictionFrame mesh_frame = PredictionFrame::kBody;
  // A posed mesh whose registration residual exceeds this is not a posed copy: refused.
  double max_registration_rms_m = 1e-3;
  // Validation: a posed object farther than this from the body's centroid (body frame) is a
  // frame mismatch (a camera-frame pose read as body frame lands ≈ 25 m away).
  double max_body_distance_m = 10;
  int registration_threads = 1;
};

struct Predictions {
  std::filesystem::path path;
  std::map<std::string, PredictionEntry> entries;  // accepted, by sample name
  std::vector<PredictionProblem> problems;         // refused entries (duplicates, NaN, …)
};

// Reads a .json / .jsonl file or a posed-mesh folder. Entries naming a sample the store does
// not have are refused ("extra sample"). Throws hoi::Error when the path is missing or the
// file is not JSON of the documented shape.
Predictions ReadPredictions(const AnnotationStore& store, const std::filesystem::path& path,
                            const PredictionOptions& options = {});

struct ValidationReport {
  std::size_t expected = 0;                 // samples the predictions should cover
  std::vector<std::string> missing;         // expected samples without an accepted entry
  std::vector<PredictionProblem> problems;  // refused entries and geometry problems
  bool ok() const { return missing.empty() && problems.empty(); }
  // One line per problem: "<sample>: <source>: <message>", missing samples as "<sample>: missing".
  std::vector<std::string> Lines() const;
};

// Checks `predictions` against `expected` samples: missing samples, the refusals of reading,
// per accepted pose a frame check (posed object centroid within max_body_distance_m of the
// human mesh's centroid, both in the body frame; loads both meshes), and per entry with
// per-vertex contact labels their count against the human mesh's vertex count.
ValidationReport ValidatePredictions(const AnnotationStore& store, const Predictions& predictions,
                                     const std::vector<Sample>& expected, const PredictionOptions& options = {});

// "wrong vertex count: contact_vertices has N labels, the sample's human mesh has M vertices"
// when the counts differ; nullopt when they agree.
std::optional<std::string> LabelCountProblem(std::size_t labels, int human_vertices);

struct PredictionImport {
  int poses = 0;             // object poses added to the stage
  int humans = 0;            // SMPL-X humans kept (stage_predictions)
  int contact_parts = 0;     // 34-part contact sets kept
  int contact_vertices = 0;  // per-vertex label sets kept
  // Accepted entries refused here, nothing of them written: per-vertex labels whose count is not
  // the sample's human mesh's vertex count (or a sample whose human mesh cannot be read).
  std::vector<PredictionProblem> refused;
};

// Keeps every accepted entry as the `stage`'s by `author` (a run: a method's output is never an
// annotation), in one transaction (all or nothing): its pose in object_poses, its human (the
// SMPL-X parameters as given, with the file's frame), contact parts and per-vertex labels (the
// indices labelled contact) as one stage prediction (stage_predictions.h). An entry with labels
// is first checked against the sample's human mesh (LabelCountProblem) and refused whole.
PredictionImport ImportPredictions(AnnotationStore& store, const Predictions& predictions, const std::string& stage,
                                   const Author& author);

// The stage's prediction for `sample` as kept in the store, in the form ReadPredictions gives an
// entry of a file (so hoi-eval scores both alike): the stage's latest pose (object_from_canonical,
// mesh_version) and its latest stage prediction (human, frame, contact parts and labels); source
// "store stage '<stage>'". nullopt when the stage has neither for the sample. Throws hoi::Error
// naming the sample and stage when a kept human is unreadable.
std::optional<PredictionEntry> StoredPredictionEntry(const AnnotationStore& store, const std::string& sample,
                                                     const std::string& stage, int mesh_version = 0);

}  // namespace hoi::store
