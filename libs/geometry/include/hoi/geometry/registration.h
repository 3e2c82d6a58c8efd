#pragma once
// Similarity registration of two posed copies of one point set (e.g. the coarse and the
// annotated object mesh of an Open3DHOI sample), whose vertex orders may differ.

#include "hoi/geometry/sim3.h"

namespace hoi::geometry {

struct RegistrationOptions {
  bool with_scale = true;    // fit s (else s = 1)
  int max_iterations = 100;  // ICP iterations of the final stage
  // Metres per unit of RGB distance in the correspondence search; < 0: 0.25 × the RMS radius
  // of src about its centroid. Ignored without colours.
  double color_weight = -1;
  // Try PCA-axis rotations as starting points too (needed for large rotations; the identity
  // rotation, centroid and RMS-radius alignment is always tried).
  bool try_principal_axes = true;
  int num_threads = 0;  // 0: the shared pool (hoi::PoolForThreads); 1: this thread only
};

struct RegistrationResult {
  Sim3 dst_from_src;          // dst ≈ s·R·src + t (metres)
  double rms = 0;             // RMS distance between s·R·src_i + t and its match dst_j, metres
  int iterations = 0;         // ICP iterations used by the final stage
  bool converged = false;     // correspondences reached a fixed point before max_iterations
  Eigen::VectorXi dst_index;  // for each src row, the index of its matched dst row
  // True when dst_index is a permutation (equal sizes, every dst row matched exactly once):
  // with a small rms this means the inputs are one point set and the fit used exact pairs.
  bool one_to_one = false;
};

// Recovers dst ≈ s·R·src + t: initial alignment of centroids and RMS radii (plus PCA-axis
// candidates), then ICP with Umeyama (scale included) on nearest neighbours in position +
// colour space, with pairs farther than 3× the median distance down-weighted to zero, until the
// correspondences stop changing. Colours are optional (both or neither). Needs >= 3 points each.
RegistrationResult RegisterSimilarityDetailed(const Points& src, const Colors* src_colors, const Points& dst,
                                              const Colors* dst_colors, const RegistrationOptions& options = {});

// As RegisterSimilarityDetailed, returning the transform; `result` (optional) gets the rest.
Sim3 RegisterSimilarity(const Points& src, const Colors* src_colors, const Points& dst, const Colors* dst_colors,
                        const RegistrationOptions& options = {}, RegistrationResult* result = nullptr);

}  // namespace hoi::geometry
