#include "hoi/image/mask_assist.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "hoi/core/error.h"

namespace hoi::image {

namespace {

cv::Rect GrownClipped(const cv::Rect& r, int by, const cv::Size& size) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by) & cv::Rect(cv::Point(0, 0), size);
}

}  // namespace

cv::Mat AssistMask(const cv::Mat& photo_rgb, const cv::Mat& rough_mask, const cv::Rect& box, const cv::Mat& strokes,
                   const MaskAssistOptions& options, const ProgressCallback& progress, const CancelToken& cancel) {
  HOI_CHECK(photo_rgb.type() == CV_8UC3 && !photo_rgb.empty(), "mask assist: the photo must be a non-empty RGB image");
  const cv::Size size = photo_rgb.size();
  HOI_CHECK(rough_mask.empty() || (rough_mask.type() == CV_8UC1 && rough_mask.size() == size),
            "mask assist: the rough mask is {}x{}, the photo {}x{} (both CV_8UC1/CV_8UC3)", rough_mask.cols,
            rough_mask.rows, size.width, size.height);
  HOI_CHECK(strokes.empty() || (strokes.type() == CV_8UC1 && strokes.size() == size),
            "mask assist: the stroke layer is {}x{}, the photo {}x{}", strokes.cols, strokes.rows, size.width,
            size.height);
  HOI_CHECK(options.iterations >= 1, "mask assist: iterations must be >= 1 (got {})", options.iterations);

  const cv::Mat fg_strokes = strokes.empty() ? cv::Mat::zeros(size, CV_8UC1) : (strokes == kForegroundStroke);
  const cv::Mat bg_strokes = strokes.empty() ? cv::Mat::zeros(size, CV_8UC1) : (strokes == kBackgroundStroke);
  const cv::Mat prior = rough_mask.empty() ? cv::Mat::zeros(size, CV_8UC1) : (rough_mask > 127);

  // The box: given, else around what the annotator marked as object.
  cv::Rect object_box = box & cv::Rect(cv::Point(0, 0), size);
  if (object_box.area() == 0) {
    cv::Mat marked;
    cv::bitwise_or(prior, fg_strokes, marked);
    object_box = cv::boundingRect(marked);
  }
  HOI_CHECK(object_box.area() > 0,
            "mask assist: nothing to start from (no box, an empty mask and no foreground stroke)");
  const int margin = static_cast<int>(std::lround(std::max(0.0, options.box_margin_px)));
  const cv::Rect grown = GrownClipped(object_box, margin, size);
  const cv::Rect window = GrownClipped(grown, std::max(0, options.context_px), size);

  // Labels in the window: certain background outside the grown box, probable inside.
  cv::Mat labels(window.size(), CV_8UC1, cv::Scalar(cv::GC_BGD));
  const cv::Rect inner = grown - window.tl();
  labels(inner).setTo(cv::GC_PR_BGD);
  cv::Mat inner_labels = labels(inner);
  if (cv::countNonZero(prior) == 0 && (box & cv::Rect(cv::Point(0, 0), size)).area() > 0) {
    // No mask yet: the box's inside is probable foreground (GrabCut's rectangle mode).
    inner_labels(object_box - grown.tl()).setTo(cv::GC_PR_FGD);
  } else {
    inner_labels.setTo(cv::GC_PR_FGD, prior(grown));
  }
  labels.setTo(cv::GC_FGD, fg_strokes(window));
  labels.setTo(cv::GC_BGD, bg_strokes(window));

  cv::Mat out = cv::Mat::zeros(size, CV_8UC1);
  const int fg = cv::countNonZero((labels == cv::GC_FGD) | (labels == cv::GC_PR_FGD));
  const int bg = cv::countNonZero((labels == cv::GC_BGD) | (labels == cv::GC_PR_BGD));
  if (fg == 0) return out;  // everything marked background
  cv::Mat result_labels = labels.clone();
  if (bg > 0) {
    cv::Mat bgr;  // GrabCut's colour models do not care about channel order; convert for clarity.
    cv::cvtColor(photo_rgb(window), bgr, cv::COLOR_RGB2BGR);
    cv::Mat bgd_model, fgd_model;
    // GrabCut seeds its colour models by k-means from OpenCV's random generator (per thread): a
    // fixed seed (the caller's generator state put back after) makes the same input give the
    // same mask. One iteration per call: the first fits the models from the labels, the next
    // ones go on from the models and labels the previous one left (cv::GC_EVAL).
    cv::RNG& rng = cv::theRNG();
    const cv::RNG saved = rng;
    rng = cv::RNG(0x4d41534b);
    for (int i = 0; i < options.iterations; ++i) {
      if (cancel.Cancelled()) {
        rng = saved;
        return cv::Mat();
      }
      try {
        cv::grabCut(bgr, result_labels, cv::Rect(), bgd_model, fgd_model, 1,
                    i == 0 ? cv::GC_INIT_WITH_MASK : cv::GC_EVAL);
      } catch (const cv::Exception& e) {
        rng = saved;
        HOI_THROW("mask assist: GrabCut failed on a {}x{} window: {}", window.width, window.height, e.what());
      }
      if (progress) progress(static_cast<std::size_t>(i + 1), static_cast<std::size_t>(options.iterations), "GrabCut");
    }
    rng = saved;
  }
  cv::Mat fg_window = (result_labels == cv::GC_FGD) | (result_labels == cv::GC_PR_FGD);
  fg_window.copyTo(out(window));
  return out;
}

}  // namespace hoi::image
