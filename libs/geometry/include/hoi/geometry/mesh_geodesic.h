#pragma once
// Distances along a triangle mesh's surface, approximated on its edge graph (docs/metrics.md §8,
// DECO's geodesic error).

#include <vector>

#include "hoi/geometry/mesh_query.h"

namespace hoi::geometry {

// Shortest-path length from every vertex to the nearest of `sources` along the edges of the
// triangles (each edge weighted by its Euclidean length): multi-source Dijkstra, O(E log V).
// Units of `vertices`; +infinity for a vertex in no component with a source (and for every vertex
// when `sources` is empty). This is an upper bound of the geodesic distance on the polyhedral
// surface: exact where a shortest path runs along edges (a path along a row of a flat grid, the
// straight diagonal of a grid triangulated along that diagonal, a ring of a cylinder: the
// polygon's arc), longer where the true path crosses faces — on a flat grid triangulated along one
// diagonal a displacement (2, 1) cells costs √2 + 1 = 2.414 instead of √5 = 2.236 (+8.0 %); the
// worst direction, across the diagonals ((1, −1): 2 against √2), is +41 %; on an icosphere, against
// the great circle, +8.5 % on average and +23 % at most (mesh_geodesic_test.cc).
// `vertices` #V×3, `faces` #F×3 indices into it; throws hoi::Error on an index out of range.
std::vector<double> EdgeGraphDistances(const Points& vertices, const Faces& faces, const std::vector<int>& sources);

}  // namespace hoi::geometry
