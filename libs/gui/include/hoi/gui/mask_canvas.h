#pragma once
// Mask editing: a Qt-free edit model (brush/eraser strokes with per-stroke undo/redo on a
// canvas that extends `margin` pixels beyond every border of the photo) and the widget that
// paints it over the photo.
//
// Coordinates: image pixels (x right, y down, centres at integers); the padded canvas pixel
// of image pixel (x, y) is (x + margin, y + margin). Masks are CV_8UC1 0/255. A saved mask
// version is the whole canvas with its offset (store::MaskCanvas), so paint beyond the
// photo's border survives saving and reopening.

#include <QWidget>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hoi/gui/zoom_pan.h"
#include "hoi/store/sample_masks.h"

namespace hoi::gui {

class MaskEditModel {
 public:
  // Starts over with `mask_in_image` (the photo's size) padded by `margin` pixels of 0.
  void Reset(const cv::Mat& mask_in_image, int margin);
  // Starts over with a stored canvas (its pixel (0, 0) at image pixel (offset_x, offset_y) ≤ 0,
  // covering the photo of `image_size`); the margin is `margin`, grown where the canvas
  // reaches further beyond the photo.
  void Reset(const store::MaskCanvas& canvas, cv::Size image_size, int margin);
  // Replaces the padded canvas (e.g. a restored draft); must be (W+2m)×(H+2m). Undoable.
  void SetPadded(const cv::Mat& padded);
  const cv::Mat& padded() const { return padded_; }
  // The part of the canvas over the photo (W×H copy).
  cv::Mat MaskInImage() const;
  // The whole canvas for saving (AnnotationStore::AddMaskVersion with its offset): the padded
  // canvas, clipped to at most one image width/height beyond each photo border (the most a
  // store accepts); offsets = −margin unless clipped.
  store::MaskCanvas Canvas() const;
  int margin() const { return margin_; }
  cv::Size image_size() const { return {padded_.cols - 2 * margin_, padded_.rows - 2 * margin_}; }

  // A stroke paints (255) or erases (0) every canvas pixel whose centre lies within
  // `radius` pixels of the polyline through the stroke's points (image coordinates).
  void BeginStroke(const cv::Point2d& p, double radius, bool erase);
  void ContinueStroke(const cv::Point2d& p);
  void EndStroke();  // one undo step
  bool in_stroke() const { return in_stroke_; }
  // Canvas rectangle changed by the last BeginStroke/ContinueStroke/Undo/Redo call.
  cv::Rect last_dirty() const { return last_dirty_; }

  bool CanUndo() const { return !undo_.empty(); }
  bool CanRedo() const { return !redo_.empty(); }
  bool Undo();
  bool Redo();
  // Back to the mask given to Reset (one undo step).
  void ResetToInitial();
  bool modified() const;  // differs from the mask given to Reset

 private:
  struct Edit {
    cv::Rect roi;  // canvas pixels
    cv::Mat before, after;
  };
  void PaintSegment(const cv::Point2d& a, const cv::Point2d& b);
  void PushEdit(const cv::Mat& before_full, const cv::Rect& roi);

  cv::Mat padded_, initial_, stroke_before_;
  int margin_ = 0;
  bool in_stroke_ = false, erase_ = false;
  double radius_ = 1;
  cv::Point2d last_point_;
  cv::Rect stroke_roi_, last_dirty_;
  std::vector<Edit> undo_, redo_;
};

// The photo (grey border of `margin` pixels around it) with the mask as a coloured overlay,
// a round brush cursor, brush (left button) and eraser (right button, or the eraser mode),
// size by `[` `]` and Ctrl+wheel; the wheel zooms at the cursor, a middle-button drag pans
// (ZoomPan), FitView() shows the whole canvas again.
//
// Mask assist (image::AssistMask, GrabCut): in seed mode strokes do not touch the mask; the
// left button marks object (green), the right button (or the eraser) background (red). The
// GrabCut run is the caller's (hoi-filter runs it on a worker thread): AssistInputFor() copies
// what it needs (photo, mask, seeds, box), ShowAssistResult() shows its result as a preview
// (a cyan overlay, the mask unchanged) unless the canvas changed since the copy;
// AcceptAssist() makes it the mask as one undo step, DiscardAssist() drops it. Seeds and
// preview are cleared by a new photo.
class MaskCanvas : public QWidget {
  Q_OBJECT
 public:
  explicit MaskCanvas(QWidget* parent = nullptr);
  // Photo RGB CV_8UC3 and its mask (same size, 0/255); margin pixels on each side.
  void SetPhotoAndMask(const cv::Mat& photo_rgb, const cv::Mat& mask, int margin);
  // Photo and a stored mask canvas (see MaskEditModel::Reset); an empty canvas mask is an
  // empty mask of the photo's size.
  void SetPhotoAndCanvas(const cv::Mat& photo_rgb, const store::MaskCanvas& canvas, int margin);
  // Replaces the padded canvas (a restored draft; MaskEditModel::SetPadded) and repaints.
  void RestorePadded(const cv::Mat& padded);
  MaskEditModel& model() { return model_; }
  const MaskEditModel& model() const { return model_; }

  double brush_radius() const { return radius_; }  // image pixels
  void SetBrushRadius(double radius);              // clamped to [1, 200]
  bool eraser() const { return eraser_; }
  void SetEraser(bool on);
  double overlay_opacity() const { return opacity_; }
  void SetOverlayOpacity(double opacity);  // [0, 1]
  void Undo();
  void Redo();
  void ResetMask();
  // View: zoom factor (1 = the whole canvas fits) and back to it.
  double zoom() const { return zoom_pan_.zoom(); }
  void FitView();

  // Mask assist (see the class comment).
  void SetSeedMode(bool on);
  bool seed_mode() const { return seed_mode_; }
  // Seed labels on the padded canvas (image::StrokeLabel values), CV_8UC1.
  const cv::Mat& seeds() const { return seeds_; }
  void ClearSeeds();
  // What a GrabCut run needs, copied (the canvas can change while it runs).
  struct AssistInput {
    cv::Mat photo, mask, seeds;  // image size: RGB CV_8UC3, 0/255, image::StrokeLabel values
    cv::Rect box;                // image pixels (empty: around the mask and the object seeds)
    std::uint64_t revision = 0;  // revision() when copied
  };
  // False with `error` when no photo is loaded.
  bool AssistInputFor(const cv::Rect& box_in_image, AssistInput* input, std::string* error) const;
  // Changes with every change of the photo, the mask (strokes, undo, redo, reset, restore,
  // accept) or the seeds.
  std::uint64_t revision() const { return revision_; }
  // Shows `result_in_image` (image size, 0/255; paint beyond the photo's border is kept as it
  // is) as the preview. False, nothing shown, when the canvas changed since `revision` (a
  // result of an older mask, marks or photo) or the size does not match the photo.
  bool ShowAssistResult(const cv::Mat& result_in_image, std::uint64_t revision);
  bool has_preview() const { return !preview_.empty(); }
  const cv::Mat& preview() const { return preview_; }  // padded canvas size, 0/255
  bool AcceptAssist();                                 // false without a preview
  void DiscardAssist();
  // Canvas mapping (pixel centres at integers), for tests and for the cursor.
  QPointF ImageToWidget(const cv::Point2d& p) const;
  cv::Point2d WidgetToImage(const QPointF& w) const;
  QSize sizeHint() const override { return {640, 480}; }

 signals:
  void strokeFinished();  // after every stroke, undo, redo or reset
  void brushRadiusChanged(double radius);
  void zoomChanged(double zoom);
  void assistChanged();  // seed mode, seeds or preview changed

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;
  void keyPressEvent(QKeyEvent*) override;
  void leaveEvent(QEvent*) override;

 private:
  void PadPhoto(const cv::Mat& photo_rgb);  // photo_padded_ for the model's margin
  void RecompositeAll();
  void Recomposite(const cv::Rect& canvas_roi);
  QRectF FitRect() const;  // widget rectangle of the whole canvas at zoom 1
  double Scale() const;
  QPointF Offset() const;
  void PaintSeed(const cv::Point2d& a, const cv::Point2d& b);  // image pixels, label seed_label_
  QRect CanvasToWidget(const cv::Rect& canvas_roi) const;      // widget pixels covering it

  MaskEditModel model_;
  cv::Mat photo_padded_;  // RGB, grey outside the photo
  QImage composite_;      // padded canvas size, RGB888
  double radius_ = 12, opacity_ = 0.5;
  bool eraser_ = false, cursor_inside_ = false;
  QPointF cursor_;
  ZoomPan zoom_pan_;
  bool panning_ = false;
  QPointF pan_from_;
  bool seed_mode_ = false, seeding_ = false;
  unsigned char seed_label_ = 0;
  cv::Point2d last_seed_;
  cv::Mat seeds_, preview_;  // padded canvas size
  std::uint64_t revision_ = 0;
};

}  // namespace hoi::gui
