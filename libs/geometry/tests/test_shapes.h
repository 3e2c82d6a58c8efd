#pragma once
// Small closed meshes for the geometry tests (outward, counter-clockwise): the hoi::mesh
// primitives as plain vertex and face arrays.

#include <utility>

#include "hoi/geometry/mesh_query.h"
#include "hoi/mesh/primitives.h"

namespace hoi::geometry::testing {

struct Shape {
  Points vertices;
  Faces faces;
};

// Axis-aligned cube [-h, h]³, 8 vertices, 12 triangles.
inline Shape Cube(double h = 0.5) {
  mesh::TriangleMesh m = mesh::MakeBox(Eigen::Vector3d::Constant(h));
  return {std::move(m.vertices), std::move(m.faces)};
}

// Icosphere of radius r with `level` subdivisions: 20·4^level triangles.
inline Shape Icosphere(int level, double r = 1.0) {
  mesh::TriangleMesh m = mesh::MakeIcosphere(level, r);
  return {std::move(m.vertices), std::move(m.faces)};
}

}  // namespace hoi::geometry::testing
