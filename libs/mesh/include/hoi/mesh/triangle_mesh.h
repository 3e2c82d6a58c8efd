#pragma once
// TriangleMesh and its file formats, volume, surface sampling and decimation.

#include <cstdint>
#include <filesystem>

#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sim3.h"

namespace hoi::mesh {

using geometry::Faces;
using geometry::Points;
// #V×3 per-vertex RGB in [0, 1].
using Colors = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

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

// Reads .obj (v x y z [r g b], f with any of v, v/vt, v//vn, v/vt/vn; polygons fanned) or
// .ply (ascii / binary little-endian, vertex colours as uchar or float). Vertex order kept.
// Throws hoi::Error naming the file and line/element on malformed or truncated input.
TriangleMesh ReadMesh(const std::filesystem::path& path);
// Writes .obj (with "v x y z r g b" when coloured) or .ply (binary), atomically.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

// Signed volume (divergence theorem), m³; positive for outward-oriented closed meshes.
double SignedVolume(const TriangleMesh& mesh);
// Total surface area, m².
double SurfaceArea(const TriangleMesh& mesh);

// Area-uniform surface samples: point = Σ barycentric·corner of face. Same seed, same samples.
struct SurfaceSamples {
  Points points;                 // N×3
  Eigen::VectorXi faces;         // N face indices
  Points barycentric;            // N×3 barycentric coordinates
};
SurfaceSamples SampleSurface(const TriangleMesh& mesh, int count, std::uint64_t seed);

// Simplifies to about `target_vertices` vertices (quadric edge collapse); keeps colours.
TriangleMesh Decimate(const TriangleMesh& mesh, int target_vertices);

}  // namespace hoi::mesh
