#include "hoi/gui/shortcuts.h"

#include <QDialog>
#include <QDialogButtonBox>
#include <QEvent>
#include <QHeaderView>
#include <QKeySequenceEdit>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QPushButton>
#include <QSettings>
#include <QTableWidget>
#include <QVBoxLayout>

#include "hoi/core/error.h"
#include "hoi/gui/image_view.h"
#include "hoi/gui/mask_canvas.h"

namespace hoi::gui {

namespace {
QString SettingsKey(const QString& id) { return QStringLiteral("shortcuts/") + id; }
}  // namespace

ShortcutManager::ShortcutManager(QWidget* window, std::optional<App> app)
    : QObject(window), window_(window), app_(app) {
  auto key = [&](const char* id, QKeySequence fallback) { return app ? DefaultKey(*app, id) : fallback; };
  Add("help", tr("Show or hide this help"), key("help", QKeySequence(Qt::Key_F1)), [this] { ToggleHelp(); });
  // Closing the window saves what the app saves on close (drafts) and releases the lease.
  Add("quit", tr("Quit"), key("quit", QKeySequence(Qt::CTRL | Qt::Key_Q)), [this] { window_->window()->close(); });
  Add("zoom_fit", tr("Fit the pictures (the wheel zooms at the cursor, a middle drag pans)"),
      key("zoom_fit", QKeySequence(Qt::CTRL | Qt::Key_0)), [this] {
        for (auto* v : window_->findChildren<ImageView*>()) v->FitView();
        for (auto* c : window_->findChildren<MaskCanvas*>()) c->FitView();
      });
}

QAction* ShortcutManager::Add(const QString& id, const QString& description, std::function<void()> fn,
                              const QList<QWidget*>& only_in) {
  HOI_CHECK(app_.has_value(), "ShortcutManager: action '{}' without a key needs the manager's app", id.toStdString());
  return Add(id, description, DefaultKey(*app_, id), std::move(fn), only_in);
}

QAction* ShortcutManager::Add(const QString& id, const QString& description, const QKeySequence& default_key,
                              std::function<void()> fn, const QList<QWidget*>& only_in) {
  auto* action = new QAction(description, window_);
  QSettings settings;
  const QVariant stored = settings.value(SettingsKey(id));
  action->setShortcut(stored.isValid() ? QKeySequence(stored.toString()) : default_key);
  action->setShortcutContext(only_in.isEmpty() ? Qt::WindowShortcut : Qt::WidgetWithChildrenShortcut);
  connect(action, &QAction::triggered, this, [fn = std::move(fn)] { fn(); });
  if (only_in.isEmpty()) window_->addAction(action);
  for (QWidget* w : only_in) w->addAction(action);
  entries_.push_back({id, description, default_key, action});
  if (overlay_) overlay_->SetText(HelpText());
  return action;
}

QKeySequence ShortcutManager::Key(const QString& id) const {
  for (const Entry& e : entries_)
    if (e.id == id) return e.action->shortcut();
  return {};
}

void ShortcutManager::SetKey(const QString& id, const QKeySequence& key) {
  for (Entry& e : entries_) {
    if (e.id != id) continue;
    e.action->setShortcut(key);
    QSettings settings;
    if (key == e.default_key) {
      settings.remove(SettingsKey(id));
    } else {
      settings.setValue(SettingsKey(id), key.toString());
    }
  }
  if (overlay_) overlay_->SetText(HelpText());
}

void ShortcutManager::ResetAll() {
  for (Entry& e : entries_) SetKey(e.id, e.default_key);
}

QString ShortcutManager::HelpText() const {
  QString text;
  for (const Entry& e : entries_) {
    const QString key = e.action->shortcut().toString(QKeySequence::NativeText);
    text += QStringLiteral("%1\t%2\n").arg(key.isEmpty() ? QStringLiteral("—") : key, e.description);
  }
  return text;
}

void ShortcutManager::ToggleHelp() {
  if (!overlay_) overlay_ = new HelpOverlay(window_);
  overlay_->SetText(HelpText());
  overlay_->setGeometry(window_->rect());
  overlay_->setVisible(!overlay_->isVisible());
  if (overlay_->isVisible()) overlay_->raise();
}

bool ShortcutManager::help_visible() const { return overlay_ && overlay_->isVisible(); }

void ShortcutManager::ShowSettingsDialog() {
  QDialog dialog(window_);
  dialog.setWindowTitle(tr("Keyboard shortcuts"));
  auto* table = new QTableWidget(static_cast<int>(entries_.size()), 2, &dialog);
  table->setHorizontalHeaderLabels({tr("Action"), tr("Key")});
  table->horizontalHeader()->setStretchLastSection(true);
  std::vector<QKeySequenceEdit*> edits;
  for (size_t i = 0; i < entries_.size(); ++i) {
    table->setItem(static_cast<int>(i), 0, new QTableWidgetItem(entries_[i].description));
    auto* edit = new QKeySequenceEdit(entries_[i].action->shortcut(), table);
    table->setCellWidget(static_cast<int>(i), 1, edit);
    edits.push_back(edit);
  }
  table->resizeColumnToContents(0);
  auto* buttons = new QDialogButtonBox(
      QDialogButtonBox::Ok | QDialogButtonBox::Cancel | QDialogButtonBox::RestoreDefaults, &dialog);
  connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  connect(buttons->button(QDialogButtonBox::RestoreDefaults), &QPushButton::clicked, &dialog, [&] {
    for (size_t i = 0; i < entries_.size(); ++i) edits[i]->setKeySequence(entries_[i].default_key);
  });
  auto* layout = new QVBoxLayout(&dialog);
  layout->addWidget(new QLabel(tr("Click a key field and press the new key."), &dialog));
  layout->addWidget(table);
  layout->addWidget(buttons);
  dialog.resize(520, 480);
  if (dialog.exec() != QDialog::Accepted) return;
  for (size_t i = 0; i < entries_.size(); ++i) SetKey(entries_[i].id, edits[i]->keySequence());
}

HelpOverlay::HelpOverlay(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_TransparentForMouseEvents, false);
  parent->installEventFilter(this);
  hide();
}

void HelpOverlay::SetText(const QString& text) {
  text_ = text;
  update();
}

void HelpOverlay::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(0, 0, 0, 190));
  QFont font = p.font();
  font.setPointSize(font.pointSize() + 1);
  p.setFont(font);
  p.setPen(QColor(240, 240, 240));
  const QStringList lines = text_.split('\n', Qt::SkipEmptyParts);
  const int line_h = p.fontMetrics().height() + 4;
  int y = 50;
  p.drawText(40, 30, tr("Keyboard shortcuts (F1 closes; remap them in Settings)"));
  int x = 40;
  for (const QString& line : lines) {
    const QStringList parts = line.split('\t');
    p.setPen(QColor(255, 220, 120));
    p.drawText(x, y, parts.value(0));
    p.setPen(QColor(240, 240, 240));
    p.drawText(x + 150, y, parts.value(1));
    y += line_h;
    if (y > height() - 20) {
      y = 50;
      x += width() / 2;
    }
  }
}

void HelpOverlay::mousePressEvent(QMouseEvent*) { hide(); }

bool HelpOverlay::eventFilter(QObject* watched, QEvent* event) {
  if (watched == parent() && event->type() == QEvent::Resize) setGeometry(parentWidget()->rect());
  return false;
}

}  // namespace hoi::gui
