#include "hoi/geometry/chamfer.h"

#include "hoi/core/error.h"
#include "hoi/geometry/kdtree.h"

namespace hoi::geometry {

ChamferResult ChamferDistances(const Points& a, const Points& b) {
  HOI_CHECK(a.rows() > 0 && b.rows() > 0, "ChamferDistances: empty point set ({} and {} points)", a.rows(), b.rows());
  ChamferResult r;
  Eigen::VectorXd d;
  KdTree tree_b(b);
  tree_b.NearestAll(a, nullptr, &d);
  r.a_to_b = d.mean();
  KdTree tree_a(a);
  tree_a.NearestAll(b, nullptr, &d);
  r.b_to_a = d.mean();
  return r;
}

double ChamferDistance(const Points& a, const Points& b) { return ChamferDistances(a, b).Sum(); }

}  // namespace hoi::geometry
