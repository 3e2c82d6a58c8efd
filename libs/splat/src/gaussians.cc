#include "hoi/splat/gaussians.h"

#include "hoi/core/error.h"

namespace hoi::splat {
namespace {

Eigen::Matrix3d RotationOfUnit(double w, double x, double y, double z) {
  Eigen::Matrix3d r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return r;
}

}  // namespace

void GaussianCloud::Validate(const std::string& what) const {
  const auto n = means.rows();
  HOI_CHECK(scales.rows() == n && rotations.rows() == n && opacity_logits.size() == n && colors.rows() == n,
            "{}: {} means but {} scales, {} rotations, {} opacities, {} colours", what, n, scales.rows(),
            rotations.rows(), opacity_logits.size(), colors.rows());
  HOI_CHECK(means.allFinite() && scales.allFinite() && rotations.allFinite() && opacity_logits.allFinite() &&
                colors.allFinite(),
            "{}: non-finite Gaussian parameters", what);
  HOI_CHECK(n == 0 || scales.minCoeff() > 0, "{}: scales must be positive", what);
}

Covariances CovariancesFromScaleRotation(const Points& scales, const Quaternions& rotations) {
  HOI_CHECK(scales.rows() == rotations.rows(), "CovariancesFromScaleRotation: {} scales, {} rotations", scales.rows(),
            rotations.rows());
  const int n = static_cast<int>(scales.rows());
  Covariances c(n, 6);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector4d q = rotations.row(i).transpose().normalized();
    const Eigen::Matrix3d r = RotationOfUnit(q[0], q[1], q[2], q[3]);
    const Eigen::Matrix3d m = r * scales.row(i).transpose().asDiagonal();
    SetCovariance(c, i, m * m.transpose());
  }
  return c;
}

void ScaleRotationBackward(const Points& scales, const Quaternions& rotations, const Covariances& d_cov,
                           Points* d_scales, Quaternions* d_rotations) {
  const int n = static_cast<int>(scales.rows());
  HOI_CHECK(rotations.rows() == n && d_cov.rows() == n, "ScaleRotationBackward: size mismatch");
  d_scales->resize(n, 3);
  d_rotations->resize(n, 4);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector4d q_raw = rotations.row(i).transpose();
    const double norm = q_raw.norm();
    const Eigen::Vector4d q = q_raw / norm;
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const Eigen::Matrix3d r = RotationOfUnit(w, x, y, z);
    const Eigen::Vector3d s = scales.row(i).transpose();
    const Eigen::Matrix3d m = r * s.asDiagonal();
    const Eigen::Matrix3d g = CovarianceGradientMatrix(d_cov, i);
    const Eigen::Matrix3d gm = 2.0 * g * m;  // dL/dM for Σ = M·Mᵀ
    for (int k = 0; k < 3; ++k) (*d_scales)(i, k) = gm.col(k).dot(r.col(k));
    const Eigen::Matrix3d gr = gm * s.asDiagonal();
    Eigen::Matrix3d dw, dx, dy, dz;
    dw << 0, -2 * z, 2 * y, 2 * z, 0, -2 * x, -2 * y, 2 * x, 0;
    dx << 0, 2 * y, 2 * z, 2 * y, -4 * x, -2 * w, 2 * z, 2 * w, -4 * x;
    dy << -4 * y, 2 * x, 2 * w, 2 * x, 0, 2 * z, -2 * w, 2 * z, -4 * y;
    dz << -4 * z, -2 * w, 2 * x, 2 * w, -4 * z, 2 * y, 2 * x, 2 * y, 0;
    Eigen::Vector4d gq(gr.cwiseProduct(dw).sum(), gr.cwiseProduct(dx).sum(), gr.cwiseProduct(dy).sum(),
                       gr.cwiseProduct(dz).sum());
    const Eigen::Vector4d g_raw = (gq - q * q.dot(gq)) / norm;
    d_rotations->row(i) = g_raw.transpose();
  }
}

}  // namespace hoi::splat
