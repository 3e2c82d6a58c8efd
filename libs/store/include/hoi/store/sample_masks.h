#pragma once
// The mask a tool should use for a sample: the one place that decides between edited mask
// versions, the dataset's refined object mask and the original masks.

#include <opencv2/core.hpp>
#include <string>

#include "hoi/store/annotation_store.h"

namespace hoi::store {

// The current `kind` ("person" or "object") mask of `sample`: its latest edited version in the
// store, else (object only) the dataset's object_mask_refine.png, else the dataset's mask file.
// CV_8UC1 0/255 of the image size (assets.image_width × image_height), or an empty Mat when the
// sample has no such mask. Throws hoi::Error naming the sample, version or file on an
// undecodable mask or one of the wrong size.
cv::Mat LoadCurrentMask(const AnnotationStore& store, const std::string& sample, const SampleAssets& assets,
                        const std::string& kind);
// The current mask on its full canvas (an edited version may extend beyond the photo, see
// MaskVersion): CV_8UC1 0/255, its pixel (0, 0) at image pixel (offset_x, offset_y) (≤ 0).
// version: the edited version it comes from, 0 for the dataset's files. mask is empty when
// the sample has no such mask.
struct MaskCanvas {
  cv::Mat mask;
  int offset_x = 0, offset_y = 0;
  int version = 0;
};
// The width×height image part of a canvas whose pixel (0, 0) is at image pixel (offset_x,
// offset_y); throws when the canvas does not cover the image.
cv::Mat CropMaskCanvas(const cv::Mat& canvas, int offset_x, int offset_y, int width, int height);
MaskCanvas LoadCurrentMaskCanvas(const AnnotationStore& store, const std::string& sample, const SampleAssets& assets,
                                 const std::string& kind);
// The same, but a sample without such a mask is an error ("sample S: no object mask").
cv::Mat RequireCurrentMask(const AnnotationStore& store, const std::string& sample, const SampleAssets& assets,
                           const std::string& kind);

}  // namespace hoi::store
