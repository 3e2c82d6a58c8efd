#include "hoi/mesh/primitives.h"

#include <cmath>
#include <map>
#include <vector>

#include "hoi/core/error.h"

namespace hoi::mesh {

TriangleMesh MakeBox(const Eigen::Vector3d& half) {
  HOI_CHECK((half.array() > 0).all(), "MakeBox: half extents must be > 0");
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) << ((i & 1) ? half.x() : -half.x()), ((i & 2) ? half.y() : -half.y()),
        ((i & 4) ? half.z() : -half.z());
  }
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return m;
}

TriangleMesh MakeIcosphere(int level, double radius) {
  HOI_CHECK(level >= 0 && level <= 8, "MakeIcosphere: level must be in [0, 8], got {}", level);
  HOI_CHECK(radius > 0, "MakeIcosphere: radius must be > 0");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    g.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  TriangleMesh m;
  m.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = radius * v[i].transpose();
  m.faces.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.faces.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

TriangleMesh MakeGrid(int n, double spacing) {
  HOI_CHECK(n >= 2 && spacing > 0, "MakeGrid: need n >= 2 and spacing > 0, got {} and {}", n, spacing);
  TriangleMesh m;
  m.vertices.resize(n * n, 3);
  m.faces.resize(2 * (n - 1) * (n - 1), 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.vertices.row(i + n * j) << i * spacing, j * spacing, 0;
  int f = 0;
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = i + n * j;
      m.faces.row(f++) << a, a + 1, a + 1 + n;
      m.faces.row(f++) << a, a + 1 + n, a + n;
    }
  }
  return m;
}

TriangleMesh MakeOpenCylinder(int segments, int rings, double radius, double height) {
  HOI_CHECK(segments >= 3 && rings >= 2 && radius > 0 && height > 0,
            "MakeOpenCylinder: need segments >= 3, rings >= 2, radius and height > 0");
  TriangleMesh m;
  m.vertices.resize(segments * rings, 3);
  m.faces.resize(2 * segments * (rings - 1), 3);
  auto id = [&](int s, int k) { return (s % segments) + segments * k; };
  for (int k = 0; k < rings; ++k) {
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.vertices.row(id(s, k)) << radius * std::cos(a), radius * std::sin(a), height * k / (rings - 1);
    }
  }
  int f = 0;
  for (int k = 0; k + 1 < rings; ++k) {
    for (int s = 0; s < segments; ++s) {
      m.faces.row(f++) << id(s, k), id(s + 1, k), id(s + 1, k + 1);
      m.faces.row(f++) << id(s, k), id(s + 1, k + 1), id(s, k + 1);
    }
  }
  return m;
}

}  // namespace hoi::mesh
