#include "hoi/store/sample_masks.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "hoi/core/error.h"
#include "hoi/image/image.h"

namespace hoi::store {

cv::Mat LoadCurrentMask(const AnnotationStore& store, const std::string& sample,
                        const SampleAssets& assets, const std::string& kind) {
  const int w = assets.image_width, h = assets.image_height;
  if (const auto edited = store.LatestMask(sample, kind)) {
    if (edited->png.empty()) return image::ReadMask(store.Resolve(edited->path), w, h);
    const cv::Mat raw = cv::imdecode(edited->png, cv::IMREAD_GRAYSCALE);
    HOI_CHECK(!raw.empty(), "sample {}: edited {} mask version {} does not decode", sample, kind,
              edited->version);
    cv::Mat mask = image::BinarizeMask(raw);
    image::CheckSameSize(mask, w, h, fmt::format("sample {}: edited {} mask v{}", sample, kind, edited->version));
    return mask;
  }
  if (kind == "object" && !assets.object_mask_refine.empty())
    return image::ReadMask(store.Resolve(assets.object_mask_refine), w, h);
  const std::string& file = kind == "object" ? assets.object_mask : assets.person_mask;
  if (file.empty()) return {};
  return image::ReadMask(store.Resolve(file), w, h);
}

cv::Mat RequireCurrentMask(const AnnotationStore& store, const std::string& sample,
                           const SampleAssets& assets, const std::string& kind) {
  cv::Mat mask = LoadCurrentMask(store, sample, assets, kind);
  HOI_CHECK(!mask.empty(), "sample {}: no {} mask", sample, kind);
  return mask;
}

}  // namespace hoi::store
