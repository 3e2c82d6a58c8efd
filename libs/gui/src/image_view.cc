#include "hoi/gui/image_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

#include "hoi/gui/qt_image.h"

namespace hoi::gui {

ImageView::ImageView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(120, 90);
  setAttribute(Qt::WA_OpaquePaintEvent);
}

void ImageView::SetImage(const cv::Mat& rgb) { SetImage(ToQImage(rgb)); }

void ImageView::SetImage(const QImage& image) {
  if (image.size() != image_.size()) zoom_pan_.Fit();
  image_ = image;
  update();
}

void ImageView::FitView() {
  zoom_pan_.Fit();
  emit zoomChanged(zoom_pan_.zoom());
  update();
}

void ImageView::SetCaption(const QString& caption) {
  caption_ = caption;
  update();
}

QRectF ImageView::TargetRect() const { return image_.isNull() ? QRectF() : zoom_pan_.Target(FitRect()); }

QRectF ImageView::FitRect() const {
  if (image_.isNull()) return {};
  const double top = caption_.isEmpty() ? 0 : 18;
  const double s =
      std::min(width() / static_cast<double>(image_.width()), (height() - top) / static_cast<double>(image_.height()));
  const double w = image_.width() * s, h = image_.height() * s;
  return {(width() - w) / 2, top + (height() - top - h) / 2, w, h};
}

QPointF ImageView::ImageToWidget(const QPointF& px) const {
  const QRectF r = TargetRect();
  if (r.isEmpty()) return {};
  const double s = r.width() / image_.width();
  return {r.left() + (px.x() + 0.5) * s, r.top() + (px.y() + 0.5) * s};
}

QPointF ImageView::WidgetToImage(const QPointF& w) const {
  const QRectF r = TargetRect();
  if (r.isEmpty()) return {};
  const double s = r.width() / image_.width();
  return {(w.x() - r.left()) / s - 0.5, (w.y() - r.top()) / s - 0.5};
}

void ImageView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(32, 32, 32));
  if (!caption_.isEmpty()) {
    p.setPen(QColor(220, 220, 220));
    p.drawText(QRectF(0, 0, width(), 18), Qt::AlignCenter, caption_);
  }
  if (image_.isNull()) return;
  // Zoomed in, image pixels are drawn as blocks (each one can be told apart); the caption
  // strip stays clear.
  p.setRenderHint(QPainter::SmoothPixmapTransform, zoom_pan_.zoom() <= 1.0);
  const double top = caption_.isEmpty() ? 0 : 18;
  p.setClipRect(QRectF(0, top, width(), height() - top));
  p.drawImage(TargetRect(), image_);
}

void ImageView::wheelEvent(QWheelEvent* e) {
  if (image_.isNull()) return;
  zoom_pan_.Wheel(FitRect(), e->position(), e->angleDelta().y());
  emit zoomChanged(zoom_pan_.zoom());
  update();
}

void ImageView::mousePressEvent(QMouseEvent* e) {
  if (e->button() != Qt::MiddleButton) return QWidget::mousePressEvent(e);
  panning_ = true;
  pan_from_ = e->position();
}

void ImageView::mouseMoveEvent(QMouseEvent* e) {
  if (!panning_) return QWidget::mouseMoveEvent(e);
  zoom_pan_.Pan(FitRect(), e->position() - pan_from_);
  pan_from_ = e->position();
  update();
}

void ImageView::mouseReleaseEvent(QMouseEvent* e) {
  if (!panning_ || e->button() != Qt::MiddleButton) return QWidget::mouseReleaseEvent(e);
  panning_ = false;
}

}  // namespace hoi::gui
