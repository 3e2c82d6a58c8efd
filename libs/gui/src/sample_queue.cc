#include "hoi/gui/sample_queue.h"

#include <QColor>
#include <QElapsedTimer>
#include <QEvent>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QPushButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>
#include <utility>

#include "hoi/core/error.h"
#include "hoi/store/team.h"

namespace hoi::gui {

namespace {
enum StatusFilter { kAll = 0, kUnfinished = 1, kFinished = 2, kNewReconstruction = 3 };

}  // namespace

SampleQueue::SampleQueue(store::AnnotationStore* store, const QString& task, const QString& annotator, QWidget* parent)
    : QWidget(parent), store_(store), task_(task.toStdString()), annotator_(annotator.toStdString()) {
  HOI_CHECK(store_ != nullptr, "SampleQueue: no store");
  HOI_CHECK(!annotator_.empty(), "SampleQueue: empty annotator name");
  category_ = new QComboBox(this);
  status_ = new QComboBox(this);
  status_->addItems({tr("all"), tr("unfinished"), tr("finished"), tr("new reconstruction")});
  jump_ = new QLineEdit(this);
  jump_->setPlaceholderText(tr("jump to category/sample…"));
  list_ = new QListWidget(this);
  // A row longer than the list is cut at its end ("…"; the tooltip has the whole row) instead of
  // widening the dock or scrolling sideways.
  list_->setTextElideMode(Qt::ElideRight);
  list_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  list_->setUniformItemSizes(true);
  progress_ = new QLabel(this);
  progress_->setWordWrap(true);
  current_label_ = new QLabel(this);
  current_label_->setObjectName(QStringLiteral("current_sample"));
  current_label_->setTextFormat(Qt::RichText);
  // A long state (a rejection reason) is cut rather than widening the window.
  current_label_->setMinimumWidth(200);
  auto* prev = new QPushButton(tr("◀ Prev"), this);
  auto* next = new QPushButton(tr("Next ▶"), this);
  auto* next_unfinished = new QPushButton(tr("Next unfinished"), this);
  auto* filters = new QHBoxLayout;
  filters->addWidget(category_, 1);
  filters->addWidget(status_, 1);
  // Two rows: the dock stays narrow (a 640-pixel wide window at QT_SCALE_FACTOR=2).
  auto* nav = new QGridLayout;
  nav->addWidget(prev, 0, 0);
  nav->addWidget(next, 0, 1);
  nav->addWidget(next_unfinished, 1, 0, 1, 2);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(2, 2, 2, 2);
  layout->addWidget(current_label_);
  layout->addLayout(filters);
  layout->addWidget(jump_);
  layout->addWidget(list_, 1);
  layout->addLayout(nav);
  layout->addWidget(progress_);
  setMinimumWidth(160);

  connect(category_, &QComboBox::currentIndexChanged, this, [this] {
    if (!rebuilding_) Rebuild();
  });
  connect(status_, &QComboBox::currentIndexChanged, this, [this] {
    if (!rebuilding_) Rebuild();
  });
  connect(jump_, &QLineEdit::returnPressed, this, [this] {
    if (Open(jump_->text().trimmed())) jump_->clear();
  });
  // A single click opens the row (Return / double click too); the list is re-read afterwards,
  // once the click is handled (the item belongs to the list being rebuilt).
  const auto open_item = [this](QListWidgetItem* item) {
    if (Open(item->data(Qt::UserRole).toString())) QTimer::singleShot(0, this, [this] { RefreshCurrent(); });
  };
  connect(list_, &QListWidget::itemActivated, this, open_item);
  connect(list_, &QListWidget::itemClicked, this, open_item);
  connect(prev, &QPushButton::clicked, this, [this] { Previous(); });
  connect(next, &QPushButton::clicked, this, [this] { Next(); });
  connect(next_unfinished, &QPushButton::clicked, this, [this] { NextUnfinished(); });
  connect(&renew_timer_, &QTimer::timeout, this, [this] { Unattended([this] { RenewLease(); }, true); });
  connect(&refresh_timer_, &QTimer::timeout, this, [this] {
    if (!navigation_pending()) Unattended([this] { Reload(); }, true);
  });
  SetRefreshInterval(std::chrono::seconds(20));
  nav_timer_.setSingleShot(true);
  nav_timer_.setInterval(0);
  connect(&nav_timer_, &QTimer::timeout, this, [this] { Unattended([this] { RunNavigation(); }, false); });
  SetLeaseDuration(lease_);
}

SampleQueue::~SampleQueue() {
  try {
    Close();
  } catch (const std::exception&) {
    // The lease expires on its own.
  }
}

// A failing store call can hold the event loop up to the store's reply timeout (7 s on a
// stalled server, gui::WindowStoreOptions). Retried on every tick and activation, that froze
// the window again and again; so after a failure the queue takes no step by itself for 10 s,
// doubling with each failure in a row up to 2 min, then tries again (one success ends it). The
// lease (10 min by default, renewed every third of it) outlives the longest pause.
void SampleQueue::Unattended(const std::function<void()>& step, bool gated) {
  const auto now = std::chrono::steady_clock::now();
  if (gated && now < unattended_resume_) return;
  try {
    step();
    unattended_failures_ = 0;
    unattended_resume_ = {};
  } catch (const std::exception& e) {
    if (!gated) {
      emit message(tr("the queue could not reach the store: %1").arg(e.what()));
      return;
    }
    const int doublings = std::min(unattended_failures_++, 4);
    const auto pause =
        std::min<std::chrono::milliseconds>(std::chrono::seconds(10) * (1 << doublings), std::chrono::minutes(2));
    unattended_resume_ = std::chrono::steady_clock::now() + pause;
    emit message(tr("the queue could not reach the store: %1 (it tries again by itself in %2 s; "
                    "your own moves and saves try at once)")
                     .arg(e.what())
                     .arg(std::chrono::duration_cast<std::chrono::seconds>(pause).count()));
  }
}

std::chrono::milliseconds SampleQueue::unattended_backoff() const {
  const auto left = unattended_resume_ - std::chrono::steady_clock::now();
  return std::max(std::chrono::duration_cast<std::chrono::milliseconds>(left), std::chrono::milliseconds(0));
}

void SampleQueue::SetStateFunction(StatesFunction fn) { state_fn_ = std::move(fn); }
void SampleQueue::SetBaseFilter(const store::SampleFilter& filter) { base_filter_ = filter; }
void SampleQueue::SetOrder(std::function<void(std::vector<store::Sample>&)> order) { order_ = std::move(order); }

void SampleQueue::SetLeaseDuration(std::chrono::milliseconds duration) {
  lease_ = duration;
  renew_timer_.setInterval(static_cast<int>(std::max<std::int64_t>(duration.count() / 3, 50)));
}

void SampleQueue::SetRefreshInterval(std::chrono::milliseconds interval) {
  refresh_timer_.stop();
  if (interval.count() <= 0) return;
  refresh_timer_.setInterval(static_cast<int>(interval.count()));
  refresh_timer_.start();
}

void SampleQueue::SetReviewTask(const QString& task, bool reviewer) {
  review_task_ = task.toStdString();
  reviewer_ = reviewer;
  if (reviewer) assigned_only_ = false;
}

bool SampleQueue::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::ActivationChange && watched == window() && window()->isActiveWindow() &&
      !navigation_pending()) {
    Unattended([this] { Reload(); }, true);
  }
  return QWidget::eventFilter(watched, event);
}

void SampleQueue::ApplyReviews(const std::vector<store::Sample>& samples, std::vector<SampleState>& states) const {
  if (review_task_.empty()) return;
  const auto reviews = store::LatestReviews(*store_, review_task_);
  for (size_t i = 0; i < samples.size(); ++i) {
    SampleState& st = states[i];
    const bool finished = st.done;
    const auto it = reviews.find(samples[i].name);
    // A review applies while the result it judged is still the current one.
    const bool applies = it != reviews.end() && finished &&
                         it->second.result_ref == store::ResultRef(*store_, samples[i].name, review_task_);
    if (applies) {
      const store::Review& r = it->second;
      st.review =
          r.verdict == store::Verdict::kApproved
              ? tr("approved by %1").arg(QString::fromStdString(r.reviewer))
              : tr("rejected by %1: %2").arg(QString::fromStdString(r.reviewer), QString::fromStdString(r.reason));
      st.rejected = r.verdict == store::Verdict::kRejected;
    } else if (finished) {
      st.review = it != reviews.end() ? tr("resubmitted, awaiting review") : tr("awaiting review");
    }
    if (reviewer_) {
      st.hidden = !finished;
      st.done = applies;  // reviewed
    } else if (st.rejected) {
      st.done = false;  // back in the annotator's queue
    }
  }
}

void SampleQueue::ApplyDoubleAnnotation(const std::vector<store::Sample>& samples,
                                        std::vector<SampleState>& states) const {
  if (review_task_.empty() || reviewer_) return;
  // A doubly assigned sample is done for this annotator when they did it themselves.
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!shared_.count(samples[i].name)) continue;
    states[i].done = store::TaskFinishedBy(*store_, samples[i].name, review_task_, annotator_);
    states[i].status += tr(" · double annotation");
  }
}

SampleState SampleQueue::state(const QString& name) const {
  for (size_t i = 0; i < all_.size(); ++i)
    if (QString::fromStdString(all_[i].name) == name) return states_[i];
  return {};
}

QString SampleQueue::leased_by(const QString& name) const {
  const auto it = leases_.find(name.toStdString());
  return it == leases_.end() ? QString() : QString::fromStdString(it->second);
}

void SampleQueue::UpdateCurrentLabel() {
  if (current_.isEmpty()) {
    current_label_->setText(tr("no sample open"));
    return;
  }
  const SampleState st = state(current_);
  QString text = QStringLiteral("<b>%1</b> · %2").arg(current_.toHtmlEscaped(), st.done ? tr("done") : tr("not done"));
  if (!st.status.isEmpty()) text += QStringLiteral(" · ") + st.status.toHtmlEscaped();
  if (!st.review.isEmpty()) {
    text += st.rejected
                ? QStringLiteral(" · <span style='color:#c00000'><b>%1</b></span>").arg(st.review.toHtmlEscaped())
                : QStringLiteral(" · ") + st.review.toHtmlEscaped();
  }
  current_label_->setText(text);
}

void SampleQueue::Reload() {
  ++reloads_;
  all_ = store_->ListSamples(base_filter_);
  shared_.clear();
  if (assigned_only_) {
    const std::set<std::string> mine = store::AssignedSamples(*store_, annotator_);
    if (!mine.empty()) std::erase_if(all_, [&mine](const store::Sample& s) { return !mine.count(s.name); });
    for (const auto& [sample, who] : store::Assignments(*store_))
      if (who.size() >= 2 && mine.count(sample)) shared_.insert(sample);
  }
  if (order_) order_(all_);
  states_.clear();
  if (state_fn_) states_ = state_fn_(all_);
  states_.resize(all_.size());
  ApplyDoubleAnnotation(all_, states_);
  ApplyReviews(all_, states_);
  {  // drop the hidden rows
    std::vector<store::Sample> kept;
    std::vector<SampleState> kept_states;
    for (size_t i = 0; i < all_.size(); ++i) {
      if (states_[i].hidden) continue;
      kept.push_back(all_[i]);
      kept_states.push_back(states_[i]);
    }
    all_ = std::move(kept);
    states_ = std::move(kept_states);
  }
  RefreshLeases();
  ReadNewReconstructions();
  rebuilding_ = true;
  const QString cat = category_->currentIndex() > 0 ? category_->currentText() : QString();
  category_->clear();
  category_->addItem(tr("all categories"));
  std::set<std::string> cats;
  for (const store::Sample& s : all_) cats.insert(s.category);
  for (const std::string& c : cats) category_->addItem(QString::fromStdString(c));
  const int idx = cat.isEmpty() ? 0 : category_->findText(cat);
  category_->setCurrentIndex(idx < 0 ? 0 : idx);
  rebuilding_ = false;
  Rebuild();
}

void SampleQueue::Rebuild() {
  shown_.clear();
  const QString cat = category_->currentIndex() > 0 ? category_->currentText() : QString();
  for (size_t i = 0; i < all_.size(); ++i) {
    if (!cat.isEmpty() && QString::fromStdString(all_[i].category) != cat) continue;
    if (status_->currentIndex() == kUnfinished && states_[i].done) continue;
    if (status_->currentIndex() == kFinished && !states_[i].done) continue;
    if (status_->currentIndex() == kNewReconstruction && !new_reconstruction_.count(all_[i].name)) continue;
    shown_.push_back(static_cast<int>(i));
  }
  list_->blockSignals(true);
  list_->clear();
  for (int i : shown_) {
    const QString name = QString::fromStdString(all_[i].name);
    auto* item = new QListWidgetItem(RowText(static_cast<std::size_t>(i)), list_);
    item->setToolTip(item->text());  // the row is cut at the list's width; the tip has all of it
    if (states_[i].rejected) item->setForeground(QColor(200, 0, 0));
    item->setData(Qt::UserRole, name);
    if (name == current_) list_->setCurrentItem(item);
  }
  list_->blockSignals(false);
  progress_->setText(progress_text());
  UpdateCurrentLabel();
}

QSize SampleQueue::sizeHint() const {
  const QSize natural = QWidget::sizeHint();
  return {std::min(natural.width(), 200), natural.height()};
}

QString SampleQueue::RowText(std::size_t i) const {
  const QString note = row_note_ ? row_note_(all_[i].name) : QString();
  QString text =
      QStringLiteral("%1 %2  %3")
          .arg(states_[i].done ? QStringLiteral("✔") : QStringLiteral("·"), QString::fromStdString(all_[i].name),
               note.isEmpty() || states_[i].status.isEmpty() ? note + states_[i].status
                                                             : note + QStringLiteral(" · ") + states_[i].status);
  if (!states_[i].review.isEmpty()) text += QStringLiteral(" · ") + states_[i].review;
  if (const auto l = leases_.find(all_[i].name); l != leases_.end())
    text += tr("  [held by %1]").arg(QString::fromStdString(l->second));  // plain text: no emoji font needed
  return text;
}

void SampleQueue::RefreshLeases() {
  leases_.clear();
  for (const auto& [sample, lease] : store::ActiveLeases(*store_, task_))
    if (lease.annotator != annotator_) leases_[sample] = lease.annotator;
}

void SampleQueue::RefreshState(std::size_t i) {
  std::vector<SampleState> one{state_fn_ ? state_fn_({all_[i]}).at(0) : SampleState{}};
  ApplyDoubleAnnotation({all_[i]}, one);
  ApplyReviews({all_[i]}, one);
  states_[i] = one[0];
  const int row = RowOf(QString::fromStdString(all_[i].name));
  if (row >= 0 && row < list_->count()) {
    QListWidgetItem* item = list_->item(row);
    item->setText(RowText(i));
    item->setToolTip(item->text());
    item->setForeground(states_[i].rejected ? QColor(200, 0, 0) : list_->palette().color(QPalette::Text));
  }
}

QString SampleQueue::progress_text() const {
  int done = 0;
  std::map<QString, int> per;
  for (const SampleState& s : states_) {
    if (!s.done) continue;
    ++done;
    if (!s.annotator.isEmpty()) ++per[s.annotator];
  }
  QString text = tr("done %1 / %2").arg(done).arg(states_.size());
  for (const auto& [who, n] : per) text += QStringLiteral(" · %1 %2").arg(who).arg(n);
  return text;
}

QStringList SampleQueue::listed() const {
  QStringList out;
  for (int i : shown_) out << QString::fromStdString(all_[i].name);
  return out;
}

int SampleQueue::RowOf(const QString& name) const {
  for (size_t r = 0; r < shown_.size(); ++r)
    if (QString::fromStdString(all_[shown_[r]].name) == name) return static_cast<int>(r);
  return -1;
}

bool SampleQueue::Open(const QString& name) {
  if (name.isEmpty()) return false;
  if (name == current_) return true;
  const std::string n = name.toStdString();
  if (!store_->FindSample(n)) {
    emit message(tr("no sample %1").arg(name));
    return false;
  }
  if (!store_->TryClaim(n, task_, annotator_, lease_)) {
    const auto lease = store_->ActiveLease(n, task_);
    emit message(tr("%1 is being worked on by %2")
                     .arg(name, lease ? QString::fromStdString(lease->annotator) : tr("someone else")));
    return false;
  }
  if (!current_.isEmpty()) store_->Release(current_.toStdString(), task_, annotator_);
  current_ = name;
  renew_timer_.start();
  const int row = RowOf(name);
  list_->blockSignals(true);
  if (row >= 0) list_->setCurrentRow(row);
  list_->blockSignals(false);
  UpdateCurrentLabel();
  if (!quiet_) {
    last_emitted_ = name;
    emit sampleOpened(name);
  }
  return true;
}

void SampleQueue::Close() {
  renew_timer_.stop();
  if (current_.isEmpty()) return;
  store_->Release(current_.toStdString(), task_, annotator_);
  current_.clear();
  last_emitted_.clear();
  UpdateCurrentLabel();
  emit sampleClosed();
}

bool SampleQueue::RenewLease() {
  if (current_.isEmpty()) return false;
  if (store_->Renew(current_.toStdString(), task_, annotator_, lease_)) return true;
  // Expired (e.g. the machine slept): take it again when nobody else did.
  if (store_->TryClaim(current_.toStdString(), task_, annotator_, lease_)) return true;
  emit message(tr("lost the lease on %1").arg(current_));
  return false;
}

bool SampleQueue::StepFrom(int direction, bool unfinished_only) {
  if (shown_.empty()) return false;
  const int n = static_cast<int>(shown_.size());
  const int start = RowOf(current_);
  for (int k = 1; k <= n; ++k) {
    int r = start < 0 ? (direction > 0 ? k - 1 : n - k) : start + direction * k;
    if (r < 0 || r >= n) {
      if (!unfinished_only) return false;  // prev/next stop at the ends
      r = ((r % n) + n) % n;
    }
    if (r == start) break;
    const int i = shown_[r];
    // (A reviewer's rejection of a done sample reaches the list with the next full refresh:
    // when the window is activated, or every 20 s.)
    if (unfinished_only && states_[i].done) continue;
    if (leases_.count(all_[i].name)) continue;  // another annotator holds it
    RefreshState(static_cast<std::size_t>(i));  // finished by someone meanwhile?
    if (unfinished_only && states_[i].done) continue;
    if (Open(QString::fromStdString(all_[i].name))) return true;
  }
  emit message(unfinished_only ? tr("no unfinished sample left") : tr("no further sample"));
  return false;
}

void SampleQueue::Navigate(int steps, bool unfinished_only) {
  pending_steps_ += steps;
  pending_unfinished_ = pending_unfinished_ || unfinished_only;
  nav_timer_.start();
}

void SampleQueue::RunNavigation() {
  const int steps = std::exchange(pending_steps_, 0);
  const bool unfinished = std::exchange(pending_unfinished_, false);
  RefreshLeases();  // move on fresh holders; each candidate's state is re-read in StepFrom
  quiet_ = true;
  try {
    for (int i = 0; i < std::abs(steps); ++i) {
      if (!StepFrom(steps > 0 ? +1 : -1, unfinished)) break;
    }
  } catch (...) {
    quiet_ = false;
    throw;
  }
  quiet_ = false;
  if (!current_.isEmpty() && current_ != last_emitted_) {
    last_emitted_ = current_;
    emit sampleOpened(current_);
  }
}

std::vector<std::string> SampleQueue::Neighbours(const QString& name) const {
  std::vector<std::string> out;
  const int r = RowOf(name);
  if (r < 0) return out;
  if (r + 1 < static_cast<int>(shown_.size())) out.push_back(all_[shown_[r + 1]].name);
  if (r > 0) out.push_back(all_[shown_[r - 1]].name);
  return out;
}

bool SampleQueue::Next() {
  RefreshLeases();
  return StepFrom(+1, false);
}
bool SampleQueue::Previous() {
  RefreshLeases();
  return StepFrom(-1, false);
}
bool SampleQueue::NextUnfinished() {
  RefreshLeases();
  return StepFrom(+1, true);
}

void SampleQueue::RefreshCurrent() {
  RefreshLeases();
  for (size_t i = 0; i < all_.size(); ++i) {
    if (QString::fromStdString(all_[i].name) == current_) RefreshState(i);
  }
  // The rows shown change only under a status or new-reconstruction filter; otherwise the
  // current row's text is all there is to update (a whole rebuild of a 25,000-row list on
  // every save would stall the window).
  if (status_->currentIndex() != kAll) {
    ReadNewReconstructions();
    Rebuild();
  } else {
    progress_->setText(progress_text());
    UpdateCurrentLabel();
  }
}

void SampleQueue::Reorder() {
  if (!order_) return;
  std::map<std::string, SampleState> by_name;
  for (size_t i = 0; i < all_.size(); ++i) by_name[all_[i].name] = states_[i];
  order_(all_);
  states_.clear();
  for (const store::Sample& s : all_) states_.push_back(by_name[s.name]);
  Rebuild();
}

void SampleQueue::ReadNewReconstructions() {
  store::SampleFilter recon = base_filter_;
  recon.new_reconstruction = true;
  recon.limit = -1;
  new_reconstruction_.clear();
  for (const store::Sample& s : store_->ListSamples(recon)) new_reconstruction_.insert(s.name);
}

}  // namespace hoi::gui
