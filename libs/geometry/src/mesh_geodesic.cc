#include "hoi/geometry/mesh_geodesic.h"

#include <algorithm>
#include <cmath>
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

namespace {

// The distance at `c` through the triangle (a, b, c) from a virtual source placed by the final
// distances ta at a and tb at b (see FastMarchingDistances); +infinity when the circles do not
// meet or the straight line from the source to c misses the edge ab.
double UnfoldedDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, double ta,
                        double tb) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d ab = b - a;
  const double len = ab.norm();
  if (!(len > 0)) return kInf;
  const Eigen::Vector3d e = ab / len;
  const double cx = (c - a).dot(e);
  const double cy = ((c - a) - cx * e).norm();
  if (!(cy > 0)) return kInf;  // c on the line ab: no plane to unfold into
  const double sx = (ta * ta - tb * tb + len * len) / (2 * len);
  const double sy2 = ta * ta - sx * sx;
  if (sy2 < 0) return kInf;
  const double sy = -std::sqrt(sy2);  // the source lies on the other side of ab than c
  // Where the segment source → c crosses the line ab (y = 0).
  const double t = -sy / (cy - sy);
  const double x = sx + t * (cx - sx);
  const double slack = 1e-12 * len;
  if (x < -slack || x > len + slack) return kInf;
  return std::hypot(cx - sx, cy - sy);
}

}  // namespace

std::vector<double> FastMarchingDistances(const Points& vertices, const Faces& faces, const std::vector<int>& sources) {
  const int n = static_cast<int>(vertices.rows());
  std::vector<std::vector<int>> faces_of(static_cast<std::size_t>(n));
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = faces(f, k);
      HOI_CHECK(v >= 0 && v < n, "fast marching: face {} has a vertex index outside [0, {})", f, n);
      faces_of[static_cast<std::size_t>(v)].push_back(static_cast<int>(f));
    }
  }
  std::vector<double> dist(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::vector<char> done(static_cast<std::size_t>(n), 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int s : sources) {
    HOI_CHECK(s >= 0 && s < n, "fast marching: source vertex {} is outside [0, {})", s, n);
    dist[static_cast<std::size_t>(s)] = 0;
    queue.emplace(0.0, s);
  }
  auto offer = [&](int w, double d) {
    if (d < dist[static_cast<std::size_t>(w)]) {
      dist[static_cast<std::size_t>(w)] = d;
      queue.emplace(d, w);
    }
  };
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (done[static_cast<std::size_t>(v)] || d > dist[static_cast<std::size_t>(v)]) continue;
    done[static_cast<std::size_t>(v)] = 1;
    const Eigen::Vector3d pv = vertices.row(v).transpose();
    for (int f : faces_of[static_cast<std::size_t>(v)]) {
      int other[2], k = 0;
      for (int j = 0; j < 3; ++j)
        if (faces(f, j) != v) other[k++] = faces(f, j);
      if (k != 2) continue;  // a degenerate face naming v twice
      for (int j = 0; j < 2; ++j) {
        const int w = other[j], o = other[1 - j];
        if (done[static_cast<std::size_t>(w)]) continue;
        const Eigen::Vector3d pw = vertices.row(w).transpose();
        offer(w, d + (pw - pv).norm());
        if (done[static_cast<std::size_t>(o)]) {
          offer(w, UnfoldedDistance(pv, vertices.row(o).transpose(), pw, d, dist[static_cast<std::size_t>(o)]));
        }
      }
    }
  }
  return dist;
}

}  // namespace hoi::geometry
