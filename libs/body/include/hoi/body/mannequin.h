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

// Writes the model file (np.savez layout, stored entries) atomically.
void WriteMannequinModel(const std::filesystem::path& npz_path, const MannequinOptions& options = {});

}  // namespace hoi::body
