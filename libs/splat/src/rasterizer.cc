#include "hoi/splat/rasterizer.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

// Layout of the work (why it is fast):
// - Per Gaussian (in parallel, double): camera-space mean and covariance, the 2D conic, and the
//   opacity-aware pixel box outside which alpha < alpha_min (not a fixed 3σ).
// - One stable LSD radix sort of the camera-space z (the IEEE bits of a positive double order
//   as the double; bytes shared by all keys are skipped), ties by index.
// - Tile lists filled in depth order (counting sort by tile, stable).
// - Per tile, Gaussian-major: each Gaussian of the tile list (front to back in the forward,
//   back to front in the backward) updates only the pixels of its box rows, in 8-pixel lane
//   vectors (GCC vector extensions) placed at the box's left edge, the same count on every
//   row (predictable branches). The per-pixel state of the tile lives in small arrays.
// - The backward reads the per-pixel final transmittance and last contributor, walks back to
//   front, and writes one gradient record per tile-list entry; the per-Gaussian sums run in a
//   fixed order afterwards (deterministic, independent of the thread count: no atomics).
// - The lane kernels are compiled for baseline x86-64, AVX2 and AVX-512VL (chosen at run time).
//   No FMA contraction anywhere, so all give bit-identical results, and the forward and the backward
//   evaluate the very same float expression for every alpha.

// The 8-lane vector types are wider than the baseline ABI's registers; they never cross a
// non-inlined call (every helper is always_inline), so the ABI note does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
// No contraction into FMA (the AVX-512 builds have FMA; GNU C++ contracts by default): every
// build must evaluate the same float expressions, and the forward and the backward must get
// bit-identical alphas.
#pragma GCC optimize("fp-contract=off")

namespace hoi::splat {
namespace {

constexpr int kTile = 16;
constexpr int kLanes = 8;    // pixels per lane vector
constexpr int kStride = 24;  // tile-state row stride: columns 0..15 plus room for an 8-lane overhang
constexpr int kTileCells = kTile * kStride;

#define HOI_INLINE inline __attribute__((always_inline))

// Vector types: 8 lanes of T and the matching integer mask type.
template <typename T>
struct Simd;
template <>
struct Simd<float> {
  typedef float V __attribute__((vector_size(32)));
  typedef std::int32_t M __attribute__((vector_size(32)));
  using I = std::int32_t;
};
template <>
struct Simd<double> {
  typedef double V __attribute__((vector_size(64)));
  typedef std::int64_t M __attribute__((vector_size(64)));
  using I = std::int64_t;
};

template <typename V, typename S>
HOI_INLINE V Load(const S* p) {
  V v;
  std::memcpy(&v, p, sizeof(V));
  return v;
}
template <typename V, typename S>
HOI_INLINE void Store(S* p, const V& v) {
  std::memcpy(p, &v, sizeof(V));
}
template <typename V, typename S>
HOI_INLINE V Splat(S s) {
  return V{} + s;
}

// 2^x, branch-free: 2^round(x) (rounding by the 1.5·2²³ shift) times a degree-5 polynomial
// of the remainder in [-½, ½] (relative error < 4e-6); x clamped at -125. Forward and backward
// use this same function, so both see identical alphas.
HOI_INLINE Simd<float>::V VecExp2(Simd<float>::V x) {
  using V = Simd<float>::V;
  using M = Simd<float>::M;
  constexpr float kShift = 12582912.0f;  // 1.5·2²³: adding it rounds to an integer
  x = x < -125.0f ? Splat<V>(-125.0f) : x;
  const V shifted = x + kShift;
  const V f = x - (shifted - kShift);
  // Estrin's scheme (short dependency chains): (1 + c1·f) + f²·(c2 + c3·f) + f⁴·(c4 + c5·f).
  const V f2 = f * f;
  const V p = (1.0f + 0.693147181f * f) + f2 * (0.240226507f + 0.0555041087f * f) +
              (f2 * f2) * (0.00961812911f + 0.00133335581f * f);
  // The low mantissa bits of `shifted` hold round(x): subtract the shift's bits, add the bias.
  const M scale = (reinterpret_cast<M>(shifted) - (0x4B400000 - 127)) << 23;
  return p * reinterpret_cast<V>(scale);
}
HOI_INLINE Simd<double>::V VecExp2(Simd<double>::V x) {
  Simd<double>::V r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::exp2(x[l]);
  return r;
}

template <typename V>
HOI_INLINE double HorizontalSum(const V& a) {
  return static_cast<double>(((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7])));
}

constexpr double kLog2e = 1.4426950408889634;

// Projected Gaussian as the tile loops read it (by source index).
template <typename T>
struct Proj {
  T u, v;        // pixel position of the mean
  T pa, pb, pc;  // the exponent in base 2: log2(e)·power = pa·dx² + pb·dx·dy + pc·dy², d = mean − pixel
  T opacity;
  T r, g, b;
  T z;                 // camera-space depth, metres
  int x0, x1, y0, y1;  // pixel box outside which alpha < alpha_min
};

// Per tile-list entry gradient record (sums over the entry's pixels, d = mean − pixel,
// dop = dL/dopacity of the pixel): Σdop, Σdop·dx, Σdop·dy, Σdop·dx², Σdop·dx·dy, Σdop·dy²,
// dL/dr, dL/dg, dL/db, dL/dz. dL/dpower = opacity·dop where alpha is not clamped, so the
// shape gradients follow from these sums per Gaussian.
constexpr int kGradStride = 10;

template <typename T>
struct PixelData {
  std::vector<Proj<T>> proj;
  std::vector<T> final_t;     // per pixel
  std::vector<T> entry_grad;  // per tile-list entry (at its Gaussian-major slot), kGradStride values
};

// What the backward's chain rule needs per Gaussian (double): camera-space mean, covariance
// (xx, xy, xz, yy, yz, zz) and conic (a, b, c), opacity.
struct ChainData {
  double t[3];
  double sigma[6];
  double conic[3];
  double opacity;
};

struct StateImpl {
  int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Matrix3d w_rot = Eigen::Matrix3d::Identity();
  int num_gaussians = 0;
  bool valid = false;
  // Per source index (buffers reused between calls).
  std::vector<ChainData> chain;
  std::vector<std::array<int, 4>> rect;          // tile range tx0, tx1, ty0, ty1 (empty: not drawn)
  std::vector<std::uint32_t> gauss_entry_start;  // n + 1 offsets of each Gaussian's entry slots
  // Depth sort.
  std::vector<std::uint64_t> keys, keys_tmp;
  std::vector<std::uint32_t> order, order_tmp;
  std::vector<int> source;  // drawn Gaussians, front to back
  int num_visible = 0;
  // Tile lists.
  std::vector<std::uint32_t> tile_start;  // num_tiles + 1 offsets into tile_list
  std::vector<std::uint32_t> tile_list;   // source indices, front to back
  std::vector<std::uint32_t> entry_slot;  // per tile_list entry: its Gaussian-major slot
  std::vector<std::uint32_t> fill;
  std::vector<std::uint32_t> tile_order;  // tiles by list length, longest first (load balance)
  std::vector<std::int32_t> n_contrib;    // per pixel: list entries up to the last contributor
  PixelData<float> f;
  PixelData<double> d;

  template <typename T>
  PixelData<T>& Data() {
    if constexpr (std::is_same_v<T, float>)
      return f;
    else
      return d;
  }
};

int NumWorkers(ThreadPool* pool) { return pool ? pool->NumThreads() : 1; }

// Runs work(tile) over all tiles in `order` (longest lists first), dynamically balanced over
// the pool. Every tile's results are its own, so the order changes no result.
template <typename F>
void ForTiles(ThreadPool* pool, const std::vector<std::uint32_t>& order, F&& work) {
  const int num_tiles = static_cast<int>(order.size());
  std::atomic<int> next{0};
  auto body = [&](std::size_t) {
    for (;;) {
      const int i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= num_tiles) break;
      work(static_cast<int>(order[i]));
    }
  };
  if (!pool || pool->NumThreads() == 1) {
    body(0);
  } else {
    pool->ParallelFor(0, static_cast<std::size_t>(NumWorkers(pool)), body);
  }
}

// Runs work(begin, end) over [0, n) in contiguous chunks (on the pool where it pays).
template <typename F>
void ForRange(ThreadPool* pool, int n, F&& work) {
  if (!pool || pool->NumThreads() == 1 || n < 2048) {
    work(0, n);
    return;
  }
  const int chunks = 4 * NumWorkers(pool);
  pool->ParallelFor(0, static_cast<std::size_t>(chunks), [&](std::size_t c) {
    work(static_cast<int>(c * n / chunks), static_cast<int>((c + 1) * n / chunks));
  });
}

template <typename T>
cv::Mat MakeMat(int h, int w, int ch) {
  constexpr int depth = std::is_same_v<T, float> ? CV_32F : CV_64F;
  return cv::Mat(h, w, CV_MAKETYPE(depth, ch));
}

// What the tile kernels read.
template <typename T>
struct TileJob {
  int width, height, tiles_x;
  const std::uint32_t* tile_start;
  const std::uint32_t* tile_list;
  const std::uint32_t* entry_slot;
  const Proj<T>* proj;
  T amax, amin, tmin;
  // Forward outputs / backward inputs.
  T* final_t;
  std::int32_t* n_contrib;
  cv::Mat* color;
  cv::Mat* alpha;
  cv::Mat* depth;
  // Backward.
  const cv::Mat* d_color;
  const cv::Mat* d_alpha;
  const cv::Mat* d_depth;
  T* entry_grad;
};

// log2(e)·power at 8 pixels of a row: dx·(pa·dx + pb·dy) + pc·dy², with the row's scalars
// rb = pb·dy and rc = pc·dy·dy. Shared by the forward and the backward (same bits).
template <typename V, typename T>
HOI_INLINE V Power2At(const V& dx, T pa, T rb, T rc) {
  return dx * (pa * dx + rb) + rc;
}

template <typename T>
HOI_INLINE void ForwardTile(const TileJob<T>& job, int tile) {
  using V = typename Simd<T>::V;
  using M = typename Simd<T>::M;
  using I = typename Simd<T>::I;
  const int tx = tile % job.tiles_x, ty = tile / job.tiles_x;
  const std::uint32_t* list = job.tile_list + job.tile_start[tile];
  const int count = static_cast<int>(job.tile_start[tile + 1] - job.tile_start[tile]);
  const int x0 = tx * kTile, y0 = ty * kTile;
  const int lanes = std::min(job.width, x0 + kTile) - x0;
  const int rows = std::min(job.height, y0 + kTile) - y0;
  alignas(64) T t[kTileCells], cr[kTileCells], cg[kTileCells], cb[kTileCells], dz[kTileCells];
  alignas(64) I last[kTileCells], done[kTileCells];
  for (int c = 0; c < kTileCells; ++c) {
    t[c] = 1;
    cr[c] = cg[c] = cb[c] = dz[c] = 0;
    last[c] = 0;
    done[c] = ((c % kStride) < lanes && (c / kStride) < rows) ? 0 : -1;
  }
  V iota;
  for (int l = 0; l < kLanes; ++l) iota[l] = static_cast<T>(l);
  const T amax = job.amax, amin = job.amin, tmin = job.tmin;
  constexpr int kAhead = 8;  // the list is in depth order, the records by index: prefetch
  for (int k = 0; k < std::min(count, kAhead); ++k) __builtin_prefetch(job.proj + list[k]);
  for (int k = 0; k < count; ++k) {
    if (k + kAhead < count) __builtin_prefetch(job.proj + list[k + kAhead]);
    const Proj<T>& p = job.proj[list[k]];
    const int ya = std::max(p.y0, y0), yb = std::min(p.y1, y0 + rows - 1);
    const int bx0 = std::max(p.x0, x0), bx1 = std::min(p.x1, x0 + lanes - 1);
    if (ya > yb || bx0 > bx1) continue;
    const T u = p.u, pa = p.pa, op = p.opacity;
    const T r = p.r, g = p.g, b = p.b, z = p.z;
    const M kk = Splat<M>(static_cast<I>(k + 1));
    M any_term = Splat<M>(0);
    // Every row of the entry covers the clipped box [bx0, bx1] with the same number of lane
    // vectors (one or two): a predictable loop beats exact ellipse spans here.
    for (int py = ya; py <= yb; ++py) {
      const T dy = p.v - static_cast<T>(py);
      const T rb = p.pb * dy, rc = p.pc * dy * dy;
      const int row = (py - y0) * kStride;
      for (int xs = bx0; xs <= bx1; xs += kLanes) {
        const int c = row + (xs - x0);
        const V dx = (u - static_cast<T>(xs)) - iota;
        const V raw = op * VecExp2(Power2At(dx, pa, rb, rc));
        const V alpha = raw < amax ? raw : Splat<V>(amax);
        const M dn = Load<M>(done + c);
        const M ok0 = (dn == 0) & (iota <= static_cast<T>(bx1 - xs)) & (alpha >= amin);
        const V tv = Load<V>(t + c);
        const V test_t = tv * (T(1) - alpha);
        const M keep = test_t >= tmin;
        const M ok = ok0 & keep;
        const M term = ok0 & ~keep;
        any_term |= term;
        Store(done + c, dn | term);
        const V w = ok ? alpha * tv : Splat<V>(T(0));
        Store(cr + c, Load<V>(cr + c) + r * w);
        Store(cg + c, Load<V>(cg + c) + g * w);
        Store(cb + c, Load<V>(cb + c) + b * w);
        Store(dz + c, Load<V>(dz + c) + z * w);
        Store(t + c, ok ? test_t : tv);
        Store(last + c, ok ? kk : Load<M>(last + c));
      }
    }
    bool any = false;
    for (int l = 0; l < kLanes; ++l) any |= any_term[l] != 0;
    if (any) {
      int all = 1;
      for (int c = 0; c < kTileCells; ++c)
        if ((c % kStride) < kTile) all &= static_cast<int>(done[c] != 0);
      if (all) break;
    }
  }
  for (int ry = 0; ry < rows; ++ry) {
    const int py = y0 + ry;
    T* crow = job.color->template ptr<T>(py);
    T* arow = job.alpha->template ptr<T>(py);
    T* drow = job.depth->template ptr<T>(py);
    const std::size_t pix0 = static_cast<std::size_t>(py) * job.width + x0;
    for (int l = 0; l < lanes; ++l) {
      const int c = ry * kStride + l;
      const int px = x0 + l;
      job.final_t[pix0 + l] = t[c];
      job.n_contrib[pix0 + l] = static_cast<std::int32_t>(last[c]);
      crow[3 * px] = cr[c];
      crow[3 * px + 1] = cg[c];
      crow[3 * px + 2] = cb[c];
      arow[px] = T(1) - t[c];
      drow[px] = dz[c];
    }
  }
}

template <typename T>
const T* RowOrNull(const cv::Mat* m, int y) {
  return m->empty() ? nullptr : m->ptr<T>(y);
}

// Back to front over the tile list. Per pixel: t is the transmittance in front of the current
// Gaussian, sd = Σ_behind (c·g)·α·T / T_current with c·g = colour·dL/dcolour + z·dL/ddepth
// (the colour "behind", already dotted with the pixel's gradient), gatf = dL/dalpha·T_final.
template <typename T, bool kDepth>
HOI_INLINE void BackwardTile(const TileJob<T>& job, int tile) {
  using V = typename Simd<T>::V;
  using M = typename Simd<T>::M;
  using I = typename Simd<T>::I;
  const int tx = tile % job.tiles_x, ty = tile / job.tiles_x;
  const std::uint32_t* list = job.tile_list + job.tile_start[tile];
  const std::uint32_t* slots = job.entry_slot + job.tile_start[tile];
  const int count = static_cast<int>(job.tile_start[tile + 1] - job.tile_start[tile]);
  const int x0 = tx * kTile, y0 = ty * kTile;
  const int lanes = std::min(job.width, x0 + kTile) - x0;
  const int rows = std::min(job.height, y0 + kTile) - y0;
  alignas(64) T t[kTileCells], sd[kTileCells], gatf[kTileCells];
  alignas(64) T gr[kTileCells], gg[kTileCells], gb[kTileCells], gd[kTileCells];
  alignas(64) I last[kTileCells];
  I max_last = 0;
  for (int c = 0; c < kTileCells; ++c) {
    t[c] = 1;
    sd[c] = gatf[c] = 0;
    gr[c] = gg[c] = gb[c] = gd[c] = 0;
    last[c] = 0;
  }
  for (int ry = 0; ry < rows; ++ry) {
    const int py = y0 + ry;
    const T* gc_row = RowOrNull<T>(job.d_color, py);
    const T* ga_row = RowOrNull<T>(job.d_alpha, py);
    const T* gd_row = RowOrNull<T>(job.d_depth, py);
    const std::size_t pix0 = static_cast<std::size_t>(py) * job.width + x0;
    for (int l = 0; l < lanes; ++l) {
      const int c = ry * kStride + l;
      const int px = x0 + l;
      t[c] = job.final_t[pix0 + l];
      last[c] = job.n_contrib[pix0 + l];
      max_last = std::max(max_last, last[c]);
      if (gc_row) {
        gr[c] = gc_row[3 * px];
        gg[c] = gc_row[3 * px + 1];
        gb[c] = gc_row[3 * px + 2];
      }
      if (ga_row) gatf[c] = ga_row[px] * t[c];
      if (gd_row) gd[c] = gd_row[px];
    }
  }
  for (int k = static_cast<int>(max_last); k < count; ++k)
    std::fill_n(job.entry_grad + static_cast<std::size_t>(slots[k]) * kGradStride, kGradStride, T(0));
  V iota;
  for (int l = 0; l < kLanes; ++l) iota[l] = static_cast<T>(l);
  const T amax = job.amax, amin = job.amin;
  constexpr int kAhead = 8;  // the list is in depth order, the records by index: prefetch
  for (int k = static_cast<int>(max_last) - 1; k >= std::max(0, static_cast<int>(max_last) - kAhead); --k)
    __builtin_prefetch(job.proj + list[k]);
  for (int k = static_cast<int>(max_last) - 1; k >= 0; --k) {
    if (k >= kAhead) __builtin_prefetch(job.proj + list[k - kAhead]);
    const Proj<T>& p = job.proj[list[k]];
    T* gout = job.entry_grad + static_cast<std::size_t>(slots[k]) * kGradStride;
    const int ya = std::max(p.y0, y0), yb = std::min(p.y1, y0 + rows - 1);
    const int bx0 = std::max(p.x0, x0), bx1 = std::min(p.x1, x0 + lanes - 1);
    if (ya > yb || bx0 > bx1) {
      std::fill_n(gout, kGradStride, T(0));
      continue;
    }
    const T u = p.u, pa = p.pa, op = p.opacity;
    const T r = p.r, g = p.g, b = p.b, z = p.z;
    const M kv = Splat<M>(static_cast<I>(k));
    const V zero = Splat<V>(T(0));
    V s_op = zero, s_x = zero, s_y = zero, s_xx = zero, s_xy = zero, s_yy = zero, a_r = zero, a_g = zero, a_b = zero,
      a_z = zero;
    for (int py = ya; py <= yb; ++py) {
      const T dy = p.v - static_cast<T>(py);
      const T rb = p.pb * dy, rc = p.pc * dy * dy;
      const int row = (py - y0) * kStride;
      for (int xs = bx0; xs <= bx1; xs += kLanes) {
        const int c = row + (xs - x0);
        const V dx = (u - static_cast<T>(xs)) - iota;
        const V gauss = VecExp2(Power2At(dx, pa, rb, rc));
        const V raw = op * gauss;
        const V alpha = raw < amax ? raw : Splat<V>(amax);
        const M ok = (kv < Load<M>(last + c)) & (iota <= static_cast<T>(bx1 - xs)) & (alpha >= amin);
        const V inv = T(1) / (T(1) - alpha);
        const V tv = Load<V>(t + c);
        const V t_front = ok ? tv * inv : tv;
        Store(t + c, t_front);
        const V w = ok ? alpha * t_front : zero;
        const V vgr = Load<V>(gr + c), vgg = Load<V>(gg + c), vgb = Load<V>(gb + c);
        a_r += w * vgr;
        a_g += w * vgg;
        a_b += w * vgb;
        V q = r * vgr + g * vgg + b * vgb;
        if constexpr (kDepth) {
          const V vgd = Load<V>(gd + c);
          a_z += w * vgd;
          q += z * vgd;
        }
        const V vsd = Load<V>(sd + c);
        const V diff = q - vsd;
        const V dl = t_front * diff + Load<V>(gatf + c) * inv;  // dL/dalpha
        Store(sd + c, ok ? vsd + alpha * diff : vsd);
        const M ms = ok & (raw <= amax);  // clamped: no shape/opacity gradient
        const V dop = ms ? gauss * dl : zero;
        const V dop_dx = dop * dx;
        s_op += dop;
        s_x += dop_dx;
        s_xx += dop_dx * dx;
        s_y += dop * dy;
        s_xy += dop_dx * dy;
        s_yy += dop * (dy * dy);
      }
    }
    gout[0] = static_cast<T>(HorizontalSum(s_op));
    gout[1] = static_cast<T>(HorizontalSum(s_x));
    gout[2] = static_cast<T>(HorizontalSum(s_y));
    gout[3] = static_cast<T>(HorizontalSum(s_xx));
    gout[4] = static_cast<T>(HorizontalSum(s_xy));
    gout[5] = static_cast<T>(HorizontalSum(s_yy));
    gout[6] = static_cast<T>(HorizontalSum(a_r));
    gout[7] = static_cast<T>(HorizontalSum(a_g));
    gout[8] = static_cast<T>(HorizontalSum(a_b));
    gout[9] = kDepth ? static_cast<T>(HorizontalSum(a_z)) : T(0);
  }
}

// Three builds of each kernel: baseline, AVX2, and AVX-512VL (the same 8-lane code with 32
// vector registers and mask registers), picked at run time (x86-64). None enables FMA (and the
// build is ISO C++, so no contraction): all three give bit-identical results.
template <typename T>
void ForwardTileBase(const TileJob<T>& job, int tile) {
  ForwardTile<T>(job, tile);
}
template <typename T, bool kDepth>
void BackwardTileBase(const TileJob<T>& job, int tile) {
  BackwardTile<T, kDepth>(job, tile);
}
#if defined(__x86_64__) && defined(__GNUC__)
#define HOI_HAVE_X86_KERNELS 1
template <typename T>
__attribute__((target("avx2"))) void ForwardTileAvx2(const TileJob<T>& job, int tile) {
  ForwardTile<T>(job, tile);
}
template <typename T, bool kDepth>
__attribute__((target("avx2"))) void BackwardTileAvx2(const TileJob<T>& job, int tile) {
  BackwardTile<T, kDepth>(job, tile);
}
template <typename T>
__attribute__((target("avx512f,avx512vl"))) void ForwardTileAvx512(const TileJob<T>& job, int tile) {
  ForwardTile<T>(job, tile);
}
template <typename T, bool kDepth>
__attribute__((target("avx512f,avx512vl"))) void BackwardTileAvx512(const TileJob<T>& job, int tile) {
  BackwardTile<T, kDepth>(job, tile);
}
// 0 baseline, 1 AVX2, 2 AVX-512VL.
int CpuLevel() {
  static const int level = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl")) return 2;
    return __builtin_cpu_supports("avx2") ? 1 : 0;
  }();
  return level;
}
#else
int CpuLevel() { return 0; }
#endif

template <typename T>
TileJob<T> MakeJob(StateImpl& s, const RasterSettings& rs) {
  PixelData<T>& pd = s.Data<T>();
  TileJob<T> job{};
  job.width = s.width;
  job.height = s.height;
  job.tiles_x = s.tiles_x;
  job.tile_start = s.tile_start.data();
  job.tile_list = s.tile_list.data();
  job.entry_slot = s.entry_slot.data();
  job.proj = pd.proj.data();
  job.amax = static_cast<T>(rs.alpha_max);
  job.amin = static_cast<T>(rs.alpha_min);
  job.tmin = static_cast<T>(rs.transmittance_min);
  job.final_t = pd.final_t.data();
  job.n_contrib = s.n_contrib.data();
  return job;
}

template <typename T>
void ForwardPixels(StateImpl& s, const RasterSettings& rs, ThreadPool* pool, RenderImages& out) {
  PixelData<T>& pd = s.Data<T>();
  out.color = MakeMat<T>(s.height, s.width, 3);
  out.alpha = MakeMat<T>(s.height, s.width, 1);
  out.depth = MakeMat<T>(s.height, s.width, 1);
  pd.final_t.resize(static_cast<std::size_t>(s.width) * s.height);
  s.n_contrib.resize(static_cast<std::size_t>(s.width) * s.height);
  TileJob<T> job = MakeJob<T>(s, rs);
  job.color = &out.color;
  job.alpha = &out.alpha;
  job.depth = &out.depth;
  const int level = rs.use_simd ? CpuLevel() : 0;
  ForTiles(pool, s.tile_order, [&](int tile) {
#ifdef HOI_HAVE_X86_KERNELS
    if (level == 2) return ForwardTileAvx512<T>(job, tile);
    if (level == 1) return ForwardTileAvx2<T>(job, tile);
#endif
    ForwardTileBase<T>(job, tile);
  });
}

template <typename T>
void BackwardPixels(StateImpl& s, const RasterSettings& rs, ThreadPool* pool, const cv::Mat& d_color,
                    const cv::Mat& d_alpha, const cv::Mat& d_depth) {
  PixelData<T>& pd = s.Data<T>();
  pd.entry_grad.resize(s.tile_list.size() * kGradStride);  // every slot is written
  TileJob<T> job = MakeJob<T>(s, rs);
  job.d_color = &d_color;
  job.d_alpha = &d_alpha;
  job.d_depth = &d_depth;
  job.entry_grad = pd.entry_grad.data();
  const int level = rs.use_simd ? CpuLevel() : 0;
  const bool depth = !d_depth.empty();
  ForTiles(pool, s.tile_order, [&](int tile) {
#ifdef HOI_HAVE_X86_KERNELS
    if (level == 2) return depth ? BackwardTileAvx512<T, true>(job, tile) : BackwardTileAvx512<T, false>(job, tile);
    if (level == 1) return depth ? BackwardTileAvx2<T, true>(job, tile) : BackwardTileAvx2<T, false>(job, tile);
#endif
    return depth ? BackwardTileBase<T, true>(job, tile) : BackwardTileBase<T, false>(job, tile);
  });
}

// Stable LSD radix sort of `order` by `keys` (8-bit digits; digits equal in all keys skipped).
void RadixSort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& order,
               std::vector<std::uint64_t>& keys_tmp, std::vector<std::uint32_t>& order_tmp) {
  const std::size_t n = keys.size();
  if (n < 2) return;
  std::uint64_t all_and = ~std::uint64_t{0}, all_or = 0;
  for (const std::uint64_t k : keys) {
    all_and &= k;
    all_or |= k;
  }
  const std::uint64_t varying = all_and ^ all_or;
  keys_tmp.resize(n);
  order_tmp.resize(n);
  for (int shift = 0; shift < 64; shift += 8) {
    if (((varying >> shift) & 0xff) == 0) continue;
    std::size_t count[257] = {0};
    for (const std::uint64_t k : keys) ++count[((k >> shift) & 0xff) + 1];
    for (int i = 0; i < 256; ++i) count[i + 1] += count[i];
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t dst = count[(keys[i] >> shift) & 0xff]++;
      keys_tmp[dst] = keys[i];
      order_tmp[dst] = order[i];
    }
    keys.swap(keys_tmp);
    order.swap(order_tmp);
  }
}

}  // namespace

struct GaussianRasterizer::State : StateImpl {};

GaussianRasterizer::GaussianRasterizer(ThreadPool* pool, RasterSettings settings)
    : pool_(pool), settings_(settings), state_(std::make_unique<State>()) {}
GaussianRasterizer::~GaussianRasterizer() = default;
GaussianRasterizer::GaussianRasterizer(GaussianRasterizer&&) noexcept = default;
GaussianRasterizer& GaussianRasterizer::operator=(GaussianRasterizer&&) noexcept = default;

int GaussianRasterizer::NumVisible() const { return state_->num_visible; }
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
            "GaussianRasterizer::Forward: invalid camera {}x{} f=({}, {})", camera.width, camera.height, camera.fx,
            camera.fy);
  State& s = *state_;
  s.valid = true;
  s.width = camera.width;
  s.height = camera.height;
  s.tiles_x = (s.width + kTile - 1) / kTile;
  s.tiles_y = (s.height + kTile - 1) / kTile;
  s.fx = camera.fx;
  s.fy = camera.fy;
  s.cx = camera.cx;
  s.cy = camera.cy;
  s.w_rot = camera.cam_from_world_rotation;
  s.num_gaussians = n;
  const Eigen::Vector3d w_t = camera.cam_from_world_translation;
  const RasterSettings& rs = settings_;

  // 1. Per Gaussian (in parallel, double, in source order): projection, conic, the
  //    opacity-aware box, what the tile loops read, the tile range and the sort key.
  const bool dbl = rs.double_precision;
  if (dbl)
    s.d.proj.resize(n);
  else
    s.f.proj.resize(n);
  s.rect.resize(n);
  s.chain.resize(n);
  s.keys_tmp.resize(n);  // the sort key of drawn Gaussians (camera z's bits), by source index
  const double logit_min = Logit(rs.alpha_min);
  ForRange(pool_, n, [&](int begin, int end) {
    for (int c = begin; c < end; ++c) {
      auto& rc = s.rect[c];
      rc = {0, -1, 0, -1};
      if (in.include && !(*in.include)[c]) continue;
      const Eigen::Vector3d t = s.w_rot * in.means->row(c).transpose() + w_t;
      const double z = t.z();
      if (!(z > rs.near_plane)) continue;
      const double logit = (*in.opacity_logits)(c);
      if (!(logit > logit_min - 1e-9)) continue;  // cheap test first: can never reach alpha_min
      const double opacity = Sigmoid(logit);
      if (!(opacity > rs.alpha_min)) continue;
      const Eigen::Matrix3d sigma = s.w_rot * CovarianceMatrix(*in.covariances, c) * s.w_rot.transpose();
      Eigen::Matrix<double, 2, 3> j;
      const double iz = 1.0 / z;
      j << s.fx * iz, 0, -s.fx * t.x() * iz * iz, 0, s.fy * iz, -s.fy * t.y() * iz * iz;
      Eigen::Matrix2d s2 = j * sigma * j.transpose();
      s2(0, 0) += rs.low_pass;
      s2(1, 1) += rs.low_pass;
      const double det = s2.determinant();
      if (!(det > 0) || !std::isfinite(det)) continue;
      const double idet = 1.0 / det;
      const double qa = s2(1, 1) * idet, qb = -s2(0, 1) * idet, qc = s2(0, 0) * idet;
      const double u = s.fx * t.x() * iz + s.cx;
      const double v = s.fy * t.y() * iz + s.cy;
      // alpha ≥ alpha_min needs dᵀΣ⁻¹d ≤ k² = 2 ln(opacity / alpha_min): the ellipse's box.
      const double k2 = 2.0 * std::log(opacity / rs.alpha_min);
      const double hx = std::sqrt(k2 * s2(0, 0)), hy = std::sqrt(k2 * s2(1, 1));
      if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(hx) || !std::isfinite(hy)) continue;
      if (u + hx < -0.5 || u - hx > s.width - 0.5 || v + hy < -0.5 || v - hy > s.height - 0.5) continue;
      const int px0 = std::max(0, static_cast<int>(std::ceil(u - hx)));
      const int px1 = std::min(s.width - 1, static_cast<int>(std::floor(u + hx)));
      const int py0 = std::max(0, static_cast<int>(std::ceil(v - hy)));
      const int py1 = std::min(s.height - 1, static_cast<int>(std::floor(v + hy)));
      if (px0 > px1 || py0 > py1) continue;
      rc = {px0 / kTile, px1 / kTile, py0 / kTile, py1 / kTile};
      s.chain[c] = {{t.x(), t.y(), t.z()},
                    {sigma(0, 0), sigma(0, 1), sigma(0, 2), sigma(1, 1), sigma(1, 2), sigma(2, 2)},
                    {qa, qb, qc},
                    opacity};
      s.keys_tmp[c] = std::bit_cast<std::uint64_t>(z);  // a positive double's bits order as it
      auto fill_proj = [&](auto& dst) {
        using T = std::remove_reference_t<decltype(dst.u)>;
        dst = {T(u),
               T(v),
               T(-0.5 * kLog2e * qa),
               T(-kLog2e * qb),
               T(-0.5 * kLog2e * qc),
               T(opacity),
               T((*in.colors)(c, 0)),
               T((*in.colors)(c, 1)),
               T((*in.colors)(c, 2)),
               T(z),
               px0,
               px1,
               py0,
               py1};
      };
      if (dbl)
        fill_proj(s.d.proj[c]);
      else
        fill_proj(s.f.proj[c]);
    }
  });
  // 2. Depth order by camera z in double (stable radix sort of the drawn Gaussians in index
  //    order: ties by index, deterministic). Each Gaussian's entry slots (Gaussian-major).
  s.keys.clear();
  s.order.clear();
  s.gauss_entry_start.resize(n + 1);
  s.gauss_entry_start[0] = 0;
  for (int c = 0; c < n; ++c) {
    const auto& rc = s.rect[c];
    const int tiles = rc[0] <= rc[1] ? (rc[1] - rc[0] + 1) * (rc[3] - rc[2] + 1) : 0;
    s.gauss_entry_start[c + 1] = s.gauss_entry_start[c] + static_cast<std::uint32_t>(tiles);
    if (tiles == 0) continue;
    s.keys.push_back(s.keys_tmp[c]);
    s.order.push_back(static_cast<std::uint32_t>(c));
  }
  RadixSort(s.keys, s.order, s.keys_tmp, s.order_tmp);
  const int nvis = static_cast<int>(s.order.size());
  s.num_visible = nvis;
  s.source.assign(s.order.begin(), s.order.end());
  // 3. Tile lists in depth order (counting sort by tile).
  const int num_tiles = s.tiles_x * s.tiles_y;
  s.tile_start.assign(num_tiles + 1, 0);
  for (int r = 0; r < nvis; ++r) {
    const auto& rc = s.rect[s.source[r]];
    for (int ty = rc[2]; ty <= rc[3]; ++ty)
      for (int tx = rc[0]; tx <= rc[1]; ++tx) ++s.tile_start[ty * s.tiles_x + tx + 1];
  }
  for (int t = 0; t < num_tiles; ++t) s.tile_start[t + 1] += s.tile_start[t];
  s.tile_list.resize(s.tile_start[num_tiles]);
  s.entry_slot.resize(s.tile_start[num_tiles]);
  s.fill.assign(s.tile_start.begin(), s.tile_start.end() - 1);
  s.tile_order.resize(num_tiles);
  for (int t = 0; t < num_tiles; ++t) s.tile_order[t] = static_cast<std::uint32_t>(t);
  std::stable_sort(s.tile_order.begin(), s.tile_order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return s.tile_start[a + 1] - s.tile_start[a] > s.tile_start[b + 1] - s.tile_start[b];
  });
  for (int r = 0; r < nvis; ++r) {
    const int c = s.source[r];
    const auto& rc = s.rect[c];
    std::uint32_t slot = s.gauss_entry_start[c];
    for (int ty = rc[2]; ty <= rc[3]; ++ty)
      for (int tx = rc[0]; tx <= rc[1]; ++tx) {
        const std::uint32_t e = s.fill[ty * s.tiles_x + tx]++;
        s.tile_list[e] = static_cast<std::uint32_t>(c);
        s.entry_slot[e] = slot++;
      }
  }
  // 5. Per-pixel compositing.
  RenderImages out;
  if (dbl)
    ForwardPixels<double>(s, rs, pool_, out);
  else
    ForwardPixels<float>(s, rs, pool_, out);
  return out;
}

RasterGradients GaussianRasterizer::Backward(const cv::Mat& d_color, const cv::Mat& d_alpha, const cv::Mat& d_depth) {
  State& s = *state_;
  HOI_CHECK(s.valid, "GaussianRasterizer::Backward called before Forward");
  const bool dbl = settings_.double_precision;
  const int want = dbl ? CV_64F : CV_32F;
  auto check = [&](const cv::Mat& m, int ch, const char* what) {
    if (m.empty()) return;
    HOI_CHECK(m.rows == s.height && m.cols == s.width && m.channels() == ch && m.depth() == want && m.isContinuous(),
              "GaussianRasterizer::Backward: {} must be {}x{}x{} of the render's float type, got {}x{}x{}", what,
              s.width, s.height, ch, m.cols, m.rows, m.channels());
  };
  check(d_color, 3, "d_color");
  check(d_alpha, 1, "d_alpha");
  check(d_depth, 1, "d_depth");
  if (dbl)
    BackwardPixels<double>(s, settings_, pool_, d_color, d_alpha, d_depth);
  else
    BackwardPixels<float>(s, settings_, pool_, d_color, d_alpha, d_depth);

  RasterGradients g;
  const int n = s.num_gaussians;
  g.means = Points::Zero(n, 3);
  g.covariances = Covariances::Zero(n, 6);
  g.opacity_logits = Eigen::VectorXd::Zero(n);
  g.colors = Colors3::Zero(n, 3);
  auto per_gaussian = [&](int i) {
    const std::uint32_t e0 = s.gauss_entry_start[i], e1 = s.gauss_entry_start[i + 1];
    if (e0 == e1) return;  // not drawn
    // Sum of the Gaussian's tile records (contiguous, in tile order).
    double a[kGradStride] = {0};
    for (std::uint32_t e = e0; e < e1; ++e)
      for (int k = 0; k < kGradStride; ++k)
        a[k] += dbl ? s.d.entry_grad[e * kGradStride + k] : static_cast<double>(s.f.entry_grad[e * kGradStride + k]);
    const ChainData& ch = s.chain[i];
    const double op = ch.opacity;
    const double qa = ch.conic[0], qb = ch.conic[1], qc = ch.conic[2];
    // dL/dpower = opacity·dop per pixel (see kGradStride): shape gradients from the sums.
    const double d_u = -op * (qa * a[1] + qb * a[2]);
    const double d_v = -op * (qc * a[2] + qb * a[1]);
    const double d_qa = -0.5 * op * a[3], d_qb = -op * a[4], d_qc = -0.5 * op * a[5];
    g.colors.row(i) << a[6], a[7], a[8];
    g.opacity_logits(i) = a[0] * op * (1.0 - op);
    const double x = ch.t[0], y = ch.t[1], z = ch.t[2];
    const double fx = s.fx, fy = s.fy;
    Eigen::Matrix<double, 2, 3> j;
    const double iz = 1.0 / z, iz2 = iz * iz;
    j << fx * iz, 0, -fx * x * iz2, 0, fy * iz, -fy * y * iz2;
    Eigen::Matrix2d q;
    q << qa, qb, qb, qc;
    Eigen::Matrix2d gq;
    gq << d_qa, 0.5 * d_qb, 0.5 * d_qb, d_qc;
    const Eigen::Matrix2d g2 = -q * gq * q;  // dL/dΣ2D (symmetric)
    Eigen::Matrix3d sc;
    sc << ch.sigma[0], ch.sigma[1], ch.sigma[2], ch.sigma[1], ch.sigma[3], ch.sigma[4], ch.sigma[2], ch.sigma[4],
        ch.sigma[5];
    const Eigen::Matrix3d gsc = j.transpose() * g2 * j;
    const Eigen::Matrix<double, 2, 3> gj = 2.0 * g2 * j * sc;
    Eigen::Vector3d gt;
    gt.x() = d_u * fx * iz + gj(0, 2) * (-fx * iz2);
    gt.y() = d_v * fy * iz + gj(1, 2) * (-fy * iz2);
    gt.z() = -d_u * fx * x * iz2 - d_v * fy * y * iz2 + gj(0, 0) * (-fx * iz2) + gj(0, 2) * (2.0 * fx * x * iz2 * iz) +
             gj(1, 1) * (-fy * iz2) + gj(1, 2) * (2.0 * fy * y * iz2 * iz) + a[9];
    g.means.row(i) = (s.w_rot.transpose() * gt).transpose();
    SetCovarianceGradient(g.covariances, i, s.w_rot.transpose() * gsc * s.w_rot);
  };
  ForRange(pool_, n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) per_gaussian(i);
  });
  return g;
}

}  // namespace hoi::splat
