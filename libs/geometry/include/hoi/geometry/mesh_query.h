#pragma once
// Queries against a triangle soup: closest point through an AABB tree (BVH), and the
// generalised winding number (Jacobson et al. 2013) for robust inside tests.

#include <memory>

#include "hoi/geometry/sim3.h"

namespace hoi::geometry {

using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct ClosestPoint {
  Eigen::Vector3d point;     // closest surface point, metres
  double distance = 0;       // Euclidean distance, metres
  int face = -1;             // index of the triangle
  Eigen::Vector3d barycentric;  // of `point` in that triangle
};

// Closest point of a single triangle to p (Ericson's region method).
ClosestPoint ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Immutable acceleration structure over vertices (#V×3) and faces (#F×3). Thread-safe queries.
class MeshQuery {
 public:
  MeshQuery(const Points& vertices, const Faces& faces);
  ~MeshQuery();
  MeshQuery(MeshQuery&&) noexcept;
  MeshQuery& operator=(MeshQuery&&) noexcept;

  ClosestPoint Closest(const Eigen::Vector3d& p) const;
  // Unsigned distances of every row of `points`; multi-threaded.
  Eigen::VectorXd Distances(const Points& points) const;
  // Generalised winding number at p (≈1 inside a closed, outward-oriented mesh, ≈0 outside).
  // Uses a hierarchical (Barnes–Hut style) approximation with accuracy parameter beta (2 default).
  double WindingNumber(const Eigen::Vector3d& p) const;
  // Winding numbers of every row; multi-threaded.
  Eigen::VectorXd WindingNumbers(const Points& points) const;
  // Exact winding number, O(#F) per point; for testing.
  double WindingNumberExact(const Eigen::Vector3d& p) const;

  const Points& Vertices() const;
  const Faces& FaceIndices() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hoi::geometry
