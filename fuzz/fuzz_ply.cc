// PLY reader (hoi::mesh::ReadMesh on a .ply file): any input gives a mesh or a hoi::Error.
#include "fuzz_util.h"
#include "hoi/core/error.h"
#include "hoi/mesh/triangle_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hoi::fuzz::InputFile(data, size, "input.ply");
  try {
    hoi::mesh::ReadMesh(path).Validate("fuzz.ply");
  } catch (const hoi::Error&) {
  }
  return 0;
}
