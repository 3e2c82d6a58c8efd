#include "hoi/geometry/sim3.h"

#include <Eigen/SVD>
#include <cmath>

#include "hoi/core/error.h"

namespace hoi::geometry {

Points Sim3::Apply(const Points& x) const {
  Points y(x.rows(), 3);
  const Eigen::Matrix3d sr = scale * rotation;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    y.row(i) = (sr * x.row(i).transpose() + translation).transpose();
  }
  return y;
}

Sim3 Sim3::operator*(const Sim3& other) const {
  Sim3 r;
  r.rotation = rotation * other.rotation;
  r.scale = scale * other.scale;
  r.translation = scale * (rotation * other.translation) + translation;
  return r;
}

Sim3 Sim3::Inverse() const {
  HOI_CHECK(scale > 0, "Sim3::Inverse: scale must be > 0, got {}", scale);
  Sim3 r;
  r.rotation = rotation.transpose();
  r.scale = 1.0 / scale;
  r.translation = -(r.scale * (r.rotation * translation));
  return r;
}

Eigen::Matrix4d Sim3::ToMatrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Sim3 Sim3::FromMatrix(const Eigen::Matrix4d& m) {
  HOI_CHECK(m.allFinite(), "Sim3::FromMatrix: matrix has non-finite entries");
  HOI_CHECK(std::abs(m(3, 0)) < 1e-9 && std::abs(m(3, 1)) < 1e-9 && std::abs(m(3, 2)) < 1e-9 &&
                std::abs(m(3, 3) - 1.0) < 1e-9,
            "Sim3::FromMatrix: last row must be [0 0 0 1]");
  const Eigen::Matrix3d sr = m.topLeftCorner<3, 3>();
  const double det = sr.determinant();
  HOI_CHECK(det > 0, "Sim3::FromMatrix: 3×3 block has determinant {} (must be s³ > 0)", det);
  Sim3 r;
  r.scale = std::cbrt(det);
  r.rotation = sr / r.scale;
  const double err = (r.rotation * r.rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  HOI_CHECK(err < 1e-6, "Sim3::FromMatrix: 3×3 block is not scale·rotation (orthonormality error {})", err);
  r.rotation = ProjectToRotation(r.rotation);
  r.translation = m.topRightCorner<3, 1>();
  return r;
}

bool Sim3::IsValid() const {
  if (!rotation.allFinite() || !translation.allFinite() || !std::isfinite(scale)) return false;
  if (!(scale > 0)) return false;
  if ((rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6) return false;
  return std::abs(rotation.determinant() - 1.0) < 1e-6;
}

Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d h;
  h << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return h;
}

Eigen::Matrix3d So3LeftJacobian(const Eigen::Vector3d& w) {
  const double th = w.norm();
  const Eigen::Matrix3d k = Hat(w);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * k + k * k / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / (th * th) * k +
         (th - std::sin(th)) / (th * th * th) * k * k;
}

Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& axis_angle) {
  const double theta2 = axis_angle.squaredNorm();
  const Eigen::Matrix3d k = Hat(axis_angle);
  double a;  // sin(θ)/θ
  double b;  // (1 − cos θ)/θ²
  if (theta2 < 1e-12) {
    // Taylor series, exact to double precision for θ < 1e-6.
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    const double theta = std::sqrt(theta2);
    const double half_sin = std::sin(0.5 * theta);
    a = std::sin(theta) / theta;
    b = 2.0 * half_sin * half_sin / theta2;  // avoids 1 − cos cancellation
  }
  return Eigen::Matrix3d::Identity() + a * k + b * (k * k);
}

Eigen::Vector3d AxisAngleFromRotation(const Eigen::Matrix3d& rotation) {
  // Through a unit quaternion (Shepperd's method inside Eigen), stable near 0 and π.
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double n = v.norm();
  if (n < 1e-12) return 2.0 * v / q.w();  // θ ≈ 2|v|/w
  const double angle = 2.0 * std::atan2(n, q.w());
  return v * (angle / n);
}

double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Quaterniond q(a.transpose() * b);
  q.normalize();
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Sim3 UmeyamaFit(const Points& src, const Points& dst, bool with_scale, const Eigen::VectorXd* weights) {
  const Eigen::Index n = src.rows();
  HOI_CHECK(dst.rows() == n, "UmeyamaFit: {} source points but {} destination points", n, dst.rows());
  HOI_CHECK(n >= 3, "UmeyamaFit: needs at least 3 point pairs, got {}", n);
  if (weights) HOI_CHECK(weights->size() == n, "UmeyamaFit: {} weights for {} points", weights->size(), n);
  double wsum = 0;
  Eigen::Vector3d mu_s = Eigen::Vector3d::Zero(), mu_d = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = weights ? (*weights)(i) : 1.0;
    HOI_CHECK(std::isfinite(w) && w >= 0, "UmeyamaFit: weight {} is {} (must be finite, >= 0)", i, w);
    wsum += w;
    mu_s += w * src.row(i).transpose();
    mu_d += w * dst.row(i).transpose();
  }
  HOI_CHECK(wsum > 0, "UmeyamaFit: all weights are zero");
  mu_s /= wsum;
  mu_d /= wsum;
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  double var_s = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = weights ? (*weights)(i) : 1.0;
    const Eigen::Vector3d a = src.row(i).transpose() - mu_s;
    const Eigen::Vector3d b = dst.row(i).transpose() - mu_d;
    sigma += w * b * a.transpose();
    var_s += w * a.squaredNorm();
  }
  sigma /= wsum;
  var_s /= wsum;
  HOI_CHECK(var_s > 0 && std::isfinite(var_s), "UmeyamaFit: source points are all identical (or not finite)");
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  HOI_CHECK(sv(1) > 1e-12 * std::max(sv(0), 1e-300), "UmeyamaFit: points are collinear, rotation undetermined");
  Eigen::Vector3d s(1, 1, 1);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) s(2) = -1;
  Sim3 r;
  r.rotation = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  r.scale = with_scale ? sv.dot(s) / var_s : 1.0;
  HOI_CHECK(r.scale > 0, "UmeyamaFit: degenerate configuration (scale {})", r.scale);
  r.translation = mu_d - r.scale * (r.rotation * mu_s);
  return r;
}

}  // namespace hoi::geometry
