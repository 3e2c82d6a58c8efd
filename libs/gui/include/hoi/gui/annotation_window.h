#pragma once
// Set-up shared by the annotation apps' main windows (hoi-filter, hoi-align): the store opened for
// one annotator, the optional part map, the leased sample queue docked on the left, and its lease
// released when the window goes.
#include <QDockWidget>
#include <QMainWindow>
#include <QString>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "hoi/body/part_map.h"
#include "hoi/gui/sample_queue.h"
#include "hoi/gui/shortcuts.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/team.h"

namespace hoi::gui {

// Opens the store at `path` (it must exist) and registers `annotator` in it. Throws hoi::Error
// "<app>: --annotator is required" when `annotator` is empty, or the store's own error.
std::unique_ptr<store::AnnotationStore> OpenStoreForAnnotator(const std::filesystem::path& path,
                                                              const std::string& annotator, const std::string& app);

// The part map read from `path` (hoi/body/part_map.h), or nothing when `path` is empty.
std::optional<body::PartMap> ReadPartMapIfGiven(const std::filesystem::path& path);

// The part map of a human mesh, for hoi-filter's contact picker and hoi-align's contact readout
// and refine: the map given (--part-map) when it has the mesh's vertex count, else the map of the
// SMPL-X model given (--smplx-model; empty: $HOI_SMPLX_MODEL), loaded when first needed and taken
// from the store (store::PartMapOfModel: derived once and kept there by the model's
// fingerprint), else none, with the reason and what to run.
class BodyPartMaps {
 public:
  // `store` must outlive this; `app` names the app in the advice ("hoi-filter").
  BodyPartMaps(store::AnnotationStore* store, const std::filesystem::path& part_map, std::string smplx_model,
               QString app);
  // The map for a mesh of `num_vertices` vertices; nullptr with `why` (when given) else.
  const body::PartMap* For(int num_vertices, QString* why = nullptr);
  // Where the model's map came from (e.g. "part map derived from M in 1.2 s, kept in the store
  // for everyone"), or why there is none; empty until it was first needed.
  const QString& model_note() const { return model_note_; }
  bool IsModelMap(const body::PartMap* map) const { return model_map_ && map == &*model_map_; }

 private:
  store::AnnotationStore* store_;
  std::filesystem::path part_map_path_;
  std::optional<body::PartMap> given_, model_map_;
  std::string model_path_;
  QString app_, model_note_;
  bool model_tried_ = false;
};

// A queue of `task` for `annotator` (a child of `window`; `store` must outlive it) whose leases
// last `lease` and whose rows show `states`, docked movable on the window's left under `title`;
// the current sample's line (SampleQueue::current_label) sits in the window's status bar, and
// the queue re-reads the store whenever the window becomes active. The dock (object name
// "queue_dock") closes with its button, View → `title` or the key BindQueueDockKey binds;
// whether it is shown is kept in QSettings ("view/sample_list_visible") for the next start.
SampleQueue* MakeDockedQueue(QMainWindow* window, store::AnnotationStore* store, const QString& task,
                             const QString& annotator, std::chrono::milliseconds lease,
                             SampleQueue::StatesFunction states, const QString& title);

// The dock MakeDockedQueue made for `window` (nullptr before).
QDockWidget* QueueDock(QMainWindow* window);
// Binds the keymap's "toggle_queue" (show or hide the sample list) in `shortcuts` to the dock.
void BindQueueDockKey(ShortcutManager* shortcuts, QMainWindow* window);

// Releases the queue's lease (for a window's destructor, while the store is still open); null is
// fine and a failure is swallowed: the lease then expires on its own.
void CloseQueueQuietly(SampleQueue* queue) noexcept;

// Writes through store::CheckedWrite (hoi/store/team.h). When the write would replace another
// annotator's result, asks the annotator with a modal question naming who saved what when
// (object name "confirm_overwrite"; Yes replaces, No keeps theirs) and, on Yes, writes again
// with the confirmation, recorded in the audit log. Returns the write's id, or nullopt when
// the annotator declined; a store error propagates.
std::optional<std::int64_t> WriteWithConfirmation(QWidget* parent, store::AnnotationStore& store,
                                                  const std::string& sample, store::ResultKind kind,
                                                  const std::string& annotator, std::int64_t seen_id,
                                                  const std::function<std::int64_t()>& write);

// The id of the latest record of `kind` (0: none): what a window remembers on opening a sample.
std::int64_t SeenId(const store::AnnotationStore& store, const std::string& sample, store::ResultKind kind);

// Opens the first unfinished sample, else the first sample; false when none could be claimed,
// and then the queue's message() says why and what to do: `empty_hint` when nothing is listed
// (the app knows what its queue needs, e.g. "run hoi-filter first, or start with --all"), or
// that every listed sample is held by others (naming them).
bool OpenFirstSample(SampleQueue& queue, const QString& empty_hint);

}  // namespace hoi::gui
