#pragma once
// Reverse-mode gradient of the SMPL-X forward pass (SmplxModel::Forward) with respect to the
// axis-angle pose of the root (global orient) and the 21 body joints. Used to learn per-joint
// body-pose corrections from a loss on the posed vertices (libs/splat BodyPoseCorrection).

#include <Eigen/Core>
#include <vector>

#include "hoi/body/smplx_model.h"

namespace hoi::body {

// Rows of a pose gradient: 0 = root_pose, 1..21 = body_pose joints 1..21 (SMPL-X order).
constexpr int kNumPoseGradientJoints = 1 + kNumBodyJoints;
using PoseGradientMatrix = Eigen::Matrix<double, kNumPoseGradientJoints, 3, Eigen::RowMajor>;

// R = Exp(v) (Rodrigues, v axis-angle in radians) and its three partial derivatives
// dR/dv_k (3×3 each); exact at v = 0 and accurate near π.
void RodriguesWithDerivatives(const Eigen::Vector3d& v, Eigen::Matrix3d* r, Eigen::Matrix3d d_r[3]);

// Per-model precomputation (sparse skinning weights); build once, use from any thread.
class SmplxPoseGradient {
 public:
  explicit SmplxPoseGradient(const SmplxModel& model);

  // Given g = dL/d(forward.vertices) (#V×3, per metre), returns dL/d(root_pose) (row 0) and
  // dL/d(body_pose joint j) (row j, j = 1..21), per radian, for the loss L at `params`.
  // `forward` must be model.Forward(params, options) with options.keep_rest = true.
  // Exact through Rodrigues, the kinematic chain, linear blend skinning and — when
  // options.pose_blend_shapes — the pose blend shapes. Jaw, eyes, hands, shape, expression
  // and translation are held fixed (their gradients are not returned).
  PoseGradientMatrix Compute(const SmplxParams& params, const SmplxOutput& forward, const Points& g_vertices,
                             const ForwardOptions& options = {}) const;

  // Per-vertex blended linear part M_i = Σ_j w_ij·G_j (3×3 each, G_j the world-from-rest
  // rotation of joint j in `forward`); a rotation where one joint dominates, in general only
  // near one. Posed vertex = M_i·rest_i + Σ_j w_ij·t_j.
  std::vector<Eigen::Matrix3d> BlendedLinear(const SmplxOutput& forward) const;

 private:
  SmplxModel model_;  // shares the model arrays
  std::vector<int> skin_begin_, skin_joint_;
  std::vector<double> skin_weight_;
};

}  // namespace hoi::body
