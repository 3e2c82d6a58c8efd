#pragma once
// Learnable SMPL-X body-pose corrections for the HOI-Gaussian optimizer (DESIGN.md: "with an
// SMPL-X model file, per-joint body-pose corrections").
//
// Parameters: δ (22×3 axis-angle increments, radians): body_pose'_j = body_pose_j + δ_j for
// the 21 body joints (rows 1..21) and, with learn_root, root_pose' = root_pose + δ_0. Hands,
// jaw, eyes, shape and translation stay as given. Human vertices in the working frame:
//   x = world_from_body · Forward(params').vertices   (#V×3, metres).
// Loss added here: the prior w·Σ_j |δ_j|² (rad²). Gradients from the caller's losses on the
// vertices (dL/dx, working frame) go through body::SmplxPoseGradient (exact LBS, chain,
// Rodrigues and pose blend shapes); Adam updates δ.
// Covariances: Σ_i = Q_i·Σ0_i·Q_iᵀ with Q_i the rotation (polar factor) of M_i(δ)·M_i(0)⁻¹,
// M_i the vertex's blended skinning matrix. Isotropic Σ0_i (the optimizer's human init) are
// left as they are, which is the same thing. dL/dΣ does not reach δ.

#include <vector>

#include "hoi/body/pose_gradient.h"
#include "hoi/body/smplx_model.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/splat/gaussians.h"
#include "hoi/splat/optimizer_options.h"

namespace hoi::splat {

struct BodyPoseCorrectionOptions {
  bool enabled = true;           // learn.body_pose: learn corrections when a model is given
  bool from_hoi = false;         // learn.body_pose_from_hoi: collision/contact gradients reach δ too
  double learning_rate = 0.01;   // Adam step size, radians
  double prior_weight = 0.0;     // w of w·Σ|δ_j|²
  bool learn_root = false;       // also correct root_pose (global orient)
  body::ForwardOptions forward;  // how the model is posed (keep_rest is set internally)
};

// The optimizer options learn.body_pose, learn.body_pose_from_hoi, learning_rates.body_pose and
// hoi_loss.pose_prior.weight (checked by OptimizerOptions::IsValid).
BodyPoseCorrectionOptions BodyPoseOptionsFrom(const OptimizerOptions& options);

// The posed human mesh (model faces) of `params` in the working frame.
mesh::TriangleMesh PosedHumanMesh(const body::SmplxModel& model, const body::SmplxParams& params,
                                  const geometry::Sim3& world_from_body, const body::ForwardOptions& options = {});

class BodyPoseCorrection {
 public:
  BodyPoseCorrection(const body::SmplxModel& model, const body::SmplxParams& params,
                     const geometry::Sim3& world_from_body, const BodyPoseCorrectionOptions& options);

  // Current posed vertices in the working frame (#V×3, metres).
  const Points& Vertices() const { return vertices_; }
  // Current corrections δ (row 0 root, rows 1..21 body joints; radians).
  const body::PoseGradientMatrix& Correction() const { return delta_; }
  // The parameters with δ applied.
  body::SmplxParams CorrectedParams() const;
  // The prior w·Σ|δ|² at the current δ.
  double PriorLoss() const;
  // dL/dδ of the caller's loss (g = dL/d(Vertices()), working frame, #V×3), without the
  // prior; rows of joints that are not learned are zero.
  body::PoseGradientMatrix DataGradient(const Points& g_vertices) const;
  // The same restricted, per joint, to the rotation about the viewing ray through the joint
  // (camera centre `eye`, working frame): the direction u_j with G_parent·J_l(θ_j)·u_j ∥ ray
  // (J_l the SO(3) left Jacobian), g_j ← (g_j·u_j / u_j·u_j)·u_j. One view fixes a limb's
  // angle in the image plane; its out-of-plane rotation mostly foreshortens it, which a
  // Gaussian render rewards for its own reasons (blur beyond the silhouette), not the body's.
  body::PoseGradientMatrix ImagePlaneGradient(const Points& g_vertices, const Eigen::Vector3d& eye) const;
  // DataGradient plus the prior's gradient 2w·δ.
  body::PoseGradientMatrix Gradient(const Points& g_vertices) const;
  // One Adam step on δ with `g_data` + the prior's gradient, then re-poses (Vertices() changes).
  void Step(const body::PoseGradientMatrix& g_data);
  void Step(const Points& g_vertices) { Step(DataGradient(g_vertices)); }
  // Rotates covariances rows [offset, offset + #V) of `cov` from `cov0` (#V×6, the covariances
  // at δ = 0) by the per-vertex rotation; returns false (and leaves them) when every row of
  // cov0 is isotropic, where the rotation changes nothing.
  bool UpdateCovariances(const Covariances& cov0, Covariances* cov, int offset) const;

 private:
  void Pose();

  body::SmplxModel model_;
  body::SmplxParams params_;
  geometry::Sim3 world_from_body_;
  BodyPoseCorrectionOptions options_;
  body::SmplxPoseGradient gradient_;
  body::PoseGradientMatrix delta_ = body::PoseGradientMatrix::Zero();
  body::PoseGradientMatrix adam_m_ = body::PoseGradientMatrix::Zero();
  double adam_v_shared_ = 0;
  int adam_t_ = 0;
  body::SmplxOutput forward_;
  mutable std::vector<Eigen::Matrix3d> blend0_inv_;  // M_i(0)⁻¹, filled on first use
  Points vertices_;
};

}  // namespace hoi::splat
