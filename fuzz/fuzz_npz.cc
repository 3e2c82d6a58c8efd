// .npy / .npz readers (hoi::ParseNpy, hoi::NpzFile::ReadBytes with a 64 MB entry limit, so
// a claimed size can never make it allocate more): any input gives arrays or a hoi::Error.
#include <cstdint>
#include <span>

#include "hoi/core/error.h"
#include "hoi/core/npz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    const hoi::NpyParseResult r = hoi::ParseNpy(bytes, "fuzz.npy");
    if (!r.is_object) (void)r.array.ToDoubles();
  } catch (const hoi::Error&) {
  }
  try {
    const hoi::NpzFile z = hoi::NpzFile::ReadBytes(bytes, "fuzz.npz", std::uint64_t{64} << 20);
    for (const auto& key : z.Keys()) (void)z.Get(key).ToInt64s();
  } catch (const hoi::Error&) {
  }
  return 0;
}
