#include "hoi/splat/body_pose_correction.h"

#include <cmath>

#include "hoi/core/error.h"

namespace hoi::splat {

BodyPoseCorrectionOptions BodyPoseOptionsFrom(const OptimizerOptions& options) {
  BodyPoseCorrectionOptions o;
  o.enabled = options.learn.body_pose;
  o.from_hoi = options.learn.body_pose_from_hoi;
  o.learning_rate = options.learning_rates.body_pose;
  o.prior_weight = options.hoi_loss.pose_prior.weight;
  return o;
}

mesh::TriangleMesh PosedHumanMesh(const body::SmplxModel& model, const body::SmplxParams& params,
                                  const geometry::Sim3& world_from_body, const body::ForwardOptions& options) {
  mesh::TriangleMesh m = model.PosedMesh(params, options);
  m.vertices = world_from_body.Apply(m.vertices);
  return m;
}

BodyPoseCorrection::BodyPoseCorrection(const body::SmplxModel& model, const body::SmplxParams& params,
                                       const geometry::Sim3& world_from_body, const BodyPoseCorrectionOptions& options)
    : model_(model), params_(params), world_from_body_(world_from_body), options_(options), gradient_(model) {
  options_.forward.keep_rest = true;
  HOI_CHECK(params.body_pose.size() == 63, "BodyPoseCorrection: 'body_pose' has {} values, expected 63",
            params.body_pose.size());
  Pose();
}

body::SmplxParams BodyPoseCorrection::CorrectedParams() const {
  body::SmplxParams p = params_;
  p.root_pose += delta_.row(0).transpose();
  for (int j = 0; j < body::kNumBodyJoints; ++j) p.body_pose.segment<3>(3 * j) += delta_.row(1 + j).transpose();
  return p;
}

void BodyPoseCorrection::Pose() {
  forward_ = model_.Forward(CorrectedParams(), options_.forward);
  vertices_ = world_from_body_.Apply(forward_.vertices);
}

double BodyPoseCorrection::PriorLoss() const { return options_.prior_weight * delta_.squaredNorm(); }

body::PoseGradientMatrix BodyPoseCorrection::DataGradient(const Points& g_vertices) const {
  HOI_CHECK(g_vertices.rows() == vertices_.rows() && g_vertices.cols() == 3,
            "BodyPoseCorrection: the vertex gradient has {} rows, the body {} vertices", g_vertices.rows(),
            vertices_.rows());
  // x_w = s·R·x_b + t  ⇒  dL/dx_b = s·Rᵀ·dL/dx_w (rows: g_b = s·g_w·R).
  const Points g_body = world_from_body_.scale * (g_vertices * world_from_body_.rotation);
  body::PoseGradientMatrix g = gradient_.Compute(CorrectedParams(), forward_, g_body, options_.forward);
  if (!options_.learn_root) g.row(0).setZero();
  return g;
}

body::PoseGradientMatrix BodyPoseCorrection::ImagePlaneGradient(const Points& g_vertices,
                                                                const Eigen::Vector3d& eye) const {
  body::PoseGradientMatrix g = DataGradient(g_vertices);
  const body::SmplxParams p = CorrectedParams();
  const std::vector<int>& parents = model_.Parents();
  const geometry::Points joints_world = world_from_body_.Apply(forward_.joints);
  for (int j = 0; j < body::kNumPoseGradientJoints; ++j) {
    // Ray through the joint, in the body frame; the joint's rotation increment dθ turns the
    // limb about the body-frame axis G_parent·J_l(θ)·dθ.
    const Eigen::Vector3d ray_world = (joints_world.row(j).transpose() - eye).normalized();
    const Eigen::Vector3d ray_body = world_from_body_.rotation.transpose() * ray_world;
    const Eigen::Matrix3d parent = j == 0
                                       ? Eigen::Matrix3d::Identity()
                                       : Eigen::Matrix3d(forward_.joint_transforms[parents[j]].topLeftCorner<3, 3>());
    const Eigen::Vector3d theta = j == 0 ? p.root_pose : Eigen::Vector3d(p.body_pose.segment<3>(3 * (j - 1)));
    const Eigen::Vector3d u = (parent * geometry::So3LeftJacobian(theta)).inverse() * ray_body;
    const Eigen::Vector3d gj = g.row(j).transpose();
    g.row(j) = (gj.dot(u) / u.squaredNorm() * u).transpose();
  }
  return g;
}

body::PoseGradientMatrix BodyPoseCorrection::Gradient(const Points& g_vertices) const {
  body::PoseGradientMatrix g = DataGradient(g_vertices) + 2.0 * options_.prior_weight * delta_;
  if (!options_.learn_root) g.row(0).setZero();
  return g;
}

void BodyPoseCorrection::Step(const body::PoseGradientMatrix& g_data) {
  body::PoseGradientMatrix g = g_data + 2.0 * options_.prior_weight * delta_;
  if (!options_.learn_root) g.row(0).setZero();
  // Adam (β1 0.9, β2 0.999, ε 1e-8) with ONE second-moment estimate shared by all learned
  // coordinates (the mean of g²): every coordinate is in radians, and a per-coordinate
  // normalisation would move weakly determined joints (twists, out-of-view motion) as fast
  // as the ones the image constrains. Each step has a norm of about learning_rate (radians,
  // over all coordinates together) in the gradient's direction (momentum-averaged).
  constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-12;
  ++adam_t_;
  const int rows = options_.learn_root ? body::kNumPoseGradientJoints : body::kNumPoseGradientJoints - 1;
  adam_m_ = b1 * adam_m_ + (1 - b1) * g;
  adam_v_shared_ = b2 * adam_v_shared_ + (1 - b2) * g.squaredNorm() / (3.0 * rows);
  const double c1 = 1 - std::pow(b1, adam_t_), c2 = 1 - std::pow(b2, adam_t_);
  const double scale = std::sqrt(adam_v_shared_ / c2) * std::sqrt(3.0 * rows);
  delta_ -= (options_.learning_rate / (c1 * (scale + eps))) * adam_m_;
  if (!options_.learn_root) delta_.row(0).setZero();
  Pose();
}

bool BodyPoseCorrection::UpdateCovariances(const Covariances& cov0, Covariances* cov, int offset) const {
  const int nv = static_cast<int>(vertices_.rows());
  HOI_CHECK(cov0.rows() == nv && cov && offset >= 0 && offset + nv <= cov->rows(),
            "BodyPoseCorrection: covariance rows do not match the body's {} vertices", nv);
  bool isotropic = true;
  for (int i = 0; i < nv && isotropic; ++i) {
    const double tol = 1e-12 * std::abs(cov0(i, 0));
    isotropic = std::abs(cov0(i, 1)) <= tol && std::abs(cov0(i, 2)) <= tol && std::abs(cov0(i, 4)) <= tol &&
                std::abs(cov0(i, 3) - cov0(i, 0)) <= tol && std::abs(cov0(i, 5) - cov0(i, 0)) <= tol;
  }
  if (isotropic) return false;
  if (blend0_inv_.empty()) {
    body::SmplxOutput f0 = model_.Forward(params_, options_.forward);
    const std::vector<Eigen::Matrix3d> m0 = gradient_.BlendedLinear(f0);
    blend0_inv_.resize(nv);
    for (int i = 0; i < nv; ++i) blend0_inv_[i] = m0[i].inverse();
  }
  const std::vector<Eigen::Matrix3d> m = gradient_.BlendedLinear(forward_);
  const Eigen::Matrix3d& rw = world_from_body_.rotation;
  for (int i = 0; i < nv; ++i) {
    // Polar factor by Newton iterations Q ← (Q + Q⁻ᵀ)/2 (Q is near a rotation).
    Eigen::Matrix3d q = m[i] * blend0_inv_[i];
    for (int k = 0; k < 4; ++k) q = 0.5 * (q + q.inverse().transpose());
    q = rw * q * rw.transpose();  // the same rotation expressed in the working frame
    SetCovariance(*cov, offset + i, q * CovarianceMatrix(cov0, i) * q.transpose());
  }
  return true;
}

}  // namespace hoi::splat
