#include "hoi/metrics/body_pose.h"

#include "hoi/core/error.h"

namespace hoi::metrics {

double RootAlignedMeanError(const geometry::Points& pred, const Eigen::Vector3d& pred_root, const geometry::Points& gt,
                            const Eigen::Vector3d& gt_root) {
  HOI_CHECK(pred.rows() == gt.rows(), "root-aligned error: {} predicted rows but {} reference rows", pred.rows(),
            gt.rows());
  HOI_CHECK(pred.rows() > 0, "root-aligned error: no points");
  double sum = 0;
  for (Eigen::Index i = 0; i < pred.rows(); ++i) {
    sum += ((pred.row(i).transpose() - pred_root) - (gt.row(i).transpose() - gt_root)).norm();
  }
  return 1000.0 * sum / static_cast<double>(pred.rows());
}

BodyPoseErrors ComputeBodyPoseErrors(const geometry::Points& pred_joints, const geometry::Points& pred_vertices,
                                     const geometry::Points& gt_joints, const geometry::Points& gt_vertices,
                                     int root_joint) {
  HOI_CHECK(root_joint >= 0 && root_joint < pred_joints.rows() && root_joint < gt_joints.rows(),
            "body-pose errors: root joint {} out of range ({} / {} joints)", root_joint, pred_joints.rows(),
            gt_joints.rows());
  const Eigen::Vector3d pr = pred_joints.row(root_joint).transpose();
  const Eigen::Vector3d gr = gt_joints.row(root_joint).transpose();
  BodyPoseErrors e;
  e.mpjpe_mm = RootAlignedMeanError(pred_joints, pr, gt_joints, gr);
  e.mpvpe_mm = RootAlignedMeanError(pred_vertices, pr, gt_vertices, gr);
  return e;
}

double MeanPointError(const geometry::Points& pred, const geometry::Points& gt) {
  return RootAlignedMeanError(pred, Eigen::Vector3d::Zero(), gt, Eigen::Vector3d::Zero());
}

double ProcrustesAlignedMeanError(const geometry::Points& pred, const geometry::Points& gt) {
  HOI_CHECK(pred.rows() == gt.rows(), "Procrustes-aligned error: {} predicted rows but {} reference rows", pred.rows(),
            gt.rows());
  HOI_CHECK(pred.rows() >= 3, "Procrustes-aligned error: {} points, need at least 3", pred.rows());
  const geometry::Sim3 gt_from_pred = geometry::UmeyamaFit(pred, gt, /*with_scale=*/true);
  HOI_CHECK(gt_from_pred.IsValid(), "Procrustes-aligned error: no alignment (degenerate points)");
  return MeanPointError(gt_from_pred.Apply(pred), gt);
}

HumanPoseErrors ComputeHumanPoseErrors(const geometry::Points& pred_joints, const geometry::Points& pred_vertices,
                                       const geometry::Points& gt_joints, const geometry::Points& gt_vertices) {
  HumanPoseErrors e;
  e.mpjpe_mm = MeanPointError(pred_joints, gt_joints);
  e.pa_mpjpe_mm = ProcrustesAlignedMeanError(pred_joints, gt_joints);
  e.mpvpe_mm = MeanPointError(pred_vertices, gt_vertices);
  e.pa_mpvpe_mm = ProcrustesAlignedMeanError(pred_vertices, gt_vertices);
  return e;
}

}  // namespace hoi::metrics
