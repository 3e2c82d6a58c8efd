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

// The same distances by fast marching on the triangles (Kimmel & Sethian's ordering, Dijkstra's
// heap): a vertex's distance comes either along an edge, as above, or across a triangle whose
// other two vertices are final — their distances place a virtual source in the triangle's
// unfolded plane (the intersection of the two circles, on the far side of their edge) and, when
// the straight line from it to the vertex crosses that edge, the vertex gets its length.
// Exact on a flat mesh from one source whatever the direction (a straight line in the plane), where
// the edge graph is up to 41 % long; on an icosphere (level 4) against the great circle 0.31 % short
// on average and at most 1.3 % (the polyhedron's chords run inside the sphere), where the edge graph
// is 8.5 % long on average and up to 23 % (mesh_geodesic_test.cc). On curved meshes it is not a
// bound either way, and where the fronts of two sources meet the virtual source mixes them and
// can come out short (0.63 % on a cylinder, GeodesicContactError's test). O(F log V). Same
// contract as EdgeGraphDistances.
std::vector<double> FastMarchingDistances(const Points& vertices, const Faces& faces, const std::vector<int>& sources);

}  // namespace hoi::geometry
