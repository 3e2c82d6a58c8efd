#include "hoi/gui/zoom_pan.h"

#include <algorithm>
#include <cmath>

namespace hoi::gui {

QRectF ZoomPan::Target(const QRectF& fit) const {
  const double w = fit.width() * zoom_, h = fit.height() * zoom_;
  const QPointF c = fit.center() + pan_;
  return {c.x() - w / 2, c.y() - h / 2, w, h};
}

void ZoomPan::ZoomAt(const QRectF& fit, const QPointF& at, double factor) {
  if (fit.isEmpty() || !(factor > 0)) return;
  const QRectF before = Target(fit);
  // The image point under the cursor, as a fraction of the image.
  const double u = (at.x() - before.left()) / before.width(), v = (at.y() - before.top()) / before.height();
  zoom_ = std::clamp(zoom_ * factor, kMinZoom, kMaxZoom);
  const double w = fit.width() * zoom_, h = fit.height() * zoom_;
  const QPointF top_left(at.x() - u * w, at.y() - v * h);
  pan_ = top_left + QPointF(w / 2, h / 2) - fit.center();
  Clamp(fit);
}

void ZoomPan::Wheel(const QRectF& fit, const QPointF& at, int angle_delta) {
  if (angle_delta == 0) return;
  ZoomAt(fit, at, std::pow(kWheelStep, angle_delta / 120.0));
}

void ZoomPan::Pan(const QRectF& fit, const QPointF& delta) {
  pan_ += delta;
  Clamp(fit);
}

void ZoomPan::Clamp(const QRectF& fit) {
  if (zoom_ <= kMinZoom) {
    zoom_ = kMinZoom;
    pan_ = {};
    return;
  }
  // The zoomed image always covers the fit rectangle's centre: it cannot be pushed out of view.
  const double max_x = fit.width() * zoom_ / 2, max_y = fit.height() * zoom_ / 2;
  pan_.setX(std::clamp(pan_.x(), -max_x, max_x));
  pan_.setY(std::clamp(pan_.y(), -max_y, max_y));
}

}  // namespace hoi::gui
