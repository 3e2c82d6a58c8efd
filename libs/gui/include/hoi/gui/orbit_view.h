#pragma once
// A 3D view: shows what a render function draws for an orbiting pinhole camera (drag with
// the left button to orbit, wheel to zoom, double-click to reset). The image is rendered at
// the widget's size, so widget pixel (x, y) is camera pixel (x, y).

#include <QWidget>
#include <functional>
#include <opencv2/core.hpp>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/render/offscreen_renderer.h"

namespace hoi::gui {

// Orbit parameters about a target, in the photo camera's frame (−y up): yaw about the
// vertical axis and pitch above the horizontal (radians), distance in metres.
struct Orbit {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double yaw = 0, pitch = 0, distance = 1;
  double fov_deg = 30;
  // yaw = pitch = 0 looks along +z (as the photo camera does).
  camera::PinholeCamera Camera(int width, int height) const;
};

class OrbitView : public QWidget {
  Q_OBJECT
 public:
  using RenderFunction = std::function<cv::Mat(const camera::PinholeCamera&)>;
  explicit OrbitView(QWidget* parent = nullptr);
  void SetRenderFunction(RenderFunction fn);
  // Frames a bounding sphere (resets yaw/pitch).
  void Frame(const camera::Bounds& bounds);
  const Orbit& orbit() const { return orbit_; }
  void SetOrbit(const Orbit& orbit);
  camera::PinholeCamera Camera() const;  // for the current widget size
  // Re-renders now (after the scene changed).
  void Refresh();
  const cv::Mat& last_image() const { return image_; }
  double last_render_ms() const { return last_render_ms_; }
  QSize sizeHint() const override { return {480, 480}; }

 signals:
  void cameraChanged();
  void hovered(QPoint pixel);  // mouse moved without buttons
  void clicked(QPoint pixel);  // press and release without dragging
  void left();                 // mouse left the widget

 protected:
  void paintEvent(QPaintEvent*) override;
  void resizeEvent(QResizeEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void mouseDoubleClickEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;
  void leaveEvent(QEvent*) override;

 private:
  RenderFunction render_;
  Orbit orbit_, home_;
  cv::Mat image_;
  QImage qimage_;
  QPoint press_pos_;
  Orbit press_orbit_;
  bool pressed_ = false, dragging_ = false;
  double last_render_ms_ = 0;
};

}  // namespace hoi::gui
