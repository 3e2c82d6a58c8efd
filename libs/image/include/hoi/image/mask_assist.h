#pragma once
// Mask assist: OpenCV's GrabCut (Rother et al. 2004, cv::grabCut) seeded by a rough mask,
// the object's box and the annotator's strokes, for the mask editor of hoi-filter.
//
// Seeds, strongest first: a foreground stroke pixel is certain foreground, a background
// stroke pixel certain background; outside the box (grown by `box_margin_px`) is certain
// background; inside it, the rough mask is probable foreground and the rest probable
// background (with an empty rough mask, the box itself is probable foreground: GrabCut's
// rectangle mode). GrabCut then fits colour models (5-component GMMs) to both and cuts the graph;
// only the probable pixels can change. Deterministic: the same input gives the same mask.
// GrabCut runs one iteration per call (the colour models carried from one to the next, which
// is what cv::grabCut does inside one call of N iterations), so a caller can see progress and
// cancel between iterations.
// Images: RGB CV_8UC3; masks CV_8UC1 (foreground > 127);
// pixels (x right, y down).

#include <opencv2/core.hpp>

#include "hoi/core/progress.h"

namespace hoi::image {

enum StrokeLabel : unsigned char { kNoStroke = 0, kForegroundStroke = 1, kBackgroundStroke = 2 };

struct MaskAssistOptions {
  int iterations = 5;         // GrabCut iterations (>= 1)
  double box_margin_px = 10;  // the box is grown by this much before "outside = background"
  // Work on the grown box plus this many pixels of context around it (the colour model of the
  // background comes from there); the result outside that window is 0.
  int context_px = 40;
};

// The refined mask (photo size, 0/255). `rough_mask` (photo size; may be empty = no prior),
// `box` (pixels; may be empty = the bounding box of rough mask and foreground strokes),
// `strokes` (photo size, StrokeLabel values; may be empty). Throws hoi::Error on sizes or
// types that do not match, or when there is nothing to start from (no box, no mask pixels and
// no foreground stroke). `progress` is called after each GrabCut iteration (done, total =
// options.iterations, "GrabCut"), on the calling thread; `cancel` is checked before the colour
// models are fitted and before each iteration: once it is set the result is an empty Mat.
cv::Mat AssistMask(const cv::Mat& photo_rgb, const cv::Mat& rough_mask, const cv::Rect& box, const cv::Mat& strokes,
                   const MaskAssistOptions& options = {}, const ProgressCallback& progress = {},
                   const CancelToken& cancel = {});

}  // namespace hoi::image
