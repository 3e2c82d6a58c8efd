#include "hoi/splat/losses.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "hoi/core/error.h"

namespace hoi::splat {
namespace {

void CheckPair(const cv::Mat& a, const cv::Mat& b, const char* what) {
  HOI_CHECK(!a.empty() && a.size() == b.size() && a.type() == b.type(),
            "{}: prediction {}x{} type {} and target {}x{} type {} differ", what, a.cols, a.rows,
            a.type(), b.cols, b.rows, b.type());
  HOI_CHECK(a.depth() == CV_32F || a.depth() == CV_64F, "{}: images must be CV_32F or CV_64F", what);
}

cv::Mat Blur(const cv::Mat& m, const cv::Mat& kernel) {
  cv::Mat out;
  cv::sepFilter2D(m, out, -1, kernel, kernel, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
  return out;
}

}  // namespace

double L1Loss(const cv::Mat& pred, const cv::Mat& target, cv::Mat* grad) {
  CheckPair(pred, target, "L1Loss");
  cv::Mat diff = pred - target;
  const double n = static_cast<double>(pred.total() * pred.channels());
  const double loss = cv::norm(diff, cv::NORM_L1) / n;
  if (grad) {
    const cv::Mat d1 = diff.reshape(1);  // single channel: comparisons per entry
    cv::Mat pos = d1 > 0, neg = d1 < 0;  // 8U masks
    cv::Mat posf, negf;
    pos.convertTo(posf, pred.depth(), 1.0 / (255.0 * n));
    neg.convertTo(negf, pred.depth(), 1.0 / (255.0 * n));
    const cv::Mat g = posf - negf;
    *grad = g.reshape(pred.channels());
  }
  return loss;
}

double MaskL2Loss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad) {
  CheckPair(pred_alpha, target_mask, "MaskL2Loss");
  cv::Mat diff = pred_alpha - target_mask;
  const double n = static_cast<double>(pred_alpha.total() * pred_alpha.channels());
  const double loss = diff.dot(diff) / n;
  if (grad) *grad = diff * (2.0 / n);
  return loss;
}

double DssimLoss(const cv::Mat& x, const cv::Mat& y, cv::Mat* grad) {
  CheckPair(x, y, "DssimLoss");
  const cv::Mat k = cv::getGaussianKernel(11, 1.5, x.depth());
  constexpr double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  const cv::Mat mx = Blur(x, k), my = Blur(y, k);
  const cv::Mat mx2 = mx.mul(mx), my2 = my.mul(my), mxy = mx.mul(my);
  const cv::Mat sx = Blur(x.mul(x), k) - mx2, sy = Blur(y.mul(y), k) - my2, sxy = Blur(x.mul(y), k) - mxy;
  const cv::Mat a1 = 2 * mxy + c1, a2 = 2 * sxy + c2, b1 = mx2 + my2 + c1, b2 = sx + sy + c2;
  cv::Mat b1b2 = b1.mul(b2);
  cv::Mat s;
  cv::divide(a1.mul(a2), b1b2, s);
  const double n = static_cast<double>(x.total() * x.channels());
  const double loss = 1.0 - cv::sum(s).dot(cv::Scalar::all(1)) / n;
  if (grad) {
    // dL/dS = −1/n; S depends on μx, σx², σxy per pixel:
    //   ∂S/∂μx = 2μy·A2/(B1B2) − 2μx·S/B1, ∂S/∂σx² = −S/B2, ∂S/∂σxy = 2A1/(B1B2);
    // σx² = G∗x² − μx², σxy = G∗(xy) − μxμy, μx = G∗x; G is self-adjoint (zero padding).
    cv::Mat ds_dmx, ds_dsx, ds_dsxy, tmp;
    cv::divide(2 * my.mul(a2), b1b2, ds_dmx);
    cv::divide(2 * mx.mul(s), b1, tmp);
    ds_dmx -= tmp;
    cv::divide(-s, b2, ds_dsx);
    cv::divide(2 * a1, b1b2, ds_dsxy);
    // Collect the μx dependence of the σ terms into the μ term.
    const cv::Mat a = ds_dmx - 2 * mx.mul(ds_dsx) - my.mul(ds_dsxy);
    cv::Mat g = Blur(a, k) + 2 * x.mul(Blur(ds_dsx, k)) + y.mul(Blur(ds_dsxy, k));
    *grad = g * (-1.0 / n);
  }
  return loss;
}

namespace {

// Sums ΣA, ΣA·x, ΣA·y of a single-channel image (double accumulation).
template <typename T>
void Moments(const cv::Mat& a, double* m0, double* mx, double* my) {
  *m0 = *mx = *my = 0;
  for (int y = 0; y < a.rows; ++y) {
    const T* row = a.ptr<T>(y);
    for (int x = 0; x < a.cols; ++x) {
      *m0 += row[x];
      *mx += row[x] * static_cast<double>(x);
      *my += row[x] * static_cast<double>(y);
    }
  }
}

void MomentsAny(const cv::Mat& a, double* m0, double* mx, double* my) {
  if (a.depth() == CV_32F) Moments<float>(a, m0, mx, my); else Moments<double>(a, m0, mx, my);
}

template <typename T>
void FillCentroidGrad(cv::Mat& g, double m0, double cx, double cy, double gx, double gy) {
  // c = (Σ A p)/ΣA; ∂c/∂A_p = (p − c)/ΣA.
  for (int y = 0; y < g.rows; ++y) {
    T* row = g.ptr<T>(y);
    for (int x = 0; x < g.cols; ++x) row[x] = static_cast<T>((gx * (x - cx) + gy * (y - cy)) / m0);
  }
}

}  // namespace

double CentroidLoss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad) {
  CheckPair(pred_alpha, target_mask, "CentroidLoss");
  HOI_CHECK(pred_alpha.channels() == 1, "CentroidLoss: single-channel images expected");
  double a0, ax, ay, m0, mx, my;
  MomentsAny(pred_alpha, &a0, &ax, &ay);
  MomentsAny(target_mask, &m0, &mx, &my);
  HOI_CHECK(m0 > 0, "CentroidLoss: the target mask is empty");
  if (!(a0 > 1e-9)) {
    if (grad) *grad = cv::Mat::zeros(pred_alpha.size(), pred_alpha.type());
    return 0.0;  // nothing rendered: the area term carries the signal
  }
  const double cx = ax / a0, cy = ay / a0, tx = mx / m0, ty = my / m0;
  const double loss = ((cx - tx) * (cx - tx) + (cy - ty) * (cy - ty)) / m0;
  if (grad) {
    grad->create(pred_alpha.size(), pred_alpha.type());
    const double gx = 2 * (cx - tx) / m0, gy = 2 * (cy - ty) / m0;
    if (pred_alpha.depth() == CV_32F) FillCentroidGrad<float>(*grad, a0, cx, cy, gx, gy);
    else FillCentroidGrad<double>(*grad, a0, cx, cy, gx, gy);
  }
  return loss;
}

double AreaLoss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad) {
  CheckPair(pred_alpha, target_mask, "AreaLoss");
  const double a = cv::sum(pred_alpha)[0], m = cv::sum(target_mask)[0];
  HOI_CHECK(m > 0, "AreaLoss: the target mask is empty");
  const double r = (a - m) / m;
  if (grad) *grad = cv::Mat(pred_alpha.size(), pred_alpha.type(), cv::Scalar(2 * r / m));
  return r * r;
}

namespace {

template <typename T>
double OrdinalImpl(const cv::Mat& dh, const cv::Mat& ah, const cv::Mat& dob, const cv::Mat& ao,
                   const cv::Mat& mh, const cv::Mat& mo, const OrdinalDepthOptions& opt, cv::Mat* gdh,
                   cv::Mat* gah, cv::Mat* gdo, cv::Mat* gao, int* count) {
  const double n = static_cast<double>(dh.total());
  double loss = 0;
  int used = 0;
  for (int y = 0; y < dh.rows; ++y) {
    for (int x = 0; x < dh.cols; ++x) {
      const double a_h = ah.at<T>(y, x), a_o = ao.at<T>(y, x);
      if (!(a_h > opt.coverage && a_o > opt.coverage)) continue;
      const bool human = mh.at<T>(y, x) > 0.5, object = mo.at<T>(y, x) > 0.5;
      if (human == object) continue;
      const double d_h = dh.at<T>(y, x) / a_h, d_o = dob.at<T>(y, x) / a_o;
      // gap = depth of the claimed (front) one minus the other.
      const double gap = human ? d_h - d_o : d_o - d_h;
      if (!(gap > 0)) continue;
      ++used;
      const bool clamped = gap > opt.clamp;
      const double g = std::min(gap, opt.clamp);
      loss += (g > 30 ? g : std::log1p(std::exp(g))) - std::log(2.0);
      if (clamped) continue;
      const double dl_dgap = 1.0 / (1.0 + std::exp(-gap)) / n;
      const double dl_ddh = human ? dl_dgap : -dl_dgap;  // ∂L/∂d_h
      const double dl_ddo = -dl_ddh;
      // d = D/A: ∂d/∂D = 1/A, ∂d/∂A = −D/A².
      if (gdh) gdh->at<T>(y, x) += static_cast<T>(dl_ddh / a_h);
      if (gah) gah->at<T>(y, x) += static_cast<T>(-dl_ddh * dh.at<T>(y, x) / (a_h * a_h));
      if (gdo) gdo->at<T>(y, x) += static_cast<T>(dl_ddo / a_o);
      if (gao) gao->at<T>(y, x) += static_cast<T>(-dl_ddo * dob.at<T>(y, x) / (a_o * a_o));
    }
  }
  if (count) *count = used;
  return loss / n;
}

}  // namespace

double OrdinalDepthLoss(const cv::Mat& depth_h, const cv::Mat& alpha_h, const cv::Mat& depth_o,
                        const cv::Mat& alpha_o, const cv::Mat& human_mask, const cv::Mat& object_mask,
                        const OrdinalDepthOptions& options, cv::Mat* grad_depth_h, cv::Mat* grad_alpha_h,
                        cv::Mat* grad_depth_o, cv::Mat* grad_alpha_o, int* num_pixels) {
  CheckPair(depth_h, alpha_h, "OrdinalDepthLoss (human)");
  CheckPair(depth_o, alpha_o, "OrdinalDepthLoss (object)");
  CheckPair(depth_h, depth_o, "OrdinalDepthLoss (human vs object)");
  CheckPair(depth_h, human_mask, "OrdinalDepthLoss (human mask)");
  CheckPair(depth_h, object_mask, "OrdinalDepthLoss (object mask)");
  for (cv::Mat* g : {grad_depth_h, grad_alpha_h, grad_depth_o, grad_alpha_o})
    if (g) *g = cv::Mat::zeros(depth_h.size(), depth_h.type());
  if (depth_h.depth() == CV_32F)
    return OrdinalImpl<float>(depth_h, alpha_h, depth_o, alpha_o, human_mask, object_mask, options,
                              grad_depth_h, grad_alpha_h, grad_depth_o, grad_alpha_o, num_pixels);
  return OrdinalImpl<double>(depth_h, alpha_h, depth_o, alpha_o, human_mask, object_mask, options,
                             grad_depth_h, grad_alpha_h, grad_depth_o, grad_alpha_o, num_pixels);
}

double InsideDepthLoss(const geometry::MeshQuery& mesh, const geometry::Points& points,
                       geometry::Points* grad, geometry::Points* closest, std::vector<int>* inside_indices) {
  const int n = static_cast<int>(points.rows());
  if (grad) *grad = geometry::Points::Zero(n, 3);
  if (closest) *closest = geometry::Points::Zero(n, 3);
  if (inside_indices) inside_indices->clear();
  if (n == 0) return 0.0;
  const Eigen::VectorXd w = mesh.WindingNumbers(points);
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    if (!(w(i) > 0.5)) continue;
    const Eigen::Vector3d p = points.row(i).transpose();
    const geometry::ClosestPoint c = mesh.Closest(p);
    sum += c.distance;
    if (inside_indices) inside_indices->push_back(i);
    if (closest) closest->row(i) = c.point.transpose();
    if (grad && c.distance > 1e-12) grad->row(i) = ((p - c.point) / (c.distance * n)).transpose();
  }
  return sum / n;
}

double ChamferToLoss(const geometry::Points& from, const geometry::KdTree& tree,
                     const geometry::Points& tree_points, geometry::Points* grad_from,
                     geometry::Points* grad_to) {
  const int n = static_cast<int>(from.rows());
  if (grad_from) *grad_from = geometry::Points::Zero(n, 3);
  if (grad_to) *grad_to = geometry::Points::Zero(tree_points.rows(), 3);
  if (n == 0) return 0.0;
  Eigen::VectorXi idx;
  Eigen::VectorXd dist;
  tree.NearestAll(from, &idx, &dist);
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::RowVector3d d = from.row(i) - tree_points.row(idx(i));
    sum += d.squaredNorm();
    if (grad_from) grad_from->row(i) = 2.0 * d / n;
    if (grad_to) grad_to->row(idx(i)) -= 2.0 * d / n;
  }
  return sum / n;
}

Adam::Adam(Eigen::VectorXd lr, double beta1, double beta2, double eps)
    : lr_(std::move(lr)), beta1_(beta1), beta2_(beta2), eps_(eps) {
  m_ = Eigen::VectorXd::Zero(lr_.size());
  v_ = Eigen::VectorXd::Zero(lr_.size());
}

void Adam::Step(Eigen::VectorXd& params, const Eigen::VectorXd& grad) {
  HOI_CHECK(params.size() == lr_.size() && grad.size() == lr_.size(),
            "Adam::Step: {} parameters, {} gradients, {} learning rates", params.size(), grad.size(),
            lr_.size());
  ++t_;
  m_ = beta1_ * m_ + (1 - beta1_) * grad;
  v_ = beta2_ * v_ + (1 - beta2_) * grad.cwiseProduct(grad);
  const double c1 = 1 - std::pow(beta1_, t_), c2 = 1 - std::pow(beta2_, t_);
  for (Eigen::Index i = 0; i < params.size(); ++i) {
    const double mh = m_(i) / c1, vh = v_(i) / c2;
    params(i) -= lr_(i) * mh / (std::sqrt(vh) + eps_);
  }
}

}  // namespace hoi::splat
