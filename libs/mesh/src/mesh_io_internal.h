#pragma once
// Format-specific readers/writers behind ReadMesh/WriteMesh (not part of the public API).

#include <filesystem>
#include <string>
#include <string_view>

#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh::internal {

TriangleMesh ReadObj(const std::filesystem::path& path);
void WriteObj(const std::filesystem::path& path, const TriangleMesh& mesh);
TriangleMesh ParseObj(std::string_view text, const std::string& name);
std::string FormatObj(const TriangleMesh& mesh);
TriangleMesh ReadPly(const std::filesystem::path& path);
void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace hoi::mesh::internal
