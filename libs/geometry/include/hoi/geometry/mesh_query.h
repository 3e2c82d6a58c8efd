#pragma once
// Queries against a triangle soup: closest point through an AABB tree (BVH), and the
// generalised winding number (Jacobson et al. 2013) for robust inside tests.

#include <memory>

#include "hoi/geometry/sim3.h"

namespace hoi::geometry {

using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct ClosestPoint {
  Eigen::Vector3d point;        // closest surface point, metres
  double distance = 0;          // Euclidean distance, metres
  int face = -1;                // index of the triangle
  Eigen::Vector3d barycentric;  // of `point` in that triangle
};

// Closest point of a single triangle to p (Ericson's region method).
ClosestPoint ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c);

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
  // Hierarchical (Barnes–Hut style) approximation: clusters of triangles farther than
  // beta × their radius use a second-moment Taylor expansion (area-weighted normal dipole plus
  // two correction terms); nearer ones are summed exactly. Default beta 3: absolute error
  // below 1e-3 on random points around a sphere (tested) and at most 1.3e-3 for points within
  // 2 cm of the sheep object's surface; beta 2 is ~2x faster with errors up to ~5e-3.
  double WindingNumber(const Eigen::Vector3d& p) const;
  // Winding numbers of every row; multi-threaded.
  Eigen::VectorXd WindingNumbers(const Points& points) const;
  // Exact winding number, O(#F) per point; for testing.
  double WindingNumberExact(const Eigen::Vector3d& p) const;

  // Accuracy of WindingNumber(s): larger is slower and more exact (>= 1; default 3).
  // Not thread-safe against concurrent queries.
  void SetWindingBeta(double beta);
  double WindingBeta() const;

  const Points& Vertices() const;
  const Faces& FaceIndices() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hoi::geometry
