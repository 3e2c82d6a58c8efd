#include "hoi/gui/annotation_window.h"

#include <QDockWidget>
#include <QMenuBar>
#include <QMessageBox>
#include <QScrollArea>
#include <QSettings>
#include <QStatusBar>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <utility>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/gui/store_options.h"
#include "hoi/store/part_maps.h"

namespace hoi::gui {

namespace {
constexpr const char* kQueueVisibleKey = "view/sample_list_visible";
}  // namespace

store::OpenOptions WindowStoreOptions() {
  store::OpenOptions options;
  options.statement_timeout_ms = 5000;  // and so a 7 s reply and a 5 s connect timeout
  return options;
}

std::unique_ptr<store::AnnotationStore> OpenStoreForAnnotator(const std::filesystem::path& path,
                                                              const std::string& annotator, const std::string& app) {
  HOI_CHECK(!annotator.empty(), "{}: --annotator is required", app);
  auto store = std::make_unique<store::AnnotationStore>(store::AnnotationStore::Open(path, WindowStoreOptions()));
  store->EnsureAnnotator(annotator);
  return store;
}

std::optional<body::PartMap> ReadPartMapIfGiven(const std::filesystem::path& path) {
  if (path.empty()) return std::nullopt;
  return body::ReadPartMap(path);
}

BodyPartMaps::BodyPartMaps(store::AnnotationStore* store, const std::filesystem::path& part_map,
                           std::string smplx_model, QString app)
    : store_(store), part_map_path_(part_map), given_(ReadPartMapIfGiven(part_map)), app_(std::move(app)) {
  const char* env = std::getenv("HOI_SMPLX_MODEL");
  model_path_ = !smplx_model.empty() ? std::move(smplx_model) : (env ? env : "");
}

const body::PartMap* BodyPartMaps::For(int num_vertices, QString* why) {
  const auto Q = [](const std::string& s) { return QString::fromStdString(s); };
  if (given_ && given_->part_of_vertex.size() == num_vertices) return &*given_;
  if (!model_tried_ && !model_path_.empty()) {
    model_tried_ = true;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      const body::SmplxModel model = body::SmplxModel::Load(model_path_);
      const store::ModelPartMap m =
          store::PartMapOfModel(*store_, model, store::FolderCacheOfPartMaps(store_->path().string()));
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      model_map_ = m.map;
      switch (m.source) {
        case store::ModelPartMap::Source::kStore:
          model_note_ = QObject::tr("part map of %1 (kept in the store)").arg(Q(model_path_));
          break;
        case store::ModelPartMap::Source::kFolderCache:
          model_note_ = QObject::tr("part map of %1 from this machine's old cache folder").arg(Q(model_path_));
          break;
        case store::ModelPartMap::Source::kDerived:
          model_note_ = QObject::tr("part map derived from %1 in %2 s").arg(Q(model_path_)).arg(s, 0, 'f', 1);
          break;
      }
      if (m.source != store::ModelPartMap::Source::kStore) {
        model_note_ += m.kept ? QObject::tr(", kept in the store for everyone")
                              : QObject::tr(", not kept in the store (%1)").arg(Q(m.problem));
      }
    } catch (const std::exception& e) {
      model_note_ = QObject::tr("no part map from the SMPL-X model: %1").arg(e.what());
    }
  }
  if (model_map_ && model_map_->part_of_vertex.size() == num_vertices) return &*model_map_;
  if (!why) return nullptr;
  const QString given = given_ ? QObject::tr("the part map %1 has %2 vertices")
                                     .arg(Q(part_map_path_.string()))
                                     .arg(given_->part_of_vertex.size())
                               : QObject::tr("no part map was given");
  if (model_map_) {
    *why = QObject::tr("%1 and the SMPL-X model %2 has %3, the human mesh %4: give the model this body was made with")
               .arg(given, Q(model_path_))
               .arg(model_map_->part_of_vertex.size())
               .arg(num_vertices);
  } else if (!model_path_.empty()) {
    *why = QObject::tr("%1, the human mesh has %2; %3").arg(given).arg(num_vertices).arg(model_note_);
  } else {
    *why = QObject::tr(
               "%1, the human mesh has %2: start %3 with --smplx-model MODEL.npz (or set "
               "HOI_SMPLX_MODEL) to derive its map, or run `hoi-body partmap --model MODEL.npz --out "
               "parts.json` and start with --part-map parts.json")
               .arg(given)
               .arg(num_vertices)
               .arg(app_);
  }
  return nullptr;
}

SampleQueue* MakeDockedQueue(QMainWindow* window, store::AnnotationStore* store, const QString& task,
                             const QString& annotator, std::chrono::milliseconds lease,
                             SampleQueue::StatesFunction states, const QString& title) {
  auto* queue = new SampleQueue(store, task, annotator, window);
  queue->SetLeaseDuration(lease);
  queue->SetStateFunction(std::move(states));
  auto* dock = new QDockWidget(title, window);
  // Scrollable (the window may be shorter than the queue's controls) and collapsible: the
  // dock's close button or View → the title hides it, the menu entry brings it back.
  auto* area = new QScrollArea(dock);
  area->setWidget(queue);
  area->setWidgetResizable(true);
  area->setFrameShape(QFrame::NoFrame);
  dock->setWidget(area);
  dock->setObjectName(QStringLiteral("queue_dock"));
  dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetClosable);
  window->addDockWidget(Qt::LeftDockWidgetArea, dock);
  window->menuBar()->addMenu(QObject::tr("&View"))->addAction(dock->toggleViewAction());
  // Shown or hidden as at the last start; a change while the window is up is remembered (not
  // the hiding that comes with closing or minimising the window).
  if (!QSettings().value(kQueueVisibleKey, true).toBool()) dock->hide();
  QObject::connect(dock, &QDockWidget::visibilityChanged, window, [window, dock](bool) {
    if (window->isVisible() && !window->isMinimized()) QSettings().setValue(kQueueVisibleKey, dock->isVisible());
  });
  window->statusBar()->addPermanentWidget(queue->current_label());
  window->installEventFilter(queue);
  return queue;
}

QDockWidget* QueueDock(QMainWindow* window) { return window->findChild<QDockWidget*>(QStringLiteral("queue_dock")); }

void BindQueueDockKey(ShortcutManager* shortcuts, QMainWindow* window) {
  QDockWidget* dock = QueueDock(window);
  HOI_CHECK(dock != nullptr, "BindQueueDockKey: the window has no queue dock (MakeDockedQueue first)");
  shortcuts->Add("toggle_queue", QObject::tr("Show/hide the sample list"),
                 [dock] { dock->setVisible(!dock->isVisible()); });
}

void CloseQueueQuietly(SampleQueue* queue) noexcept {
  try {
    if (queue) queue->Close();
  } catch (const std::exception&) {
    // The lease expires on its own.
  }
}

std::int64_t SeenId(const store::AnnotationStore& store, const std::string& sample, store::ResultKind kind) {
  const auto r = store::LatestResult(store, sample, kind);
  return r ? r->id : 0;
}

std::optional<std::int64_t> WriteWithConfirmation(QWidget* parent, store::AnnotationStore& store,
                                                  const std::string& sample, store::ResultKind kind,
                                                  const std::string& annotator, std::int64_t seen_id,
                                                  const std::function<std::int64_t()>& write) {
  store::OverwriteCheck check{annotator, seen_id, false};
  try {
    return store::CheckedWrite(store, sample, kind, check, write);
  } catch (const store::OverwriteConflict& c) {
    const QString kind_text = QString::fromStdString(store::ToString(kind));
    QMessageBox box(QMessageBox::Warning, QObject::tr("Replace another annotator's result?"),
                    QObject::tr("%1 saved the %2 of %3 at %4%5.\n\nReplace it with yours? Theirs stays in the "
                                "history; the replacement is recorded.")
                        .arg(QString::fromStdString(c.theirs.annotator), kind_text, QString::fromStdString(sample),
                             QString::fromStdString(c.theirs.created_at),
                             c.newer_than_seen ? QObject::tr(", after you opened the sample") : QString()),
                    QMessageBox::Yes | QMessageBox::No, parent);
    box.setObjectName(QStringLiteral("confirm_overwrite"));
    box.setDefaultButton(QMessageBox::No);
    if (box.exec() != QMessageBox::Yes) return std::nullopt;
  }
  check.confirmed = true;
  return store::CheckedWrite(store, sample, kind, check, write);
}

bool OpenFirstSample(SampleQueue& queue, const QString& empty_hint) {
  if (queue.NextUnfinished()) return true;
  if (queue.Next()) return true;
  const QStringList listed = queue.listed();
  if (listed.isEmpty()) {
    emit queue.message(QObject::tr("the queue is empty: %1").arg(empty_hint));
    return false;
  }
  QStringList holders;
  for (const QString& n : listed) {
    const QString who = queue.leased_by(n);
    if (!who.isEmpty() && !holders.contains(who)) holders << who;
  }
  emit queue.message(QObject::tr("all %1 listed samples are being worked on by others (%2); they come free when "
                                 "those windows move on or their leases expire")
                         .arg(listed.size())
                         .arg(holders.join(", ")));
  return false;
}

}  // namespace hoi::gui
