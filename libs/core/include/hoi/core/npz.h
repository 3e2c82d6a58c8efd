#pragma once
// NumPy .npy / .npz files: reading (format versions 1-3, stored or deflate zip entries,
// zip64 extra fields) and writing (np.save / np.savez layout, stored entries, fixed
// 1980-01-01 timestamps so equal inputs give byte-identical files).
// Supported element types: bool (|b1), signed/unsigned 8..64-bit integers, float32,
// float64, little or big endian; object arrays (|O) are skipped when reading archives.

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace hoi {

enum class NpyType { kBool, kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64, kFloat32, kFloat64 };

// Bytes per element of a type, and its NumPy descr string ("<f8", "|b1", ...).
int NpyTypeSize(NpyType type);
std::string NpyDescr(NpyType type);

// One array: C-order (row-major) elements in little-endian byte order.
struct NpyArray {
  NpyType type = NpyType::kFloat64;
  std::vector<std::int64_t> shape;  // empty = scalar (one element)
  std::vector<std::uint8_t> data;   // NumElements() * NpyTypeSize(type) bytes

  std::int64_t NumElements() const;
  // "(10475, 3)" style text for messages.
  std::string ShapeString() const;
  bool IsFloat() const { return type == NpyType::kFloat32 || type == NpyType::kFloat64; }
  bool IsInteger() const { return !IsFloat() && type != NpyType::kBool; }
  // Element values converted to double / int64 (bool -> 0/1). Integers above 2^63 wrap.
  std::vector<double> ToDoubles() const;
  std::vector<std::int64_t> ToInt64s() const;

  static NpyArray FromDoubles(std::vector<std::int64_t> shape, std::span<const double> values);
  static NpyArray FromFloats(std::vector<std::int64_t> shape, std::span<const float> values);
  static NpyArray FromInt64s(std::vector<std::int64_t> shape, std::span<const std::int64_t> values);
  static NpyArray FromInt32s(std::vector<std::int64_t> shape, std::span<const std::int32_t> values);
  static NpyArray FromUInt32s(std::vector<std::int64_t> shape, std::span<const std::uint32_t> values);
  static NpyArray FromBools(std::vector<std::int64_t> shape, const std::vector<bool>& values);
};

// Thrown-away object arrays are reported as this type by ParseNpy (data left empty).
struct NpyParseResult {
  NpyArray array;
  bool is_object = false;  // descr "|O": pickled data, not decoded
};

// Largest array (data bytes) read from a .npy file or .npz entry by default: 1 GiB (the
// SMPL-X model's largest array is about 120 MB). Sizes are checked before any allocation.
inline constexpr std::uint64_t kMaxNpyBytes = std::uint64_t{1} << 30;

// Parses one .npy file image; a shape whose data would not fit in `bytes` is refused before
// allocating (also when the element count overflows). `what` names the source in error messages (file and key).
NpyParseResult ParseNpy(std::span<const std::uint8_t> bytes, const std::string& what);
// The .npy file image of an array (format 1.0, header padded so data starts at a multiple of 64).
std::string SerializeNpy(const NpyArray& array);

// Reads a single .npy file; throws hoi::Error naming the file (object arrays are an error
// here; so is a file over max_bytes).
NpyArray ReadNpy(const std::filesystem::path& path, std::uint64_t max_bytes = kMaxNpyBytes);
// Writes a single .npy file atomically.
void WriteNpy(const std::filesystem::path& path, const NpyArray& array);

// The arrays of an .npz archive, by key (entry name without ".npy").
class NpzFile {
 public:
  // Reads every entry. Throws hoi::Error naming the file for a missing file, a file that is
  // not a zip archive, a truncated or corrupt archive, an entry whose CRC-32 does not match,
  // an entry claiming more than max_entry_bytes (or more than its compressed size can hold),
  // or a malformed .npy entry (naming the key). Claimed sizes are checked before allocating.
  static NpzFile Read(const std::filesystem::path& path, std::uint64_t max_entry_bytes = kMaxNpyBytes);
  // The same for an archive in memory; `label` names it in messages.
  static NpzFile ReadBytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& label,
                           std::uint64_t max_entry_bytes = kMaxNpyBytes);
  // An archive held in memory (e.g. generated); `label` stands for the file name in messages.
  static NpzFile FromArrays(std::map<std::string, NpyArray> arrays, const std::filesystem::path& label);

  bool Has(const std::string& key) const { return arrays_.count(key) > 0; }
  // Throws hoi::Error "<file>: missing key '<key>'" when absent (also for skipped object keys,
  // with a note that the key holds pickled objects).
  const NpyArray& Get(const std::string& key) const;
  // Get() plus a shape check: `expected` entries of -1 match any size. Throws naming the
  // file, the key, the expected and the actual shape.
  const NpyArray& Get(const std::string& key, const std::vector<std::int64_t>& expected) const;
  std::vector<std::string> Keys() const;
  const std::vector<std::string>& SkippedObjectKeys() const { return skipped_; }
  const std::filesystem::path& Path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::map<std::string, NpyArray> arrays_;
  std::vector<std::string> skipped_;
};

enum class NpzCompression {
  kStored,   // np.savez: zip method 0 (hand-written, no extra fields)
  kDeflate,  // np.savez_compressed: zip method 8 (written with libzip)
};
// Writes an .npz archive like np.savez / np.savez_compressed: entries "<key>.npy" in the
// given order, timestamps 1980-01-01 00:00; atomically. Deterministic bytes.
void WriteNpz(const std::filesystem::path& path, const std::vector<std::pair<std::string, NpyArray>>& arrays,
              NpzCompression compression = NpzCompression::kStored);
// The archive bytes WriteNpz would write.
std::string SerializeNpz(const std::vector<std::pair<std::string, NpyArray>>& arrays,
                         NpzCompression compression = NpzCompression::kStored);

}  // namespace hoi
