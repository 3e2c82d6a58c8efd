#pragma once
// A widget showing one image scaled to fit (aspect kept), with an optional caption.

#include <QString>
#include <QWidget>
#include <opencv2/core.hpp>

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

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  QRectF TargetRect() const;
  QImage image_;
  QString caption_;
};

}  // namespace hoi::gui
