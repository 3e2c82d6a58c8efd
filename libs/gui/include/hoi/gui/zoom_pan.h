#pragma once
// Zoom and pan of an image drawn in a widget, shared by ImageView and MaskCanvas (both apps):
// the wheel zooms about the point under the cursor (that image point stays under it), a
// middle-button drag pans, Fit() goes back to the whole image. Widget pixels throughout; the
// "fit" rectangle is where the whole image lies at zoom 1 (aspect kept, centred).

#include <QPointF>
#include <QRectF>

namespace hoi::gui {

class ZoomPan {
 public:
  static constexpr double kMinZoom = 1.0;     // never smaller than the fitted image
  static constexpr double kMaxZoom = 40.0;    // about one image pixel per 40 widget pixels on a fitted photo
  static constexpr double kWheelStep = 1.25;  // zoom factor per wheel notch (120 units)

  // Where the image lies now, given where it lies at zoom 1.
  QRectF Target(const QRectF& fit) const;
  // Multiplies the zoom by `factor` (clamped to [kMinZoom, kMaxZoom]) keeping the image point
  // under `at` (widget pixels) in place. Back at zoom 1 the image is centred again.
  void ZoomAt(const QRectF& fit, const QPointF& at, double factor);
  // Zoom by wheel units (angleDelta().y(): 120 per notch, positive = in).
  void Wheel(const QRectF& fit, const QPointF& at, int angle_delta);
  // Moves the image by `delta` widget pixels, kept so that part of it stays in `fit`'s area.
  void Pan(const QRectF& fit, const QPointF& delta);
  void Fit() { zoom_ = 1, pan_ = {}; }
  double zoom() const { return zoom_; }
  QPointF pan() const { return pan_; }

 private:
  void Clamp(const QRectF& fit);
  double zoom_ = 1;
  QPointF pan_;  // target centre minus fit centre, widget pixels
};

}  // namespace hoi::gui
