// Mask and image readers: the header size (hoi::image::HeaderImageSize) and ReadMask /
// ReadDepth with a 4-megapixel limit (as import uses --max-image-pixels). Any input gives an
// image or a hoi::Error.
#include <cstdint>
#include <span>

#include "fuzz_util.h"
#include "hoi/core/error.h"
#include "hoi/image/image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)hoi::image::HeaderImageSize(std::span<const std::uint8_t>(data, size));
  const auto path = hoi::fuzz::InputFile(data, size, "mask.png");
  constexpr std::int64_t kPixels = 4'000'000;
  try {
    (void)hoi::image::ReadMask(path, kPixels);
  } catch (const hoi::Error&) {
  }
  try {
    (void)hoi::image::ReadDepth(path, {}, kPixels);
  } catch (const hoi::Error&) {
  }
  return 0;
}
