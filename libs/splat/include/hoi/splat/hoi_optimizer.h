#pragma once
// The HOI-Gaussian optimizer (Open3DHOI §4; DESIGN.md "The HOI-Gaussian optimizer"), Qt-free,
// with progress and cancel. Human Gaussians: one per human vertex (fixed means and
// covariances); object Gaussians: area-uniform surface samples of the posed object mesh,
// moved by a learnable similarity about the object's initial vertex centroid c:
//   x = s·R·(x₀ − c) + c + t,  Σ = s²·R·Σ₀·Rᵀ  (R = Exp(ω), s = exp(log_scale)),
// plus learnable opacities and colours of all Gaussians. Stage 1 fits three renders (all,
// human only, object only) to the image and masks; stage 2 adds the HOI losses (ordinal depth,
// collision, contact). The human is fixed, unless OptimizerInput::smplx_model is set and
// learn.body_pose is true: then per-joint body-pose corrections (21 body joints, axis-angle
// increments, BodyPoseCorrection) are learned in both stages from the gradients reaching the
// human Gaussians' means from the renders (all, human; ordinal depth in stage 2), restricted
// per joint to rotations in the image plane (BodyPoseCorrection::ImagePlaneGradient), with the
// prior hoi_loss.pose_prior.weight·Σ|δ|² and step learning_rates.body_pose. With
// learn.body_pose_from_hoi (default false) the stage-2 collision (human vertices inside the
// object) and contact gradients reach the corrections too, unrestricted; the object-inside-
// human collision term never does. The human Gaussians' covariances stay isotropic.
// The contact term acts on R and t only, never on s (a body region around the object would
// otherwise be matched by inflating it); s is kept within [1/limits.scale_ratio,
// limits.scale_ratio] of the input (default 1.25). Its region (hoi_loss.contact.source,
// ResolveContactSource) is either
// - predicted: the paper's Gaussian region (score c = w_α·Norm(α) + w_d·Norm(d_nn) < τ), with a
//   one-way Chamfer (region vertices → object Gaussians) at hoi_loss.contact.weight; or
// - annotated / both: the vertices of OptimizerInput::annotated_contact_parts (both: per part
//   the facing_fraction with the lowest c), with PartContactLoss (each part's closest vertex
//   pulled onto the object surface, pseudo-Huber, linear beyond delta_m) at
//   hoi_loss.contact.annotated.weight, ramped up linearly over the first ramp_iters of stage 2,
//   plus a barrier: object Gaussians inside the human pushed out with `barrier` times the
//   pull's strength (mean inside depth over the inside points), so a wrong region cannot drag
//   the object through the body. Its along-ray step is that of τ's Adam (≤ about
//   √3·learning_rates.translation_ray per iteration, see below).
//
// What makes the pose improve on a good start (measured on hoi-synth, where the paper's
// reference code left the coarse pose worse; see docs/optimizer.md for the numbers):
// - Occlusion (render_loss.occlusion): the masks are VISIBLE parts. The object-only render (and,
//   with occlusion.human, the human-only one) is compared to its mask only where the other
//   body's mask, dilated by dilate_px, does not cover: render and target are both multiplied
//   by that visibility weight for L1, mask L2, D-SSIM, centroid and area.
// - Depth (render_loss.along_ray = false): t = B·τ, B = (image x, image y, viewing ray through
//   c). The render terms' pull along the ray is dropped (at 20–30 m they cannot tell depth
//   from size; s does that); depth changes only through the 3D terms. τ has its own Adam with
//   one second moment for the vector (learning_rates.translation, translation_ray), so weak,
//   steady 3D gradients along the ray never walk it at the full rate.
// - Soft masks (render_loss.soft_masks): a working pixel's target is its foreground fraction.
// - iterations.pose_warmup: iterations that fit only opacities and colours (default 0).

#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/progress.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/splat/gaussians.h"
#include "hoi/splat/optimizer_options.h"

namespace hoi::splat {

// The built-in defaults as a configuration: OptimizerOptions{}.ToJson() with "threads": 0
// (identical to resources/optimizer/default.json; a test checks it).
nlohmann::json DefaultOptimizerConfig();
// Names of the presets: gs-only, gs+depth, gs+colli, gs+depth+colli, full, silhouette.
std::vector<std::string> OptimizerPresetNames();
// The overlay of a preset (identical to resources/optimizer/presets/<name>.json); throws
// hoi::Error listing the known names for an unknown one.
nlohmann::json OptimizerPreset(const std::string& name);
// Recursively merges `overlay` into `base` (objects merge, other values replace). Throws
// hoi::Error naming `what` and the key when a key is not in `base` (typos never pass silently).
void MergeConfig(nlohmann::json& base, const nlohmann::json& overlay, const std::string& what);
// Applies "dotted.key=value" (value parsed as JSON, else taken as a string); the key must exist
// and the value must have the same JSON type (numbers interchange). Throws naming the setting.
void ApplyConfigSetting(nlohmann::json& config, const std::string& setting);
// The contact region's source for one sample from hoi_loss.contact.source: "auto" gives
// "annotated" when the sample has annotated contact parts (and a part map for them), else
// "predicted"; "predicted" is always possible; "annotated" and "both" need annotated parts
// (throws hoi::Error naming `what` otherwise). Throws for an unknown value.
std::string ResolveContactSource(const std::string& configured, bool has_annotated_parts, const std::string& what);

struct OptimizerInput {
  cv::Mat image;                            // RGB CV_8UC3, full resolution
  cv::Mat human_mask;                       // CV_8UC1 0/255, image size
  cv::Mat object_mask;                      // CV_8UC1 0/255, image size
  camera::PinholeCamera camera;             // full resolution; cam_from_world maps the working frame
  mesh::TriangleMesh human;                 // posed human (10,475 vertices for SMPL-X), working frame
  mesh::TriangleMesh object;                // the object in its INITIAL pose, working frame (vertex colours optional)
  const body::PartMap* part_map = nullptr;  // optional: contact parts (must match human vertices)
  // 34-part ids an annotator marked as touching the object (needs part_map); empty: none.
  // With hoi_loss.contact.source auto, annotated or both they form the contact region (the default
  // source is predicted: see docs/optimizer.md §7).
  std::vector<int> annotated_contact_parts;
  // Optional SMPL-X model (not owned): the human is then model.Forward(smplx_params) mapped by
  // world_from_body, and `human` must be that mesh (PosedHumanMesh; checked to 1e-6 m).
  const body::SmplxModel* smplx_model = nullptr;
  body::SmplxParams smplx_params;
  geometry::Sim3 world_from_body;
};

struct IterationLosses {
  int iteration = 0;
  int stage = 1;
  std::map<std::string, double> terms;  // weighted terms, e.g. "l1_all", "depth", "total"
};

// Depth-aware contact initialisation (hoi_loss.contact.depth_init): the offset dz (metres) along
// the unit `ray` by which to move `object_points` (N×3) so that the contact `parts` (vertex
// indices into `human`, #V×3) touch it. E(dz) = mean over parts of the distance from the part's
// closest vertex to the moved points, on the grid [−range_m, range_m] (steps of step_m); dz is
// the smallest |dz| with E(dz) <= min E + tolerance_m: the least move that makes contact, on the
// side of the body where the object already is (0 when the parts already touch). All 0 when no
// part has vertices.
struct ContactDepthMove {
  double dz_m = 0;         // the least move (+ = away from the camera along `ray`)
  double gap_m = 0;        // E(0): the parts' mean distance to the object where it is
  double gap_after_m = 0;  // E(dz_m)
};
ContactDepthMove ContactDepthOffset(const geometry::Points& human, const std::vector<std::vector<int>>& parts,
                                    const geometry::Points& object_points, const Eigen::Vector3d& ray, double range_m,
                                    double step_m, double tolerance_m);
// The evidence gate of the initialisation (OptimizerOptions::HoiLoss::Contact::DepthInit): the
// move is applied only when the annotated parts are apart from the object where it starts
// (gap_m > min_gap_m) and the move closes that gap by at least min_closing·|dz| (a move along
// the ray that mostly slides past the parts, e.g. a gap across the ray that a depth change
// cannot close, is not evidence of a wrong depth). A move of 0 is never applied.
bool DepthMoveWarranted(const ContactDepthMove& move, double min_gap_m, double min_closing);

// What a run did, after Ceres's Solver::Summary: per stage the iterations planned and run, the
// weighted loss terms of its first and last iteration and its wall time; why the run stopped;
// the Gaussians; the contact region used. Timings vary between runs; everything else is a
// function of the input and the options.
struct OptimizerSummary {
  struct Stage {
    int iterations_planned = 0;  // iterations.stage1 / stage2
    int iterations = 0;          // run (fewer when cancelled)
    // IterationLosses::terms (weighted, "total" included) of the stage's first and last
    // iteration run; empty when none ran.
    std::map<std::string, double> initial_terms, final_terms;
    double seconds = 0;  // wall time of the stage's iterations
  };
  enum class Termination { kCompleted, kCancelled };
  Termination termination = Termination::kCompleted;
  std::string message;       // "all 160 iterations run", "cancelled before iteration 42 of 160"
  Stage stages[2];           // stage 1 (render terms), stage 2 (render + HOI terms)
  double setup_seconds = 0;  // checks, targets, Gaussian init, spill calibration, depth init
  double total_seconds = 0;  // the whole call (OptimizerResult::seconds)
  int num_human_gaussians = 0, num_object_gaussians = 0;
  std::string contact_source;       // as OptimizerResult::contact_source
  int contact_region_vertices = 0;  // as OptimizerResult::contact_region_vertices
  double depth_init_m = 0;          // as OptimizerResult::depth_init_m
  bool depth_init_applied = false;
  bool depth_init_searched = false;  // as OptimizerResult::depth_init_move's presence
  ContactDepthMove depth_init_move;  // as OptimizerResult::depth_init_move
  bool body_pose_corrected = false;  // SMPL-X body-pose corrections were learned

  // One line: iterations, termination, total loss first → last per stage, contact source, seconds.
  std::string BriefReport() const;
  // Every field; stages as {"iterations_planned", "iterations", "initial_terms", "final_terms",
  // "seconds"}, termination "completed" or "cancelled".
  nlohmann::json ToJson() const;
};

struct OptimizerResult {
  // Similarity from the initial object pose to the optimised one (working frame):
  // optimised = delta · initial.
  geometry::Sim3 delta;
  std::vector<IterationLosses> losses;
  Eigen::VectorXd contact_score;      // per human vertex, c = w_α·Norm(α) + w_d·Norm(d_nn)
  std::vector<int> contact_vertices;  // c < τ
  std::vector<int> contact_parts;     // 34-part ids with enough contact vertices (needs part_map)
  // The contact region's source used (ResolveContactSource): "annotated", "predicted" or
  // "both", and its size in vertices (annotated: the parts' vertices; both: after the facing
  // restriction, last iteration; predicted: contact_vertices).
  std::string contact_source;
  int contact_region_vertices = 0;
  // hoi_loss.contact.depth_init: the move along the viewing ray (metres, + = away from the
  // camera) that put the annotated parts onto the object before the iterations; 0 when off,
  // without annotated parts, or when the evidence gate (DepthMoveWarranted) kept the depth.
  double depth_init_m = 0;
  bool depth_init_applied = false;
  // The search behind it (the proposed move and the gaps before and after), when it ran (on,
  // annotated parts with vertices in the mesh, translation learned).
  bool depth_init_searched = false;
  ContactDepthMove depth_init_move;
  cv::Mat render_initial, render_final;            // RGB CV_8UC3 "all" renders at the working size
  cv::Mat render_side_initial, render_side_final;  // the same from a side view (90° about the scene's vertical)
  camera::PinholeCamera working_camera;            // the rescaled camera the renders use
  // With body-pose corrections: the corrected parameters, the corrections δ (22×3, row 0 root,
  // rows 1..21 body joints, radians) and the final human vertices (working frame).
  std::optional<body::SmplxParams> body_params;
  Eigen::MatrixXd body_pose_correction;
  geometry::Points human_vertices;
  bool cancelled = false;
  double seconds = 0;
  OptimizerSummary summary;  // the run in figures (its contact and depth-init fields repeat the ones above)
};

// Runs the optimizer. Throws hoi::Error on invalid inputs (sizes, empty masks) and on options
// that are not IsValid. The result does not depend on `execution`. `progress` is called after
// every iteration (done = iterations finished, total = stage1 + stage2) on the calling thread.
// `cancel` is checked before every iteration (it may be set from any thread, or from
// `progress`): a cancelled run stops there and returns the pose reached so far with
// cancelled = true and the losses of the iterations done (none when cancelled before the
// first: delta is then the identity).
OptimizerResult OptimizeHoi(const OptimizerInput& input, const OptimizerOptions& options,
                            const ExecutionOptions& execution = {}, const ProgressCallback& progress = {},
                            const CancelToken& cancel = {});
// The same from a full configuration (DefaultOptimizerConfig() merged with overrides):
// OptimizerOptions::FromJson and ExecutionFromJson of `config`.
OptimizerResult OptimizeHoi(const OptimizerInput& input, const nlohmann::json& config,
                            const ProgressCallback& progress = {}, const CancelToken& cancel = {});

}  // namespace hoi::splat
