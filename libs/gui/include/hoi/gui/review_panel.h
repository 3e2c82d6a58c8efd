#pragma once
// The review bar of the annotation apps (reviews: hoi/store/team.h), on a toolbar above the
// window's screens.
//
// Reviewer (hoi-filter --review, hoi-align --review): shows whose result is on screen and its
// latest review, with Approve (Y), Reject with one of the task's preset reasons (Ctrl+1 …
// Ctrl+4, one key each) and Reject with a written reason (Ctrl+E goes to the reason field;
// Return there rejects with it, Escape goes back). A verdict is stored at once (one
// transaction, audited) and the queue moves on to the next sample awaiting review.
//
// Annotator: a red banner, shown only while the current sample's result stands rejected,
// naming the reviewer and the reason; the sample is unfinished again in the annotator's queue
// until it is saved anew (and then awaits review again).

#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QMainWindow>
#include <QString>
#include <QStringList>
#include <QToolBar>
#include <QWidget>

#include "hoi/gui/sample_queue.h"
#include "hoi/gui/shortcuts.h"
#include "hoi/store/annotation_store.h"

namespace hoi::gui {

class ReviewPanel : public QWidget {
  Q_OBJECT
 public:
  // Adds the bar to `window` on a toolbar of its own; `store` and `queue` must outlive it.
  // `task`: "filter" or "align"; `user`: the reviewer (reviewer true) or the annotator.
  ReviewPanel(QMainWindow* window, store::AnnotationStore* store, SampleQueue* queue, const QString& task,
              const QString& user, bool reviewer);

  // The preset rejection reasons of a task (four).
  static QStringList PresetReasons(const QString& task);

  // Reviewer actions on the current sample; false (and a message) when nothing was stored.
  bool Approve();
  bool Reject(const QString& reason);
  bool RejectPreset(int index);  // 0-based index into PresetReasons
  // Binds Y, Ctrl+1…Ctrl+4 and Ctrl+E (reviewer only).
  void BindShortcuts(ShortcutManager* shortcuts);
  // Re-reads the current sample's review (on open and after a save).
  void Refresh();

  bool reviewer() const { return reviewer_; }
  QLabel* label() const { return label_; }
  QLineEdit* reason_field() const { return reason_; }
  QToolBar* toolbar() const { return toolbar_; }
  QString last_message() const { return last_message_; }

 signals:
  void message(const QString& text);

 private:
  bool Store(bool approve, const QString& reason);

  QMainWindow* window_;
  store::AnnotationStore* store_;
  SampleQueue* queue_;
  std::string task_, user_;
  bool reviewer_;
  QToolBar* toolbar_ = nullptr;
  QLabel* label_ = nullptr;
  QLineEdit* reason_ = nullptr;
  QString last_message_;
};

}  // namespace hoi::gui
