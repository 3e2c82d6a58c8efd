#include "hoi/gui/mask_canvas.h"

#include <QKeyEvent>
#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "hoi/core/error.h"
#include "hoi/image/mask_assist.h"

namespace hoi::gui {

// ---------------------------------------------------------------- MaskEditModel

namespace {

// The margin that holds `c` and is at least `margin`.
int MarginFor(const store::MaskCanvas& c, cv::Size image, int margin) {
  int m = std::max(margin, 0);
  if (c.mask.empty()) return m;
  m = std::max(
      {m, -c.offset_x, -c.offset_y, c.offset_x + c.mask.cols - image.width, c.offset_y + c.mask.rows - image.height});
  return m;
}

}  // namespace

void MaskEditModel::Reset(const cv::Mat& mask, int margin) {
  HOI_CHECK(mask.type() == CV_8UC1 && !mask.empty(), "MaskEditModel: mask must be CV_8UC1, got type {}", mask.type());
  HOI_CHECK(margin >= 0, "MaskEditModel: negative margin {}", margin);
  store::MaskCanvas c;
  c.mask = mask;
  Reset(c, mask.size(), margin);
}

void MaskEditModel::Reset(const store::MaskCanvas& c, cv::Size image, int margin) {
  HOI_CHECK(image.width > 0 && image.height > 0, "MaskEditModel: empty image size");
  if (c.mask.empty()) {
    Reset(cv::Mat::zeros(image, CV_8UC1), std::max(margin, 0));
    return;
  }
  HOI_CHECK(margin >= 0, "MaskEditModel: negative margin {}", margin);
  HOI_CHECK(c.mask.type() == CV_8UC1, "MaskEditModel: mask canvas must be CV_8UC1, got type {}", c.mask.type());
  HOI_CHECK(c.offset_x <= 0 && c.offset_y <= 0 && c.offset_x + c.mask.cols >= image.width &&
                c.offset_y + c.mask.rows >= image.height,
            "MaskEditModel: a {}x{} canvas at ({}, {}) does not cover the {}x{} photo", c.mask.cols, c.mask.rows,
            c.offset_x, c.offset_y, image.width, image.height);
  const int m = MarginFor(c, image, margin);
  margin_ = m;
  padded_ = cv::Mat(image.height + 2 * m, image.width + 2 * m, CV_8UC1, cv::Scalar(0));
  cv::Mat binary = c.mask > 127;
  binary.copyTo(padded_(cv::Rect(c.offset_x + m, c.offset_y + m, c.mask.cols, c.mask.rows)));
  initial_ = padded_.clone();
  undo_.clear();
  redo_.clear();
  in_stroke_ = false;
  last_dirty_ = cv::Rect(0, 0, padded_.cols, padded_.rows);
}

store::MaskCanvas MaskEditModel::Canvas() const {
  store::MaskCanvas c;
  if (padded_.empty()) return c;
  const cv::Size s = image_size();
  // The store's limit, in padded pixels: one image size beyond each border.
  const cv::Rect allowed(margin_ - s.width, margin_ - s.height, 3 * s.width, 3 * s.height);
  const cv::Rect r = allowed & cv::Rect(0, 0, padded_.cols, padded_.rows);
  c.mask = padded_(r).clone();
  c.offset_x = r.x - margin_;
  c.offset_y = r.y - margin_;
  return c;
}

void MaskEditModel::SetPadded(const cv::Mat& padded) {
  HOI_CHECK(padded.type() == CV_8UC1 && padded.size() == padded_.size(),
            "MaskEditModel: padded canvas must be {}x{} CV_8UC1, got {}x{}", padded_.cols, padded_.rows, padded.cols,
            padded.rows);
  const cv::Mat before = padded_.clone();
  padded_ = padded > 127;
  PushEdit(before, cv::Rect(0, 0, padded_.cols, padded_.rows));
  last_dirty_ = cv::Rect(0, 0, padded_.cols, padded_.rows);
}

cv::Mat MaskEditModel::MaskInImage() const {
  const cv::Size s = image_size();
  return padded_(cv::Rect(margin_, margin_, s.width, s.height)).clone();
}

void MaskEditModel::BeginStroke(const cv::Point2d& p, double radius, bool erase) {
  HOI_CHECK(!padded_.empty(), "MaskEditModel: no mask loaded");
  if (in_stroke_) EndStroke();
  in_stroke_ = true;
  erase_ = erase;
  radius_ = std::max(radius, 0.5);
  stroke_before_ = padded_.clone();
  stroke_roi_ = cv::Rect();
  last_point_ = p;
  PaintSegment(p, p);
}

void MaskEditModel::ContinueStroke(const cv::Point2d& p) {
  if (!in_stroke_) return;
  PaintSegment(last_point_, p);
  last_point_ = p;
}

void MaskEditModel::EndStroke() {
  if (!in_stroke_) return;
  in_stroke_ = false;
  if (stroke_roi_.area() > 0) PushEdit(stroke_before_, stroke_roi_);
  stroke_before_.release();
}

void MaskEditModel::PaintSegment(const cv::Point2d& a_img, const cv::Point2d& b_img) {
  const cv::Point2d a = a_img + cv::Point2d(margin_, margin_), b = b_img + cv::Point2d(margin_, margin_);
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x, b.x) - radius_)));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - radius_)));
  const int x1 = std::min(padded_.cols - 1, static_cast<int>(std::ceil(std::max(a.x, b.x) + radius_)));
  const int y1 = std::min(padded_.rows - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + radius_)));
  if (x1 < x0 || y1 < y0) {
    last_dirty_ = cv::Rect();
    return;
  }
  const cv::Point2d ab = b - a;
  const double len2 = ab.dot(ab), r2 = radius_ * radius_;
  const uchar value = erase_ ? 0 : 255;
  for (int y = y0; y <= y1; ++y) {
    uchar* row = padded_.ptr<uchar>(y);
    for (int x = x0; x <= x1; ++x) {
      const cv::Point2d p(x, y);
      double t = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      const cv::Point2d d = p - (a + t * ab);
      if (d.dot(d) <= r2) row[x] = value;
    }
  }
  last_dirty_ = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  stroke_roi_ = stroke_roi_.area() > 0 ? (stroke_roi_ | last_dirty_) : last_dirty_;
}

void MaskEditModel::PushEdit(const cv::Mat& before_full, const cv::Rect& roi) {
  Edit e;
  e.roi = roi;
  e.before = before_full(roi).clone();
  e.after = padded_(roi).clone();
  undo_.push_back(std::move(e));
  redo_.clear();
}

bool MaskEditModel::Undo() {
  if (in_stroke_) EndStroke();
  if (undo_.empty()) return false;
  Edit e = std::move(undo_.back());
  undo_.pop_back();
  e.before.copyTo(padded_(e.roi));
  last_dirty_ = e.roi;
  redo_.push_back(std::move(e));
  return true;
}

bool MaskEditModel::Redo() {
  if (redo_.empty()) return false;
  Edit e = std::move(redo_.back());
  redo_.pop_back();
  e.after.copyTo(padded_(e.roi));
  last_dirty_ = e.roi;
  undo_.push_back(std::move(e));
  return true;
}

void MaskEditModel::ResetToInitial() {
  if (in_stroke_) EndStroke();
  const cv::Mat before = padded_.clone();
  initial_.copyTo(padded_);
  PushEdit(before, cv::Rect(0, 0, padded_.cols, padded_.rows));
  last_dirty_ = cv::Rect(0, 0, padded_.cols, padded_.rows);
}

bool MaskEditModel::modified() const { return !padded_.empty() && cv::countNonZero(padded_ != initial_) > 0; }

// ---------------------------------------------------------------- MaskCanvas

MaskCanvas::MaskCanvas(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setFocusPolicy(Qt::StrongFocus);
  setAttribute(Qt::WA_OpaquePaintEvent);
  setCursor(Qt::BlankCursor);
  setMinimumSize(200, 150);
}

void MaskCanvas::SetPhotoAndMask(const cv::Mat& photo, const cv::Mat& mask, int margin) {
  HOI_CHECK(photo.type() == CV_8UC3, "MaskCanvas: photo must be RGB CV_8UC3");
  HOI_CHECK(photo.size() == mask.size(), "MaskCanvas: mask {}x{} does not match the photo {}x{}", mask.cols, mask.rows,
            photo.cols, photo.rows);
  model_.Reset(mask, margin);
  PadPhoto(photo);
  RecompositeAll();
}

void MaskCanvas::SetPhotoAndCanvas(const cv::Mat& photo, const store::MaskCanvas& canvas, int margin) {
  HOI_CHECK(photo.type() == CV_8UC3, "MaskCanvas: photo must be RGB CV_8UC3");
  model_.Reset(canvas, photo.size(), margin);
  PadPhoto(photo);
  RecompositeAll();
}

void MaskCanvas::PadPhoto(const cv::Mat& photo) {
  const int margin = model_.margin();
  // A new photo: the view fits it again, seeds and preview of the last one are gone.
  zoom_pan_.Fit();
  ++revision_;
  seeds_ = cv::Mat::zeros(photo.rows + 2 * margin, photo.cols + 2 * margin, CV_8UC1);
  preview_.release();
  seeding_ = false;
  emit assistChanged();
  photo_padded_ = cv::Mat(photo.rows + 2 * margin, photo.cols + 2 * margin, CV_8UC3, cv::Scalar(90, 90, 90));
  // A checker in the margin shows where the photo ends.
  for (int y = 0; y < photo_padded_.rows; ++y)
    for (int x = 0; x < photo_padded_.cols; ++x)
      if (((x / 16) + (y / 16)) % 2) photo_padded_.at<cv::Vec3b>(y, x) = cv::Vec3b(70, 70, 70);
  photo.copyTo(photo_padded_(cv::Rect(margin, margin, photo.cols, photo.rows)));
}

void MaskCanvas::RestorePadded(const cv::Mat& padded) {
  model_.SetPadded(padded);
  ++revision_;
  Recomposite(model_.last_dirty());
}

void MaskCanvas::SetBrushRadius(double radius) {
  radius_ = std::clamp(radius, 1.0, 200.0);
  emit brushRadiusChanged(radius_);
  update();
}

void MaskCanvas::SetEraser(bool on) {
  eraser_ = on;
  update();
}

void MaskCanvas::SetOverlayOpacity(double opacity) {
  opacity_ = std::clamp(opacity, 0.0, 1.0);
  RecompositeAll();
}

void MaskCanvas::Undo() {
  if (model_.Undo()) {
    ++revision_;
    Recomposite(model_.last_dirty());
    emit strokeFinished();
  }
}

void MaskCanvas::Redo() {
  if (model_.Redo()) {
    ++revision_;
    Recomposite(model_.last_dirty());
    emit strokeFinished();
  }
}

void MaskCanvas::ResetMask() {
  if (model_.padded().empty()) return;
  model_.ResetToInitial();
  ++revision_;
  RecompositeAll();
  emit strokeFinished();
}

void MaskCanvas::RecompositeAll() {
  if (model_.padded().empty()) return;
  composite_ = QImage(model_.padded().cols, model_.padded().rows, QImage::Format_RGB888);
  Recomposite(cv::Rect(0, 0, model_.padded().cols, model_.padded().rows));
  update();  // also around the canvas (its size may have changed)
}

void MaskCanvas::Recomposite(const cv::Rect& roi_in) {
  if (composite_.isNull()) return;
  const cv::Rect roi = roi_in & cv::Rect(0, 0, composite_.width(), composite_.height());
  const int a = static_cast<int>(std::lround(opacity_ * 256));
  const cv::Vec3b tint(255, 40, 160), preview_tint(0, 220, 255);
  const cv::Vec3b seed_colour[3] = {{0, 0, 0}, {40, 230, 60}, {240, 40, 40}};  // none, object, background
  const bool show_preview = !preview_.empty();
  const bool show_seeds = !seeds_.empty() && seeds_.size() == model_.padded().size();
  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    // With a preview on screen it is drawn instead of the mask (what Accept would give).
    const uchar* m = show_preview ? preview_.ptr<uchar>(y) : model_.padded().ptr<uchar>(y);
    const uchar* sd = show_seeds ? seeds_.ptr<uchar>(y) : nullptr;
    const cv::Vec3b* src = photo_padded_.ptr<cv::Vec3b>(y);
    const cv::Vec3b& t = show_preview ? preview_tint : tint;
    uchar* dst = composite_.scanLine(y);
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      cv::Vec3b c = src[x];
      if (m[x]) {
        for (int k = 0; k < 3; ++k) c[k] = static_cast<uchar>((c[k] * (256 - a) + t[k] * a) >> 8);
      }
      if (sd && sd[x] != 0 && sd[x] < 3) {
        const cv::Vec3b& s = seed_colour[sd[x]];
        for (int k = 0; k < 3; ++k) c[k] = static_cast<uchar>((c[k] + 3 * s[k]) >> 2);
      }
      std::memcpy(dst + 3 * x, &c[0], 3);
    }
  }
  update(CanvasToWidget(roi));  // only what changed: a brush segment repaints a few pixels
}

QRect MaskCanvas::CanvasToWidget(const cv::Rect& r) const {
  const double s = Scale();
  const QPointF o = Offset();
  return QRectF(o.x() + r.x * s, o.y() + r.y * s, r.width * s, r.height * s).toAlignedRect().adjusted(-2, -2, 2, 2);
}

QRectF MaskCanvas::FitRect() const {
  if (composite_.isNull()) return {};
  const double s =
      std::min(width() / static_cast<double>(composite_.width()), height() / static_cast<double>(composite_.height()));
  const double w = composite_.width() * s, h = composite_.height() * s;
  return {(width() - w) / 2, (height() - h) / 2, w, h};
}

double MaskCanvas::Scale() const {
  if (composite_.isNull()) return 1;
  return zoom_pan_.Target(FitRect()).width() / composite_.width();
}

QPointF MaskCanvas::Offset() const {
  if (composite_.isNull()) return {};
  return zoom_pan_.Target(FitRect()).topLeft();
}

void MaskCanvas::FitView() {
  zoom_pan_.Fit();
  emit zoomChanged(zoom_pan_.zoom());
  update();
}

void MaskCanvas::SetSeedMode(bool on) {
  seed_mode_ = on;
  seeding_ = false;
  emit assistChanged();
  update();
}

void MaskCanvas::ClearSeeds() {
  if (seeds_.empty()) return;
  seeds_.setTo(0);
  ++revision_;
  RecompositeAll();
  emit assistChanged();
}

void MaskCanvas::PaintSeed(const cv::Point2d& a_img, const cv::Point2d& b_img) {
  const int m = model_.margin();
  const cv::Point a(static_cast<int>(std::lround(a_img.x + m)), static_cast<int>(std::lround(a_img.y + m)));
  const cv::Point b(static_cast<int>(std::lround(b_img.x + m)), static_cast<int>(std::lround(b_img.y + m)));
  const int r = std::max(1, static_cast<int>(std::lround(radius_)));
  ++revision_;
  cv::line(seeds_, a, b, cv::Scalar(seed_label_), 2 * r + 1, cv::LINE_8);
  const cv::Rect dirty = cv::Rect(std::min(a.x, b.x) - r - 1, std::min(a.y, b.y) - r - 1,
                                  std::abs(a.x - b.x) + 2 * r + 3, std::abs(a.y - b.y) + 2 * r + 3);
  Recomposite(dirty);
}

bool MaskCanvas::AssistInputFor(const cv::Rect& box_in_image, AssistInput* input, std::string* error) const {
  if (model_.padded().empty()) {
    if (error) *error = "no photo loaded";
    return false;
  }
  const int m = model_.margin();
  const cv::Size s = model_.image_size();
  const cv::Rect photo_rect(m, m, s.width, s.height);
  input->photo = photo_padded_(photo_rect).clone();
  input->mask = model_.MaskInImage();
  input->seeds = seeds_(photo_rect).clone();
  input->box = box_in_image;
  input->revision = revision_;
  return true;
}

bool MaskCanvas::ShowAssistResult(const cv::Mat& result, std::uint64_t revision) {
  if (revision != revision_ || model_.padded().empty() || result.size() != model_.image_size() ||
      result.type() != CV_8UC1) {
    return false;
  }
  const int m = model_.margin();
  preview_ = model_.padded().clone();
  result.copyTo(preview_(cv::Rect(m, m, result.cols, result.rows)));
  RecompositeAll();
  emit assistChanged();
  return true;
}

bool MaskCanvas::AcceptAssist() {
  if (preview_.empty()) return false;
  const cv::Mat accepted = preview_;
  preview_.release();
  model_.SetPadded(accepted);  // one undo step
  seeds_.setTo(0);
  ++revision_;
  RecompositeAll();
  emit assistChanged();
  emit strokeFinished();
  return true;
}

void MaskCanvas::DiscardAssist() {
  if (preview_.empty()) return;
  preview_.release();
  RecompositeAll();
  emit assistChanged();
}

QPointF MaskCanvas::ImageToWidget(const cv::Point2d& p) const {
  const double s = Scale();
  const QPointF o = Offset();
  const int m = model_.margin();
  return {o.x() + (p.x + m + 0.5) * s, o.y() + (p.y + m + 0.5) * s};
}

cv::Point2d MaskCanvas::WidgetToImage(const QPointF& w) const {
  const double s = Scale();
  const QPointF o = Offset();
  const int m = model_.margin();
  return {(w.x() - o.x()) / s - 0.5 - m, (w.y() - o.y()) / s - 0.5 - m};
}

void MaskCanvas::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(30, 30, 30));
  if (composite_.isNull()) return;
  const double s = Scale();
  const QPointF o = Offset();
  p.drawImage(QRectF(o.x(), o.y(), composite_.width() * s, composite_.height() * s), composite_);
  // Photo border.
  const int m = model_.margin();
  p.setPen(QPen(QColor(255, 255, 0, 160), 1, Qt::DashLine));
  p.drawRect(QRectF(o.x() + m * s, o.y() + m * s, model_.image_size().width * s, model_.image_size().height * s));
  if (cursor_inside_) {
    p.setRenderHint(QPainter::Antialiasing, true);
    const QColor colour = seed_mode_ ? (eraser_ ? QColor(240, 40, 40) : QColor(40, 230, 60))
                                     : (eraser_ ? QColor(80, 200, 255) : QColor(255, 255, 255));
    p.setPen(QPen(colour, 1.5));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(cursor_, radius_ * s, radius_ * s);
  }
}

void MaskCanvas::mousePressEvent(QMouseEvent* e) {
  if (model_.padded().empty()) return;
  if (e->button() == Qt::MiddleButton) {
    panning_ = true;
    pan_from_ = e->position();
    return;
  }
  if (e->button() != Qt::LeftButton && e->button() != Qt::RightButton) return;
  const bool erase = eraser_ || e->button() == Qt::RightButton;
  if (seed_mode_) {
    seeding_ = true;
    seed_label_ = erase ? image::kBackgroundStroke : image::kForegroundStroke;
    last_seed_ = WidgetToImage(e->position());
    PaintSeed(last_seed_, last_seed_);
    return;
  }
  DiscardAssist();  // a stroke on the mask makes a preview of the old one stale
  ++revision_;
  model_.BeginStroke(WidgetToImage(e->position()), radius_, erase);
  Recomposite(model_.last_dirty());
}

void MaskCanvas::mouseMoveEvent(QMouseEvent* e) {
  const QPointF old = cursor_;
  cursor_ = e->position();
  cursor_inside_ = true;
  if (panning_) {
    zoom_pan_.Pan(FitRect(), e->position() - pan_from_);
    pan_from_ = e->position();
    update();
    return;
  }
  if (seeding_) {
    const cv::Point2d p = WidgetToImage(e->position());
    PaintSeed(last_seed_, p);
    last_seed_ = p;
  }
  if (model_.in_stroke()) {
    model_.ContinueStroke(WidgetToImage(e->position()));
    Recomposite(model_.last_dirty());
  }
  // The round cursor at its old and new place.
  const double r = radius_ * Scale() + 3;
  update(QRectF(old.x() - r, old.y() - r, 2 * r, 2 * r).toAlignedRect());
  update(QRectF(cursor_.x() - r, cursor_.y() - r, 2 * r, 2 * r).toAlignedRect());
}

void MaskCanvas::mouseReleaseEvent(QMouseEvent* e) {
  if (panning_ && e->button() == Qt::MiddleButton) {
    panning_ = false;
    return;
  }
  if (seeding_) {
    seeding_ = false;
    emit assistChanged();
    return;
  }
  if (!model_.in_stroke()) return;
  model_.EndStroke();
  emit strokeFinished();
}

void MaskCanvas::wheelEvent(QWheelEvent* e) {
  if (e->modifiers() & Qt::ControlModifier) {  // brush size
    const double steps = e->angleDelta().y() / 120.0;
    SetBrushRadius(radius_ * std::pow(1.15, steps));
    return;
  }
  if (composite_.isNull()) return;
  zoom_pan_.Wheel(FitRect(), e->position(), e->angleDelta().y());
  emit zoomChanged(zoom_pan_.zoom());
  update();
}

void MaskCanvas::keyPressEvent(QKeyEvent* e) {
  if (e->key() == Qt::Key_BracketLeft) {
    SetBrushRadius(radius_ / 1.25);
  } else if (e->key() == Qt::Key_BracketRight) {
    SetBrushRadius(radius_ * 1.25);
  } else {
    QWidget::keyPressEvent(e);
  }
}

void MaskCanvas::leaveEvent(QEvent*) {
  cursor_inside_ = false;
  update();
}

}  // namespace hoi::gui
