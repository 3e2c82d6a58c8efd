#pragma once
// Internal: a float matrix stored in row blocks of 32 for a bandwidth-bound GEMV
// (out[r] += Σ_k M[r,k]·c[k]). Layout: block b, column k, row-in-block i at
// ((b·cols + k)·32 + i). Products are summed in float over chunks of 8 columns and the chunk
// sums in double, so a 486-column product keeps ~1e-7 relative accuracy.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <vector>

namespace hoi::body::internal {

constexpr int kBlockRows = 32;

class BlockedMatrix {
 public:
  BlockedMatrix() = default;
  // `row_major` holds rows×cols values, element (r, k) at r·cols + k; rounded to float.
  BlockedMatrix(const double* row_major, int rows, int cols);
  // Columns [col_start, col_start + count) of a row-major rows × total_cols float32 or
  // float64 buffer (`bytes`, little-endian). Returns false if a value is not finite.
  static bool FromColumns(const std::uint8_t* bytes, bool is_float32, int rows, int total_cols, int col_start,
                          int count, BlockedMatrix* out);
  BlockedMatrix(const BlockedMatrix& other) : BlockedMatrix() { *this = other; }
  BlockedMatrix& operator=(const BlockedMatrix& other);

  int Rows() const { return rows_; }
  int Cols() const { return cols_; }
  int NumBlocks() const { return num_blocks_; }
  // Rows padded to a multiple of 32 (size of the `out` buffers).
  int PaddedRows() const { return num_blocks_ * kBlockRows; }
  float At(int r, int k) const {
    return data_[(static_cast<std::size_t>(r / kBlockRows) * cols_ + k) * kBlockRows + r % kBlockRows];
  }

  // out[0..PaddedRows) += M[:, k_begin:k_end] · coeffs[0..k_end-k_begin).
  void MultiplyAdd(int k_begin, int k_end, const float* coeffs, double* out) const;

 private:
  struct Free {
    void operator()(float* p) const { ::operator delete[](p, std::align_val_t(64)); }
  };
  int rows_ = 0, cols_ = 0, num_blocks_ = 0;
  std::size_t size_ = 0;
  std::unique_ptr<float[], Free> data_;
};

// The same product with all-zero groups of `group_size` consecutive columns skipped per row
// block (pose correctives: 9 columns per joint, often zero away from the joint). The packed
// data holds only the non-zero groups; a dense matrix costs the same as BlockedMatrix.
class GroupSparseBlocked {
 public:
  GroupSparseBlocked() = default;
  GroupSparseBlocked(const BlockedMatrix& dense, int group_size);
  // out[0..PaddedRows) += M · coeffs[0..cols) (coeffs padded to whole groups).
  void MultiplyAdd(const float* coeffs, double* out) const;
  // out[0..cols) += Mᵀ · in[0..PaddedRows) (`in` rounded to float, float sums over each block of
  // 32 rows, added in double; `out` padded to whole groups).
  // Groups >= group_end are skipped (their outputs untouched).
  void TransposeMultiplyAdd(const double* in, double* out, int group_end = 1 << 30) const;
  int Cols() const { return cols_; }
  std::size_t StoredFloats() const { return size_; }

 private:
  struct Free {
    void operator()(float* p) const { ::operator delete[](p, std::align_val_t(64)); }
  };
  int rows_ = 0, cols_ = 0, group_size_ = 1, num_blocks_ = 0;
  std::size_t size_ = 0;
  std::vector<std::size_t> block_offset_;  // per block, first float in data_
  std::vector<int> group_begin_;           // per block, first entry in groups_ (num_blocks + 1)
  std::vector<int> groups_;                // non-zero group ids
  std::unique_ptr<float[], Free> data_;
};

}  // namespace hoi::body::internal
