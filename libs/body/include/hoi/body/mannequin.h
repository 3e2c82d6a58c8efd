#pragma once
// A procedural mannequin in the real SMPL-X .npz format (real 55-joint tree, closed
// human-shaped surface of a few thousand vertices, smooth skinning weights, simple shape and
// pose blend shapes). Deterministic: the same options give byte-identical files.
// Geometry: T-pose, metres, +x = body's left, +y up, +z forward, floor at y = -1.30 and the
// pelvis near (0, -0.35, 0) as in SMPL-X; about 5,500 vertices (surface nets at 2 cm on a
// smooth union of capsules/ellipsoids: torso, head with nose/ears/chin, arms, mitten hands
// with a thumb, legs, feet); a closed, outward-oriented 2-manifold.
// Rig: weights from distance to the bones (<= 4 joints per vertex; eye joints unweighted),
// J_regressor rows = minimum-norm affine weights of the 24 nearest vertices (sum 1),
// shape columns 0..9 = size, girth, belly, shoulder width, leg length, arm length, head size,
// hip width, chest depth, neck length; expression columns 300..309 = face deformations;
// pose correctives bulge the skin at joint blends; hand PCA = orthonormal DCT rows.
// Not written: the pickled object keys joint2num / part2num (loaders skip them anyway).

#include <filesystem>

namespace hoi::body {

struct MannequinOptions {
  double height_m = 1.72;
  int num_betas = 10;  // shape columns with content, 0..10 (written in a 300 + 100 layout)
};

// Writes the model file atomically, in the np.savez_compressed layout (deflate entries; the
// blend-shape arrays are float32 and mostly zero, so the file stays small).
void WriteMannequinModel(const std::filesystem::path& npz_path, const MannequinOptions& options = {});

}  // namespace hoi::body
