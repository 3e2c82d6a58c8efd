#pragma once
// The OBJ reader and writer of ReadMesh/WriteMesh on text in memory (e.g. a mesh kept in a
// database): the same format, checks and bit-exact round trip.

#include <string>
#include <string_view>

#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh {

// Parses OBJ text; `name` prefixes error messages ("<name>:12: malformed vertex line …").
TriangleMesh ParseObjText(std::string_view text, const std::string& name);
// OBJ text of the mesh (validated first), as WriteMesh writes a .obj file.
std::string FormatObjText(const TriangleMesh& mesh);

}  // namespace hoi::mesh
