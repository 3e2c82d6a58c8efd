#pragma once
// SHA-256 (FIPS 180-4) of bytes, as 64 lowercase hex digits: the content address of the
// store's blobs.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace hoi {

std::string Sha256Hex(std::span<const std::uint8_t> bytes);
inline std::string Sha256Hex(std::string_view bytes) {
  return Sha256Hex(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

}  // namespace hoi
