#include "hoi/geometry/mesh_geodesic.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

#include "hoi/core/error.h"

namespace hoi::geometry {

std::vector<double> EdgeGraphDistances(const Points& vertices, const Faces& faces, const std::vector<int>& sources) {
  const int n = static_cast<int>(vertices.rows());
  // Adjacency from the triangles' edges (an edge shared by two triangles appears twice; harmless).
  std::vector<std::vector<std::pair<int, double>>> adjacent(static_cast<std::size_t>(n));
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      HOI_CHECK(a >= 0 && a < n && b >= 0 && b < n, "edge graph: face {} has a vertex index outside [0, {})", f, n);
      const double w = (vertices.row(a) - vertices.row(b)).norm();
      adjacent[static_cast<std::size_t>(a)].emplace_back(b, w);
      adjacent[static_cast<std::size_t>(b)].emplace_back(a, w);
    }
  }
  std::vector<double> dist(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int s : sources) {
    HOI_CHECK(s >= 0 && s < n, "edge graph: source vertex {} is outside [0, {})", s, n);
    dist[static_cast<std::size_t>(s)] = 0;
    queue.emplace(0.0, s);
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    for (const auto& [u, w] : adjacent[static_cast<std::size_t>(v)]) {
      if (d + w < dist[static_cast<std::size_t>(u)]) {
        dist[static_cast<std::size_t>(u)] = d + w;
        queue.emplace(d + w, u);
      }
    }
  }
  return dist;
}

}  // namespace hoi::geometry
