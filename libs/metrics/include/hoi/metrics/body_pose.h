#pragma once
// Body-pose errors (schemas/metrics.md §7): root-aligned mean per-joint / per-vertex
// position errors, millimetres.

#include "hoi/geometry/sim3.h"

namespace hoi::metrics {

// Mean Euclidean distance between corresponding rows after subtracting each set's root
// point (pred_root from pred, gt_root from gt), in millimetres. Throws on a row-count
// mismatch or empty input.
double RootAlignedMeanError(const geometry::Points& pred, const Eigen::Vector3d& pred_root,
                            const geometry::Points& gt, const Eigen::Vector3d& gt_root);

struct BodyPoseErrors {
  double mpjpe_mm = 0;  // joints, root-aligned on joint `root_joint`
  double mpvpe_mm = 0;  // vertices, aligned on the same root joints
};
// pred_joints/gt_joints J×3, pred_vertices/gt_vertices V×3, metres. root_joint 0 = pelvis.
BodyPoseErrors ComputeBodyPoseErrors(const geometry::Points& pred_joints,
                                     const geometry::Points& pred_vertices,
                                     const geometry::Points& gt_joints,
                                     const geometry::Points& gt_vertices, int root_joint = 0);

}  // namespace hoi::metrics
