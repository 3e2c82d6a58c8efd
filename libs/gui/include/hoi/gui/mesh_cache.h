#pragma once
// Decimated copies of meshes (the apps' drawing aids: wireframes, novel and six views),
// computed once per mesh content and kept on disk, so that reopening a sample — in this
// session, after a restart or by another annotator on the same machine — does not decimate
// again. Entries are binary PLY files named by a content key of the input mesh (FNV-1a 64 over
// its vertex, face and colour arrays) and the vertex budget; a file is written atomically and
// one that cannot be read is recomputed (and rewritten). Safe to use from several threads and
// processes at once: the worst case is computing the same entry twice.
#include <filesystem>
#include <string>

#include "hoi/mesh/triangle_mesh.h"

namespace hoi::gui {

class DecimationCache {
 public:
  // `dir` empty: no disk cache (every call decimates).
  explicit DecimationCache(std::filesystem::path dir = {});
  // The cache of a store: store::LocalDir(store, "cache")/decimated (<store>.cache/decimated
  // beside a .hoidb file).
  static DecimationCache ForStore(const std::filesystem::path& store);

  // mesh::Decimate(mesh, max_vertices); the mesh itself when max_vertices <= 0 or it has at most
  // max_vertices vertices.
  mesh::TriangleMesh Decimated(const mesh::TriangleMesh& mesh, int max_vertices) const;
  // "<16 hex digits>" of the mesh's arrays.
  static std::string ContentKey(const mesh::TriangleMesh& mesh);
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

}  // namespace hoi::gui
