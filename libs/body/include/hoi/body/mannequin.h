#pragma once
// A procedural mannequin in the real SMPL-X .npz format (real 55-joint tree, closed
// human-shaped surface of a few thousand vertices, smooth skinning weights, simple shape and
// pose blend shapes). Deterministic: the same options give byte-identical files.

#include <filesystem>

namespace hoi::body {

struct MannequinOptions {
  double height_m = 1.72;
  int num_betas = 10;         // shape columns with content (written in a 300 + 100 layout)
};

// Writes the model file atomically, in the np.savez_compressed layout (deflate entries; the
// blend-shape arrays are float32 and mostly zero, so the file stays small).
void WriteMannequinModel(const std::filesystem::path& npz_path, const MannequinOptions& options = {});

}  // namespace hoi::body
