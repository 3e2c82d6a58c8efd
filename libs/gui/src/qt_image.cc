#include "hoi/gui/qt_image.h"

#include <opencv2/imgproc.hpp>

#include "hoi/core/error.h"

namespace hoi::gui {

QImage ToQImage(const cv::Mat& image) {
  if (image.empty()) return {};
  if (image.type() == CV_8UC3) {
    QImage out(image.cols, image.rows, QImage::Format_RGB888);
    for (int y = 0; y < image.rows; ++y) std::memcpy(out.scanLine(y), image.ptr(y), 3 * image.cols);
    return out;
  }
  if (image.type() == CV_8UC1) {
    QImage out(image.cols, image.rows, QImage::Format_Grayscale8);
    for (int y = 0; y < image.rows; ++y) std::memcpy(out.scanLine(y), image.ptr(y), image.cols);
    return out;
  }
  HOI_THROW("ToQImage: unsupported cv::Mat type {} (want CV_8UC3 RGB or CV_8UC1)", image.type());
}

cv::Mat FromQImage(const QImage& image) {
  if (image.isNull()) return {};
  const QImage rgb = image.convertToFormat(QImage::Format_RGB888);
  cv::Mat out(rgb.height(), rgb.width(), CV_8UC3);
  for (int y = 0; y < rgb.height(); ++y) std::memcpy(out.ptr(y), rgb.constScanLine(y), 3 * rgb.width());
  return out;
}

}  // namespace hoi::gui
