#include "hoi/geometry/kdtree.h"

#include <cmath>
#include <nanoflann.hpp>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

namespace hoi::geometry {

namespace {
struct PointsAdaptor {
  const Points* points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points->rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return (*points)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>, PointsAdaptor, 3,
                                                 std::uint32_t>;
}  // namespace

struct KdTree::Impl {
  Points points;
  PointsAdaptor adaptor;
  std::unique_ptr<Tree> tree;
};

KdTree::KdTree(const Points& points) : impl_(std::make_unique<Impl>()) {
  HOI_CHECK(points.allFinite(), "KdTree: input points contain non-finite values");
  impl_->points = points;
  impl_->adaptor.points = &impl_->points;
  if (points.rows() > 0) {
    impl_->tree = std::make_unique<Tree>(3, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
}

KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

int KdTree::Size() const { return static_cast<int>(impl_->points.rows()); }

std::pair<int, double> KdTree::Nearest(const Eigen::Vector3d& query) const {
  HOI_CHECK(impl_->tree, "KdTree::Nearest: the tree is empty");
  std::uint32_t index = 0;
  double d2 = 0;
  nanoflann::KNNResultSet<double, std::uint32_t> result(1);
  result.init(&index, &d2);
  impl_->tree->findNeighbors(result, query.data(), nanoflann::SearchParams());
  return {static_cast<int>(index), d2};
}

void KdTree::KNearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
                      std::vector<double>* squared_distances) const {
  HOI_CHECK(impl_->tree, "KdTree::KNearest: the tree is empty");
  HOI_CHECK(k >= 1, "KdTree::KNearest: k must be >= 1, got {}", k);
  const std::size_t kk = std::min<std::size_t>(static_cast<std::size_t>(k), impl_->points.rows());
  std::vector<std::uint32_t> idx(kk);
  std::vector<double> d2(kk);
  const std::size_t found = impl_->tree->knnSearch(query.data(), kk, idx.data(), d2.data());
  indices->assign(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(found));
  d2.resize(found);
  *squared_distances = std::move(d2);
}

void KdTree::NearestAll(const Points& queries, Eigen::VectorXi* indices, Eigen::VectorXd* distances) const {
  HOI_CHECK(impl_->tree, "KdTree::NearestAll: the tree is empty");
  const std::size_t n = static_cast<std::size_t>(queries.rows());
  if (indices) indices->resize(static_cast<Eigen::Index>(n));
  if (distances) distances->resize(static_cast<Eigen::Index>(n));
  ParallelFor(&DefaultThreadPool(), n, 512, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Index r = static_cast<Eigen::Index>(i);
      const Eigen::Vector3d q = queries.row(r).transpose();
      std::uint32_t index = 0;
      double d2 = 0;
      nanoflann::KNNResultSet<double, std::uint32_t> result(1);
      result.init(&index, &d2);
      impl_->tree->findNeighbors(result, q.data(), nanoflann::SearchParams());
      if (indices) (*indices)(r) = static_cast<int>(index);
      if (distances) (*distances)(r) = std::sqrt(d2);
    }
  });
}

}  // namespace hoi::geometry
