#include "hoi/body/pose_gradient.h"

#include <array>
#include <cmath>

#include "hoi/core/error.h"
#include "hoi/geometry/sim3.h"

namespace hoi::body {

using geometry::Hat;

void RodriguesWithDerivatives(const Eigen::Vector3d& v, Eigen::Matrix3d* r, Eigen::Matrix3d d_r[3]) {
  // R = I + a(s)·K + b(s)·K², K = [v]×, s = |v|², a = sin t / t, b = (1 − cos t) / t².
  // dR/dv_k = 2·v_k·(a'·K + b'·K²) + a·E_k + b·(E_k·K + K·E_k), E_k = [e_k]×, with
  // a' = (cos t − a) / 2s and b' = (a − 2b) / 2s (series below s = 1e-4).
  const double s = v.squaredNorm();
  double a, b, da, db;
  if (s < 1e-4) {
    a = 1.0 - s / 6.0 + s * s / 120.0 - s * s * s / 5040.0;
    b = 0.5 - s / 24.0 + s * s / 720.0 - s * s * s / 40320.0;
    da = -1.0 / 6.0 + s / 60.0 - s * s / 1680.0;
    db = -1.0 / 24.0 + s / 360.0 - s * s / 13440.0;
  } else {
    const double t = std::sqrt(s);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / s;
    da = (std::cos(t) - a) / (2.0 * s);
    db = (a - 2.0 * b) / (2.0 * s);
  }
  const Eigen::Matrix3d k = Hat(v), k2 = k * k;
  *r = Eigen::Matrix3d::Identity() + a * k + b * k2;
  for (int c = 0; c < 3; ++c) {
    const Eigen::Matrix3d e = Hat(Eigen::Vector3d::Unit(c));
    d_r[c] = 2.0 * v[c] * (da * k + db * k2) + a * e + b * (e * k + k * e);
  }
}

SmplxPoseGradient::SmplxPoseGradient(const SmplxModel& model) : model_(model) {
  const Eigen::MatrixXd& w = model.SkinningWeights();
  skin_begin_.assign(1, 0);
  for (Eigen::Index v = 0; v < w.rows(); ++v) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (w(v, j) != 0.0) {
        skin_joint_.push_back(j);
        skin_weight_.push_back(w(v, j));
      }
    }
    skin_begin_.push_back(static_cast<int>(skin_joint_.size()));
  }
}

std::vector<Eigen::Matrix3d> SmplxPoseGradient::BlendedLinear(const SmplxOutput& forward) const {
  const int nv = model_.NumVertices();
  HOI_CHECK(forward.vertices.rows() == nv && static_cast<int>(forward.joint_transforms.size()) == kNumJoints,
            "SmplxPoseGradient: the forward output has {} vertices, the model {}", forward.vertices.rows(), nv);
  std::vector<Eigen::Matrix3d> m(nv);
  for (int i = 0; i < nv; ++i) {
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    for (int e = skin_begin_[i]; e < skin_begin_[i + 1]; ++e)
      s += skin_weight_[e] * forward.joint_transforms[skin_joint_[e]].topLeftCorner<3, 3>();
    m[i] = s;
  }
  return m;
}

PoseGradientMatrix SmplxPoseGradient::Compute(const SmplxParams& params, const SmplxOutput& forward,
                                              const Points& g_vertices, const ForwardOptions& options) const {
  const int nv = model_.NumVertices();
  HOI_CHECK(g_vertices.rows() == nv && g_vertices.cols() == 3,
            "SmplxPoseGradient: the vertex gradient has {} rows, the model {} vertices", g_vertices.rows(), nv);
  HOI_CHECK(forward.rest_vertices.rows() == nv && forward.rest_joints.rows() == kNumJoints &&
                static_cast<int>(forward.joint_transforms.size()) == kNumJoints,
            "SmplxPoseGradient: the forward output lacks rest_vertices/rest_joints (run Forward with keep_rest)");
  HOI_CHECK(params.body_pose.size() == 63, "SmplxPoseGradient: 'body_pose' has {} values, expected 63",
            params.body_pose.size());
  const std::vector<int>& parents = model_.Parents();

  // x_i = Σ_j w_ij·(G_j·(v_i − J_j) + g_j) + transl, with G_j, g_j the global rotation and
  // posed position of joint j. Accumulate dL/dG_j and dL/dg_j over the vertices.
  std::array<Eigen::Matrix3d, kNumJoints> g_rot, rot_global;
  std::array<Eigen::Vector3d, kNumJoints> g_pos;
  for (int j = 0; j < kNumJoints; ++j) {
    g_rot[j].setZero();
    g_pos[j].setZero();
    rot_global[j] = forward.joint_transforms[j].topLeftCorner<3, 3>();
  }
  const bool blend = options.pose_blend_shapes;
  Points g_rest;
  if (blend) g_rest.setZero(nv, 3);
  for (int i = 0; i < nv; ++i) {
    const Eigen::Vector3d g = g_vertices.row(i).transpose();
    if (g.isZero(0.0)) continue;
    const Eigen::Vector3d v = forward.rest_vertices.row(i).transpose();
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (int e = skin_begin_[i]; e < skin_begin_[i + 1]; ++e) {
      const int j = skin_joint_[e];
      const double w = skin_weight_[e];
      const Eigen::Vector3d wg = w * g;
      g_rot[j].noalias() += wg * (v - forward.rest_joints.row(j).transpose()).transpose();
      g_pos[j] += wg;
      if (blend) m += w * rot_global[j];
    }
    if (blend) g_rest.row(i) = (m.transpose() * g).transpose();
  }

  // Local rotations, then the chain backwards: G_j = G_p·R_j, g_j = G_p·(J_j − J_p) + g_p.
  std::array<Eigen::Matrix3d, kNumJoints> rot_local;
  for (int j = 0; j < kNumJoints; ++j) {
    rot_local[j] = j == 0 ? rot_global[0] : Eigen::Matrix3d(rot_global[parents[j]].transpose() * rot_global[j]);
  }
  std::array<Eigen::Matrix3d, kNumJoints> g_local;
  for (int j = kNumJoints - 1; j >= 1; --j) {
    const int p = parents[j];
    g_local[j] = rot_global[p].transpose() * g_rot[j];
    g_rot[p].noalias() += g_rot[j] * rot_local[j].transpose();
    const Eigen::Vector3d rel = (forward.rest_joints.row(j) - forward.rest_joints.row(p)).transpose();
    g_rot[p].noalias() += g_pos[j] * rel.transpose();
    g_pos[p] += g_pos[j];
  }
  g_local[0] = g_rot[0];

  // Pose blend shapes: feature entries (R_j − I)(r, c) for j >= 1.
  if (blend) {
    const Eigen::VectorXd g_feature = model_.PoseBlendTranspose(g_rest, kNumPoseGradientJoints);
    for (int j = 1; j < kNumPoseGradientJoints; ++j)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) g_local[j](r, c) += g_feature[9 * (j - 1) + 3 * r + c];
  }

  // Through Rodrigues of the axis-angles (root, body joints).
  PoseGradientMatrix out;
  for (int j = 0; j < kNumPoseGradientJoints; ++j) {
    const Eigen::Vector3d aa = j == 0 ? params.root_pose : Eigen::Vector3d(params.body_pose.segment<3>(3 * (j - 1)));
    Eigen::Matrix3d r, dr[3];
    RodriguesWithDerivatives(aa, &r, dr);
    for (int c = 0; c < 3; ++c) out(j, c) = g_local[j].cwiseProduct(dr[c]).sum();
  }
  return out;
}

}  // namespace hoi::body
