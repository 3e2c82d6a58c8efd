// Area-uniform surface sampling. Random numbers come straight from std::mt19937_64's raw
// 64-bit output (fully specified by the standard), turned into doubles by hand, so the same
// seed gives the same samples on every platform and standard library.

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh {

namespace {
// Uniform double in [0, 1) from the top 53 bits.
inline double UnitDouble(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

SurfaceSamples SampleSurface(const TriangleMesh& mesh, int count, std::uint64_t seed) {
  HOI_CHECK(count >= 0, "SampleSurface: count must be >= 0, got {}", count);
  HOI_CHECK(mesh.NumFaces() > 0, "SampleSurface: mesh has no faces");
  const int nf = mesh.NumFaces();
  std::vector<double> cumulative(static_cast<std::size_t>(nf));
  double total = 0;
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[static_cast<std::size_t>(f)] = total;
  }
  HOI_CHECK(total > 0 && std::isfinite(total), "SampleSurface: mesh has zero (or non-finite) surface area");
  std::mt19937_64 rng(seed);
  SurfaceSamples s;
  s.points.resize(count, 3);
  s.faces.resize(count);
  s.barycentric.resize(count, 3);
  for (int i = 0; i < count; ++i) {
    const double u = UnitDouble(rng) * total;
    int f = static_cast<int>(std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin());
    f = std::min(f, nf - 1);
    // Zero-area faces cannot be chosen: upper_bound skips equal cumulative values.
    const double r1 = std::sqrt(UnitDouble(rng));
    const double r2 = UnitDouble(rng);
    const double b0 = 1.0 - r1, b1 = r1 * (1.0 - r2), b2 = r1 * r2;
    s.faces(i) = f;
    s.barycentric.row(i) << b0, b1, b2;
    s.points.row(i) = b0 * mesh.vertices.row(mesh.faces(f, 0)) + b1 * mesh.vertices.row(mesh.faces(f, 1)) +
                      b2 * mesh.vertices.row(mesh.faces(f, 2));
  }
  return s;
}

}  // namespace hoi::mesh
