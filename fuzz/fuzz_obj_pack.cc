// OBJ columns (hoi::mesh::PackObjText / UnpackObjText): every input packs to a form that unpacks
// to exactly the input, and any bytes given to the unpacker give text or a hoi::Error.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "hoi/core/error.h"
#include "hoi/mesh/obj_pack.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  if (const auto packed = hoi::mesh::PackObjText(input)) {
    if (hoi::mesh::UnpackObjText(*packed, "fuzz") != input) std::abort();  // not lossless: a finding
  }
  try {
    (void)hoi::mesh::UnpackObjText(input, "fuzz");
  } catch (const hoi::Error&) {
  }
  return 0;
}
