#pragma once
// A widget showing one image scaled to fit (aspect kept), with an optional caption. The wheel
// zooms at the cursor and a middle-button drag pans (ZoomPan); FitView() or a new image of
// another size shows the whole image again (a new image of the same size keeps the view, so
// a re-rendered overlay does not jump).

#include <QString>
#include <QWidget>
#include <opencv2/core.hpp>

#include "hoi/gui/zoom_pan.h"

namespace hoi::gui {

class ImageView : public QWidget {
  Q_OBJECT
 public:
  explicit ImageView(QWidget* parent = nullptr);
  void SetImage(const cv::Mat& rgb);  // RGB CV_8UC3 or grey CV_8UC1; empty clears
  void SetImage(const QImage& image);
  void SetCaption(const QString& caption);
  const QImage& image() const { return image_; }
  // Widget position of image pixel centre (x, y), and back (pixel centres at integers).
  QPointF ImageToWidget(const QPointF& px) const;
  QPointF WidgetToImage(const QPointF& w) const;
  QSize sizeHint() const override { return {320, 240}; }
  double zoom() const { return zoom_pan_.zoom(); }
  void FitView();

 signals:
  void zoomChanged(double zoom);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;

 private:
  QRectF FitRect() const;     // the whole image at zoom 1
  QRectF TargetRect() const;  // where it lies now
  ZoomPan zoom_pan_;
  bool panning_ = false;
  QPointF pan_from_;
  QImage image_;
  QString caption_;
};

}  // namespace hoi::gui
