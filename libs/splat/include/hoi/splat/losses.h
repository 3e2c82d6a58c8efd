#pragma once
// Losses of the HOI-Gaussian optimizer with their gradients. Images are cv::Mat of CV_32F
// (or CV_64F for gradient checks; pred, target and gradients share the type); colour images
// H×W×3 in [0, 1], alphas and masks H×W in [0, 1]. Every function returns the loss and,
// when `grad` is non-null, writes dLoss/dpred (same size and type as pred).

#include <opencv2/core.hpp>
#include <vector>

#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sim3.h"

namespace hoi::splat {

// Mean absolute difference over all pixels and channels.
double L1Loss(const cv::Mat& pred, const cv::Mat& target, cv::Mat* grad);
// Mean squared difference of an alpha image and a mask.
double MaskL2Loss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad);
// 1 − SSIM (11×11 Gaussian window, σ = 1.5, C1 = 0.01², C2 = 0.03², zero padding, mean over
// pixels and channels).
double DssimLoss(const cv::Mat& pred, const cv::Mat& target, cv::Mat* grad);

// Object silhouette terms on a rendered alpha A against a mask M (both H×W), normalised by
// the mask area |M| = ΣM (px²):
//   centroid: ‖c(A) − c(M)‖² / |M|, c = alpha-weighted mean pixel position;
//   area:     ((ΣA − |M|) / |M|)².
double CentroidLoss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad);
double AreaLoss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad);

// Ordinal depth (PHOSA style). Rendered mean depths d = D/A of the human-only and object-only
// renders (D: un-normalised depth images, A: alphas; metres). Over pixels where both renders
// cover (A > `coverage`) and exactly one mask claims the pixel, the claimed one should be in
// front; where the rendered depths disagree (gap = d_claimed − d_other > 0) the loss adds
// softplus(min(gap, clamp)) − ln 2 (so agreement costs 0). Mean over the image's pixels.
// Gradients w.r.t. the four input images (any may be null).
struct OrdinalDepthOptions {
  double coverage = 0.5;  // alpha above which a render covers a pixel
  double clamp = 1.0;     // metres
};
double OrdinalDepthLoss(const cv::Mat& depth_h, const cv::Mat& alpha_h, const cv::Mat& depth_o, const cv::Mat& alpha_o,
                        const cv::Mat& human_mask, const cv::Mat& object_mask, const OrdinalDepthOptions& options,
                        cv::Mat* grad_depth_h, cv::Mat* grad_alpha_h, cv::Mat* grad_depth_o, cv::Mat* grad_alpha_o,
                        int* num_pixels = nullptr);

// Inside-depth of points in a closed mesh: Σ over points with winding number > 0.5 of the
// distance to the closest surface point, divided by the number of points (metres). The
// gradient w.r.t. each inside point is the unit vector from its closest surface point
// (moving it along −gradient pushes it out); `grad` (N×3) is zero for outside points.
// `closest` (optional, N×3) gets the closest surface points of inside points.
double InsideDepthLoss(const geometry::MeshQuery& mesh, const geometry::Points& points, geometry::Points* grad,
                       geometry::Points* closest = nullptr, std::vector<int>* inside_indices = nullptr);

// One-way Chamfer from `from` (N×3) to the point set of `tree`: mean squared distance to the
// nearest point (m²). grad_to gets dL/d(target points) (same rows as the tree's points,
// accumulated), grad_from dL/d(from). Either may be null.
double ChamferToLoss(const geometry::Points& from, const geometry::KdTree& tree, const geometry::Points& tree_points,
                     geometry::Points* grad_from, geometry::Points* grad_to);

// Contact of body parts with a surface: for each part (row indices into `from`, N×3), each
// point's distance d to the nearest point of `tree` (surface samples, `tree_points`); the
// part's cost is the mean of ρ(d) = √(d² + δ²) − δ over its k = max(1, round(closest_fraction
// · size)) closest points, and the loss the mean over the non-empty parts (metres). ρ is a
// pseudo-Huber with δ = `delta_m` > 0: linear far away, so a distant object is pulled at a
// constant rate, quadratic within δ, so it settles. closest_fraction → 0 is the part's single
// closest point (in contact anywhere costs 0, but on curved surfaces that leaves the depth
// loose); 1 is every point of the part (the contact metric's mean, which pulls the surface
// into the part where it cannot lie flush). Only the points used get gradients: grad_from
// (N×3) gets dL/d(from), grad_to dL/d(tree points) (accumulated); either may be null. Parts
// with no points are skipped; *num_parts (optional) gets the number used. Throws hoi::Error
// for an index out of range, delta_m <= 0 or closest_fraction outside (0, 1].
double PartContactLoss(const geometry::Points& from, const std::vector<std::vector<int>>& parts,
                       const geometry::KdTree& tree, const geometry::Points& tree_points, double delta_m,
                       double closest_fraction, geometry::Points* grad_from, geometry::Points* grad_to,
                       int* num_parts = nullptr);

// Adam (Kingma & Ba) over one flat parameter vector with per-entry learning rates.
class Adam {
 public:
  Adam() = default;
  // `lr` has one learning rate per parameter entry.
  explicit Adam(Eigen::VectorXd lr, double beta1 = 0.9, double beta2 = 0.999, double eps = 1e-8);
  // params ← params − lr·m̂/(√v̂ + eps).
  void Step(Eigen::VectorXd& params, const Eigen::VectorXd& grad);
  int Steps() const { return t_; }

 private:
  Eigen::VectorXd lr_, m_, v_;
  double beta1_ = 0.9, beta2_ = 0.999, eps_ = 1e-8;
  int t_ = 0;
};

}  // namespace hoi::splat
