#pragma once
// A queue's ordering figures, computed in the background and kept in the store, so that an app
// opens at once on any store size and a second launch or annotator pays nothing again.
//
// The figure of a sample (e.g. hoi-align's human+object IoU of the starting pose) is stored with
// its basis (AnnotationStore::QueueScores; the basis names what it was computed from, e.g.
// SceneBasis). The scorer's worker thread opens its own store connection, walks the samples in
// the order given, recomputes a figure only where the stored basis differs from the current
// one, writes new figures in batches (one transaction each) and reports them to the GUI thread
// (`scored`, at most every `report_interval`), with progress. The window orders its queue by
// the figures it has and re-sorts as more arrive; a sample without one keeps its place after
// the scored ones.
#include <QHash>
#include <QObject>
#include <QString>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::gui {

class QueueScorer : public QObject {
  Q_OBJECT
 public:
  // The basis of a sample's figure now (cheap: queries only).
  using Basis = std::function<std::string(const store::AnnotationStore&, const std::string& sample)>;
  // The figure itself (may load files; may throw: the sample then scores kUnreadable).
  using Score = std::function<double(const store::AnnotationStore&, const std::string& sample)>;
  static constexpr double kUnreadable = -1;

  QueueScorer(std::filesystem::path store, std::string task, Basis basis, Score score, QObject* parent = nullptr);
  ~QueueScorer() override;  // stops the worker after the sample in progress

  // Scores these samples in this order (a running pass is stopped first).
  void Start(std::vector<std::string> samples);
  bool running() const { return running_; }
  int computed() const { return computed_; }  // figures recomputed by the latest pass (not taken from the store)
  void set_report_interval(std::chrono::milliseconds interval) { report_interval_ = interval; }

 signals:
  // Figures that are new or changed since the store was read, by sample name.
  void scored(const QHash<QString, double>& figures);
  void progress(int checked, int total);
  void finished();

 private:
  void Stop();
  void Run(std::vector<std::string> samples);

  const std::filesystem::path store_path_;
  const std::string task_;
  const Basis basis_;
  const Score score_;
  std::chrono::milliseconds report_interval_{300};
  std::atomic<bool> stop_{false}, running_{false};
  std::atomic<int> computed_{0};
  std::thread worker_;
};

}  // namespace hoi::gui
