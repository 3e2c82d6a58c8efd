#include "hoi/gui/sample_queue.h"

#include <QHBoxLayout>
#include <QPushButton>
#include <QVBoxLayout>

#include <cstdlib>
#include <map>
#include <utility>
#include <set>

#include "hoi/core/error.h"

namespace hoi::gui {

namespace {
enum StatusFilter { kAll = 0, kUnfinished = 1, kFinished = 2, kNewReconstruction = 3 };
}

SampleQueue::SampleQueue(store::AnnotationStore* store, const QString& task, const QString& annotator,
                         QWidget* parent)
    : QWidget(parent), store_(store), task_(task.toStdString()), annotator_(annotator.toStdString()) {
  HOI_CHECK(store_ != nullptr, "SampleQueue: no store");
  HOI_CHECK(!annotator_.empty(), "SampleQueue: empty annotator name");
  category_ = new QComboBox(this);
  status_ = new QComboBox(this);
  status_->addItems({tr("all"), tr("unfinished"), tr("finished"), tr("new reconstruction")});
  jump_ = new QLineEdit(this);
  jump_->setPlaceholderText(tr("jump to category/sample…"));
  list_ = new QListWidget(this);
  progress_ = new QLabel(this);
  progress_->setWordWrap(true);
  auto* prev = new QPushButton(tr("◀ Prev"), this);
  auto* next = new QPushButton(tr("Next ▶"), this);
  auto* next_unfinished = new QPushButton(tr("Next unfinished"), this);
  auto* filters = new QHBoxLayout;
  filters->addWidget(category_, 1);
  filters->addWidget(status_, 1);
  auto* nav = new QHBoxLayout;
  nav->addWidget(prev);
  nav->addWidget(next);
  nav->addWidget(next_unfinished);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(2, 2, 2, 2);
  layout->addLayout(filters);
  layout->addWidget(jump_);
  layout->addWidget(list_, 1);
  layout->addLayout(nav);
  layout->addWidget(progress_);
  setMinimumWidth(240);

  connect(category_, &QComboBox::currentIndexChanged, this, [this] { if (!rebuilding_) Rebuild(); });
  connect(status_, &QComboBox::currentIndexChanged, this, [this] { if (!rebuilding_) Rebuild(); });
  connect(jump_, &QLineEdit::returnPressed, this, [this] {
    if (Open(jump_->text().trimmed())) jump_->clear();
  });
  connect(list_, &QListWidget::itemActivated, this, [this](QListWidgetItem* item) {
    Open(item->data(Qt::UserRole).toString());
  });
  connect(prev, &QPushButton::clicked, this, [this] { Previous(); });
  connect(next, &QPushButton::clicked, this, [this] { Next(); });
  connect(next_unfinished, &QPushButton::clicked, this, [this] { NextUnfinished(); });
  connect(&renew_timer_, &QTimer::timeout, this, [this] { RenewLease(); });
  nav_timer_.setSingleShot(true);
  nav_timer_.setInterval(0);
  connect(&nav_timer_, &QTimer::timeout, this, [this] { RunNavigation(); });
  SetLeaseDuration(lease_);
}

SampleQueue::~SampleQueue() {
  try {
    Close();
  } catch (const std::exception&) {
    // The lease expires on its own.
  }
}

void SampleQueue::SetStateFunction(StatesFunction fn) { state_fn_ = std::move(fn); }
void SampleQueue::SetBaseFilter(const store::SampleFilter& filter) { base_filter_ = filter; }
void SampleQueue::SetOrder(std::function<void(std::vector<store::Sample>&)> order) { order_ = std::move(order); }

void SampleQueue::SetLeaseDuration(std::chrono::milliseconds duration) {
  lease_ = duration;
  renew_timer_.setInterval(static_cast<int>(std::max<std::int64_t>(duration.count() / 3, 50)));
}

void SampleQueue::Reload() {
  all_ = store_->ListSamples(base_filter_);
  if (order_) order_(all_);
  states_.clear();
  if (state_fn_) states_ = state_fn_(all_);
  states_.resize(all_.size());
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
    auto* item = new QListWidgetItem(
        QStringLiteral("%1 %2  %3").arg(states_[i].done ? QStringLiteral("✔") : QStringLiteral("·"), name,
                                        states_[i].status),
        list_);
    item->setData(Qt::UserRole, name);
    if (name == current_) list_->setCurrentItem(item);
  }
  list_->blockSignals(false);
  progress_->setText(progress_text());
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
    emit message(tr("%1 is being worked on by %2").arg(name, lease ? QString::fromStdString(lease->annotator)
                                                                   : tr("someone else")));
    return false;
  }
  if (!current_.isEmpty()) store_->Release(current_.toStdString(), task_, annotator_);
  current_ = name;
  renew_timer_.start();
  const int row = RowOf(name);
  list_->blockSignals(true);
  if (row >= 0) list_->setCurrentRow(row);
  list_->blockSignals(false);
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

bool SampleQueue::Next() { return StepFrom(+1, false); }
bool SampleQueue::Previous() { return StepFrom(-1, false); }
bool SampleQueue::NextUnfinished() { return StepFrom(+1, true); }

void SampleQueue::RefreshCurrent() {
  for (size_t i = 0; i < all_.size(); ++i) {
    if (QString::fromStdString(all_[i].name) != current_) continue;
    states_[i] = state_fn_ ? state_fn_({all_[i]}).at(0) : SampleState{};
  }
  ReadNewReconstructions();
  Rebuild();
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
