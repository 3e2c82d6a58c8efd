#pragma once
// Inside-only distance grid for the paper-compatible collision mode: a regular grid over the
// mesh's bounding box enlarged about its centre; each grid node holds its distance to the
// surface when it is inside the mesh (winding number > 0.5) and 0 outside. Sampled by
// trilinear interpolation.

#include <vector>

#include "hoi/geometry/mesh_query.h"

namespace hoi::geometry {

class InsideDistanceGrid {
 public:
  // `resolution` nodes per axis (>= 2) spanning the bounding box of the mesh's vertices scaled by
  // `padding` about its centre, nodes at both ends (node i at lo + i·(hi − lo)/(resolution − 1)).
  explicit InsideDistanceGrid(const MeshQuery& mesh, int resolution = 32, double padding = 1.2);

  // Trilinear interpolation of the node values at p (metres); 0 outside the grid.
  double Sample(const Eigen::Vector3d& p) const;
  // Sample for every row of `points` (N×3).
  Eigen::VectorXd SampleAll(const Points& points) const;

  int Resolution() const { return resolution_; }
  const Eigen::Vector3d& Lower() const { return lo_; }  // grid node (0, 0, 0), metres
  const Eigen::Vector3d& Upper() const { return hi_; }  // grid node (n−1, n−1, n−1), metres
  // Node values, x fastest then y then z: index = x + n·(y + n·z). Metres, >= 0.
  const std::vector<double>& Values() const { return values_; }

 private:
  int resolution_;
  Eigen::Vector3d lo_, hi_, step_;
  std::vector<double> values_;
};

}  // namespace hoi::geometry
