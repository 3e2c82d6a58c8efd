#include "hoi/splat/losses.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "hoi/core/error.h"

namespace hoi::splat {
namespace {

void CheckPair(const cv::Mat& a, const cv::Mat& b, const char* what) {
  HOI_CHECK(!a.empty() && a.size() == b.size() && a.type() == b.type(),
            "{}: prediction {}x{} type {} and target {}x{} type {} differ", what, a.cols, a.rows, a.type(), b.cols,
            b.rows, b.type());
  HOI_CHECK(a.depth() == CV_32F || a.depth() == CV_64F, "{}: images must be CV_32F or CV_64F", what);
}

// The 11-tap Gaussian window (σ = 1.5), normalised like cv::getGaussianKernel(11, 1.5).
template <typename T>
const std::array<T, 11>& SsimWindow() {
  static const std::array<T, 11> k = [] {
    std::array<T, 11> w{};
    const cv::Mat g = cv::getGaussianKernel(11, 1.5, CV_64F);
    for (int i = 0; i < 11; ++i) w[i] = static_cast<T>(g.at<double>(i));
    return w;
  }();
  return k;
}

#define HOI_LOSS_INLINE inline __attribute__((always_inline))

// One row of the horizontal pass: d[i] = Σ_j k_j·s[i + (j − 5)·c], s padded with 5·c zeros on
// both sides; the symmetric window is used as k5·s[i] + Σ_o k_{5+o}·(s[i − o·c] + s[i + o·c]).
template <typename T>
HOI_LOSS_INLINE void BlurRowH(const T* __restrict s, T* __restrict d, int l, int c, const std::array<T, 11>& k) {
  const T k5 = k[5], k6 = k[6], k7 = k[7], k8 = k[8], k9 = k[9], k10 = k[10];
  const int c2 = 2 * c, c3 = 3 * c, c4 = 4 * c, c5 = 5 * c;
  for (int i = 0; i < l; ++i)
    d[i] = k5 * s[i] + k6 * (s[i - c] + s[i + c]) + k7 * (s[i - c2] + s[i + c2]) + k8 * (s[i - c3] + s[i + c3]) +
           k9 * (s[i - c4] + s[i + c4]) + k10 * (s[i - c5] + s[i + c5]);
}

// One row of the vertical pass from the 11 source rows r[0..10] (zero rows outside).
template <typename T>
HOI_LOSS_INLINE void BlurRowV(const T* const* r, T* __restrict d, int l, const std::array<T, 11>& k) {
  const T k5 = k[5], k6 = k[6], k7 = k[7], k8 = k[8], k9 = k[9], k10 = k[10];
  const T* __restrict r0 = r[0];
  const T* __restrict r1 = r[1];
  const T* __restrict r2 = r[2];
  const T* __restrict r3 = r[3];
  const T* __restrict r4 = r[4];
  const T* __restrict r5 = r[5];
  const T* __restrict r6 = r[6];
  const T* __restrict r7 = r[7];
  const T* __restrict r8 = r[8];
  const T* __restrict r9 = r[9];
  const T* __restrict r10 = r[10];
  for (int i = 0; i < l; ++i)
    d[i] = k5 * r5[i] + k6 * (r4[i] + r6[i]) + k7 * (r3[i] + r7[i]) + k8 * (r2[i] + r8[i]) + k9 * (r1[i] + r9[i]) +
           k10 * (r0[i] + r10[i]);
}

// Separable blur with the SSIM window and zero padding (as sepFilter2D with BORDER_CONSTANT:
// rows first, then columns) of an H×L interleaved image with C channels (L = W·C). `tmp` has
// H·L entries, `pad` L + 10·C (zeroed here). The row loops vectorise.
template <typename T>
HOI_LOSS_INLINE void BlurImpl(const T* in, T* out, T* tmp, T* pad, int h, int l, int c) {
  const std::array<T, 11>& k = SsimWindow<T>();
  std::fill(pad, pad + l + 10 * c, T(0));
  T* padded = pad + 5 * c;
  for (int y = 0; y < h; ++y) {
    std::copy(in + static_cast<std::size_t>(y) * l, in + static_cast<std::size_t>(y + 1) * l, padded);
    BlurRowH(padded, tmp + static_cast<std::size_t>(y) * l, l, c, k);
  }
  std::fill(padded, padded + l, T(0));  // now a zero row
  for (int y = 0; y < h; ++y) {
    const T* r[11];
    for (int j = 0; j < 11; ++j) {
      const int yy = y + j - 5;
      r[j] = (yy < 0 || yy >= h) ? padded : tmp + static_cast<std::size_t>(yy) * l;
    }
    BlurRowV(r, out + static_cast<std::size_t>(y) * l, l, k);
  }
}

template <typename T>
void BlurBase(const T* in, T* out, T* tmp, T* pad, int h, int l, int c) {
  BlurImpl(in, out, tmp, pad, h, l, c);
}
#if defined(__x86_64__) && defined(__GNUC__)
// The same loops for AVX2 where the CPU has it (no FMA: results equal the baseline's).
template <typename T>
__attribute__((target("avx2"))) void BlurAvx2(const T* in, T* out, T* tmp, T* pad, int h, int l, int c) {
  BlurImpl(in, out, tmp, pad, h, l, c);
}
bool HasAvx2() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
}
#endif

template <typename T>
void BlurInterleaved(const T* in, T* out, T* tmp, T* pad, int h, int l, int c) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx2()) return BlurAvx2(in, out, tmp, pad, h, l, c);
#endif
  BlurBase(in, out, tmp, pad, h, l, c);
}

// Scratch buffers reused between calls (per thread), so a loss allocates nothing but its
// gradient image.
template <typename T>
T* Scratch(int slot, std::size_t n) {
  thread_local std::vector<T> buffers[12];
  std::vector<T>& b = buffers[slot];
  if (b.size() < n) b.resize(n);
  return b.data();
}

// Per entry: S = A1·A2/(B1·B2) with A1 = 2μxμy + C1, A2 = 2σxy + C2, B1 = μx² + μy² + C1,
// B2 = σx² + σy² + C2. For the gradient (ga non-null), dL/dS = −1/n and S depends on μx, σx²,
// σxy: ∂S/∂μx = 2μy·A2/(B1B2) − 2μx·S/B1, ∂S/∂σx² = −S/B2, ∂S/∂σxy = 2A1/(B1B2); with
// σx² = G∗x² − μx², σxy = G∗(xy) − μxμy, μx = G∗x and G self-adjoint (zero padding),
// dL/dx = −(G∗a + 2x·G∗(∂S/∂σx²) + y·G∗(∂S/∂σxy))/n, a = ∂S/∂μx − 2μx·∂S/∂σx² − μy·∂S/∂σxy.
// Branch-free loops over separate arrays, so they vectorise (one division per entry).
template <typename T>
HOI_LOSS_INLINE void SsimTermsImpl(const T* __restrict mx, const T* __restrict my, const T* __restrict exx,
                                   const T* __restrict eyy, const T* __restrict exy, T* __restrict sv, T* __restrict ga,
                                   T* __restrict gsx, T* __restrict gsxy, std::size_t n) {
  constexpr T c1 = T(0.01 * 0.01), c2 = T(0.03 * 0.03);
  if (!ga) {
    for (std::size_t i = 0; i < n; ++i) {
      const T mxi = mx[i], myi = my[i];
      const T mx2 = mxi * mxi, my2 = myi * myi, mxy = mxi * myi;
      const T a1 = 2 * mxy + c1, a2 = 2 * (exy[i] - mxy) + c2, b1 = mx2 + my2 + c1,
              b2 = (exx[i] - mx2) + (eyy[i] - my2) + c2;
      sv[i] = (a1 * a2) / (b1 * b2);
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const T mxi = mx[i], myi = my[i];
    const T mx2 = mxi * mxi, my2 = myi * myi, mxy = mxi * myi;
    const T a1 = 2 * mxy + c1, a2 = 2 * (exy[i] - mxy) + c2, b1 = mx2 + my2 + c1,
            b2 = (exx[i] - mx2) + (eyy[i] - my2) + c2;
    const T inv = T(1) / (b1 * b2);  // 1/(B1B2); 1/B1 = B2/(B1B2), 1/B2 = B1/(B1B2)
    const T s = a1 * a2 * inv;
    sv[i] = s;
    const T ds_dmx = 2 * myi * a2 * inv - 2 * mxi * s * b2 * inv;
    const T ds_dsx = -s * b1 * inv;
    const T ds_dsxy = 2 * a1 * inv;
    ga[i] = ds_dmx - 2 * mxi * ds_dsx - myi * ds_dsxy;
    gsx[i] = ds_dsx;
    gsxy[i] = ds_dsxy;
  }
}

template <typename T>
void SsimTermsBase(const T* mx, const T* my, const T* exx, const T* eyy, const T* exy, T* sv, T* ga, T* gsx, T* gsxy,
                   std::size_t n) {
  SsimTermsImpl(mx, my, exx, eyy, exy, sv, ga, gsx, gsxy, n);
}
#if defined(__x86_64__) && defined(__GNUC__)
template <typename T>
__attribute__((target("avx2"))) void SsimTermsAvx2(const T* mx, const T* my, const T* exx, const T* eyy, const T* exy,
                                                   T* sv, T* ga, T* gsx, T* gsxy, std::size_t n) {
  SsimTermsImpl(mx, my, exx, eyy, exy, sv, ga, gsx, gsxy, n);
}
#endif

template <typename T>
void SsimTerms(const T* mx, const T* my, const T* exx, const T* eyy, const T* exy, T* sv, T* ga, T* gsx, T* gsxy,
               std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx2()) return SsimTermsAvx2(mx, my, exx, eyy, exy, sv, ga, gsx, gsxy, n);
#endif
  SsimTermsBase(mx, my, exx, eyy, exy, sv, ga, gsx, gsxy, n);
}

template <typename T>
double DssimImpl(const cv::Mat& xm, const cv::Mat& ym, cv::Mat* grad) {
  const int h = xm.rows, c = xm.channels(), l = xm.cols * c;
  const std::size_t n = static_cast<std::size_t>(h) * l;
  const cv::Mat xc = xm.isContinuous() ? xm : xm.clone(), yc = ym.isContinuous() ? ym : ym.clone();
  const T* x = xc.ptr<T>();
  const T* y = yc.ptr<T>();
  T* tmp = Scratch<T>(0, n);
  T* mx = Scratch<T>(1, n);
  T* my = Scratch<T>(2, n);
  T* exx = Scratch<T>(3, n);
  T* eyy = Scratch<T>(4, n);
  T* exy = Scratch<T>(5, n);
  T* prod = Scratch<T>(6, n);
  T* pad = Scratch<T>(7, static_cast<std::size_t>(l) + 10 * c);
  BlurInterleaved(x, mx, tmp, pad, h, l, c);
  BlurInterleaved(y, my, tmp, pad, h, l, c);
  for (std::size_t i = 0; i < n; ++i) prod[i] = x[i] * x[i];
  BlurInterleaved(prod, exx, tmp, pad, h, l, c);
  for (std::size_t i = 0; i < n; ++i) prod[i] = y[i] * y[i];
  BlurInterleaved(prod, eyy, tmp, pad, h, l, c);
  for (std::size_t i = 0; i < n; ++i) prod[i] = x[i] * y[i];
  BlurInterleaved(prod, exy, tmp, pad, h, l, c);
  T* sv = Scratch<T>(8, n);
  T* ga = Scratch<T>(9, n);
  T* gsx = Scratch<T>(10, n);
  T* gsxy = Scratch<T>(11, n);
  SsimTerms(mx, my, exx, eyy, exy, sv, grad ? ga : nullptr, gsx, gsxy, n);
  double part[4] = {0, 0, 0, 0};  // four partial sums: a short dependency chain
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4)
    for (int j = 0; j < 4; ++j) part[j] += sv[i + j];
  for (; i < n; ++i) part[0] += sv[i];
  const double sum_s = (part[0] + part[1]) + (part[2] + part[3]);
  const double count = static_cast<double>(n);
  if (grad) {
    T* bga = mx;  // μ is no longer needed
    T* bgsx = my;
    T* bgsxy = prod;
    BlurInterleaved(ga, bga, tmp, pad, h, l, c);
    BlurInterleaved(gsx, bgsx, tmp, pad, h, l, c);
    BlurInterleaved(gsxy, bgsxy, tmp, pad, h, l, c);
    grad->create(xm.size(), xm.type());
    T* g = grad->ptr<T>();
    const T scale = static_cast<T>(-1.0 / count);
    for (std::size_t i = 0; i < n; ++i) g[i] = (bga[i] + 2 * x[i] * bgsx[i] + y[i] * bgsxy[i]) * scale;
  }
  return 1.0 - sum_s / count;
}

// Mean over every entry of term(pred − target); entry i of the gradient is
// term's derivative factor × grad_scale / n. term(d, &g) returns the entry's loss (double) and
// writes g.
template <typename T, typename Term>
double PixelwiseMeanImpl(const cv::Mat& pm, const cv::Mat& tm, cv::Mat* grad, double grad_scale, Term term) {
  const int rows = pm.rows, l = pm.cols * pm.channels();
  const double n = static_cast<double>(pm.total() * pm.channels());
  const T k = static_cast<T>(grad_scale / n);
  if (grad) grad->create(pm.size(), pm.type());
  double sum = 0;
  for (int y = 0; y < rows; ++y) {
    const T* p = pm.ptr<T>(y);
    const T* t = tm.ptr<T>(y);
    T* g = grad ? grad->ptr<T>(y) : nullptr;
    for (int i = 0; i < l; ++i) {
      T gi;
      sum += term(static_cast<T>(p[i] - t[i]), &gi);
      if (g) g[i] = gi * k;
    }
  }
  return sum / n;
}

template <typename T>
double L1Impl(const cv::Mat& pm, const cv::Mat& tm, cv::Mat* grad) {
  return PixelwiseMeanImpl<T>(pm, tm, grad, 1.0, [](T d, T* g) {
    *g = d > 0 ? T(1) : (d < 0 ? T(-1) : T(0));
    return static_cast<double>(std::abs(d));
  });
}

template <typename T>
double MaskL2Impl(const cv::Mat& pm, const cv::Mat& tm, cv::Mat* grad) {
  return PixelwiseMeanImpl<T>(pm, tm, grad, 2.0, [](T d, T* g) {
    *g = d;
    return static_cast<double>(d) * d;
  });
}

}  // namespace

// Mean absolute difference; the gradient is sign(pred − target)/n per entry (0 where equal).
double L1Loss(const cv::Mat& pred, const cv::Mat& target, cv::Mat* grad) {
  CheckPair(pred, target, "L1Loss");
  return pred.depth() == CV_32F ? L1Impl<float>(pred, target, grad) : L1Impl<double>(pred, target, grad);
}

double MaskL2Loss(const cv::Mat& pred_alpha, const cv::Mat& target_mask, cv::Mat* grad) {
  CheckPair(pred_alpha, target_mask, "MaskL2Loss");
  return pred_alpha.depth() == CV_32F ? MaskL2Impl<float>(pred_alpha, target_mask, grad)
                                      : MaskL2Impl<double>(pred_alpha, target_mask, grad);
}

// Fused: five blurs for the value, three more for the gradient, no temporaries (the D-SSIM
// of every render of every iteration goes through here).
double DssimLoss(const cv::Mat& x, const cv::Mat& y, cv::Mat* grad) {
  CheckPair(x, y, "DssimLoss");
  return x.depth() == CV_32F ? DssimImpl<float>(x, y, grad) : DssimImpl<double>(x, y, grad);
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
  if (a.depth() == CV_32F)
    Moments<float>(a, m0, mx, my);
  else
    Moments<double>(a, m0, mx, my);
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
    if (pred_alpha.depth() == CV_32F)
      FillCentroidGrad<float>(*grad, a0, cx, cy, gx, gy);
    else
      FillCentroidGrad<double>(*grad, a0, cx, cy, gx, gy);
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
double OrdinalImpl(const cv::Mat& dh, const cv::Mat& ah, const cv::Mat& dob, const cv::Mat& ao, const cv::Mat& mh,
                   const cv::Mat& mo, const OrdinalDepthOptions& opt, cv::Mat* gdh, cv::Mat* gah, cv::Mat* gdo,
                   cv::Mat* gao, int* count) {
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

double OrdinalDepthLoss(const cv::Mat& depth_h, const cv::Mat& alpha_h, const cv::Mat& depth_o, const cv::Mat& alpha_o,
                        const cv::Mat& human_mask, const cv::Mat& object_mask, const OrdinalDepthOptions& options,
                        cv::Mat* grad_depth_h, cv::Mat* grad_alpha_h, cv::Mat* grad_depth_o, cv::Mat* grad_alpha_o,
                        int* num_pixels) {
  CheckPair(depth_h, alpha_h, "OrdinalDepthLoss (human)");
  CheckPair(depth_o, alpha_o, "OrdinalDepthLoss (object)");
  CheckPair(depth_h, depth_o, "OrdinalDepthLoss (human vs object)");
  CheckPair(depth_h, human_mask, "OrdinalDepthLoss (human mask)");
  CheckPair(depth_h, object_mask, "OrdinalDepthLoss (object mask)");
  for (cv::Mat* g : {grad_depth_h, grad_alpha_h, grad_depth_o, grad_alpha_o})
    if (g) *g = cv::Mat::zeros(depth_h.size(), depth_h.type());
  if (depth_h.depth() == CV_32F)
    return OrdinalImpl<float>(depth_h, alpha_h, depth_o, alpha_o, human_mask, object_mask, options, grad_depth_h,
                              grad_alpha_h, grad_depth_o, grad_alpha_o, num_pixels);
  return OrdinalImpl<double>(depth_h, alpha_h, depth_o, alpha_o, human_mask, object_mask, options, grad_depth_h,
                             grad_alpha_h, grad_depth_o, grad_alpha_o, num_pixels);
}

double InsideDepthLoss(const geometry::MeshQuery& mesh, const geometry::Points& points, geometry::Points* grad,
                       geometry::Points* closest, std::vector<int>* inside_indices) {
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

double PartContactLoss(const geometry::Points& from, const std::vector<std::vector<int>>& parts,
                       const geometry::KdTree& tree, const geometry::Points& tree_points, double delta_m,
                       double closest_fraction, geometry::Points* grad_from, geometry::Points* grad_to,
                       int* num_parts) {
  HOI_CHECK(delta_m > 0, "PartContactLoss: delta_m must be > 0 (got {})", delta_m);
  HOI_CHECK(closest_fraction > 0 && closest_fraction <= 1,
            "PartContactLoss: closest_fraction must lie in (0, 1] (got {})", closest_fraction);
  if (grad_from) *grad_from = geometry::Points::Zero(from.rows(), 3);
  if (grad_to) *grad_to = geometry::Points::Zero(tree_points.rows(), 3);
  struct Pair {
    int from = -1, to = -1;
    double distance = 0;
  };
  std::vector<std::vector<Pair>> used;  // per non-empty part: its k closest points
  for (const auto& part : parts) {
    if (part.empty()) continue;
    std::vector<Pair> pairs;
    pairs.reserve(part.size());
    for (const int i : part) {
      HOI_CHECK(i >= 0 && i < from.rows(), "PartContactLoss: point index {} out of range [0, {})", i, from.rows());
      const auto [j, d2] = tree.Nearest(from.row(i).transpose());
      pairs.push_back({i, j, std::sqrt(d2)});
    }
    const auto k =
        static_cast<std::size_t>(std::max<long>(1, std::lround(closest_fraction * static_cast<double>(pairs.size()))));
    std::nth_element(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(k - 1), pairs.end(),
                     [](const Pair& a, const Pair& b) {
                       return a.distance < b.distance || (a.distance == b.distance && a.from < b.from);
                     });
    pairs.resize(k);
    used.push_back(std::move(pairs));
  }
  if (num_parts) *num_parts = static_cast<int>(used.size());
  if (used.empty()) return 0.0;
  const double n = static_cast<double>(used.size());
  double sum = 0;
  for (const auto& pairs : used) {
    const double k = static_cast<double>(pairs.size());
    for (const Pair& c : pairs) {
      const double h = std::sqrt(c.distance * c.distance + delta_m * delta_m);
      sum += (h - delta_m) / k;
      // d/dx (√(‖x − y‖² + δ²)) = (x − y) / h.
      const Eigen::RowVector3d g = (from.row(c.from) - tree_points.row(c.to)) / (h * n * k);
      if (grad_from) grad_from->row(c.from) += g;
      if (grad_to) grad_to->row(c.to) -= g;
    }
  }
  return sum / n;
}

double ChamferToLoss(const geometry::Points& from, const geometry::KdTree& tree, const geometry::Points& tree_points,
                     geometry::Points* grad_from, geometry::Points* grad_to) {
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
            "Adam::Step: {} parameters, {} gradients, {} learning rates", params.size(), grad.size(), lr_.size());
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
