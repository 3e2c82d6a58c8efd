#pragma once
// cv::Mat ↔ QImage conversions (deep copies).

#include <QImage>
#include <opencv2/core.hpp>

namespace hoi::gui {

// RGB CV_8UC3 or grey CV_8UC1 → QImage (RGB888 / Grayscale8), deep copy.
QImage ToQImage(const cv::Mat& image);
// Any QImage → RGB CV_8UC3, deep copy.
cv::Mat FromQImage(const QImage& image);

}  // namespace hoi::gui
