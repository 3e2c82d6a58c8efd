#include "hoi/store/sample_masks.h"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include "hoi/core/error.h"
#include "hoi/image/image.h"

namespace hoi::store {

cv::Mat CropMaskCanvas(const cv::Mat& canvas, int offset_x, int offset_y, int width, int height) {
  HOI_CHECK(offset_x <= 0 && offset_y <= 0 && offset_x + canvas.cols >= width && offset_y + canvas.rows >= height,
            "a {}x{} mask canvas at offset ({}, {}) does not cover the {}x{} image", canvas.cols, canvas.rows, offset_x,
            offset_y, width, height);
  return canvas(cv::Rect(-offset_x, -offset_y, width, height)).clone();
}

MaskCanvas LoadCurrentMaskCanvas(const AnnotationStore& store, const std::string& sample, const SampleAssets& assets,
                                 const std::string& kind) {
  const int w = assets.image_width, h = assets.image_height;
  if (const auto edited = store.LatestMask(sample, kind)) {
    const std::string what = fmt::format("sample {}: edited {} mask v{}", sample, kind, edited->version);
    cv::Mat mask;
    if (edited->png.empty()) {
      mask = image::ReadMask(store.Resolve(edited->path));
    } else {
      const cv::Mat raw = cv::imdecode(edited->png, cv::IMREAD_GRAYSCALE);
      HOI_CHECK(!raw.empty(), "{} does not decode", what);
      mask = image::BinarizeMask(raw);
    }
    const int ox = edited->offset_x, oy = edited->offset_y;
    if (ox == 0 && oy == 0) image::CheckSameSize(mask, w, h, what);
    HOI_CHECK(ox <= 0 && oy <= 0 && ox + mask.cols >= w && oy + mask.rows >= h,
              "{}: its {}x{} canvas at offset ({}, {}) does not cover the {}x{} image", what, mask.cols, mask.rows, ox,
              oy, w, h);
    return MaskCanvas{mask, ox, oy, edited->version};
  }
  std::string file;
  if (kind == "object" && !assets.object_mask_refine.empty())
    file = assets.object_mask_refine;
  else
    file = kind == "object" ? assets.object_mask : assets.person_mask;
  if (file.empty()) return {};
  return MaskCanvas{image::ReadMask(store.Resolve(file), w, h), 0, 0, 0};
}

cv::Mat LoadCurrentMask(const AnnotationStore& store, const std::string& sample, const SampleAssets& assets,
                        const std::string& kind) {
  const MaskCanvas canvas = LoadCurrentMaskCanvas(store, sample, assets, kind);
  if (canvas.mask.empty() || (canvas.offset_x == 0 && canvas.offset_y == 0 && canvas.mask.cols == assets.image_width &&
                              canvas.mask.rows == assets.image_height)) {
    return canvas.mask;
  }
  return CropMaskCanvas(canvas.mask, canvas.offset_x, canvas.offset_y, assets.image_width, assets.image_height);
}

cv::Mat RequireCurrentMask(const AnnotationStore& store, const std::string& sample, const SampleAssets& assets,
                           const std::string& kind) {
  cv::Mat mask = LoadCurrentMask(store, sample, assets, kind);
  HOI_CHECK(!mask.empty(), "sample {}: no {} mask", sample, kind);
  return mask;
}

}  // namespace hoi::store
