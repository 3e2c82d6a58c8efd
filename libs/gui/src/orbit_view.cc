#include "hoi/gui/orbit_view.h"

#include <QElapsedTimer>
#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include "hoi/gui/qt_image.h"

namespace hoi::gui {

camera::PinholeCamera Orbit::Camera(int width, int height) const {
  const Eigen::Vector3d dir(-std::sin(yaw) * std::cos(pitch), -std::sin(pitch), -std::cos(yaw) * std::cos(pitch));
  return camera::LookAtCamera(target + distance * dir, target, Eigen::Vector3d(0, -1, 0), std::max(width, 1),
                              std::max(height, 1), fov_deg);
}

OrbitView::OrbitView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setAttribute(Qt::WA_OpaquePaintEvent);
  setMinimumSize(160, 160);
}

void OrbitView::SetRenderFunction(RenderFunction fn) {
  render_ = std::move(fn);
  Refresh();
}

void OrbitView::Frame(const camera::Bounds& b) {
  orbit_ = Orbit();
  orbit_.target = b.center;
  orbit_.distance = 1.15 * b.radius / std::sin(0.5 * orbit_.fov_deg * M_PI / 180.0);
  home_ = orbit_;
  Refresh();
  emit cameraChanged();
}

void OrbitView::SetOrbit(const Orbit& orbit) {
  orbit_ = orbit;
  Refresh();
  emit cameraChanged();
}

camera::PinholeCamera OrbitView::Camera() const { return orbit_.Camera(width(), height()); }

void OrbitView::Refresh() {
  if (!render_ || width() < 2 || height() < 2) return;
  QElapsedTimer timer;
  timer.start();
  image_ = render_(Camera());
  qimage_ = ToQImage(image_);
  last_render_ms_ = timer.nsecsElapsed() / 1e6;
  update();
}

void OrbitView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  if (qimage_.isNull() || qimage_.size() != size()) {
    p.fillRect(rect(), QColor(40, 40, 40));
  }
  if (!qimage_.isNull()) p.drawImage(0, 0, qimage_);
}

void OrbitView::resizeEvent(QResizeEvent*) {
  Refresh();
  emit cameraChanged();
}

void OrbitView::mousePressEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton) return;
  pressed_ = true;
  dragging_ = false;
  press_pos_ = e->position().toPoint();
  press_orbit_ = orbit_;
}

void OrbitView::mouseMoveEvent(QMouseEvent* e) {
  const QPoint pos = e->position().toPoint();
  if (!pressed_) {
    emit hovered(pos);
    return;
  }
  const QPoint d = pos - press_pos_;
  if (!dragging_ && d.manhattanLength() < 4) return;
  dragging_ = true;
  orbit_ = press_orbit_;
  orbit_.yaw += d.x() * 0.01;
  orbit_.pitch = std::clamp(orbit_.pitch + d.y() * 0.01, -1.5, 1.5);
  Refresh();
  emit cameraChanged();
}

void OrbitView::mouseReleaseEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton || !pressed_) return;
  pressed_ = false;
  if (!dragging_) emit clicked(e->position().toPoint());
  dragging_ = false;
}

void OrbitView::mouseDoubleClickEvent(QMouseEvent*) {
  orbit_ = home_;
  Refresh();
  emit cameraChanged();
}

void OrbitView::wheelEvent(QWheelEvent* e) {
  orbit_.distance *= std::pow(0.9, e->angleDelta().y() / 120.0);
  Refresh();
  emit cameraChanged();
}

void OrbitView::leaveEvent(QEvent*) { emit left(); }

}  // namespace hoi::gui
