#pragma once
// Projection IoU of the human, the object and both against the image masks, at the image
// resolution with pixel centres at integer coordinates (docs/metrics.md §6).

#include <opencv2/core.hpp>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::metrics {

struct ProjectionIoU {
  double human = 0;         // silhouette(human) vs human mask
  double object = 0;        // silhouette(object) vs object mask
  double human_object = 0;  // silhouette(human) ∪ silhouette(object) vs human mask ∪ object mask
};

// Silhouette (CV_8UC1 0/255, camera size) of a mesh given in world coordinates.
cv::Mat Silhouette(const camera::PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world, int num_threads = 1);

// IoUs from silhouettes and masks (CV_8UC1, foreground > 127, all the same size; the error
// names the mismatching one). An IoU of two empty masks is 0.
ProjectionIoU ProjectionIoUFromSilhouettes(const cv::Mat& human_silhouette, const cv::Mat& object_silhouette,
                                           const cv::Mat& human_mask, const cv::Mat& object_mask);

// IoU of one silhouette against one mask (CV_8UC1, foreground > 127, the same size; the error
// names `what`); 0 when both are empty.
double MaskIoU(const cv::Mat& silhouette, const cv::Mat& mask, const char* what = "mask");

// Rasterizes both meshes (world coordinates) with `camera` and compares with the masks.
ProjectionIoU ComputeProjectionIoU(const camera::PinholeCamera& camera, const mesh::TriangleMesh& human_in_world,
                                   const mesh::TriangleMesh& object_in_world, const cv::Mat& human_mask,
                                   const cv::Mat& object_mask, int num_threads = 1);

}  // namespace hoi::metrics
