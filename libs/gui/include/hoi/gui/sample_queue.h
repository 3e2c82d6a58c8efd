#pragma once
// The sample queue shared by the apps: samples of a store for one task ("filter", "align"),
// each opened under a work lease (claimed on open, renewed by a timer while open, released
// when another sample opens or the queue is destroyed; a sample another annotator holds is
// skipped). Filters by category and status (all, unfinished, finished, new reconstruction: a new
// object mesh version awaiting its object decision, store::SampleFilter::new_reconstruction), progress (done / total
// and per annotator), jump by name, previous / next / next unfinished.
//
// Team work (hoi/store/team.h): the list is re-read from the store on every move to another
// sample, when the window becomes active and every refresh interval (default 20 s), so a
// sample another annotator finished or holds is shown as such (✔ / "[held by name]") and skipped by
// "next unfinished" (and a held one by every move). A single click on a row opens it. When the
// annotator has assignments (hoi-store assign) only the assigned samples are listed, and a
// sample assigned to two is done for each when they did it themselves (TaskFinishedBy). The
// current sample's name, state and author are always shown in current_label() (the apps put
// it in the status bar). With SetReviewTask the rows carry review states: for an annotator a
// rejected sample is unfinished again and shows the reason; for a reviewer only finished
// samples are listed and "done" means reviewed.

#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QTimer>
#include <QWidget>
#include <chrono>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::gui {

// What the app says about one sample.
struct SampleState {
  bool done = false;
  QString status;         // short text, e.g. "human pass · object —"
  QString annotator;      // who finished it (for per-annotator progress); empty when not done
  bool hidden = false;    // not listed at all (e.g. an unfinished sample in review mode)
  QString review;         // review state text (set by the queue with SetReviewTask), e.g. "rejected by rita: …"
  bool rejected = false;  // the current result was rejected in review
};

class SampleQueue : public QWidget {
  Q_OBJECT
 public:
  // `store` must outlive the queue.
  SampleQueue(store::AnnotationStore* store, const QString& task, const QString& annotator, QWidget* parent = nullptr);
  // Narrow by default (200 logical pixels, the dock's first width: a 640-pixel wide window at
  // QT_SCALE_FACTOR=2 keeps most of its width for the pictures); the user can widen the dock.
  QSize sizeHint() const override;
  ~SampleQueue() override;

  // The states of several samples at once (one call for the whole list on Reload, so an app
  // can read them with a few bulk queries; one sample after a change). Same order as given.
  using StatesFunction = std::function<std::vector<SampleState>(const std::vector<store::Sample>&)>;
  void SetStateFunction(StatesFunction fn);
  // Which samples belong to the task at all (e.g. passed filtering), before the UI filters.
  void SetBaseFilter(const store::SampleFilter& filter);
  // Optional ordering of the listed samples (default: by name).
  void SetOrder(std::function<void(std::vector<store::Sample>&)> order);
  // A note drawn on each row after the sample's name (e.g. hoi-align's IoU figure), asked
  // whenever a row is drawn: figures that change without a store read (background scores)
  // show at the next Reorder, RefreshCurrent or Reload.
  void SetRowNote(std::function<QString(const std::string& sample)> note) { row_note_ = std::move(note); }
  // Lease length; the renew timer fires at a third of it.
  void SetLeaseDuration(std::chrono::milliseconds duration);
  // How often the list is re-read from the store while idle (0: never).
  void SetRefreshInterval(std::chrono::milliseconds interval);
  // Review states of `task` ("filter"/"align") on the rows; `reviewer`: the reviewer's queue.
  void SetReviewTask(const QString& task, bool reviewer);
  // List only the samples assigned to the annotator when there are any (default true; off for reviewers).
  void SetAssignedOnly(bool assigned_only) { assigned_only_ = assigned_only; }
  // The state of a listed sample (default state when not listed).
  SampleState state(const QString& name) const;
  // Who else holds a lease on a sample (empty: nobody else), as of the latest reload.
  QString leased_by(const QString& name) const;
  QLabel* current_label() const { return current_label_; }
  QListWidget* list() const { return list_; }
  int reloads() const { return reloads_; }  // for tests: how often the list was re-read

  // Re-reads samples and states from the store (keeps the current sample).
  void Reload();
  // Claims and opens a sample; false (and a message) when another annotator holds it or it
  // is unknown. Releases the previous lease.
  bool Open(const QString& name);
  // Releases the current lease and closes the sample.
  void Close();
  bool Next();  // the next listed sample that can be claimed
  bool Previous();
  bool NextUnfinished();  // the next listed sample not done
  // Keyboard navigation (the apps' PageDown / PageUp / N): steps accumulate until the event
  // loop is free, then the queue moves through all of them and opens only the sample it ends
  // on (one sampleOpened), so a held key never queues a load per press. steps < 0: backwards.
  void Navigate(int steps, bool unfinished_only = false);
  bool navigation_pending() const { return nav_timer_.isActive(); }
  // The listed neighbours of `name` (next first, then previous; fewer at the ends).
  std::vector<std::string> Neighbours(const QString& name) const;
  // Renews the current lease now (also done by the timer); false when it was lost.
  bool RenewLease();
  // Re-reads the state of the current sample (after a decision) and the progress.
  void RefreshCurrent();
  // Applies the ordering again to the samples already read (no store access; states kept), e.g.
  // when background figures arrive; the current sample stays current and selected.
  void Reorder();

  QString current() const { return current_; }
  QStringList listed() const;  // names in list order after the UI filters
  QComboBox* category_filter() const { return category_; }
  QComboBox* status_filter() const { return status_; }
  QLabel* progress_label() const { return progress_; }
  QString progress_text() const;
  // After a store failure in a step the queue takes by itself (its timers, the window's
  // activation), the time until it takes such a step again (zero when it is not holding back).
  std::chrono::milliseconds unattended_backoff() const;

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;  // window activation → Reload

 signals:
  void sampleOpened(const QString& name);
  void sampleClosed();
  void message(const QString& text);

 private:
  void Rebuild();
  // Runs `step`; a store error becomes the queue's message (never an exception through Qt's
  // event loop). `gated`: a step the queue takes by itself, skipped while it backs off after a
  // failure (see sample_queue.cc); the annotator's own moves are never gated.
  void Unattended(const std::function<void()>& step, bool gated);
  // What a move needs fresh, at a cost independent of the queue's length (a whole Reload of a
  // 2,500-sample queue on every move took the next sample from 73 to 343 ms): who holds which
  // sample now, and (StepFrom) the state of each candidate before it is opened or skipped.
  void RefreshLeases();
  void RefreshState(std::size_t i);
  QString RowText(std::size_t i) const;
  void ApplyReviews(const std::vector<store::Sample>& samples, std::vector<SampleState>& states) const;
  void ApplyDoubleAnnotation(const std::vector<store::Sample>& samples, std::vector<SampleState>& states) const;
  void UpdateCurrentLabel();
  void RunNavigation();
  void ReadNewReconstructions();
  bool StepFrom(int direction, bool unfinished_only);
  int RowOf(const QString& name) const;

  store::AnnotationStore* store_;
  std::string task_, annotator_;
  StatesFunction state_fn_;
  std::function<void(std::vector<store::Sample>&)> order_;
  std::function<QString(const std::string&)> row_note_;
  store::SampleFilter base_filter_;
  std::chrono::milliseconds lease_{std::chrono::minutes(10)};
  std::vector<store::Sample> all_;
  std::vector<SampleState> states_;
  std::vector<int> shown_;                    // indices into all_
  std::set<std::string> new_reconstruction_;  // names of listed samples with a new reconstruction
  QString current_;
  QComboBox* category_;
  QComboBox* status_;
  QLineEdit* jump_;
  QListWidget* list_;
  QLabel* progress_;
  QTimer renew_timer_;
  QTimer nav_timer_;
  int pending_steps_ = 0;
  bool pending_unfinished_ = false;
  bool quiet_ = false;    // inside a navigation batch: opens emit nothing
  QString last_emitted_;  // the sample of the latest sampleOpened
  bool rebuilding_ = false;
  QTimer refresh_timer_;
  std::map<std::string, std::string> leases_;  // sample → other annotator holding it
  std::set<std::string> shared_;  // samples assigned to this annotator and another (as of the latest reload)
  std::string review_task_;
  bool reviewer_ = false;
  bool assigned_only_ = true;
  QLabel* current_label_ = nullptr;
  int reloads_ = 0;
  std::chrono::steady_clock::time_point unattended_resume_{};  // no gated step before
  int unattended_failures_ = 0;                                // in a row
};

}  // namespace hoi::gui
