#pragma once
// KD-tree over a fixed 3-D point set (nanoflann), for nearest-neighbour queries.

#include <memory>
#include <vector>

#include "hoi/geometry/sim3.h"

namespace hoi::geometry {

class KdTree {
 public:
  // Builds over a copy of `points` (N×3, metres). N may be 0 (queries then throw).
  explicit KdTree(const Points& points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;

  int Size() const;
  // Index and squared distance of the nearest point. Thread-safe.
  std::pair<int, double> Nearest(const Eigen::Vector3d& query) const;
  // The k nearest (sorted by distance): indices and squared distances.
  void KNearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
                std::vector<double>* squared_distances) const;
  // Nearest index and distance (not squared) for each row of `queries`; multi-threaded.
  void NearestAll(const Points& queries, Eigen::VectorXi* indices, Eigen::VectorXd* distances) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hoi::geometry
