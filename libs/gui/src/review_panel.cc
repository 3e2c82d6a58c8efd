#include "hoi/gui/review_panel.h"

#include <QHBoxLayout>
#include <QKeyEvent>
#include <QPushButton>

#include "hoi/store/team.h"

namespace hoi::gui {

namespace {
QString Q(const std::string& s) { return QString::fromStdString(s); }
}  // namespace

QStringList ReviewPanel::PresetReasons(const QString& task) {
  if (task == store::kTaskAlign) {
    return {QObject::tr("object misplaced in depth"), QObject::tr("object rotated wrongly"),
            QObject::tr("object scale wrong"), QObject::tr("should be flagged cannot annotate")};
  }
  return {QObject::tr("human decision wrong"), QObject::tr("object decision wrong"), QObject::tr("contacts wrong"),
          QObject::tr("mask incomplete")};
}

ReviewPanel::ReviewPanel(QMainWindow* window, store::AnnotationStore* store, SampleQueue* queue, const QString& task,
                         const QString& user, bool reviewer)
    : QWidget(window),
      window_(window),
      store_(store),
      queue_(queue),
      task_(task.toStdString()),
      user_(user.toStdString()),
      reviewer_(reviewer) {
  setObjectName(QStringLiteral("review_panel"));
  label_ = new QLabel(this);
  label_->setObjectName(QStringLiteral("review_label"));
  label_->setTextFormat(Qt::RichText);
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(4, 2, 4, 2);
  layout->addWidget(label_, 1);
  // The text never widens the window (it is cut instead); the buttons sit on the toolbar itself,
  // which folds what does not fit behind its extension button (1280×720, QT_SCALE_FACTOR=2).
  setMinimumWidth(160);
  toolbar_ = new QToolBar(reviewer_ ? tr("Review") : tr("Review result"), window);
  toolbar_->setObjectName(QStringLiteral("review_toolbar"));
  toolbar_->setMovable(false);
  toolbar_->addWidget(this);
  if (reviewer_) {
    auto* approve = new QPushButton(tr("Approve (Y)"), toolbar_);
    approve->setFocusPolicy(Qt::NoFocus);
    connect(approve, &QPushButton::clicked, this, [this] { Approve(); });
    toolbar_->addWidget(approve);
    const QStringList presets = PresetReasons(task);
    for (int i = 0; i < presets.size(); ++i) {
      auto* b = new QPushButton(tr("✗ %1 (Ctrl+%2)").arg(presets[i]).arg(i + 1), toolbar_);
      b->setToolTip(tr("Reject: %1").arg(presets[i]));
      b->setFocusPolicy(Qt::NoFocus);
      connect(b, &QPushButton::clicked, this, [this, i] { RejectPreset(i); });
      toolbar_->addWidget(b);
    }
    reason_ = new QLineEdit(toolbar_);
    reason_->setPlaceholderText(tr("or a reason, Return rejects (Ctrl+E)"));
    reason_->setMinimumWidth(160);
    connect(reason_, &QLineEdit::returnPressed, this, [this] {
      if (Reject(reason_->text().trimmed())) reason_->clear();
      if (QWidget* central = window_->centralWidget()) central->setFocus();  // back to the canvas
    });
    toolbar_->addWidget(reason_);
  }
  window->addToolBar(Qt::TopToolBarArea, toolbar_);
  connect(queue_, &SampleQueue::sampleOpened, this, [this] { Refresh(); });
  Refresh();
}

void ReviewPanel::BindShortcuts(ShortcutManager* s) {
  if (!reviewer_) return;
  // The keymap's keys (hoi/gui/keymap.h), the same in both apps.
  const App app = task_ == "align" ? App::kAlign : App::kFilter;
  s->Add("review_approve", tr("Review: approve the result on screen"), DefaultKey(app, "review_approve"),
         [this] { Approve(); });
  for (int i = 0; i < 4; ++i) {
    const QString id = QStringLiteral("review_reject_%1").arg(i + 1);
    s->Add(id, tr("Review: reject — %1").arg(PresetReasons(Q(task_)).value(i)), DefaultKey(app, id),
           [this, i] { RejectPreset(i); });
  }
  s->Add("review_reason", tr("Review: write a rejection reason"), DefaultKey(app, "review_reason"),
         [this] { reason_->setFocus(); });
}

void ReviewPanel::Refresh() {
  const QString sample = queue_->current();
  if (sample.isEmpty()) {
    label_->setText(reviewer_ ? tr("no sample to review") : QString());
    if (!reviewer_) toolbar_->setVisible(false);
    return;
  }
  const std::string n = sample.toStdString();
  const store::ReviewStatus status = store::ReviewStatusOf(*store_, n, task_);
  const QString author = Q(store::ResultAuthor(*store_, n, task_));
  if (!reviewer_) {
    const bool rejected = status.state == store::ReviewState::kRejected;
    toolbar_->setVisible(rejected);
    if (rejected) {
      label_->setText(tr("<span style='color:#c00000'><b>Rejected by %1</b> (%2): %3</span> — fix it and save again")
                          .arg(Q(status.review->reviewer).toHtmlEscaped(), Q(status.review->created_at),
                               Q(status.review->reason).toHtmlEscaped()));
    }
    return;
  }
  QString text = tr("<b>%1</b> by %2 · %3")
                     .arg(sample.toHtmlEscaped(), author.isEmpty() ? tr("nobody") : author.toHtmlEscaped(),
                          Q(store::ToString(status.state)));
  if (status.resubmitted) text += tr(" (resubmitted)");
  if (status.review) {
    text += tr(" · last review: %1 by %2%3")
                .arg(Q(store::ToString(status.review->verdict)), Q(status.review->reviewer).toHtmlEscaped(),
                     status.review->reason.empty() ? QString()
                                                   : QStringLiteral(": ") + Q(status.review->reason).toHtmlEscaped());
  }
  label_->setText(text);
}

bool ReviewPanel::Approve() { return Store(true, {}); }
bool ReviewPanel::Reject(const QString& reason) { return Store(false, reason); }
bool ReviewPanel::RejectPreset(int index) {
  const QStringList presets = PresetReasons(Q(task_));
  if (index < 0 || index >= presets.size()) return false;
  return Store(false, presets[index]);
}

bool ReviewPanel::Store(bool approve, const QString& reason) {
  const QString sample = queue_->current();
  const auto say = [this](const QString& text) {
    last_message_ = text;
    emit message(text);
  };
  if (!reviewer_) {
    say(tr("not in review mode (--review)"));
    return false;
  }
  if (sample.isEmpty()) {
    say(tr("no sample to review"));
    return false;
  }
  if (!approve && reason.isEmpty()) {
    say(tr("a rejection needs a reason: a preset (Ctrl+1…4) or a written one (Ctrl+E)"));
    return false;
  }
  try {
    store::AddReview(*store_, sample.toStdString(), task_,
                     approve ? store::Verdict::kApproved : store::Verdict::kRejected, reason.toStdString(), user_);
  } catch (const std::exception& e) {
    say(tr("review not saved: %1").arg(e.what()));
    return false;
  }
  say(approve ? tr("approved %1").arg(sample) : tr("rejected %1: %2").arg(sample, reason));
  queue_->RefreshCurrent();
  Refresh();
  queue_->Navigate(+1, /*unfinished_only=*/true);  // the next sample awaiting review
  return true;
}

}  // namespace hoi::gui
