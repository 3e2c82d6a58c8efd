#pragma once
// The alignment app's main window: a queue of samples that passed filtering (lowest
// human+object IoU first, task "align", leased), the photo with the human and the object as
// wireframes / translucent silhouettes, three novel views (side, top, back) of human + object,
// translate / rotate / scale steps (fine and coarse), numeric fields, camera or object axes,
// undo / redo / reset, a live readout (object IoU, human+object IoU, collision, contact) and
// Save (Enter) of a `fine` stage pose. The pose in progress is autosaved to a draft file.

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QMainWindow>
#include <QRadioButton>

#include <array>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/geometry/sim3.h"
#include "hoi/gui/image_view.h"
#include "hoi/gui/sample_queue.h"
#include "hoi/gui/sample_scene.h"
#include "hoi/gui/shortcuts.h"
#include "hoi/render/offscreen_renderer.h"
#include "hoi/store/annotation_store.h"

namespace hoi::metrics {
class CollisionEvaluator;
}
namespace hoi::geometry {
class MeshQuery;
}

namespace hoi::align {

struct AlignOptions {
  std::filesystem::path store;     // .hoidb (must exist)
  std::string annotator;
  std::filesystem::path part_map;  // for the contact readout (optional)
  bool all_samples = false;        // queue every sample, not only those that passed filtering
  std::chrono::milliseconds lease{std::chrono::minutes(10)};
  int novel_view_size = 300;       // pixels (square)
  int collision_samples = 2000;    // surface samples per mesh for the live collision readout
};

// Live readout of one pose.
struct Readout {
  double object_iou = 0, human_object_iou = 0;
  double collision = 0;   // metrics::CollisionEvaluator value (/ Size)
  double contact = -1;    // metrics::ContactDistance value (/ Size); -1: no contact parts
  double ms = 0;          // time to compute it
};

class AlignWindow : public QMainWindow {
  Q_OBJECT
 public:
  enum class Op { kTranslate, kRotate, kScale };
  explicit AlignWindow(const AlignOptions& options, QWidget* parent = nullptr);
  ~AlignWindow() override;

  bool OpenFirst();
  QString current_sample() const { return queue_->current(); }

  // One step: axis 0..2 (x, y, z; ignored for scale), sign ±1, coarse or fine.
  void Step(Op op, int axis, int sign, bool coarse);
  // Moves the object by a world-frame (= body-frame axes) translation, metres.
  void Translate(const Eigen::Vector3d& delta);
  void SetPose(const geometry::Sim3& object_from_canonical);  // an undoable edit
  void Undo();
  void Redo();
  void ResetPose();   // back to the pose the sample opened with (undoable)
  void Save();        // writes a `fine` pose
  void MarkCannotAnnotate(const QString& reason);

  const geometry::Sim3& pose() const { return pose_; }
  const Readout& readout() const { return readout_; }
  double last_update_ms() const { return last_update_ms_; }
  double last_views_ms() const { return last_views_ms_; }
  store::AnnotationStore& store() { return *store_; }
  gui::SampleQueue* queue() const { return queue_; }
  gui::ShortcutManager* shortcuts() const { return shortcuts_; }
  gui::ImageView* main_view() const { return main_view_; }
  gui::ImageView* novel_view(int i) const { return novel_[i]; }
  QComboBox* axes() const { return axes_; }
  QString last_status() const { return last_status_; }
  QString readout_text() const;
  std::filesystem::path DraftPath(const QString& sample) const;
  // Translation step sizes (metres), rotation (radians), scale (fraction), fine / coarse.
  double step(Op op, bool coarse) const;

 private:
  void BuildUi();
  void BindShortcuts();
  void LoadSample(const QString& name);
  void ApplyDelta(const geometry::Sim3& delta_about_centroid);
  void Update();  // readout, photo overlay, novel views, fields, autosave
  void UpdateFields();
  void ApplyFields();
  void WriteDraft();
  void Status(const QString& text);
  gui::SampleState StateOf(const store::Sample& s) const;
  void OrderQueue(std::vector<store::Sample>& samples);
  Readout ComputeReadout(const geometry::Sim3& pose);
  void DragInView(int view, const QPointF& from, const QPointF& to);

  AlignOptions options_;
  std::unique_ptr<store::AnnotationStore> store_;
  std::optional<body::PartMap> part_map_;
  std::optional<gui::SampleScene> scene_;
  geometry::Sim3 pose_, start_pose_;
  std::vector<geometry::Sim3> undo_, redo_;
  Readout readout_;
  // Per sample caches.
  cv::Mat human_silhouette_, human_wire_, union_mask_, object_silhouette_;
  double canonical_size_ = 1;
  Eigen::Vector3d canonical_centroid_ = Eigen::Vector3d::Zero();
  std::unique_ptr<metrics::CollisionEvaluator> collision_;
  std::unique_ptr<geometry::MeshQuery> object_query_;
  std::vector<int> contact_parts_;
  std::unique_ptr<render::OffscreenRenderer> renderer_;
  std::array<camera::PinholeCamera, 3> novel_cameras_;
  std::map<std::string, double> iou_cache_;

  gui::SampleQueue* queue_ = nullptr;
  gui::ShortcutManager* shortcuts_ = nullptr;
  gui::ImageView* main_view_ = nullptr;
  std::array<gui::ImageView*, 3> novel_{};
  QCheckBox* show_wire_ = nullptr;
  QCheckBox* show_silhouette_ = nullptr;
  QCheckBox* show_human_ = nullptr;
  QCheckBox* show_object_ = nullptr;
  QComboBox* axes_ = nullptr;
  QRadioButton* coarse_ = nullptr;
  std::array<QDoubleSpinBox*, 3> fine_steps_{}, coarse_steps_{};
  std::array<QDoubleSpinBox*, 7> fields_{};  // tx ty tz (m), rx ry rz (axis-angle, deg), s
  QLabel* readout_label_ = nullptr;
  QLabel* pose_label_ = nullptr;
  QString last_status_;
  double last_update_ms_ = 0, last_views_ms_ = 0;
  bool updating_fields_ = false;
};

}  // namespace hoi::align
