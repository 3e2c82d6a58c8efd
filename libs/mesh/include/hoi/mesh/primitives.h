#pragma once
// Closed, outward-oriented (counter-clockwise seen from outside) primitive meshes, metres.

#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh {

// Axis-aligned box centred at the origin with half extents `half` (8 vertices, 12 faces).
TriangleMesh MakeBox(const Eigen::Vector3d& half);
// Icosphere of `radius` centred at the origin: 20·4^level faces, 10·4^level + 2 vertices.
TriangleMesh MakeIcosphere(int level, double radius = 1.0);

}  // namespace hoi::mesh
