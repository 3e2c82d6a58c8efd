#pragma once
// Procedural, closed, outward-oriented object meshes with per-vertex colours, built in a
// canonical object frame: metres, +y up, origin at the centre of the bounding box.

#include <string>
#include <vector>

#include "hoi/mesh/triangle_mesh.h"
#include "hoi/synth/random.h"

namespace hoi::synth {

enum class ShapeKind { kBox, kCylinder, kSphere, kTorus, kChair, kBag };

// "box", "cylinder", "sphere", "torus", "chair", "bag".
const char* ShapeName(ShapeKind kind);
const std::vector<ShapeKind>& AllShapeKinds();

// Axis-aligned box of the given full extents (metres), each face a `n`×`n` grid of quads.
mesh::TriangleMesh MakeBox(const Eigen::Vector3d& extents, int n = 6);
// Cylinder along y: `radius`, full `height` (metres), `segments` around, capped.
mesh::TriangleMesh MakeCylinder(double radius, double height, int segments = 32, int rings = 6);
// UV sphere of `radius` metres.
mesh::TriangleMesh MakeSphere(double radius, int segments = 32, int stacks = 16);
// Torus around the y axis: ring radius `major`, tube radius `minor` (metres).
mesh::TriangleMesh MakeTorus(double major, double minor, int segments = 40, int sides = 16);
// Concatenates meshes (faces re-indexed); colours kept when all have them.
mesh::TriangleMesh Concatenate(const std::vector<mesh::TriangleMesh>& parts);

// A procedural object of `kind` whose largest extent is `size` metres (0.1 to 1.5), with
// seeded vertex colours (a base hue and stripes), re-centred on its bounding box.
// `anchor` (optional, object frame) receives the point that touches the body first: the
// seat's top centre for a chair, the top of the handle for a bag, the centre otherwise.
mesh::TriangleMesh MakeShape(ShapeKind kind, double size, Rng& rng, Eigen::Vector3d* anchor = nullptr);

}  // namespace hoi::synth
