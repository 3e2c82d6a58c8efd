#include "hoi/geometry/registration.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

namespace hoi::geometry {

namespace {

using Features = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

struct FeatureAdaptor {
  const Features* f;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(f->rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return (*f)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using FeatureTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, FeatureAdaptor>,
                                                        FeatureAdaptor, 6, std::uint32_t>;

Features MakeFeatures(const Points& p, const Colors* c, double lambda) {
  Features f(p.rows(), 6);
  f.leftCols<3>() = p;
  if (c) {
    f.rightCols<3>() = lambda * c->cast<double>();
  } else {
    f.rightCols<3>().setZero();
  }
  return f;
}

struct Stage {
  Sim3 t;
  double feature_rms = 0;  // RMS in feature space (position + weighted colour), for ranking
  double rms = 0;          // RMS in position only
  int iterations = 0;
  bool converged = false;
  Eigen::VectorXi match;
};

class Matcher {
 public:
  Matcher(const Points& dst, const Colors* dst_colors, double lambda)
      : features_(MakeFeatures(dst, dst_colors, lambda)),
        adaptor_{&features_},
        tree_(6, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}

  // Nearest dst feature for each (transformed) src feature; squared feature distances.
  void Match(const Features& q, Eigen::VectorXi* idx, Eigen::VectorXd* d2, int threads) const {
    idx->resize(q.rows());
    d2->resize(q.rows());
    std::optional<ThreadPool> owned;
    ParallelFor(PoolForThreads(threads, owned), static_cast<std::size_t>(q.rows()), 1024,
                [&](std::size_t b, std::size_t e) {
                  for (std::size_t i = b; i < e; ++i) {
                    const Eigen::Index r = static_cast<Eigen::Index>(i);
                    double query[6];
                    for (int k = 0; k < 6; ++k) query[k] = q(r, k);
                    std::uint32_t index = 0;
                    double dist = 0;
                    nanoflann::KNNResultSet<double, std::uint32_t> result(1);
                    result.init(&index, &dist);
                    tree_.findNeighbors(result, query, nanoflann::SearchParams());
                    (*idx)(r) = static_cast<int>(index);
                    (*d2)(r) = dist;
                  }
                });
  }

 private:
  Features features_;
  FeatureAdaptor adaptor_;
  FeatureTree tree_;
};

// ICP from `start` using the rows `rows` of src.
Stage RunIcp(const Points& src, const Colors* src_colors, const Points& dst, const Matcher& matcher, double lambda,
             const std::vector<int>& rows, Sim3 start, int max_iterations, bool with_scale, int threads) {
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  Points sub(n, 3);
  Colors sub_colors;
  if (src_colors) sub_colors.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    sub.row(i) = src.row(rows[static_cast<std::size_t>(i)]);
    if (src_colors) sub_colors.row(i) = src_colors->row(rows[static_cast<std::size_t>(i)]);
  }
  Features q = MakeFeatures(sub, src_colors ? &sub_colors : nullptr, lambda);
  Stage s;
  s.t = start;
  Eigen::VectorXi idx, prev;
  Eigen::VectorXd d2;
  Points matched(n, 3);
  Eigen::VectorXd w(n);
  for (int it = 0; it < max_iterations; ++it) {
    q.leftCols<3>() = s.t.Apply(sub);
    matcher.Match(q, &idx, &d2, threads);
    s.iterations = it + 1;
    if (prev.size() == idx.size() && (prev.array() == idx.array()).all()) {
      s.converged = true;  // same pairs as the last fit: a fixed point
      break;
    }
    prev = idx;
    std::vector<double> sorted(d2.data(), d2.data() + d2.size());
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double median2 = sorted[sorted.size() / 2];
    const double cutoff2 = std::max(9.0 * median2, 1e-30);
    for (Eigen::Index i = 0; i < n; ++i) {
      matched.row(i) = dst.row(idx(i));
      w(i) = d2(i) <= cutoff2 ? 1.0 : 0.0;
    }
    s.t = UmeyamaFit(sub, matched, with_scale, &w);
  }
  // Final residuals with the final transform.
  q.leftCols<3>() = s.t.Apply(sub);
  matcher.Match(q, &idx, &d2, threads);
  s.match = idx;
  s.feature_rms = std::sqrt(d2.mean());
  const Points moved = s.t.Apply(sub);
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) sum += (moved.row(i) - dst.row(idx(i))).squaredNorm();
  s.rms = std::sqrt(sum / static_cast<double>(n));
  return s;
}

void CentroidAndAxes(const Points& p, Eigen::Vector3d* c, double* rms_radius, Eigen::Matrix3d* axes) {
  *c = p.colwise().mean().transpose();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const Eigen::Vector3d d = p.row(i).transpose() - *c;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(p.rows());
  *rms_radius = std::sqrt(cov.trace());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  *axes = es.eigenvectors();  // columns, ascending eigenvalues
  if (axes->determinant() < 0) axes->col(0) = -axes->col(0);
}

}  // namespace

RegistrationResult RegisterSimilarityDetailed(const Points& src, const Colors* src_colors, const Points& dst,
                                              const Colors* dst_colors, const RegistrationOptions& options) {
  HOI_CHECK(src.rows() >= 3 && dst.rows() >= 3, "RegisterSimilarity: needs >= 3 points each (got {} and {})",
            src.rows(), dst.rows());
  HOI_CHECK(src.allFinite() && dst.allFinite(), "RegisterSimilarity: points contain non-finite values");
  HOI_CHECK((src_colors == nullptr) == (dst_colors == nullptr),
            "RegisterSimilarity: give colours for both point sets or for neither");
  if (src_colors) {
    HOI_CHECK(src_colors->rows() == src.rows(), "RegisterSimilarity: {} source colours for {} points",
              src_colors->rows(), src.rows());
    HOI_CHECK(dst_colors->rows() == dst.rows(), "RegisterSimilarity: {} destination colours for {} points",
              dst_colors->rows(), dst.rows());
  }
  Eigen::Vector3d cs, cd;
  double rs, rd;
  Eigen::Matrix3d as, ad;
  CentroidAndAxes(src, &cs, &rs, &as);
  CentroidAndAxes(dst, &cd, &rd, &ad);
  HOI_CHECK(rs > 0 && rd > 0, "RegisterSimilarity: a point set has all points identical");
  const double lambda = src_colors ? (options.color_weight >= 0 ? options.color_weight : 0.25 * rs) : 0.0;
  const Matcher matcher(dst, dst_colors, lambda);

  // Starting rotations: identity, and the four proper maps of src's principal axes onto dst's.
  std::vector<Eigen::Matrix3d> rotations = {Eigen::Matrix3d::Identity()};
  if (options.try_principal_axes) {
    for (int flip = 0; flip < 4; ++flip) {
      Eigen::Vector3d sign(1, (flip & 1) ? -1 : 1, (flip & 2) ? -1 : 1);
      sign(0) = sign(1) * sign(2);  // det +1
      rotations.push_back(ad * sign.asDiagonal() * as.transpose());
    }
  }
  const double s0 = options.with_scale ? rd / rs : 1.0;
  // Rank the candidates by a short ICP on a subsample, then refine the best on all points.
  const int n = static_cast<int>(src.rows());
  const int stride = std::max(1, n / 2000);
  std::vector<int> sub_rows, all_rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; i += stride) sub_rows.push_back(i);
  for (int i = 0; i < n; ++i) all_rows[static_cast<std::size_t>(i)] = i;
  Stage best;
  best.feature_rms = std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& r : rotations) {
    Sim3 start;
    start.rotation = r;
    start.scale = s0;
    start.translation = cd - s0 * (r * cs);
    const Stage st =
        RunIcp(src, src_colors, dst, matcher, lambda, sub_rows, start, 30, options.with_scale, options.num_threads);
    // The identity start (first) wins ties: symmetric shapes keep the small-motion answer.
    if (st.feature_rms < best.feature_rms * (1 - 1e-3)) best = st;
    // A start that already matches to 1e-4 of the object's radius cannot be beaten meaningfully.
    if (best.converged && best.feature_rms < 1e-4 * rs) break;
  }
  const Stage fin = RunIcp(src, src_colors, dst, matcher, lambda, all_rows, best.t, options.max_iterations,
                           options.with_scale, options.num_threads);
  RegistrationResult out;
  out.dst_from_src = fin.t;
  out.rms = fin.rms;
  out.iterations = fin.iterations;
  out.converged = fin.converged;
  out.dst_index = fin.match;
  // One-to-one: every dst row matched exactly once (a permutation) and in position alone the
  // match is also the nearest point.
  if (src.rows() == dst.rows()) {
    std::vector<char> seen(static_cast<std::size_t>(dst.rows()), 0);
    bool perm = true;
    for (Eigen::Index i = 0; i < fin.match.size() && perm; ++i) {
      char& s = seen[static_cast<std::size_t>(fin.match(i))];
      if (s) perm = false;
      s = 1;
    }
    out.one_to_one = perm;
  }
  return out;
}

Sim3 RegisterSimilarity(const Points& src, const Colors* src_colors, const Points& dst, const Colors* dst_colors,
                        const RegistrationOptions& options, RegistrationResult* result) {
  RegistrationResult r = RegisterSimilarityDetailed(src, src_colors, dst, dst_colors, options);
  const Sim3 t = r.dst_from_src;
  if (result) *result = std::move(r);
  return t;
}

}  // namespace hoi::geometry
