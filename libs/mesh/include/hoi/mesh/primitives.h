#pragma once
// Closed, outward-oriented (counter-clockwise seen from outside) primitive meshes, metres.

#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh {

// Axis-aligned box centred at the origin with half extents `half` (8 vertices, 12 faces).
TriangleMesh MakeBox(const Eigen::Vector3d& half);
// Icosphere of `radius` centred at the origin: 20·4^level faces, 10·4^level + 2 vertices.
TriangleMesh MakeIcosphere(int level, double radius = 1.0);

// Open surfaces (constructed meshes with known distances on them, for tests):
// An n×n flat grid of spacing `spacing` in the z = 0 plane, vertex (i, j) at (i, j, 0)·spacing with
// index i + n·j, each cell split along its (i, j)–(i+1, j+1) diagonal; n >= 2.
TriangleMesh MakeGrid(int n, double spacing);
// An open cylinder about the z axis from z = 0 to `height`: `rings` rings (>= 2) of `segments`
// (>= 3) vertices, vertex s of ring k at angle 2π·s/segments, index s + segments·k; each quad split
// along its (s, k)–(s+1, k+1) diagonal.
TriangleMesh MakeOpenCylinder(int segments, int rings, double radius, double height);

}  // namespace hoi::mesh
