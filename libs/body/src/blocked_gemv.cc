#include "blocked_gemv.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define HOI_BODY_X86 1
#endif

namespace hoi::body::internal {

BlockedMatrix::BlockedMatrix(const double* row_major, int rows, int cols)
    : rows_(rows), cols_(cols), num_blocks_((rows + kBlockRows - 1) / kBlockRows) {
  size_ = static_cast<std::size_t>(num_blocks_) * cols_ * kBlockRows;
  data_.reset(
      static_cast<float*>(::operator new[](std::max<std::size_t>(size_, 1) * sizeof(float), std::align_val_t(64))));
  std::fill(data_.get(), data_.get() + size_, 0.0f);
  for (int r = 0; r < rows; ++r) {
    const std::size_t b = r / kBlockRows, i = r % kBlockRows;
    const double* src = row_major + static_cast<std::size_t>(r) * cols;
    for (int k = 0; k < cols; ++k) data_[(b * cols_ + k) * kBlockRows + i] = static_cast<float>(src[k]);
  }
}

bool BlockedMatrix::FromColumns(const std::uint8_t* bytes, bool is_float32, int rows, int total_cols, int col_start,
                                int count, BlockedMatrix* out) {
  BlockedMatrix& m = *out;
  m.rows_ = rows;
  m.cols_ = count;
  m.num_blocks_ = (rows + kBlockRows - 1) / kBlockRows;
  m.size_ = static_cast<std::size_t>(m.num_blocks_) * count * kBlockRows;
  m.data_.reset(
      static_cast<float*>(::operator new[](std::max<std::size_t>(m.size_, 1) * sizeof(float), std::align_val_t(64))));
  std::fill(m.data_.get(), m.data_.get() + m.size_, 0.0f);
  bool finite = true;
  for (int r = 0; r < rows; ++r) {
    const std::size_t b = r / kBlockRows, i = r % kBlockRows;
    float* dst = m.data_.get() + b * count * kBlockRows + i;
    const std::size_t src0 = static_cast<std::size_t>(r) * total_cols + col_start;
    for (int k = 0; k < count; ++k) {
      float x;
      if (is_float32) {
        std::memcpy(&x, bytes + (src0 + k) * 4, 4);
      } else {
        double dv;
        std::memcpy(&dv, bytes + (src0 + k) * 8, 8);
        x = static_cast<float>(dv);
        finite = finite && std::isfinite(dv);
      }
      finite = finite && std::isfinite(x);
      dst[static_cast<std::size_t>(k) * kBlockRows] = x;
    }
  }
  return finite;
}

BlockedMatrix& BlockedMatrix::operator=(const BlockedMatrix& other) {
  if (this == &other) return *this;
  rows_ = other.rows_;
  cols_ = other.cols_;
  num_blocks_ = other.num_blocks_;
  size_ = other.size_;
  data_.reset(
      static_cast<float*>(::operator new[](std::max<std::size_t>(size_, 1) * sizeof(float), std::align_val_t(64))));
  if (size_) std::memcpy(data_.get(), other.data_.get(), size_ * sizeof(float));
  return *this;
}

namespace {

constexpr int kChunk = 8;

void KernelGeneric(const float* blocks, int cols, int num_blocks, int k_begin, int k_end, const float* c, double* out) {
  for (int b = 0; b < num_blocks; ++b) {
    const float* base = blocks + static_cast<std::size_t>(b) * cols * kBlockRows;
    double* o = out + static_cast<std::size_t>(b) * kBlockRows;
    for (int k0 = k_begin; k0 < k_end; k0 += kChunk) {
      const int k1 = std::min(k0 + kChunk, k_end);
      float acc[kBlockRows] = {};
      for (int k = k0; k < k1; ++k) {
        const float ck = c[k - k_begin];
        const float* p = base + static_cast<std::size_t>(k) * kBlockRows;
        for (int i = 0; i < kBlockRows; ++i) acc[i] += p[i] * ck;
      }
      for (int i = 0; i < kBlockRows; ++i) o[i] += acc[i];
    }
  }
}

#ifdef HOI_BODY_X86
// Adds Σ_k column_k · c[k] for `count` consecutive 32-row columns at p into d (32 doubles).
__attribute__((target("avx2,fma"), always_inline)) inline void RunAvx2(const float* p, const float* c, int count,
                                                                       __m256d* d) {
  int k = 0;
  while (k < count) {
    const int kend = std::min(k + kChunk, count);
    __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0, b0 = a0, b1 = a0, b2 = a0, b3 = a0;
    for (; k + 1 < kend; k += 2) {
      const __m256 c0 = _mm256_broadcast_ss(c + k);
      const __m256 c1 = _mm256_broadcast_ss(c + k + 1);
      a0 = _mm256_fmadd_ps(_mm256_load_ps(p), c0, a0);
      a1 = _mm256_fmadd_ps(_mm256_load_ps(p + 8), c0, a1);
      a2 = _mm256_fmadd_ps(_mm256_load_ps(p + 16), c0, a2);
      a3 = _mm256_fmadd_ps(_mm256_load_ps(p + 24), c0, a3);
      b0 = _mm256_fmadd_ps(_mm256_load_ps(p + 32), c1, b0);
      b1 = _mm256_fmadd_ps(_mm256_load_ps(p + 40), c1, b1);
      b2 = _mm256_fmadd_ps(_mm256_load_ps(p + 48), c1, b2);
      b3 = _mm256_fmadd_ps(_mm256_load_ps(p + 56), c1, b3);
      p += 64;
    }
    if (k < kend) {
      const __m256 c0 = _mm256_broadcast_ss(c + k);
      a0 = _mm256_fmadd_ps(_mm256_load_ps(p), c0, a0);
      a1 = _mm256_fmadd_ps(_mm256_load_ps(p + 8), c0, a1);
      a2 = _mm256_fmadd_ps(_mm256_load_ps(p + 16), c0, a2);
      a3 = _mm256_fmadd_ps(_mm256_load_ps(p + 24), c0, a3);
      p += 32;
      ++k;
    }
    a0 = _mm256_add_ps(a0, b0);
    a1 = _mm256_add_ps(a1, b1);
    a2 = _mm256_add_ps(a2, b2);
    a3 = _mm256_add_ps(a3, b3);
    d[0] = _mm256_add_pd(d[0], _mm256_cvtps_pd(_mm256_castps256_ps128(a0)));
    d[1] = _mm256_add_pd(d[1], _mm256_cvtps_pd(_mm256_extractf128_ps(a0, 1)));
    d[2] = _mm256_add_pd(d[2], _mm256_cvtps_pd(_mm256_castps256_ps128(a1)));
    d[3] = _mm256_add_pd(d[3], _mm256_cvtps_pd(_mm256_extractf128_ps(a1, 1)));
    d[4] = _mm256_add_pd(d[4], _mm256_cvtps_pd(_mm256_castps256_ps128(a2)));
    d[5] = _mm256_add_pd(d[5], _mm256_cvtps_pd(_mm256_extractf128_ps(a2, 1)));
    d[6] = _mm256_add_pd(d[6], _mm256_cvtps_pd(_mm256_castps256_ps128(a3)));
    d[7] = _mm256_add_pd(d[7], _mm256_cvtps_pd(_mm256_extractf128_ps(a3, 1)));
  }
}

__attribute__((target("avx2,fma"))) void KernelAvx2(const float* blocks, int cols, int num_blocks, int k_begin,
                                                    int k_end, const float* c, double* out) {
  for (int b = 0; b < num_blocks; ++b) {
    const float* p = blocks + (static_cast<std::size_t>(b) * cols + k_begin) * kBlockRows;
    double* o = out + static_cast<std::size_t>(b) * kBlockRows;
    __m256d d[8];
    for (int j = 0; j < 8; ++j) d[j] = _mm256_loadu_pd(o + 4 * j);
    RunAvx2(p, c, k_end - k_begin, d);
    for (int j = 0; j < 8; ++j) _mm256_storeu_pd(o + 4 * j, d[j]);
  }
}

__attribute__((target("avx2,fma"))) void GroupKernelAvx2(const float* packed, const std::size_t* block_offset,
                                                         const int* group_begin, const int* groups, int group_size,
                                                         int num_blocks, const float* c, double* out) {
  for (int b = 0; b < num_blocks; ++b) {
    const float* p = packed + block_offset[b];
    double* o = out + static_cast<std::size_t>(b) * kBlockRows;
    __m256d d[8];
    for (int j = 0; j < 8; ++j) d[j] = _mm256_loadu_pd(o + 4 * j);
    for (int e = group_begin[b]; e < group_begin[b + 1]; ++e) {
      RunAvx2(p, c + static_cast<std::size_t>(groups[e]) * group_size, group_size, d);
      p += static_cast<std::size_t>(group_size) * kBlockRows;
    }
    for (int j = 0; j < 8; ++j) _mm256_storeu_pd(o + 4 * j, d[j]);
  }
}

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#endif

}  // namespace

void BlockedMatrix::MultiplyAdd(int k_begin, int k_end, const float* coeffs, double* out) const {
  k_begin = std::max(k_begin, 0);
  k_end = std::min(k_end, cols_);
  if (k_end <= k_begin || num_blocks_ == 0) return;
#ifdef HOI_BODY_X86
  if (HasAvx2()) {
    KernelAvx2(data_.get(), cols_, num_blocks_, k_begin, k_end, coeffs, out);
    return;
  }
#endif
  KernelGeneric(data_.get(), cols_, num_blocks_, k_begin, k_end, coeffs, out);
}

GroupSparseBlocked::GroupSparseBlocked(const BlockedMatrix& dense, int group_size)
    : rows_(dense.Rows()), cols_(dense.Cols()), group_size_(group_size), num_blocks_(dense.NumBlocks()) {
  const int num_groups = (cols_ + group_size - 1) / group_size;
  group_begin_.assign(1, 0);
  block_offset_.clear();
  std::vector<float> packed;
  for (int b = 0; b < num_blocks_; ++b) {
    block_offset_.push_back(packed.size());
    for (int g = 0; g < num_groups; ++g) {
      bool nonzero = false;
      for (int k = g * group_size; k < std::min(cols_, (g + 1) * group_size) && !nonzero; ++k) {
        for (int i = 0; i < kBlockRows && !nonzero; ++i) {
          const int r = b * kBlockRows + i;
          nonzero = r < rows_ && dense.At(r, k) != 0.0f;
        }
      }
      if (!nonzero) continue;
      groups_.push_back(g);
      for (int k = g * group_size; k < (g + 1) * group_size; ++k) {
        for (int i = 0; i < kBlockRows; ++i) {
          const int r = b * kBlockRows + i;
          packed.push_back(r < rows_ && k < cols_ ? dense.At(r, k) : 0.0f);
        }
      }
    }
    group_begin_.push_back(static_cast<int>(groups_.size()));
  }
  size_ = packed.size();
  data_.reset(
      static_cast<float*>(::operator new[](std::max<std::size_t>(size_, 1) * sizeof(float), std::align_val_t(64))));
  if (size_) std::memcpy(data_.get(), packed.data(), size_ * sizeof(float));
}

void GroupSparseBlocked::MultiplyAdd(const float* coeffs, double* out) const {
#ifdef HOI_BODY_X86
  if (HasAvx2()) {
    GroupKernelAvx2(data_.get(), block_offset_.data(), group_begin_.data(), groups_.data(), group_size_, num_blocks_,
                    coeffs, out);
    return;
  }
#endif
  for (int b = 0; b < num_blocks_; ++b) {
    const float* p = data_.get() + block_offset_[b];
    double* o = out + static_cast<std::size_t>(b) * kBlockRows;
    for (int e = group_begin_[b]; e < group_begin_[b + 1]; ++e) {
      const float* c = coeffs + static_cast<std::size_t>(groups_[e]) * group_size_;
      float acc[kBlockRows] = {};
      for (int k = 0; k < group_size_; ++k, p += kBlockRows) {
        for (int i = 0; i < kBlockRows; ++i) acc[i] += p[i] * c[k];
      }
      for (int i = 0; i < kBlockRows; ++i) o[i] += acc[i];
    }
  }
}

void GroupSparseBlocked::TransposeMultiplyAdd(const double* in, double* out, int group_end) const {
  // Per row block: float dot products of 32 rows in 8 lanes (vectorisable), added in double.
  std::vector<float> xf(static_cast<std::size_t>(num_blocks_) * kBlockRows);
  for (std::size_t i = 0; i < xf.size(); ++i) xf[i] = static_cast<float>(in[i]);
  for (int b = 0; b < num_blocks_; ++b) {
    const float* p = data_.get() + block_offset_[b];
    const float* x = xf.data() + static_cast<std::size_t>(b) * kBlockRows;
    for (int e = group_begin_[b]; e < group_begin_[b + 1]; ++e) {
      if (groups_[e] >= group_end) {
        p += static_cast<std::size_t>(group_size_) * kBlockRows;
        continue;
      }
      double* o = out + static_cast<std::size_t>(groups_[e]) * group_size_;
      for (int k = 0; k < group_size_; ++k, p += kBlockRows) {
        float lane[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        for (int i = 0; i < kBlockRows; i += 8)
          for (int l = 0; l < 8; ++l) lane[l] += p[i + l] * x[i + l];
        o[k] += static_cast<double>((lane[0] + lane[4]) + (lane[1] + lane[5])) +
                static_cast<double>((lane[2] + lane[6]) + (lane[3] + lane[7]));
      }
    }
  }
}

}  // namespace hoi::body::internal
