#include "hoi/gui/queue_scorer.h"

#include <QMetaObject>
#include <optional>
#include <utility>

#include "hoi/core/log.h"
#include "hoi/gui/store_options.h"

namespace hoi::gui {

QueueScorer::QueueScorer(std::filesystem::path store, std::string task, Basis basis, Score score, QObject* parent)
    : QObject(parent),
      store_path_(std::move(store)),
      task_(std::move(task)),
      basis_(std::move(basis)),
      score_(std::move(score)) {}

QueueScorer::~QueueScorer() { Stop(); }

void QueueScorer::Stop() {
  stop_ = true;
  if (worker_.joinable()) worker_.join();
  stop_ = false;
}

void QueueScorer::Start(std::vector<std::string> samples) {
  Stop();
  running_ = true;
  computed_ = 0;
  worker_ = std::thread([this, s = std::move(samples)]() mutable { Run(std::move(s)); });
}

void QueueScorer::Run(std::vector<std::string> samples) {
  using Clock = std::chrono::steady_clock;
  const int total = static_cast<int>(samples.size());
  QHash<QString, double> batch;
  std::vector<std::pair<std::string, store::QueueScore>> writes;
  auto last_report = Clock::now();
  std::optional<store::AnnotationStore> store;
  const auto flush = [&](int checked) {
    if (!writes.empty()) {
      try {
        store->PutQueueScores(task_, writes);
      } catch (const std::exception& e) {
        // A read-only or locked store still orders this session's queue; it just is not kept.
        spdlog::warn("queue scores of '{}' not stored: {}", task_, e.what());
      }
      writes.clear();
    }
    QHash<QString, double> figures;
    std::swap(figures, batch);
    QMetaObject::invokeMethod(
        this,
        [this, figures = std::move(figures), checked, total] {
          if (!figures.isEmpty()) emit scored(figures);
          emit progress(checked, total);
        },
        Qt::QueuedConnection);
    last_report = Clock::now();
  };
  try {
    store.emplace(store::AnnotationStore::Open(store_path_, WindowStoreOptions()));
    const std::map<std::string, store::QueueScore> known = store->QueueScores(task_);
    int checked = 0;
    for (const std::string& sample : samples) {
      if (stop_) break;
      std::string basis;
      try {
        basis = basis_(*store, sample);
      } catch (const std::exception& e) {
        basis = std::string("error: ") + e.what();
      }
      const auto it = known.find(sample);
      if (it == known.end() || it->second.basis != basis) {
        double value = kUnreadable;
        try {
          value = score_(*store, sample);
        } catch (const std::exception& e) {
          spdlog::info("queue score of {}: {}", sample, e.what());
        }
        ++computed_;
        writes.push_back({sample, store::QueueScore{basis, value, {}}});
        if (it == known.end() || it->second.value != value) batch.insert(QString::fromStdString(sample), value);
      }
      ++checked;
      if (Clock::now() - last_report >= report_interval_) flush(checked);
    }
    flush(checked);
  } catch (const std::exception& e) {
    spdlog::warn("queue scoring of '{}' stopped: {}", task_, e.what());
  }
  running_ = false;
  QMetaObject::invokeMethod(
      this, [this] { emit finished(); }, Qt::QueuedConnection);
}

}  // namespace hoi::gui
