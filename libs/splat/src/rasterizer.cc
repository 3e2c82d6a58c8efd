#include "hoi/splat/rasterizer.h"

#include <algorithm>
#include <bit>
#include <atomic>
#include <cmath>
#include <numeric>
#include <type_traits>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

namespace hoi::splat {
namespace {

constexpr int kTile = 16;

// Projected Gaussian as the per-pixel loops read it.
template <typename T>
struct Proj {
  T u, v;        // pixel position of the mean
  T qa, qb, qc;  // conic Σ2D⁻¹ = [[qa, qb], [qb, qc]]
  T opacity;
  T r, g, b;
  T z;          // camera-space depth, metres
  T power_min;  // alpha < alpha_min exactly when power < power_min = ln(alpha_min / opacity)
  int x0, x1, y0, y1;  // pixel box outside which alpha < alpha_min
};

// Per visible Gaussian gradient accumulators: du dv dqa dqb dqc dopacity dr dg db dz.
constexpr int kGradStride = 10;

template <typename T>
struct PixelData {
  std::vector<Proj<T>> proj;                 // in depth order (index = rank)
  std::vector<T> final_t;                    // per pixel
  std::vector<std::vector<T>> grad_buffers;  // per worker
};

struct StateImpl {
  int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Matrix3d w_rot = Eigen::Matrix3d::Identity();
  int num_gaussians = 0;
  bool valid = false;
  // Per visible Gaussian (depth order): source index and what the backward needs, double.
  std::vector<int> source;
  std::vector<Eigen::Vector3d> t_cam;
  std::vector<Eigen::Matrix3d> sigma_cam;
  std::vector<Eigen::Matrix2d> conic;
  std::vector<double> opacity;
  // Tile lists.
  std::vector<std::uint32_t> tile_start;  // num_tiles + 1 offsets into tile_list
  std::vector<std::uint32_t> tile_list;   // visible ranks, front to back
  std::vector<std::uint32_t> n_contrib;   // per pixel: list entries up to the last contributor
  PixelData<float> f;
  PixelData<double> d;

  template <typename T>
  PixelData<T>& Data() {
    if constexpr (std::is_same_v<T, float>) return f; else return d;
  }
};

int NumWorkers(ThreadPool* pool) { return pool ? pool->NumThreads() + 1 : 1; }

// Runs work(worker, tile) over all tiles, dynamically balanced over the pool.
template <typename F>
void ForTiles(ThreadPool* pool, int num_tiles, F&& work) {
  std::atomic<int> next{0};
  auto body = [&](std::size_t worker) {
    for (;;) {
      const int tile = next.fetch_add(1, std::memory_order_relaxed);
      if (tile >= num_tiles) break;
      work(static_cast<int>(worker), tile);
    }
  };
  if (!pool || pool->NumThreads() == 0) {
    body(0);
  } else {
    pool->ParallelFor(0, static_cast<std::size_t>(NumWorkers(pool)), body);
  }
}

template <typename T>
cv::Mat MakeMat(int h, int w, int ch) {
  constexpr int depth = std::is_same_v<T, float> ? CV_32F : CV_64F;
  return cv::Mat(h, w, CV_MAKETYPE(depth, ch), cv::Scalar::all(0));
}

// exp(x) for x in [-80, 0]: 2^round(x·log2 e) times a degree-6 polynomial on [-½, ½]·ln 2
// (relative error < 3e-7). Branch-free so the per-lane loops vectorise; the forward and the
// backward use the same function, so both see identical alphas.
inline float LaneExp(float x) {
  x = std::max(x, -80.0f);
  const float t = x * 1.44269504f;
  const int i = static_cast<int>(t - 0.5f);  // t ≤ 0: truncation gives round-half-down
  const float f = (t - static_cast<float>(i)) * 0.693147181f;  // in [-½, ½]·ln 2
  const float p =
      1.0f + f * (1.0f + f * (0.5f + f * (0.166666672f + f * (0.0416666679f + f * (0.00833333377f + f * 0.00138888892f)))));
  return p * std::bit_cast<float>((i + 127) << 23);
}
inline double LaneExp(double x) { return std::exp(x); }

// One tile row is processed as 16 pixel lanes, Gaussian by Gaussian (front to back in the
// forward, back to front in the backward), so the lane loops vectorise.
template <typename T>
void ForwardPixels(StateImpl& s, const RasterSettings& rs, ThreadPool* pool, RenderImages& out) {
  PixelData<T>& pd = s.Data<T>();
  out.color = MakeMat<T>(s.height, s.width, 3);
  out.alpha = MakeMat<T>(s.height, s.width, 1);
  out.depth = MakeMat<T>(s.height, s.width, 1);
  pd.final_t.assign(static_cast<std::size_t>(s.width) * s.height, T(1));
  s.n_contrib.assign(static_cast<std::size_t>(s.width) * s.height, 0);
  const T amax = static_cast<T>(rs.alpha_max), amin = static_cast<T>(rs.alpha_min),
          tmin = static_cast<T>(rs.transmittance_min);
  const Proj<T>* proj = pd.proj.data();
  ForTiles(pool, s.tiles_x * s.tiles_y, [&](int, int tile) {
    const int tx = tile % s.tiles_x, ty = tile / s.tiles_x;
    const std::uint32_t* list = s.tile_list.data() + s.tile_start[tile];
    const int count = static_cast<int>(s.tile_start[tile + 1] - s.tile_start[tile]);
    if (count == 0) return;
    const int x0 = tx * kTile;
    const int lanes = std::min(s.width, x0 + kTile) - x0;
    const int y1 = std::min(s.height, (ty + 1) * kTile);
    std::vector<int> row;
    row.reserve(count);
    for (int py = ty * kTile; py < y1; ++py) {
      row.clear();
      for (int k = 0; k < count; ++k) {
        const Proj<T>& p = proj[list[k]];
        if (p.y0 <= py && py <= p.y1) row.push_back(k);
      }
      alignas(64) T t[kTile], cr[kTile], cg[kTile], cb[kTile], dz[kTile], lx[kTile];
      alignas(64) int last[kTile], done[kTile];
      for (int l = 0; l < kTile; ++l) {
        t[l] = 1; cr[l] = cg[l] = cb[l] = dz[l] = 0;
        lx[l] = static_cast<T>(x0 + l);
        last[l] = 0;
        done[l] = l < lanes ? 0 : 1;
      }
      const T fy = static_cast<T>(py);
      int steps = 0;
      for (const int k : row) {
        const Proj<T>& p = proj[list[k]];
        const T u = p.u, dy = p.v - fy, qa = p.qa, qb = p.qb, qc = p.qc, op = p.opacity,
                pmin = p.power_min, r = p.r, g = p.g, b = p.b, z = p.z;
        const T bx0 = static_cast<T>(p.x0), bx1 = static_cast<T>(p.x1);
        const T cy = T(-0.5) * qc * dy * dy;
        const int kk = k + 1;
#pragma GCC ivdep
        for (int l = 0; l < kTile; ++l) {
          const T dx = u - lx[l];
          const T power = T(-0.5) * qa * dx * dx + cy - qb * dx * dy;
          const T alpha = std::min(amax, op * LaneExp(power));
          const bool ok0 = (done[l] == 0) & (lx[l] >= bx0) & (lx[l] <= bx1) & (power <= T(0)) &
                           (power >= pmin) & (alpha >= amin);
          const T test_t = t[l] * (T(1) - alpha);
          const bool term = ok0 & (test_t < tmin);
          const bool ok = ok0 & !term;
          done[l] = done[l] | static_cast<int>(term);
          const T w = ok ? alpha * t[l] : T(0);
          cr[l] += r * w; cg[l] += g * w; cb[l] += b * w; dz[l] += z * w;
          t[l] = ok ? test_t : t[l];
          last[l] = ok ? kk : last[l];
        }
        if ((++steps & 7) == 0) {
          int all = 1;
          for (int l = 0; l < kTile; ++l) all &= done[l];
          if (all) break;
        }
      }
      T* crow = out.color.ptr<T>(py);
      T* arow = out.alpha.ptr<T>(py);
      T* drow = out.depth.ptr<T>(py);
      const std::size_t pix0 = static_cast<std::size_t>(py) * s.width + x0;
      for (int l = 0; l < lanes; ++l) {
        const int px = x0 + l;
        pd.final_t[pix0 + l] = t[l];
        s.n_contrib[pix0 + l] = static_cast<std::uint32_t>(last[l]);
        crow[3 * px] = cr[l]; crow[3 * px + 1] = cg[l]; crow[3 * px + 2] = cb[l];
        arow[px] = T(1) - t[l];
        drow[px] = dz[l];
      }
    }
  });
}

template <typename T>
const T* RowOrNull(const cv::Mat& m, int y) {
  return m.empty() ? nullptr : m.ptr<T>(y);
}

template <typename T>
void BackwardPixels(StateImpl& s, const RasterSettings& rs, ThreadPool* pool, const cv::Mat& d_color,
                    const cv::Mat& d_alpha, const cv::Mat& d_depth) {
  PixelData<T>& pd = s.Data<T>();
  const int workers = NumWorkers(pool);
  const std::size_t nvis = s.source.size();
  pd.grad_buffers.resize(workers);
  for (auto& b : pd.grad_buffers) b.assign(nvis * kGradStride, T(0));
  const T amax = static_cast<T>(rs.alpha_max), amin = static_cast<T>(rs.alpha_min);
  const Proj<T>* proj = pd.proj.data();
  ForTiles(pool, s.tiles_x * s.tiles_y, [&](int worker, int tile) {
    const int tx = tile % s.tiles_x, ty = tile / s.tiles_x;
    const std::uint32_t* list = s.tile_list.data() + s.tile_start[tile];
    const int count = static_cast<int>(s.tile_start[tile + 1] - s.tile_start[tile]);
    if (count == 0) return;
    T* grad = pd.grad_buffers[worker].data();
    const int x0 = tx * kTile;
    const int lanes = std::min(s.width, x0 + kTile) - x0;
    const int y1 = std::min(s.height, (ty + 1) * kTile);
    std::vector<int> row;
    row.reserve(count);
    for (int py = ty * kTile; py < y1; ++py) {
      const T* gc_row = RowOrNull<T>(d_color, py);
      const T* ga_row = RowOrNull<T>(d_alpha, py);
      const T* gd_row = RowOrNull<T>(d_depth, py);
      const std::size_t pix0 = static_cast<std::size_t>(py) * s.width + x0;
      alignas(64) T t[kTile], t_final[kTile], sr[kTile], sg[kTile], sb[kTile], sz[kTile], lx[kTile];
      alignas(64) T gr[kTile], gg[kTile], gb[kTile], ga[kTile], gd[kTile];
      alignas(64) int last[kTile];
      int max_last = 0;
      for (int l = 0; l < kTile; ++l) {
        lx[l] = static_cast<T>(x0 + l);
        sr[l] = sg[l] = sb[l] = sz[l] = 0;
        if (l < lanes) {
          const int px = x0 + l;
          t[l] = t_final[l] = pd.final_t[pix0 + l];
          last[l] = static_cast<int>(s.n_contrib[pix0 + l]);
          gr[l] = gc_row ? gc_row[3 * px] : T(0);
          gg[l] = gc_row ? gc_row[3 * px + 1] : T(0);
          gb[l] = gc_row ? gc_row[3 * px + 2] : T(0);
          ga[l] = ga_row ? ga_row[px] : T(0);
          gd[l] = gd_row ? gd_row[px] : T(0);
        } else {
          t[l] = t_final[l] = 1;
          last[l] = 0;
          gr[l] = gg[l] = gb[l] = ga[l] = gd[l] = 0;
        }
        max_last = std::max(max_last, last[l]);
      }
      if (max_last == 0) continue;
      row.clear();
      for (int k = 0; k < max_last; ++k) {
        const Proj<T>& p = proj[list[k]];
        if (p.y0 <= py && py <= p.y1) row.push_back(k);
      }
      const T fy = static_cast<T>(py);
      for (int j = static_cast<int>(row.size()) - 1; j >= 0; --j) {
        const int k = row[j];
        const std::uint32_t rank = list[k];
        const Proj<T>& p = proj[rank];
        const T u = p.u, dy = p.v - fy, qa = p.qa, qb = p.qb, qc = p.qc, op = p.opacity,
                pmin = p.power_min, r = p.r, g = p.g, b = p.b, z = p.z;
        const T bx0 = static_cast<T>(p.x0), bx1 = static_cast<T>(p.x1);
        const T cy = T(-0.5) * qc * dy * dy;
        // Per-lane contributions: dcolour (3), dz, dopacity, dpower·(dpower/d{u, v, qa, qb, qc}).
        alignas(64) T acc[kGradStride * kTile];
#pragma GCC ivdep
        for (int l = 0; l < kTile; ++l) {
          const T dx = u - lx[l];
          const T power = T(-0.5) * qa * dx * dx + cy - qb * dx * dy;
          const T gauss = LaneExp(power);
          const T raw = op * gauss;
          const T alpha = std::min(amax, raw);
          // An int mask (a bool one defeats GCC's vectoriser here).
          const int ok = static_cast<int>((k < last[l]) & (lx[l] >= bx0) & (lx[l] <= bx1) &
                                          (power <= T(0)) & (power >= pmin) & (alpha >= amin));
          const T one_minus = T(1) - alpha;
          const T m = static_cast<T>(ok);
          const T t_front = t[l] + m * (t[l] / one_minus - t[l]);
          const T w = m * alpha * t_front;
          acc[6 * kTile + l] = w * gr[l];
          acc[7 * kTile + l] = w * gg[l];
          acc[8 * kTile + l] = w * gb[l];
          acc[9 * kTile + l] = w * gd[l];
          const T dl_dalpha = t_front * ((r - sr[l]) * gr[l] + (g - sg[l]) * gg[l] + (b - sb[l]) * gb[l] +
                                         (z - sz[l]) * gd[l]) +
                              ga[l] * t_final[l] / one_minus;
          sr[l] += m * (alpha * r - alpha * sr[l]);
          sg[l] += m * (alpha * g - alpha * sg[l]);
          sb[l] += m * (alpha * b - alpha * sb[l]);
          sz[l] += m * (alpha * z - alpha * sz[l]);
          t[l] = t_front;
          const T ms = static_cast<T>(ok & static_cast<int>(raw <= amax));  // clamped: no shape/opacity gradient
          const T dop = ms * gauss * dl_dalpha;
          const T dpow = ms * alpha * dl_dalpha;
          acc[5 * kTile + l] = dop;
          acc[0 * kTile + l] = dpow * (-(qa * dx + qb * dy));
          acc[1 * kTile + l] = dpow * (-(qc * dy + qb * dx));
          acc[2 * kTile + l] = dpow * (T(-0.5) * dx * dx);
          acc[3 * kTile + l] = dpow * (-dx * dy);
          acc[4 * kTile + l] = dpow * (T(-0.5) * dy * dy);
        }
        // Pairwise lane sums (explicit, so they vectorise without re-association).
        for (int q = 0; q < kGradStride; ++q)
          for (int l = 0; l < 8; ++l) acc[q * kTile + l] += acc[q * kTile + l + 8];
        for (int q = 0; q < kGradStride; ++q)
          for (int l = 0; l < 4; ++l) acc[q * kTile + l] += acc[q * kTile + l + 4];
        T* gout = grad + static_cast<std::size_t>(rank) * kGradStride;
        for (int q = 0; q < kGradStride; ++q) gout[q] += (acc[q * kTile + 0] + acc[q * kTile + 2]) + (acc[q * kTile + 1] + acc[q * kTile + 3]);
      }
    }
  });
}

}  // namespace

struct GaussianRasterizer::State : StateImpl {};

GaussianRasterizer::GaussianRasterizer(ThreadPool* pool, RasterSettings settings)
    : pool_(pool), settings_(settings), state_(std::make_unique<State>()) {}
GaussianRasterizer::~GaussianRasterizer() = default;
GaussianRasterizer::GaussianRasterizer(GaussianRasterizer&&) noexcept = default;
GaussianRasterizer& GaussianRasterizer::operator=(GaussianRasterizer&&) noexcept = default;

int GaussianRasterizer::NumVisible() const { return static_cast<int>(state_->source.size()); }
std::size_t GaussianRasterizer::NumTileEntries() const { return state_->tile_list.size(); }

RenderImages GaussianRasterizer::Forward(const camera::PinholeCamera& camera, const RasterInput& in) {
  HOI_CHECK(in.means && in.covariances && in.opacity_logits && in.colors,
            "GaussianRasterizer::Forward: missing input arrays");
  const int n = static_cast<int>(in.means->rows());
  HOI_CHECK(in.covariances->rows() == n && in.opacity_logits->size() == n && in.colors->rows() == n,
            "GaussianRasterizer::Forward: {} means but {} covariances, {} opacities, {} colours", n,
            in.covariances->rows(), in.opacity_logits->size(), in.colors->rows());
  HOI_CHECK(!in.include || static_cast<int>(in.include->size()) == n,
            "GaussianRasterizer::Forward: include mask has {} entries for {} Gaussians",
            in.include ? in.include->size() : 0, n);
  HOI_CHECK(camera.width > 0 && camera.height > 0 && camera.fx > 0 && camera.fy > 0,
            "GaussianRasterizer::Forward: invalid camera {}x{} f=({}, {})", camera.width, camera.height,
            camera.fx, camera.fy);
  State& s = *state_;
  s.valid = true;
  s.width = camera.width;
  s.height = camera.height;
  s.tiles_x = (s.width + kTile - 1) / kTile;
  s.tiles_y = (s.height + kTile - 1) / kTile;
  s.fx = camera.fx; s.fy = camera.fy; s.cx = camera.cx; s.cy = camera.cy;
  s.w_rot = camera.cam_from_world_rotation;
  s.num_gaussians = n;
  const Eigen::Vector3d w_t = camera.cam_from_world_translation;

  // 1. Project every Gaussian (double precision).
  struct Projected {
    Eigen::Vector3d t;
    Eigen::Matrix3d sigma;
    Eigen::Matrix2d conic;
    double u, v, opacity, hx, hy;
  };
  std::vector<Projected> projected(n);
  std::vector<int> visible;
  visible.reserve(n);
  const double k2_base = settings_.alpha_min;
  for (int i = 0; i < n; ++i) {
    if (in.include && !(*in.include)[i]) continue;
    Projected& p = projected[i];
    p.t = s.w_rot * in.means->row(i).transpose() + w_t;
    const double z = p.t.z();
    if (!(z > settings_.near_plane)) continue;
    p.opacity = Sigmoid((*in.opacity_logits)(i));
    if (!(p.opacity > k2_base)) continue;  // can never reach alpha_min
    p.sigma = s.w_rot * CovarianceMatrix(*in.covariances, i) * s.w_rot.transpose();
    Eigen::Matrix<double, 2, 3> j;
    j << s.fx / z, 0, -s.fx * p.t.x() / (z * z), 0, s.fy / z, -s.fy * p.t.y() / (z * z);
    Eigen::Matrix2d s2 = j * p.sigma * j.transpose();
    s2(0, 0) += settings_.low_pass;
    s2(1, 1) += settings_.low_pass;
    const double det = s2.determinant();
    if (!(det > 0) || !std::isfinite(det)) continue;
    p.conic << s2(1, 1) / det, -s2(0, 1) / det, -s2(1, 0) / det, s2(0, 0) / det;
    p.u = s.fx * p.t.x() / z + s.cx;
    p.v = s.fy * p.t.y() / z + s.cy;
    // alpha ≥ alpha_min needs dᵀΣ⁻¹d ≤ k² = 2 ln(opacity / alpha_min): the ellipse's box.
    const double k2 = 2.0 * std::log(p.opacity / settings_.alpha_min);
    p.hx = std::sqrt(k2 * s2(0, 0));
    p.hy = std::sqrt(k2 * s2(1, 1));
    if (!std::isfinite(p.u) || !std::isfinite(p.v)) continue;
    if (p.u + p.hx < -0.5 || p.u - p.hx > s.width - 0.5 || p.v + p.hy < -0.5 ||
        p.v - p.hy > s.height - 0.5)
      continue;
    visible.push_back(i);
  }
  // 2. Depth order by camera z in double (ties by index, deterministic).
  std::sort(visible.begin(), visible.end(), [&](int a, int b) {
    const double za = projected[a].t.z(), zb = projected[b].t.z();
    return za < zb || (za == zb && a < b);
  });
  const int nvis = static_cast<int>(visible.size());
  s.source = visible;
  s.t_cam.resize(nvis);
  s.sigma_cam.resize(nvis);
  s.conic.resize(nvis);
  s.opacity.resize(nvis);
  const bool dbl = settings_.double_precision;
  if (dbl) s.d.proj.resize(nvis); else s.f.proj.resize(nvis);
  // 3. Tile ranges per Gaussian, counts, then lists filled in depth order (already sorted).
  const int num_tiles = s.tiles_x * s.tiles_y;
  std::vector<std::array<int, 4>> rect(nvis);
  std::vector<std::uint32_t> counts(num_tiles + 1, 0);
  for (int r = 0; r < nvis; ++r) {
    const Projected& p = projected[visible[r]];
    s.t_cam[r] = p.t;
    s.sigma_cam[r] = p.sigma;
    s.conic[r] = p.conic;
    s.opacity[r] = p.opacity;
    const int c = visible[r];
    const int px0 = std::max(0, static_cast<int>(std::ceil(p.u - p.hx)));
    const int px1 = std::min(s.width - 1, static_cast<int>(std::floor(p.u + p.hx)));
    const int py0 = std::max(0, static_cast<int>(std::ceil(p.v - p.hy)));
    const int py1 = std::min(s.height - 1, static_cast<int>(std::floor(p.v + p.hy)));
    const double power_min = std::log(settings_.alpha_min / p.opacity);
    if (dbl) {
      s.d.proj[r] = {p.u, p.v, p.conic(0, 0), p.conic(0, 1), p.conic(1, 1), p.opacity,
                     (*in.colors)(c, 0), (*in.colors)(c, 1), (*in.colors)(c, 2), p.t.z(), power_min,
                     px0, px1, py0, py1};
    } else {
      s.f.proj[r] = {float(p.u), float(p.v), float(p.conic(0, 0)), float(p.conic(0, 1)),
                     float(p.conic(1, 1)), float(p.opacity), float((*in.colors)(c, 0)),
                     float((*in.colors)(c, 1)), float((*in.colors)(c, 2)), float(p.t.z()),
                     float(power_min), px0, px1, py0, py1};
    }
    auto& rc = rect[r];
    if (px0 > px1 || py0 > py1) {
      rc = {0, -1, 0, -1};
      continue;
    }
    rc = {px0 / kTile, px1 / kTile, py0 / kTile, py1 / kTile};
    for (int ty = rc[2]; ty <= rc[3]; ++ty)
      for (int tx = rc[0]; tx <= rc[1]; ++tx) ++counts[ty * s.tiles_x + tx];
  }
  s.tile_start.assign(num_tiles + 1, 0);
  for (int t = 0; t < num_tiles; ++t) s.tile_start[t + 1] = s.tile_start[t] + counts[t];
  s.tile_list.resize(s.tile_start[num_tiles]);
  std::vector<std::uint32_t> fill(s.tile_start.begin(), s.tile_start.end() - 1);
  for (int r = 0; r < nvis; ++r) {
    const auto& rc = rect[r];
    for (int ty = rc[2]; ty <= rc[3]; ++ty)
      for (int tx = rc[0]; tx <= rc[1]; ++tx) s.tile_list[fill[ty * s.tiles_x + tx]++] = r;
  }
  // 4. Per-pixel compositing.
  RenderImages out;
  if (dbl) ForwardPixels<double>(s, settings_, pool_, out);
  else ForwardPixels<float>(s, settings_, pool_, out);
  return out;
}

RasterGradients GaussianRasterizer::Backward(const cv::Mat& d_color, const cv::Mat& d_alpha,
                                             const cv::Mat& d_depth) {
  State& s = *state_;
  HOI_CHECK(s.valid, "GaussianRasterizer::Backward called before Forward");
  const bool dbl = settings_.double_precision;
  const int want = dbl ? CV_64F : CV_32F;
  auto check = [&](const cv::Mat& m, int ch, const char* what) {
    if (m.empty()) return;
    HOI_CHECK(m.rows == s.height && m.cols == s.width && m.channels() == ch && m.depth() == want &&
                  m.isContinuous(),
              "GaussianRasterizer::Backward: {} must be {}x{}x{} of the render's float type, got {}x{}x{}",
              what, s.width, s.height, ch, m.cols, m.rows, m.channels());
  };
  check(d_color, 3, "d_color");
  check(d_alpha, 1, "d_alpha");
  check(d_depth, 1, "d_depth");
  if (dbl) BackwardPixels<double>(s, settings_, pool_, d_color, d_alpha, d_depth);
  else BackwardPixels<float>(s, settings_, pool_, d_color, d_alpha, d_depth);

  RasterGradients g;
  const int n = s.num_gaussians;
  g.means = Points::Zero(n, 3);
  g.covariances = Covariances::Zero(n, 6);
  g.opacity_logits = Eigen::VectorXd::Zero(n);
  g.colors = Colors3::Zero(n, 3);
  const int nvis = static_cast<int>(s.source.size());
  const int workers = NumWorkers(pool_);
  auto per_gaussian = [&](int r) {
    double a[kGradStride] = {0};
    for (int w = 0; w < workers; ++w) {
      for (int k = 0; k < kGradStride; ++k) {
        a[k] += dbl ? s.d.grad_buffers[w][static_cast<std::size_t>(r) * kGradStride + k]
                    : static_cast<double>(s.f.grad_buffers[w][static_cast<std::size_t>(r) * kGradStride + k]);
      }
    }
    const int i = s.source[r];
    g.colors.row(i) << a[6], a[7], a[8];
    const double op = s.opacity[r];
    g.opacity_logits(i) = a[5] * op * (1.0 - op);
    const Eigen::Vector3d& t = s.t_cam[r];
    const double x = t.x(), y = t.y(), z = t.z();
    const double fx = s.fx, fy = s.fy;
    Eigen::Matrix<double, 2, 3> j;
    j << fx / z, 0, -fx * x / (z * z), 0, fy / z, -fy * y / (z * z);
    const Eigen::Matrix2d& q = s.conic[r];
    Eigen::Matrix2d gq;
    gq << a[2], 0.5 * a[3], 0.5 * a[3], a[4];
    const Eigen::Matrix2d g2 = -q * gq * q;  // dL/dΣ2D (symmetric)
    const Eigen::Matrix3d& sc = s.sigma_cam[r];
    const Eigen::Matrix3d gsc = j.transpose() * g2 * j;
    const Eigen::Matrix<double, 2, 3> gj = 2.0 * g2 * j * sc;
    Eigen::Vector3d gt;
    gt.x() = a[0] * fx / z + gj(0, 2) * (-fx / (z * z));
    gt.y() = a[1] * fy / z + gj(1, 2) * (-fy / (z * z));
    gt.z() = -a[0] * fx * x / (z * z) - a[1] * fy * y / (z * z) + gj(0, 0) * (-fx / (z * z)) +
             gj(0, 2) * (2.0 * fx * x / (z * z * z)) + gj(1, 1) * (-fy / (z * z)) +
             gj(1, 2) * (2.0 * fy * y / (z * z * z)) + a[9];
    g.means.row(i) = (s.w_rot.transpose() * gt).transpose();
    SetCovarianceGradient(g.covariances, i, s.w_rot.transpose() * gsc * s.w_rot);
  };
  if (pool_ && nvis > 2048) {
    const int chunks = 4 * workers;
    pool_->ParallelFor(0, chunks, [&](std::size_t c) {
      const int b = static_cast<int>(c * nvis / chunks), e = static_cast<int>((c + 1) * nvis / chunks);
      for (int r = b; r < e; ++r) per_gaussian(r);
    });
  } else {
    for (int r = 0; r < nvis; ++r) per_gaussian(r);
  }
  return g;
}

}  // namespace hoi::splat
