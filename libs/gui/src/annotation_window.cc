#include "hoi/gui/annotation_window.h"

#include <QDockWidget>

#include <exception>
#include <utility>

#include "hoi/core/error.h"

namespace hoi::gui {

std::unique_ptr<store::AnnotationStore> OpenStoreForAnnotator(const std::filesystem::path& path,
                                                              const std::string& annotator,
                                                              const std::string& app) {
  HOI_CHECK(!annotator.empty(), "{}: --annotator is required", app);
  auto store = std::make_unique<store::AnnotationStore>(store::AnnotationStore::Open(path));
  store->EnsureAnnotator(annotator);
  return store;
}

std::optional<body::PartMap> ReadPartMapIfGiven(const std::filesystem::path& path) {
  if (path.empty()) return std::nullopt;
  return body::ReadPartMap(path);
}

SampleQueue* MakeDockedQueue(QMainWindow* window, store::AnnotationStore* store, const QString& task,
                             const QString& annotator, std::chrono::milliseconds lease,
                             SampleQueue::StatesFunction states, const QString& title) {
  auto* queue = new SampleQueue(store, task, annotator, window);
  queue->SetLeaseDuration(lease);
  queue->SetStateFunction(std::move(states));
  auto* dock = new QDockWidget(title, window);
  dock->setWidget(queue);
  dock->setFeatures(QDockWidget::DockWidgetMovable);
  window->addDockWidget(Qt::LeftDockWidgetArea, dock);
  return queue;
}

void CloseQueueQuietly(SampleQueue* queue) noexcept {
  try {
    if (queue) queue->Close();
  } catch (const std::exception&) {
    // The lease expires on its own.
  }
}

bool OpenFirstSample(SampleQueue& queue) {
  if (queue.NextUnfinished()) return true;
  return queue.Next();
}

}  // namespace hoi::gui
