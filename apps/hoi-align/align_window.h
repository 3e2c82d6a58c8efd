#pragma once
// The alignment app's main window: a queue of samples that passed filtering (lowest
// human+object IoU first, task "align", leased; the figures are computed in the background
// and kept in the store, gui::QueueScorer), the photo with the human and the object as
// wireframes / translucent silhouettes, three novel views (side, top, back) of human + object,
// translate / rotate / scale steps (fine and coarse), numeric fields, camera or object axes,
// undo / redo / reset, a live readout (object IoU, human+object IoU, collision, contact) and
// Save (Ctrl+S, or Return on the photo or a view) of a `fine` stage pose, a "cannot annotate" flag with a reason
// (stored in the store, undoable). The pose in progress is autosaved to a draft file at most every kAutosaveIntervalMs
// (500 ms; and when the sample changes or the window closes): a crash loses about the last half second of edits at most
// (plus an update still running). The wireframe on the photo and the novel views draw decimated copies of big meshes;
// the readout never does.
//
// Update latency: a pose change immediately recomputes the object silhouette, both IoUs and
// the photo overlay (Update); collision, contact and the three novel views follow in one
// deferred update (a zero-timer), so a burst of key-repeat events collapses to the latest
// pose — the final pose is always fully updated. FlushUpdates() runs the deferred work now.
//
// Refine (Ctrl+R): the HOI-Gaussian optimizer (splat::OptimizeHoi, the entry point of
// hoi-optimize, configured by RefineConfig) runs from the current pose on a worker thread with
// progress in the side panel; the window stays usable (one core is left to it). The result is a
// candidate: drawn in magenta over the photo and in the novel views, its readout beside the
// current one, until it is accepted (Ctrl+Return: the pose becomes it, one undoable step, saved
// by Save like any pose) or discarded (Esc on the photo or a view, which also cancels a running
// refine through the optimizer's CancelToken). Opening another sample or closing cancels it.

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QHash>
#include <QLabel>
#include <QMainWindow>
#include <QProgressBar>
#include <QPushButton>
#include <QRadioButton>
#include <QTimer>
#include <any>
#include <array>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/core/progress.h"
#include "hoi/geometry/sim3.h"
#include "hoi/gui/annotation_window.h"
#include "hoi/gui/image_view.h"
#include "hoi/gui/mesh_cache.h"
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
namespace hoi::splat {
struct OptimizerResult;
}
namespace hoi::gui {
class QueueScorer;
class ReviewPanel;
class ScenePrefetcher;
}  // namespace hoi::gui

namespace hoi::align {

struct AlignOptions {
  std::filesystem::path store;  // .hoidb (must exist)
  std::string annotator;
  std::filesystem::path part_map;  // for the contact readout and refine (optional)
  // SMPL-X .npz (--smplx-model; empty: $HOI_SMPLX_MODEL, if set): where the human mesh does not
  // fit `part_map` (a real SMPL-X body has 10,475 vertices), the model's part map, kept in the
  // store by the model's fingerprint (gui::BodyPartMaps).
  std::string smplx_model;
  bool all_samples = false;  // queue every sample, not only those that passed filtering
  // Review mode (a reviewer): walk the finished samples showing the annotator's fine pose and
  // approve or reject it (gui::ReviewPanel); nothing else is saved.
  bool review = false;
  std::chrono::milliseconds lease{std::chrono::minutes(10)};
  int novel_view_size = 300;     // pixels (square)
  int collision_samples = 2000;  // surface samples per mesh for the live collision readout
  // Drawing aids only (the readout always uses the full meshes): meshes above these vertex
  // counts are decimated (mesh::Decimate, once per sample) for the photo's object wireframe
  // and for the novel views. 0: never decimate.
  int wireframe_max_vertices = 1500;
  int novel_view_max_vertices = 3000;
  // Refine: "dotted.key=value" settings applied over RefineConfig's defaults (e.g.
  // "iterations.stage1=40"), as hoi-optimize --set.
  std::vector<std::string> refine_settings;
};

// The optimizer configuration of Refine: hoi-optimize's default one (DefaultOptimizerConfig with
// its default preset "full": 100 + 60 iterations at a 256 px working size, 4,000 object
// Gaussians), with hoi_loss.contact.source "auto" (the sample's contact parts marked by an
// annotator when it has them and the part map matches the human mesh, else the predicted
// region; ResolveContactSource) and threads = all hardware threads but one (the window keeps
// one), then `settings` (splat::ApplyConfigSetting). Throws hoi::Error naming a bad setting.
nlohmann::json RefineConfig(const std::vector<std::string>& settings);

// The latest refine (milliseconds from Ctrl+R, wall clock, measured on the GUI thread).
struct RefineTimings {
  double first_progress_ms = -1;  // the first iteration's progress shown (-1: none yet)
  double result_ms = -1;          // the result (or the cancellation or error) shown
  int iterations = 0, total = 0;  // iterations reported / planned
  int progress_events = 0;        // progress updates the window handled
  bool cancelled = false;
  std::string contact_source;  // "annotated", "predicted" or "both" (the optimizer's choice)
  std::string error;           // the optimizer's error, when it failed
};

// Autosave throttle: the draft is written at most this often while the pose changes.
inline constexpr int kAutosaveIntervalMs = 500;

// Live readout of one pose.
struct Readout {
  double object_iou = 0, human_object_iou = 0;  // for the current pose, always
  double collision = 0;                         // metrics::CollisionEvaluator value (/ Size)
  double contact = -1;                          // metrics::ContactDistance value (/ Size); -1: no contact parts
  // true: collision and contact still belong to an earlier pose (the deferred update has not
  // run yet; FlushUpdates() runs it).
  bool metrics_pending = false;
  double iou_ms = 0;      // object silhouette + both IoUs, milliseconds
  double metrics_ms = 0;  // collision + contact, milliseconds
  double ms = 0;          // iou_ms + metrics_ms
};

// Where the time of the latest pose change went (milliseconds, wall clock).
struct UpdateTimings {
  double immediate_ms = 0;  // silhouette + IoU + photo overlay + fields (on the key press)
  double overlay_ms = 0;    //   of which the photo overlay
  double deferred_ms = 0;   // collision + contact + three novel views (coalesced)
  double views_ms = 0;      //   of which the three novel views
  double autosave_ms = 0;   // the latest draft write (throttled, not per update)
  int coalesced = 0;        // pose changes folded into the latest deferred update
};

class AlignWindow : public QMainWindow {
  Q_OBJECT
 public:
  enum class Op { kTranslate, kRotate, kScale };
  explicit AlignWindow(const AlignOptions& options, QWidget* parent = nullptr);
  ~AlignWindow() override;

  bool OpenFirst();
  QString current_sample() const { return queue_->current(); }
  // The sample on screen (empty before the first load or after a failed one). Differs from
  // current_sample() only while queued navigation keys have not been handled yet.
  QString shown_sample() const { return shown_; }
  // Loading and background work, for tests and benchmarks: sample loads started since
  // construction; navigation keys waiting to be handled; neighbours still being prepared;
  // the queue's ordering figures still being checked or computed.
  int loads_started() const { return loads_started_; }
  bool load_pending() const { return queue_->navigation_pending(); }
  bool prefetch_pending() const;
  bool scoring_pending() const;
  int scorer_computed() const;  // figures the latest scoring pass recomputed (not taken from the store)
  // The queue's ordering figure of a sample (human+object IoU of its starting pose), when known.
  std::optional<double> queue_score(const QString& sample) const;

  // One step: axis 0..2 (x, y, z; ignored for scale), sign ±1, coarse or fine.
  void Step(Op op, int axis, int sign, bool coarse);
  // Moves the object by a world-frame (= body-frame axes) translation, metres.
  void Translate(const Eigen::Vector3d& delta);
  void SetPose(const geometry::Sim3& object_from_canonical);  // an undoable edit
  void Undo();
  void Redo();
  void ResetPose();  // back to the pose the sample opened with (undoable)
  // Writes a `fine` pose. A pose whose object IoU is below the one the sample opened with
  // (or was last saved with) asks first (a QMessageBox named "confirm_lower_iou"; No keeps it
  // unsaved).
  void Save();
  // Refine (see the top of this file). StartRefine is false (with a status message) when no
  // sample is open, one is running, in review mode or for a bad RefineConfig. CancelRefine asks
  // the running optimizer to stop before its next iteration; no candidate then comes.
  bool StartRefine();
  void CancelRefine();
  bool refine_running() const { return refine_thread_.joinable(); }
  // The refined pose waiting for a decision (body frame), and its readout (always complete).
  const std::optional<geometry::Sim3>& candidate() const { return candidate_; }
  const Readout& candidate_readout() const { return candidate_readout_; }
  void AcceptCandidate();  // the pose becomes the candidate: one undoable step
  void DiscardCandidate();
  const RefineTimings& refine_timings() const { return refine_timings_; }
  QProgressBar* refine_progress() const { return refine_progress_; }
  // Asks for a "cannot annotate" reason (preset reasons or a written one; Ctrl+K) and flags.
  void AskCannotAnnotate();
  // The preset reasons the dialog offers.
  static QStringList CannotAnnotateReasons();
  // The autosave indicator in the status bar: "autosave: pending", "autosaved HH:MM:SS", ….
  QLabel* autosave_label() const { return autosave_label_; }
  QPushButton* save_button() const { return save_button_; }
  QLabel* readout_label() const { return readout_label_; }
  QDoubleSpinBox* pose_field(int i) const { return fields_[i]; }
  // Flags the current sample "cannot annotate" with a non-empty reason (replacing an earlier
  // flag); undoable. False (and a status message) when the reason is empty or the write fails.
  bool MarkCannotAnnotate(const QString& reason);
  // Clears the current sample's flag; undoable. False when there is none.
  bool ClearCannotAnnotate();
  // The current sample's flag in the store.
  std::optional<store::CannotAnnotateFlag> cannot_annotate() const;
  // Runs the pending deferred update (collision, contact, novel views) and the pending
  // autosave now. Called on sample change, Save and close.
  void FlushUpdates();
  bool updates_pending() const { return deferred_timer_.isActive(); }
  bool autosave_pending() const { return draft_dirty_; }

  const geometry::Sim3& pose() const { return pose_; }
  const Readout& readout() const { return readout_; }
  // Immediate + deferred time of the latest fully updated pose, and the novel views' share.
  double last_update_ms() const { return timings_.immediate_ms + timings_.deferred_ms; }
  double last_views_ms() const { return timings_.views_ms; }
  const UpdateTimings& timings() const { return timings_; }
  store::AnnotationStore& store() { return *store_; }
  gui::SampleQueue* queue() const { return queue_; }
  gui::ReviewPanel* review_panel() const { return review_; }
  gui::ShortcutManager* shortcuts() const { return shortcuts_; }
  gui::ImageView* main_view() const { return main_view_; }
  gui::ImageView* novel_view(int i) const { return novel_[i]; }
  // The camera of novel view i (0 side, 1 top, 2 back), world frame, view-image pixels.
  const camera::PinholeCamera& novel_camera(int i) const { return novel_cameras_[i]; }
  QLabel* flag_label() const { return flag_label_; }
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
  void ApplyDeltaNoUndo(const geometry::Sim3& delta_about_centroid);
  void Update();          // immediate: silhouette, IoUs, photo overlay, fields; schedules the rest
  void DeferredUpdate();  // collision, contact, novel views (zero-timer; coalesces key repeat)
  void DrawOverlay();
  void RebuildOverlayBase(int key);
  void UpdateFields();
  void UpdateReadoutLabel();
  void UpdateFlagUi();
  void ApplyFields();
  void ScheduleAutosave();
  void WriteDraft();
  void closeEvent(QCloseEvent* event) override;
  bool eventFilter(QObject* watched, QEvent* event) override;
  void Status(const QString& text);
  std::vector<gui::SampleState> StatesOf(const std::vector<store::Sample>& samples) const;
  void OrderQueue(std::vector<store::Sample>& samples);
  void StartScoring();
  void OnScored(const QHash<QString, double>& figures);
  void OnScoringProgress(int checked, int total);
  // Everything LoadSample derives from a scene that needs no widget or VTK: computed by the
  // prefetcher's worker for the neighbours of the open sample, else on opening.
  struct Prepared {
    cv::Mat human_silhouette, human_wire, human_wire_mask, object_tint;
    mesh::TriangleMesh object_wire_canonical, human_view, object_view;
    double canonical_size = 1;
    Eigen::Vector3d canonical_centroid = Eigen::Vector3d::Zero();
    std::shared_ptr<metrics::CollisionEvaluator> collision;
    std::shared_ptr<geometry::MeshQuery> object_query;
  };
  static std::any Prepare(const gui::SampleScene& scene, const AlignOptions& options,
                          const gui::DecimationCache& cache);
  void PrefetchNeighbours(const QString& name);
  // The IoUs of `pose` into `out` and its silhouette into `silhouette`.
  void ComputeIoU(const geometry::Sim3& pose, Readout& out, cv::Mat& silhouette) const;
  void ComputeMetrics(const geometry::Sim3& pose, Readout& out) const;  // collision + contact
  void DrawObjectWire(cv::Mat& img, const geometry::Sim3& pose, const cv::Vec3b& rgb) const;
  void OnRefineProgress(int generation, int done, int total);
  void OnRefineFinished(int generation, const std::shared_ptr<splat::OptimizerResult>& result, const QString& error);
  void StopRefine();  // cancels and joins a running refine; its events are then ignored
  void UpdateRefineUi();
  void SetAutosaveText(const QString& text);
  void RenderNovelViews();
  // A drag in a novel view: the object follows the pointer in the view's image plane at the
  // object's depth; the whole drag is one undo step.
  void BeginDrag(int view);
  void DragInView(int view, const QPointF& from, const QPointF& to);
  void EndDrag(int view);
  // Writes a flag state (reason; nullopt: unflagged) to the store; false on failure.
  bool WriteFlag(const std::optional<std::string>& reason);

  AlignOptions options_;
  gui::DecimationCache decimation_cache_;
  std::unique_ptr<store::AnnotationStore> store_;
  // --part-map, else the SMPL-X model's (from the store); mutable: the model's map is loaded on first need,
  // also from the const readout.
  mutable gui::BodyPartMaps part_maps_;
  std::optional<gui::SampleScene> scene_;
  geometry::Sim3 pose_, start_pose_;
  double start_object_iou_ = 0;    // of start_pose_ (a save below it asks first)
  std::int64_t seen_pose_id_ = 0;  // the latest fine pose when the sample opened (no silent overwrite)
  // One undoable edit: the state to go back to (a pose, or the flag's reason; nullopt:
  // unflagged).
  struct Edit {
    bool is_flag = false;
    geometry::Sim3 pose;
    std::optional<std::string> flag;
  };
  void ApplyEdit(const Edit& edit, std::vector<Edit>& inverse_to);
  std::vector<Edit> undo_, redo_;
  std::optional<geometry::Sim3> drag_start_;
  Readout readout_;
  UpdateTimings timings_;
  int changes_since_deferred_ = 0;
  double pending_immediate_ms_ = 0, pending_overlay_ms_ = 0;
  QTimer deferred_timer_, autosave_timer_;
  QElapsedTimer since_draft_;
  bool draft_dirty_ = false;
  // Per sample caches.
  cv::Mat human_silhouette_, human_wire_, human_wire_mask_, object_silhouette_;
  // Photo overlay caches: the photo with the human layers (rebuilt when a display toggle
  // changes), the photo blended with the object tint, and the object's wireframe mesh.
  cv::Mat overlay_base_, object_tint_;
  int overlay_base_key_ = -1;
  mesh::TriangleMesh object_wire_canonical_;
  double canonical_size_ = 1;
  Eigen::Vector3d canonical_centroid_ = Eigen::Vector3d::Zero();
  std::shared_ptr<metrics::CollisionEvaluator> collision_;
  std::shared_ptr<geometry::MeshQuery> object_query_;
  std::vector<int> contact_parts_;
  std::unique_ptr<render::OffscreenRenderer> renderer_;
  std::array<camera::PinholeCamera, 3> novel_cameras_;
  std::map<std::string, double> iou_cache_;  // queue ordering figures (stored + scorer's)
  gui::QueueScorer* scorer_ = nullptr;
  gui::ScenePrefetcher* prefetcher_ = nullptr;
  QLabel* scoring_label_ = nullptr;
  QString shown_;
  int loads_started_ = 0;
  // Refine.
  std::thread refine_thread_;
  CancelToken refine_cancel_;
  int refine_generation_ = 0;  // events of an older refine are ignored
  QElapsedTimer refine_clock_;
  geometry::Sim3 refine_from_;
  std::optional<geometry::Sim3> candidate_;
  Readout candidate_readout_;
  RefineTimings refine_timings_;
  int candidate_slot_ = -1;  // the candidate's actor in the novel views

  gui::SampleQueue* queue_ = nullptr;
  gui::ReviewPanel* review_ = nullptr;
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
  QPushButton* save_button_ = nullptr;
  QPushButton* refine_button_ = nullptr;  // "Cancel" while a refine runs
  QPushButton* accept_candidate_ = nullptr;
  QPushButton* discard_candidate_ = nullptr;
  QProgressBar* refine_progress_ = nullptr;
  QLabel* autosave_label_ = nullptr;
  QLabel* pose_label_ = nullptr;
  QLabel* flag_label_ = nullptr;
  QPushButton* clear_flag_ = nullptr;
  QString last_status_;
  bool updating_fields_ = false;
};

}  // namespace hoi::align
