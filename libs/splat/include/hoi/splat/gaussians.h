#pragma once
// 3D Gaussian primitives and the covariance parameterisation Σ = R·diag(s²)·Rᵀ.

#include <Eigen/Core>

#include "hoi/geometry/sim3.h"

namespace hoi::splat {

using geometry::Points;
// N×6 symmetric 3×3 covariances stored as (xx, xy, xz, yy, yz, zz), metres².
using Covariances = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
// N×4 quaternions (w, x, y, z); need not be normalised (normalised where used).
using Quaternions = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;
// N×3 RGB in [0, 1] (not clamped by the renderer).
using Colors3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A set of N Gaussians in the "scale + rotation" parameterisation (what 3DGS learns).
struct GaussianCloud {
  Points means;                    // N×3 centres, metres, world frame
  Points scales;                   // N×3 standard deviations along the local axes, metres (> 0)
  Quaternions rotations;           // N×4 local→world rotations (w, x, y, z)
  Eigen::VectorXd opacity_logits;  // N, opacity = sigmoid(logit)
  Colors3 colors;                  // N×3 RGB

  int Size() const { return static_cast<int>(means.rows()); }
  // Throws hoi::Error naming `what` when sizes disagree or values are not finite.
  void Validate(const std::string& what) const;
};

inline double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
inline double Logit(double p) { return std::log(p / (1.0 - p)); }

// Σ_i = R(q_i)·diag(s_i²)·R(q_i)ᵀ for every Gaussian (N×6).
Covariances CovariancesFromScaleRotation(const Points& scales, const Quaternions& rotations);
// Chains dL/dΣ (N×6, the gradient w.r.t. the six stored entries, each off-diagonal stored once)
// back to dL/dscale (N×3) and dL/dquaternion (N×4, w.r.t. the unnormalised input).
void ScaleRotationBackward(const Points& scales, const Quaternions& rotations, const Covariances& d_cov,
                           Points* d_scales, Quaternions* d_rotations);

// Full 3×3 matrix of a stored covariance row, and back.
inline Eigen::Matrix3d CovarianceMatrix(const Covariances& c, int i) {
  Eigen::Matrix3d m;
  m << c(i, 0), c(i, 1), c(i, 2), c(i, 1), c(i, 3), c(i, 4), c(i, 2), c(i, 4), c(i, 5);
  return m;
}
inline void SetCovariance(Covariances& c, int i, const Eigen::Matrix3d& m) {
  c.row(i) << m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2);
}
// A gradient row dL/d(stored entries) as the symmetric matrix G with dL = Σ_ab G_ab dΣ_ab
// (off-diagonals halved), and back.
inline Eigen::Matrix3d CovarianceGradientMatrix(const Covariances& g, int i) {
  Eigen::Matrix3d m;
  m << g(i, 0), 0.5 * g(i, 1), 0.5 * g(i, 2), 0.5 * g(i, 1), g(i, 3), 0.5 * g(i, 4), 0.5 * g(i, 2), 0.5 * g(i, 4),
      g(i, 5);
  return m;
}
inline void SetCovarianceGradient(Covariances& g, int i, const Eigen::Matrix3d& m) {
  g.row(i) << m(0, 0), m(0, 1) + m(1, 0), m(0, 2) + m(2, 0), m(1, 1), m(1, 2) + m(2, 1), m(2, 2);
}

}  // namespace hoi::splat
