#include "hoi/geometry/sdf_grid.h"

#include <cmath>

#include "hoi/core/error.h"

namespace hoi::geometry {

InsideDistanceGrid::InsideDistanceGrid(const MeshQuery& mesh, int resolution, double padding)
    : resolution_(resolution) {
  HOI_CHECK(resolution >= 2, "InsideDistanceGrid: resolution must be >= 2, got {}", resolution);
  HOI_CHECK(padding > 0 && std::isfinite(padding), "InsideDistanceGrid: padding must be > 0, got {}", padding);
  const Points& v = mesh.Vertices();
  const Eigen::Vector3d lo = v.colwise().minCoeff().transpose(), hi = v.colwise().maxCoeff().transpose();
  const Eigen::Vector3d c = 0.5 * (lo + hi), h = 0.5 * padding * (hi - lo);
  lo_ = c - h;
  hi_ = c + h;
  step_ = (hi_ - lo_) / (resolution - 1);
  const int n = resolution;
  Points nodes(static_cast<Eigen::Index>(n) * n * n, 3);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        nodes.row(x + n * (y + n * z)) << lo_.x() + x * step_.x(), lo_.y() + y * step_.y(), lo_.z() + z * step_.z();
      }
  const Eigen::VectorXd w = mesh.WindingNumbers(nodes);
  Points inside_nodes(nodes.rows(), 3);
  std::vector<Eigen::Index> inside_index;
  for (Eigen::Index i = 0; i < nodes.rows(); ++i) {
    if (w(i) > 0.5) {
      inside_nodes.row(static_cast<Eigen::Index>(inside_index.size())) = nodes.row(i);
      inside_index.push_back(i);
    }
  }
  values_.assign(static_cast<std::size_t>(nodes.rows()), 0.0);
  if (!inside_index.empty()) {
    const Eigen::VectorXd d = mesh.Distances(inside_nodes.topRows(static_cast<Eigen::Index>(inside_index.size())));
    for (std::size_t k = 0; k < inside_index.size(); ++k)
      values_[static_cast<std::size_t>(inside_index[k])] = d(static_cast<Eigen::Index>(k));
  }
}

double InsideDistanceGrid::Sample(const Eigen::Vector3d& p) const {
  const int n = resolution_;
  double g[3];
  int i0[3];
  double f[3];
  for (int k = 0; k < 3; ++k) {
    g[k] = step_(k) > 0 ? (p(k) - lo_(k)) / step_(k) : 0.0;
    if (!(g[k] >= 0.0 && g[k] <= n - 1)) return 0.0;  // outside (also NaN)
    i0[k] = std::min(static_cast<int>(g[k]), n - 2);
    f[k] = g[k] - i0[k];
  }
  double r = 0;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const double wgt = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
        if (wgt == 0) continue;
        r += wgt * values_[static_cast<std::size_t>((i0[0] + dx) + n * ((i0[1] + dy) + n * (i0[2] + dz)))];
      }
  return r;
}

Eigen::VectorXd InsideDistanceGrid::SampleAll(const Points& points) const {
  Eigen::VectorXd out(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) out(i) = Sample(points.row(i).transpose());
  return out;
}

}  // namespace hoi::geometry
