#pragma once
// The parts of the HOI-Gaussian optimizer (OptimizeHoi, hoi_optimizer.h; docs/optimizer.md), each
// a function or class of its own with its own tests: Gaussian init, the object's pose
// parameterisation, the visibility and spill-calibrated targets, the render terms, the HOI terms
// and the contact score. OptimizeHoi is these parts in order; what each computes here is exactly
// what the optimizer uses (same operations in the same order: results are bit-identical).
//
// Working-frame conventions as in hoi_optimizer.h: metres; images at the working size (the
// camera Rescaled to image_long_side), colour CV_32FC3 in [0, 1], masks and alphas CV_32FC1;
// the three renders are indexed 0 all, 1 human only, 2 object only.

#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/splat/gaussians.h"
#include "hoi/splat/optimizer_options.h"
#include "hoi/splat/rasterizer.h"

namespace hoi::splat {

// Weighted loss terms of one iteration, in the order they are added: terms[key] = value and
// total += value (IterationLosses::terms gets `terms` plus "total").
struct LossTerms {
  std::map<std::string, double> terms;
  double total = 0;
  void Add(const std::string& key, double value) {
    terms[key] = value;
    total += value;
  }
};

// --- working images ---

// RGB CV_8UC3 → CV_32FC3 in [0, 1] at `size` (INTER_AREA when resized).
cv::Mat WorkingImage(const cv::Mat& rgb8, const cv::Size& size);
// Foreground = value > 127 at full resolution, resampled to `size` (INTER_AREA). soft: each
// working pixel is its foreground fraction; else 1 where that fraction is > 0.5, 0 elsewhere.
// CV_32FC1.
cv::Mat WorkingMask(const cv::Mat& mask8, const cv::Size& size, bool soft);
// The camera centre in the working frame, −Rᵀ·t.
Eigen::Vector3d CameraCentre(const camera::PinholeCamera& camera);

// --- Gaussian init (init.*) ---

// The Gaussians before the first iteration: rows [0, num_human) the human (one per human vertex,
// at the vertex), rows [num_human, n) the object (init.object_source "samples": object_gaussians
// area-uniform samples with `seed`; "vertices": the object's vertices, decimated to about
// object_gaussians when it has more). Isotropic covariances σ²·I with σ² = factor·d², d the mean
// distance to the init.knn nearest other Gaussians of the same body (human_sigma2_factor,
// object_sigma2_factor; at least 1e-10 m²). Opacity init.opacity, backface_opacity for human
// vertices facing away from the camera (body::BackFacingVertices). Colours: the mesh's vertex
// colours for the object when it has them (interpolated at samples), else, like every human
// Gaussian, the working image's pixel nearest the projection (0.5 grey behind the camera).
struct InitialGaussians {
  Points means;                    // n×3, metres
  Covariances covariances;         // n×6
  Eigen::VectorXd opacity_logits;  // n
  Colors3 colors;                  // n×3
  int num_human = 0;
  int NumObject() const { return static_cast<int>(means.rows()) - num_human; }
};
InitialGaussians InitGaussians(const mesh::TriangleMesh& human, const mesh::TriangleMesh& object,
                               const cv::Mat& working_image, const camera::PinholeCamera& working_camera,
                               const OptimizerOptions::Init& init, std::uint64_t seed);
// Mean distance of each row of `points` (N×3) to its k nearest other rows (0 for N = 1).
Eigen::VectorXd MeanKnnDistance(const Points& points, int k);

// The HOI terms' length scale: cbrt(|signed volume|) of the object mesh, or its bounding box's
// longest side when the volume is 0 (open or flat meshes). Metres.
double HoiLengthScale(const mesh::TriangleMesh& object);

// --- pose parameterisation ---

// The object's learnable similarity about its initial vertex centroid c:
//   x = s·R·(x₀ − c) + c + t,  Σ = s²·R·Σ₀·Rᵀ,  R = Exp(ω), s = exp(log_s), t = B·τ,
// parameters p = (ω, τ, log_s) (the first 7 entries of the optimizer's vector). B's columns are
// the camera's image x axis made orthogonal to the ray, the image y axis (ray × x) and the unit
// viewing ray from the camera centre through c; learning τ in this basis gives the depth (τ₂) a
// step of its own.
class ObjectPoseParameterisation {
 public:
  struct Pose {
    Eigen::Matrix3d rotation;
    double scale = 1;
    Eigen::Vector3d translation;
  };
  // dL/d(rotation increment φ, left: R ← Exp(φ)·R), dL/dt and dL/dlog_s, accumulated.
  struct Gradient {
    Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    double log_scale = 0;
  };

  ObjectPoseParameterisation(const Eigen::Vector3d& centre, const camera::PinholeCamera& camera);

  const Eigen::Vector3d& Centre() const { return centre_; }
  const Eigen::Matrix3d& Basis() const { return basis_; }
  Eigen::Vector3d Ray() const { return basis_.col(2); }

  // R, s, t of p (p.size() >= 7; entries from 7 on are ignored).
  Pose Unpack(const Eigen::VectorXd& p) const;
  // Rows [first_row, first_row + means0.rows()) of `means` and `covariances` set to the object
  // Gaussians (means0, covariances0: the initial ones) moved by `pose`.
  void Apply(const Pose& pose, const Points& means0, const Covariances& covariances0, int first_row, Points* means,
             Covariances* covariances) const;
  // The similarity x ↦ s·R·x + (c + t − s·R·c) of `pose` (optimised = delta · initial).
  geometry::Sim3 Delta(const Pose& pose) const;

  // Chains dL/dx of a moved point x (= s·R·(x₀ − c) + c + t) to the pose; with to_scale false
  // the scale gets none of it (the contact term's rule).
  void AddPointGradient(const Pose& pose, const Eigen::Vector3d& x, const Eigen::Vector3d& dx, bool to_scale,
                        Gradient* gradient) const;
  // Chains dL/dΣ (the symmetric G with dL = Σ_ab G_ab dΣ_ab, CovarianceGradientMatrix) of a moved
  // covariance Σ to the pose.
  static void AddCovarianceGradient(const Eigen::Matrix3d& sigma, const Eigen::Matrix3d& d_sigma, Gradient* gradient);
  // Both for object Gaussians rows [first_row, first_row + count) of means/covariances with
  // their gradients g_means/g_covariances (stored-entry convention), point then covariance per row.
  void AddGaussianGradients(const Pose& pose, const Points& means, const Covariances& covariances,
                            const Points& g_means, const Covariances& g_covariances, int first_row, int count,
                            Gradient* gradient) const;
  // dL/dp for p = (ω, τ, log_s): (J_l(ω)ᵀ·rotation, Bᵀ·translation, log_scale).
  Eigen::Matrix<double, 7, 1> ParameterGradient(const Eigen::VectorXd& p, const Gradient& gradient) const;

 private:
  Eigen::Vector3d centre_;
  Eigen::Matrix3d basis_;
};

// --- visibility and spill weights (render_loss.occlusion, render_loss.calibrate_spill) ---

// The visibility weight of a single-body render: 1 − the OTHER body's working mask, dilated by
// a (2·dilate_px + 1)² square first (dilate_px >= 0). CV_32FC1.
cv::Mat VisibilityWeight(const cv::Mat& other_mask, int dilate_px);

// The render terms' targets at the working size. visible[k]: the weight w of render k (empty: 1
// everywhere; render_loss.occlusion.human sets 1 from the object mask, .object sets 2 from the
// human mask). mask[k] = w·M_k (M_0 = max(M_human, M_object)); color[k] = image·mask[k]. Spill
// calibration changes mask and color (CalibrateSpill), never human_mask/object_mask.
struct RenderTargets {
  cv::Mat image;                    // CV_32FC3
  cv::Mat human_mask, object_mask;  // CV_32FC1, soft or hard (render_loss.soft_masks)
  cv::Mat visible[3], mask[3], color[3];
};
// Throws hoi::Error when the object mask is empty at the working size.
RenderTargets MakeRenderTargets(const cv::Mat& image8, const cv::Mat& human_mask8, const cv::Mat& object_mask8,
                                const cv::Size& working_size, const OptimizerOptions::RenderLoss& options);
// Spill calibration of one render's targets: with the start render (alpha A₀, colour C₀) and the
// start pose's hard silhouette S₀ at the working size (WorkingMask of the rasterized mesh),
//   mask ← clamp(mask + w·(A₀ − S₀), 0, 1),  color ← color + w·C₀·(1 − S₀)
// (w = visible, or 1 when empty): the render of the start pose then balances its own targets.
void CalibrateSpill(const RenderImages& start, const cv::Mat& silhouette, const cv::Mat& visible, cv::Mat* mask,
                    cv::Mat* color);

// --- render terms (render_loss.*) ---

// dL/d(render k's colour, alpha) of the render terms.
struct RenderTermGradients {
  cv::Mat color[3], alpha[3];
};
// Each render k as the terms see it, w·render (w = targets.visible[k]), against the targets:
// l1_<k> = l1[k]·L1(w·C_k, color[k]), ssim_<k> = ssim[k]·DSSIM(w·C_k, color[k]),
// mask_<k> = mask[k]·MaskL2(w·A_k, mask[k]) for k = all, human, object (terms with weight 0
// are skipped), then centroid·Centroid(w·A₂, mask[2]) and area·Area(w·A₂, mask[2]); the
// gradients are w.r.t. the raw renders (through w: zero where w is 0).
void RenderTerms(const OptimizerOptions::RenderLoss& options, const RenderImages (&renders)[3],
                 const RenderTargets& targets, LossTerms* terms, RenderTermGradients* gradients);

// --- contact score (contact.*) ---

// The paper's contact score over the human vertices: c = w_α·Norm(α) + w_d·Norm(d), α the
// human Gaussians' opacities (sigmoid of human_opacity_logits, one per vertex), d the distance
// of each vertex to the nearest object Gaussian, Norm the min-max normalisation to [0, 1] (0
// when constant). The region: vertices with c < τ (and d <= max_distance_factor·length_scale
// when that factor is > 0), ascending.
struct ContactScore {
  Eigen::VectorXd score;      // per human vertex
  std::vector<int> vertices;  // the region
};
ContactScore ScoreContact(const Points& human_vertices, const Eigen::VectorXd& human_opacity_logits,
                          const Points& object_points, const OptimizerOptions::ContactScore& options,
                          double length_scale);
// Source both: each part keeps the round(facing_fraction·size) (at least 1) of its vertices
// with the lowest score (ties: lower index), in no particular order.
std::vector<std::vector<int>> FacingRegion(std::vector<std::vector<int>> parts, const Eigen::VectorXd& score,
                                           double facing_fraction);
// The vertices of each listed 34-part id in `part_map`, parts without vertices dropped.
std::vector<std::vector<int>> PartRegion(const body::PartMap& part_map, const std::vector<int>& part_ids);
// The 34-part ids with at least min_part_vertices of `vertices`, ascending.
std::vector<int> ContactParts(const body::PartMap& part_map, const std::vector<int>& vertices, int min_part_vertices);

// --- HOI terms (hoi_loss.*, stage 2) ---

// What the HOI terms see of one stage-2 iteration.
struct HoiTermsInput {
  int stage2_iteration = 0;                     // 0 at the first stage-2 iteration (the contact ramp)
  const RenderImages* human_render = nullptr;   // the human-only render (depth, alpha)
  const RenderImages* object_render = nullptr;  // the object-only render
  const cv::Mat* human_mask = nullptr;          // RenderTargets::human_mask / object_mask
  const cv::Mat* object_mask = nullptr;
  const Points* object_points = nullptr;              // the object Gaussians' means now (no×3)
  const Points* human_vertices = nullptr;             // the human now (nh×3)
  const geometry::MeshQuery* human_query = nullptr;   // over human_vertices
  const mesh::TriangleMesh* object = nullptr;         // the object mesh in its INITIAL pose
  const geometry::MeshQuery* object_query = nullptr;  // over *object
  ObjectPoseParameterisation::Pose pose;              // the object's pose now
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();   // ObjectPoseParameterisation::Centre
  double length_scale = 1;                            // HoiLengthScale(*object)
  // The contact region: annotated (or facing, source both) parts when use_region, else the
  // predicted vertices (ScoreContact's region).
  bool use_region = false;
  const std::vector<std::vector<int>>* region_parts = nullptr;
  const std::vector<int>* predicted_vertices = nullptr;
  bool human_gradients = false;  // body-pose corrections: also dL/d(human vertices)
};
// Their gradients (empty when the term is off).
struct HoiTermGradients {
  cv::Mat depth_human, depth_object, alpha_object;  // ordinal depth; its human-alpha part is added in place
  Points object_points;                             // no×3: collision (object inside human) and the barrier
  Points contact_points;                            // no×3 or empty: the contact's pull, to R and t only
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> surface_points;  // (moved object surface point, dL/dpoint)
  Points human_points;                                                      // nh×3 with human_gradients, else empty
};
// Adds, in order: depth = weight·OrdinalDepth (gradient to the human-only alpha added to
// *alpha_human); collision = weight·(inside(object Gaussians in the human) + Σ over human
// vertices inside the object of the distance to its moved surface / nh) / length_scale;
// annotated region (use_region; weight·min(1, (stage2_iteration + 1)/ramp_iters)):
// contact = w·PartContact / length_scale and, with barrier > 0 and object Gaussians inside the
// human, contact_barrier = w·barrier·(no/#inside)·inside / length_scale; predicted region:
// contact = weight·Chamfer(region → object Gaussians) / length_scale².
void HoiTerms(const OptimizerOptions::HoiLoss& options, const HoiTermsInput& input, LossTerms* terms,
              cv::Mat* alpha_human, HoiTermGradients* gradients);

}  // namespace hoi::splat
