#include "hoi/mesh/triangle_mesh.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "hoi/core/error.h"
#include "mesh_io_internal.h"

namespace hoi::mesh {

TriangleMesh TriangleMesh::Transformed(const geometry::Sim3& t) const {
  TriangleMesh m = *this;
  m.vertices = t.Apply(vertices);
  return m;
}

Eigen::Vector3d TriangleMesh::VertexCentroid() const {
  HOI_CHECK(vertices.rows() > 0, "VertexCentroid: mesh has no vertices");
  return vertices.colwise().mean().transpose();
}

void TriangleMesh::Validate(const std::string& what) const {
  HOI_CHECK(vertices.rows() > 0, "{}: mesh has no vertices", what);
  const int nv = NumVertices();
  for (Eigen::Index i = 0; i < vertices.rows(); ++i) {
    if (!vertices.row(i).allFinite())
      HOI_THROW("{}: vertex {} is not finite ({}, {}, {})", what, i, vertices(i, 0), vertices(i, 1), vertices(i, 2));
  }
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces(f, k) < 0 || faces(f, k) >= nv) {
        HOI_THROW("{}: face {} has vertex index {} out of range [0, {})", what, f, faces(f, k), nv);
      }
    }
  }
  if (colors.rows() != 0) {
    HOI_CHECK(colors.rows() == vertices.rows(), "{}: {} colours for {} vertices", what, colors.rows(), vertices.rows());
    for (Eigen::Index i = 0; i < colors.rows(); ++i) {
      if (!colors.row(i).allFinite()) HOI_THROW("{}: colour of vertex {} is not finite", what, i);
    }
  }
}

namespace {
std::string LowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}
}  // namespace

TriangleMesh ReadMesh(const std::filesystem::path& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".obj") return internal::ReadObj(path);
  if (ext == ".ply") return internal::ReadPly(path);
  HOI_THROW("{}: unsupported mesh format '{}' (expected .obj or .ply)", path.string(), ext);
}

void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh) {
  mesh.Validate(path.string());
  const std::string ext = LowerExtension(path);
  if (ext == ".obj") return internal::WriteObj(path, mesh);
  if (ext == ".ply") return internal::WritePly(path, mesh);
  HOI_THROW("{}: unsupported mesh format '{}' (expected .obj or .ply)", path.string(), ext);
}

double SignedVolume(const TriangleMesh& mesh) {
  double v = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    v += a.dot(b.cross(c));
  }
  return v / 6.0;
}

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

}  // namespace hoi::mesh
