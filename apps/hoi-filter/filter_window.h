#pragma once
// The filtering app's main window: a sample queue (task "filter", leased) and five screens —
// human check, object check (six views), object mask editor, template assignment, contact
// picker. Every decision is written to the store at once; the last one can be undone.

#include <QCheckBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QListWidget>
#include <QMainWindow>
#include <QProgressBar>
#include <QPushButton>
#include <QSlider>
#include <QTabWidget>
#include <QTimer>
#include <any>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/core/progress.h"
#include "hoi/gui/annotation_window.h"
#include "hoi/gui/image_view.h"
#include "hoi/gui/mask_canvas.h"
#include "hoi/gui/mesh_cache.h"
#include "hoi/gui/part_picker.h"
#include "hoi/gui/sample_queue.h"
#include "hoi/gui/sample_scene.h"
#include "hoi/gui/shortcuts.h"
#include "hoi/render/offscreen_renderer.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/sample_masks.h"
#include "hoi/store/team.h"

namespace hoi::gui {
class ReviewPanel;
class ScenePrefetcher;
}  // namespace hoi::gui

namespace hoi::filter {

struct FilterOptions {
  std::filesystem::path store;      // .hoidb (must exist)
  std::string annotator;            // who decides
  std::filesystem::path templates;  // template library <category>/*.ply|obj (optional)
  std::filesystem::path part_map;   // part-map JSON (hoi/body/part_map.h) for the contact picker
  // SMPL-X .npz (--smplx-model; empty: $HOI_SMPLX_MODEL, if set): when the human mesh does not
  // match `part_map` (a real SMPL-X body has 10,475 vertices), its part map is derived from
  // this model, kept in the store by the model's fingerprint (store::PartMapOfModel).
  std::string smplx_model;
  std::chrono::milliseconds lease{std::chrono::minutes(10)};
  // Review mode (a reviewer): walk the finished samples showing the annotator's decisions,
  // mask and contacts, and approve or reject them (gui::ReviewPanel); nothing else is changed.
  bool review = false;
  int mask_margin = 64;     // canvas pixels beyond each photo border (at least: grown
                            // to hold a saved canvas that reaches further)
  int six_view_size = 200;  // pixels per object view
  // A freshly opened object above this many vertices is first drawn from a decimated copy
  // (prepared in the background), then from the full mesh once the event loop is free. 0: never.
  int six_view_preview_max_vertices = 5000;
};

class FilterWindow : public QMainWindow {
  Q_OBJECT
 public:
  enum Screen { kHuman = 0, kObject, kMask, kTemplate, kContacts };
  explicit FilterWindow(const FilterOptions& options, QWidget* parent = nullptr);
  ~FilterWindow() override;

  // Opens the first unfinished sample (or the first one); false when none can be claimed.
  bool OpenFirst();
  QString current_sample() const { return queue_->current(); }
  // The sample on screen (empty before the first load or after a failed one); differs from
  // current_sample() only while queued navigation keys have not been handled yet.
  QString shown_sample() const { return shown_; }
  bool prefetch_pending() const;  // neighbours of the open sample still being prepared
  bool full_views_pending() const { return full_views_timer_.isActive(); }  // six views still from the preview
  void ShowScreen(Screen screen);

  // Actions (also bound to buttons and shortcuts).
  void Pass();  // decision for the current screen's target (human or object)
  void Delete();
  void NeedsReconstruction();  // object only
  // Undoes the last decision of this window, whatever it was (pass/delete/needs
  // reconstruction, a mask version, a template assignment, a contact set), in the order they
  // were made; the status bar says what was undone. The undone sample is opened first when
  // another one is on screen (e.g. after the window moved on).
  void UndoLastDecision();
  void SaveMask();  // new object mask version: the whole canvas with its offset
  // Mask assist (gui::MaskCanvas, image::AssistMask): marks object/background strokes in
  // seed mode; RunMaskAssist starts GrabCut from the editor's mask, the object box and the marks
  // on a worker thread (false, with a status message, when no sample is open or one is
  // running) and returns at once: the window stays usable, the mask screen shows the iterations
  // done. The result is shown as a preview, unless the annotator left the sample or changed
  // the mask or the marks meanwhile (then it is dropped, and the status says so). Accept makes
  // the preview the editor's mask (one stroke undo step, saved by SaveMask like any stroke),
  // Discard drops it. CancelMaskAssist (Esc on the mask while it runs; also opening another
  // sample and closing the window): GrabCut has no cancel hook of its own, so the assist runs
  // it one iteration at a time and stops before the next one (at most one iteration, ~0.2 s on
  // the 800×426 sheep, is still computed); whatever arrives after a cancel is dropped.
  void SetMaskAssistMarking(bool on);
  bool RunMaskAssist();
  void CancelMaskAssist();
  bool mask_assist_running() const { return assist_running_; }
  void AcceptMaskAssist();
  void DiscardMaskAssist();
  // The latest assist (milliseconds from RunMaskAssist, wall clock, on the GUI thread).
  struct AssistTimings {
    double first_progress_ms = -1;  // the first iteration shown (-1: none)
    double result_ms = -1;          // the preview (or the failure) shown (-1: none)
    int iterations = 0, total = 0;  // iterations reported / planned
  };
  const AssistTimings& mask_assist_timings() const { return assist_timings_; }
  QProgressBar* mask_assist_progress() const { return assist_progress_; }
  // For tests: called on the worker thread after each GrabCut iteration (done, total), e.g. to
  // hold the worker until the test has left the sample.
  void SetMaskAssistIterationHookForTests(std::function<void(int, int)> hook) { assist_hook_ = std::move(hook); }
  // Object screen: flips the six views between the sample's latest object mesh version (a new
  // reconstruction) and the previous one, each with its own latest pose; a no-op (with a status
  // message) for a sample with one version.
  void FlipMeshVersion();
  int shown_mesh_version() const;  // the version the six views show (0: no sample)
  void AssignSelectedTemplate();
  // Contact screen (Return there): confirms the picked set — none ticked is "no contact" —,
  // saves it unless the store already holds it as this annotator's, and moves on: to the first
  // step of this sample not done yet (human, object, mask), or, when every step is done, to
  // the next sample not done (its human screen). False (with a status message) when nothing
  // was saved (no part map fits the body, review mode, the other annotator's result kept).
  bool ConfirmContacts();

  // For tests and screenshots.
  store::AnnotationStore& store() { return *store_; }
  gui::SampleQueue* queue() const { return queue_; }
  gui::ReviewPanel* review_panel() const { return review_; }
  gui::MaskCanvas* mask_canvas() const { return mask_canvas_; }
  gui::PartPicker* picker() const { return picker_; }
  QTabWidget* tabs() const { return tabs_; }
  QListWidget* templates() const { return templates_; }
  gui::ShortcutManager* shortcuts() const { return shortcuts_; }
  QSlider* human_opacity() const { return human_opacity_; }
  gui::ImageView* six_views() const { return six_views_; }
  QLabel* mesh_version_label() const { return mesh_version_label_; }
  QLabel* human_decision_label() const { return human_decision_; }  // current decision and history
  QString last_status() const { return last_status_; }
  std::filesystem::path DraftPath(const QString& sample) const;

 private:
  struct UndoEntry {
    enum Kind { kDecision, kContacts, kTemplate, kMask };
    UndoEntry(Kind k, std::string s) : kind(k), sample(std::move(s)) {}
    Kind kind;
    std::string sample;
    store::DecisionTarget target = store::DecisionTarget::kHuman;
    std::int64_t decision_id = 0;  // kDecision: the decision made
    std::vector<int> previous_parts;
    std::string part_map_version;  // kContacts: the map the parts were picked on
    bool had_contacts = false;
    std::int64_t template_id = 0;  // kTemplate: the assignment made
    std::string template_path;
    int mask_version = 0;  // kMask: the version saved
  };
  void BuildUi();
  void BindShortcuts();
  void LoadSample(const QString& name);
  void Decide(store::DecisionTarget target, store::Decision decision);
  // After a decision or a mask save: when it completed the current sample's steps
  // (store::FilterStepsDone; `was_done`: it was complete before), opens the next sample not
  // done on its first screen (human). Contact picks never move on (one click per part).
  void AdvanceWhenDone(bool was_done);
  // A write of the current sample through gui::WriteWithConfirmation (no silent overwrite);
  // the record's id, or nullopt when the annotator kept the other result.
  std::optional<std::int64_t> CheckedWrite(store::ResultKind kind, const std::function<std::int64_t()>& write);
  static constexpr store::ResultKind kCheckedKinds[] = {store::ResultKind::kHumanDecision,
                                                        store::ResultKind::kObjectDecision,
                                                        store::ResultKind::kContacts, store::ResultKind::kObjectMask};
  std::map<store::ResultKind, std::int64_t> seen_;  // latest record ids when the sample opened
  void UpdateHumanView();
  // The six views of the object (`preview`: a decimated copy of the canonical mesh to draw
  // instead, for the first frame of a freshly opened sample).
  void UpdateObjectViews(const mesh::TriangleMesh* preview = nullptr);
  void UpdateMeshVersionLabel();
  void UpdateObjectCrops();  // the object crop and its mask (after a mask save or undo)
  void UpdateDecisionLabels();
  void LoadTemplates();
  void OnContactsChanged(const std::vector<int>& parts);
  void LoadContacts();
  void OnStroke();
  void OnMaskAssistProgress(int generation, int done, int total);
  void OnMaskAssistFinished(int generation, const cv::Mat& result, const QString& error);
  void UpdateMaskAssistUi();
  void LoadMaskEditor(const QString& sample, bool restore_draft);
  void Status(const QString& text);
  std::vector<gui::SampleState> StatesOf(const std::vector<store::Sample>& samples) const;
  // What LoadSample derives from a scene without widgets or VTK (the prefetcher's extras):
  // the human layers (shaded render, silhouette) and the six views' preview mesh.
  struct Prepared {
    cv::Mat human_shaded, human_silhouette;
    mesh::TriangleMesh object_preview;  // empty when the object is small enough to draw at once
  };
  static std::any Prepare(const gui::SampleScene& scene, const FilterOptions& options,
                          const gui::DecimationCache& cache);

  FilterOptions options_;
  gui::DecimationCache decimation_cache_;
  std::unique_ptr<store::AnnotationStore> store_;
  gui::BodyPartMaps part_maps_;                 // --part-map, else the SMPL-X model's (from the store)
  const body::PartMap* contact_map_ = nullptr;  // the map of the shown sample's body (or none)
  std::optional<gui::SampleScene> scene_;
  std::unique_ptr<render::OffscreenRenderer> renderer_;
  cv::Mat human_shaded_, human_silhouette_;
  gui::ScenePrefetcher* prefetcher_ = nullptr;
  QTimer full_views_timer_;  // the six views from the full mesh after a preview
  QString shown_;
  std::vector<UndoEntry> undo_;

  gui::SampleQueue* queue_ = nullptr;
  gui::ReviewPanel* review_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  gui::ShortcutManager* shortcuts_ = nullptr;
  // human
  gui::ImageView* human_view_ = nullptr;
  QSlider* human_opacity_ = nullptr;
  QCheckBox* human_toggle_ = nullptr;
  QLabel* human_decision_ = nullptr;
  // object
  gui::ImageView* six_views_ = nullptr;
  gui::ImageView* object_crop_ = nullptr;
  gui::ImageView* object_mask_crop_ = nullptr;
  QLabel* object_decision_ = nullptr;
  QLabel* mesh_version_label_ = nullptr;
  QPushButton* flip_button_ = nullptr;
  // The other mesh version shown instead of the scene's (after FlipMeshVersion); none: the scene's.
  std::optional<gui::ObjectVersionView> flipped_;
  // mask
  gui::MaskCanvas* mask_canvas_ = nullptr;
  QSlider* brush_size_ = nullptr;
  QSlider* mask_opacity_ = nullptr;
  QPushButton* eraser_button_ = nullptr;
  QPushButton* assist_mark_button_ = nullptr;
  QPushButton* assist_run_button_ = nullptr;  // "Cancel assist" while one runs
  QProgressBar* assist_progress_ = nullptr;
  QPushButton* assist_accept_button_ = nullptr;
  QPushButton* assist_discard_button_ = nullptr;
  QLabel* mask_label_ = nullptr;
  // Mask assist worker: one thread at a time; assist_generation_ is the run whose result is
  // wanted (bumped by a cancel, so whatever an older run posts is dropped).
  std::thread assist_thread_;
  int assist_thread_generation_ = 0;  // the run assist_thread_ executes
  int assist_generation_ = 0;
  bool assist_running_ = false;
  CancelToken assist_cancel_;
  std::string assist_sample_;
  std::uint64_t assist_revision_ = 0;  // the canvas revision the run started from
  QElapsedTimer assist_clock_;
  AssistTimings assist_timings_;
  std::function<void(int, int)> assist_hook_;
  // template
  QListWidget* templates_ = nullptr;
  QLabel* template_label_ = nullptr;
  // contacts
  gui::PartPicker* picker_ = nullptr;
  QWidget* contacts_page_ = nullptr;         // the contact screen (its scroll area): Return confirms there
  QPushButton* confirm_contacts_ = nullptr;  // disabled where no part map fits the body
  gui::ImageView* contact_photo_ = nullptr;
  QLabel* contact_label_ = nullptr;

  QString last_status_;
};

}  // namespace hoi::filter
