#include "hoi/gui/mesh_cache.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdint>
#include <system_error>

#include "hoi/core/hash.h"
#include "hoi/store/annotation_store.h"

namespace hoi::gui {

DecimationCache::DecimationCache(std::filesystem::path dir) : dir_(std::move(dir)) {}

DecimationCache DecimationCache::ForStore(const std::filesystem::path& store) {
  return DecimationCache(store::LocalDir(store.string(), "cache") / "decimated");
}

std::string DecimationCache::ContentKey(const mesh::TriangleMesh& m) {
  std::uint64_t h = kFnv1a64Offset;
  const std::int64_t sizes[3] = {m.vertices.rows(), m.faces.rows(), m.colors.rows()};
  h = Fnv1a64(sizes, sizeof(sizes), h);
  h = Fnv1a64(m.vertices.data(), sizeof(double) * static_cast<std::size_t>(m.vertices.size()), h);
  h = Fnv1a64(m.faces.data(), sizeof(int) * static_cast<std::size_t>(m.faces.size()), h);
  h = Fnv1a64(m.colors.data(), sizeof(float) * static_cast<std::size_t>(m.colors.size()), h);
  return fmt::format("{:016x}", h);
}

mesh::TriangleMesh DecimationCache::Decimated(const mesh::TriangleMesh& mesh, int max_vertices) const {
  if (max_vertices <= 0 || mesh.NumVertices() <= max_vertices) return mesh;
  if (dir_.empty()) return mesh::Decimate(mesh, max_vertices);
  const std::filesystem::path file = dir_ / fmt::format("{}-{}.ply", ContentKey(mesh), max_vertices);
  std::error_code ec;
  if (std::filesystem::exists(file, ec)) {
    try {
      return mesh::ReadMesh(file);
    } catch (const std::exception& e) {
      spdlog::warn("decimation cache: {} unreadable, recomputing: {}", file.string(), e.what());
    }
  }
  mesh::TriangleMesh out = mesh::Decimate(mesh, max_vertices);
  try {
    std::filesystem::create_directories(dir_);
    mesh::WriteMesh(file, out);
  } catch (const std::exception& e) {
    // A read-only folder still works, only without keeping the result.
    spdlog::warn("decimation cache: cannot write {}: {}", file.string(), e.what());
  }
  return out;
}

}  // namespace hoi::gui
