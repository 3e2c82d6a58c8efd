#include "hoi/metrics/projection.h"

#include <opencv2/core.hpp>

#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/image/image.h"

namespace hoi::metrics {

namespace {

// §6: two empty images give 0.
double Iou(const cv::Mat& a, const cv::Mat& b) { return image::MaskIoU(a, b, /*both_empty=*/0.0); }

void CheckMask(const cv::Mat& m, const cv::Mat& ref, const char* what) {
  HOI_CHECK(!m.empty(), "projection IoU: {} is missing", what);
  HOI_CHECK(m.type() == CV_8UC1, "projection IoU: {} must be a grey 8-bit mask", what);
  image::CheckSameSize(m, ref.cols, ref.rows, what);
}

}  // namespace

cv::Mat Silhouette(const camera::PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world, int num_threads) {
  camera::RasterOptions options;
  options.num_threads = num_threads;
  return camera::Rasterize(camera, mesh_in_world, options).silhouette;
}

double MaskIoU(const cv::Mat& silhouette, const cv::Mat& mask, const char* what) {
  CheckMask(mask, silhouette, what);
  CheckMask(silhouette, mask, "silhouette");
  return Iou(silhouette, mask);
}

ProjectionIoU ProjectionIoUFromSilhouettes(const cv::Mat& human_silhouette, const cv::Mat& object_silhouette,
                                           const cv::Mat& human_mask, const cv::Mat& object_mask) {
  CheckMask(human_mask, human_mask, "human mask");
  CheckMask(object_mask, human_mask, "object mask");
  CheckMask(human_silhouette, human_mask, "human silhouette");
  CheckMask(object_silhouette, human_mask, "object silhouette");
  ProjectionIoU r;
  r.human = Iou(human_silhouette, human_mask);
  r.object = Iou(object_silhouette, object_mask);
  const cv::Mat both_sil = (human_silhouette > 127) | (object_silhouette > 127);
  const cv::Mat both_mask = (human_mask > 127) | (object_mask > 127);
  r.human_object = Iou(both_sil, both_mask);
  return r;
}

ProjectionIoU ComputeProjectionIoU(const camera::PinholeCamera& camera, const mesh::TriangleMesh& human_in_world,
                                   const mesh::TriangleMesh& object_in_world, const cv::Mat& human_mask,
                                   const cv::Mat& object_mask, int num_threads) {
  camera.Validate("camera");
  HOI_CHECK(!human_mask.empty() && !object_mask.empty(), "projection IoU: the sample has no {} mask",
            human_mask.empty() ? "human" : "object");
  image::CheckSameSize(human_mask, camera.width, camera.height, "human mask");
  image::CheckSameSize(object_mask, camera.width, camera.height, "object mask");
  return ProjectionIoUFromSilhouettes(Silhouette(camera, human_in_world, num_threads),
                                      Silhouette(camera, object_in_world, num_threads), human_mask, object_mask);
}

}  // namespace hoi::metrics
