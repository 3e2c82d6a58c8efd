#pragma once
// FNV-1a, 64 bit: the cheap non-cryptographic content hash of hoikit (file and mesh-version
// content hashes "fnv1a64:…", store dumps, cache keys). Integrity against tampering uses
// Sha256Hex (sha256.h) instead.
#include <cstddef>
#include <cstdint>

namespace hoi {

inline constexpr std::uint64_t kFnv1a64Offset = 1469598103934665603ULL;

// Hash of `n` bytes at `data`, continuing from `h` (chain calls to hash several buffers).
inline std::uint64_t Fnv1a64(const void* data, std::size_t n, std::uint64_t h = kFnv1a64Offset) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

}  // namespace hoi
