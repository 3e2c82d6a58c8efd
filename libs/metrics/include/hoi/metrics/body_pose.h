#pragma once
// Body-pose errors (docs/metrics.md §7): root-aligned mean per-joint / per-vertex
// position errors, and the errors of a predicted human against the reference human in one
// frame, plain and Procrustes-aligned (PA-), millimetres.

#include "hoi/geometry/sim3.h"

namespace hoi::metrics {

// Mean Euclidean distance between corresponding rows after subtracting each set's root
// point (pred_root from pred, gt_root from gt), in millimetres. Throws on a row-count
// mismatch or empty input.
double RootAlignedMeanError(const geometry::Points& pred, const Eigen::Vector3d& pred_root, const geometry::Points& gt,
                            const Eigen::Vector3d& gt_root);

struct BodyPoseErrors {
  double mpjpe_mm = 0;  // joints, root-aligned on joint `root_joint`
  double mpvpe_mm = 0;  // vertices, aligned on the same root joints
};
// pred_joints/gt_joints J×3, pred_vertices/gt_vertices V×3, metres. root_joint 0 = pelvis.
BodyPoseErrors ComputeBodyPoseErrors(const geometry::Points& pred_joints, const geometry::Points& pred_vertices,
                                     const geometry::Points& gt_joints, const geometry::Points& gt_vertices,
                                     int root_joint = 0);

// Mean Euclidean distance between corresponding rows (no alignment), millimetres. Throws on a
// row-count mismatch or empty input.
double MeanPointError(const geometry::Points& pred, const geometry::Points& gt);
// The same after the similarity (rotation, uniform scale, translation; geometry::UmeyamaFit)
// that maps `pred` best onto `gt` in the least-squares sense (PA- errors). Needs >= 3
// non-collinear rows.
double ProcrustesAlignedMeanError(const geometry::Points& pred, const geometry::Points& gt);

// A predicted human against the reference human, both in the same frame (metres), joints and
// vertices of the same model (rows correspond). Keys human_mpjpe_mm, human_pa_mpjpe_mm,
// human_mpvpe_mm, human_pa_mpvpe_mm (docs/metrics.md §7).
struct HumanPoseErrors {
  double mpjpe_mm = 0;     // mean joint error, no alignment
  double pa_mpjpe_mm = 0;  // after the joints' own Procrustes alignment
  double mpvpe_mm = 0;     // mean vertex error, no alignment
  double pa_mpvpe_mm = 0;  // after the vertices' own Procrustes alignment
};
HumanPoseErrors ComputeHumanPoseErrors(const geometry::Points& pred_joints, const geometry::Points& pred_vertices,
                                       const geometry::Points& gt_joints, const geometry::Points& gt_vertices);

}  // namespace hoi::metrics
