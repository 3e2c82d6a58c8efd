#pragma once
// Similarity transforms y = s·R·x + t (metres, radians) and rotation helpers.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hoi::geometry {

// Row-major N×3 point array, the layout used for all point sets in hoikit.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
// Row-major N×3 per-point RGB in [0, 1] (hoi::mesh::Colors is the same type).
using Colors = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A similarity transform target_from_source: x_target = scale · rotation · x_source + translation.
struct Sim3 {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // proper rotation, det = +1
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // metres
  double scale = 1.0;                                      // > 0

  static Sim3 Identity() { return {}; }
  // Applies to one point.
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  // Applies to every row of an N×3 point array.
  Points Apply(const Points& x) const;
  // Composition: (a * b)(x) = a(b(x)).
  Sim3 operator*(const Sim3& other) const;
  Sim3 Inverse() const;
  // 4×4 homogeneous matrix [sR t; 0 1] and back (the 3×3 block must be s·R with R proper).
  Eigen::Matrix4d ToMatrix() const;
  static Sim3 FromMatrix(const Eigen::Matrix4d& m);
  // True when every entry is finite, scale > 0 and rotation is orthonormal with det +1 (1e-6).
  bool IsValid() const;
};

// The cross-product matrix [v]×: Hat(v)·x = v × x.
Eigen::Matrix3d Hat(const Eigen::Vector3d& v);
// Left Jacobian of SO(3) at axis-angle ω: Exp(ω + dω) ≈ Exp(J_l(ω)·dω)·Exp(ω) to first order.
Eigen::Matrix3d So3LeftJacobian(const Eigen::Vector3d& axis_angle);

// Rotation from axis-angle (radians, |v| = angle); exact near 0 and π.
Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& axis_angle);
// Axis-angle of a rotation matrix, angle in [0, π].
Eigen::Vector3d AxisAngleFromRotation(const Eigen::Matrix3d& rotation);
// Geodesic angle between two rotations, radians in [0, π].
double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
// Nearest rotation (SVD projection, det +1) to an arbitrary 3×3 matrix.
Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m);

// Least-squares similarity dst ≈ s·R·src + t (Umeyama 1991). Rows correspond. With
// with_scale = false, s = 1. Optional per-point weights (>= 0). Needs >= 3 non-collinear points.
Sim3 UmeyamaFit(const Points& src, const Points& dst, bool with_scale = true, const Eigen::VectorXd* weights = nullptr);

}  // namespace hoi::geometry
