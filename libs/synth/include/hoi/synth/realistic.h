#pragma once
// The "realistic" hoi-synth profile (docs/synth.md): the inputs the pipeline would really get
// from a photo (a monocular depth estimate, automatic masks, an image-to-3D object mesh, a
// single-image body fit, a fixed-focal camera assumption) made from a scene whose ground truth
// stays exact. Every perturbation has its size as a parameter here and is drawn from its own
// seeded stream, so the scene (human, object, placement, photo) is the ideal profile's.

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "hoi/body/smplx_model.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/synth/random.h"

namespace hoi::synth {

enum class Profile { kIdeal, kRealistic };
Profile ParseProfile(const std::string& text);  // "ideal" | "realistic"; throws otherwise
const char* ProfileName(Profile p);

// Sizes of the perturbations. Magnitudes are exact; signs, directions, axes and phases are drawn.
// RealisticOptions::None() gives all sizes 0 (the realistic path then writes the ideal inputs).
struct RealisticOptions {
  // Depth (on the ideal depth map, metres): d' = a·d·(1 + w(x, y)) + b, then the object's bias,
  // then the edges.
  double depth_scale_error = 0.05;    // |a − 1|
  double depth_shift_m = 0.5;         // |b|, metres
  double depth_warp = 0.004;          // peak |w| of a cosine warp, period = the image's shorter side
  double object_depth_bias_m = 0.15;  // |extra bias| on object pixels for an object >= thin_reference_m
  double thin_reference_m = 0.2;      // thinner objects: bias × reference/thickness, at most ×3
  double edge_blur_px = 1.5;          // Gaussian σ of the blur in the band around depth edges
  double flying_fraction = 0.3;       // share of the 3×3 edge band set to a random mix of both sides
  // Masks (person and object): boundary moved by a smooth field of peak |offset|, holes, spurs,
  // and the object mask bleeding into the person where they touch.
  double mask_boundary_px = 2.5;
  int mask_holes = 1;       // per mask
  double mask_hole_px = 2;  // hole radius
  int mask_spurs = 1;       // per mask
  double mask_spur_px = 6;  // spur length (2 px wide)
  double mask_bleed_probability = 0.3;
  double mask_bleed_px = 3;
  // Object mesh (obj_pcd_h_align.obj / object_mesh.obj): Taubin smoothing, a volume-preserving
  // anisotropic scale (1 + a, 1/(1 + a), 1) along drawn axes, the back side (away from the
  // camera) flattened by this fraction of the object's depth extent, and the reconstruction's
  // canonical orientation off by this angle about a drawn axis (a coarse rotation error).
  int mesh_smooth_iterations = 3;
  double mesh_anisotropy = 0.2;
  double mesh_back_flatten = 0.3;
  double mesh_rotation_deg = 15;
  // Human fit (smplx_parameters.json, h_mesh.obj): every body joint rotated by this angle about a
  // drawn axis; every shape coefficient moved by ± this amount.
  double body_pose_deg = 4;
  double body_shape = 0.3;
  // Camera: the given focal (calibration.json, smplx focal) is this fixed value; the human is put
  // at the depth that keeps its projected size (cam_trans z × assumed / true). 0: the true focal.
  double assumed_focal_px = 5000;

  static RealisticOptions None();
  nlohmann::json ToJson() const;
  // Sets one parameter by its ToJson() name ("depth_warp=0.01"); throws on unknown names.
  void Set(const std::string& assignment);
};

// Monocular-style depth from the ideal depth map (CV_32F metres) and the true label image
// (CV_32S: 0 human, 1 object, else background). `object_thickness_m` is the object's smallest
// extent. Records the drawn values in `truth`.
cv::Mat RealisticDepth(const cv::Mat& ideal_depth, const cv::Mat& labels, double object_thickness_m,
                       const RealisticOptions& o, Rng& rng, nlohmann::json& truth);

// Segmenter-style masks from the true ones (CV_8U 0/255), in place. Records counts in `truth`.
void RealisticMasks(cv::Mat& person_mask, cv::Mat& object_mask, const RealisticOptions& o, Rng& rng,
                    nlohmann::json& truth);

// The reconstruction-like object in its true pose (body frame): smoothed, back flattened along
// `view_dir` (unit, body frame, camera → object), anisotropically scaled about the true centroid.
// Same vertices and faces as `truth_mesh`. Records the axes and factors in `truth`.
mesh::TriangleMesh ReconstructedObject(const mesh::TriangleMesh& truth_mesh, const Eigen::Vector3d& view_dir,
                                       const RealisticOptions& o, Rng& rng, nlohmann::json& truth);

// The rotation error of the reconstruction's canonical frame: `mesh_rotation_deg` about a drawn axis.
Eigen::Matrix3d CanonicalRotationError(const RealisticOptions& o, Rng& rng, nlohmann::json& truth);

// A single-image fit of the true parameters: body joints and shape perturbed (root, hands, face
// exact).
body::SmplxParams FittedParams(const body::SmplxParams& truth_params, const RealisticOptions& o, Rng& rng,
                               nlohmann::json& truth);

// Taubin λ|μ smoothing (λ 0.5, μ −0.53) over the mesh's vertex graph, `iterations` times.
geometry::Points TaubinSmooth(const mesh::TriangleMesh& m, int iterations);

}  // namespace hoi::synth
