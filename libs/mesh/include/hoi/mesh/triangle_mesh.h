#pragma once
// TriangleMesh and its file formats, volume, surface sampling and decimation.

#include <cstdint>
#include <filesystem>

#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sim3.h"

namespace hoi::mesh {

using geometry::Faces;
using geometry::Points;
// #V×3 per-vertex RGB in [0, 1] (float, row-major; defined in hoi/geometry/sim3.h).
using geometry::Colors;

struct TriangleMesh {
  Points vertices;  // #V×3 positions, metres (frame given by the owner)
  Faces faces;      // #F×3 vertex indices, 0-based, counter-clockwise seen from outside
  Colors colors;    // #V×3 in [0, 1], or 0 rows when the mesh has no colours

  int NumVertices() const { return static_cast<int>(vertices.rows()); }
  int NumFaces() const { return static_cast<int>(faces.rows()); }
  bool HasColors() const { return colors.rows() == vertices.rows() && colors.rows() > 0; }
  // A copy with every vertex moved by `t`.
  TriangleMesh Transformed(const geometry::Sim3& t) const;
  // Per-vertex mean; the "vertex centroid" used by the translation metric.
  Eigen::Vector3d VertexCentroid() const;
  // Throws hoi::Error naming `what` if faces index out of range or values are not finite.
  void Validate(const std::string& what) const;
};

// Reads .obj (v x y z [r g b], f with any of v, v/vt, v//vn, v/vt/vn, negative indices;
// polygons fanned) or .ply (ascii / binary little- or big-endian, vertex colours as uchar or
// float). Vertex i of the file is vertex i of the mesh. Both formats are read directly, not
// through assimp: assimp's OBJ importer keeps colours but splits/reorders vertices
// (libs/mesh/tests/assimp_obj_test.cc). Throws hoi::Error naming the file and line
// ("obj_annot1.obj:123: face index 99999 out of range ...") or PLY element on malformed input;
// an Open3D "# number of vertices: N" header that disagrees with the file reports truncation.
TriangleMesh ReadMesh(const std::filesystem::path& path);
// Writes .obj (with "v x y z r g b" when coloured; shortest round-trip decimal digits, so
// reading back is bit-exact) or .ply (binary little-endian, double x y z, float colours),
// atomically (hoi::WriteFileAtomic). Validates the mesh first.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

// Signed volume (divergence theorem), m³; positive for outward-oriented closed meshes.
double SignedVolume(const TriangleMesh& mesh);
// Total surface area, m².
double SurfaceArea(const TriangleMesh& mesh);

// Area-uniform surface samples: point = Σ barycentric·corner of face. Same seed, same samples
// on every platform (raw std::mt19937_64 output turned into doubles by hand).
struct SurfaceSamples {
  Points points;          // N×3
  Eigen::VectorXi faces;  // N face indices
  Points barycentric;     // N×3 barycentric coordinates
};
SurfaceSamples SampleSurface(const TriangleMesh& mesh, int count, std::uint64_t seed);

// Simplifies to about `target_vertices` (>= 4) vertices by quadric-error edge collapse; boundary
// edges are preserved by extra quadrics, collapses that would flip faces or break manifoldness are
// skipped (so the result can stay above the target), colours interpolated along each collapsed
// edge. Unreferenced vertices are dropped; remaining vertices keep their relative order.
TriangleMesh Decimate(const TriangleMesh& mesh, int target_vertices);

}  // namespace hoi::mesh
