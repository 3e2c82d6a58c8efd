// OBJ reader (hoi::mesh::ParseObjText + Validate): any input gives a mesh or a hoi::Error.
#include <cstdint>
#include <string_view>

#include "hoi/core/error.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/mesh/triangle_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const hoi::mesh::TriangleMesh m =
        hoi::mesh::ParseObjText(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.obj");
    m.Validate("fuzz.obj");
  } catch (const hoi::Error&) {
  }
  return 0;
}
