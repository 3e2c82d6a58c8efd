#pragma once
// Keyboard shortcuts that users can remap: each action has an id, a description and a
// default key (from the keymap both apps share, hoi/gui/keymap.h, when the manager knows its
// app); overrides persist in QSettings under "shortcuts/<id>". F1 toggles a help overlay
// listing them; a settings dialog edits them; Ctrl+Q closes the window (quits); Ctrl+0 fits
// every picture of the window (gui::ImageView, gui::MaskCanvas) after zooming.

#include <QAction>
#include <QKeySequence>
#include <QString>
#include <QWidget>
#include <functional>
#include <optional>
#include <vector>

#include "hoi/gui/keymap.h"

namespace hoi::gui {

class HelpOverlay;

class ShortcutManager : public QObject {
  Q_OBJECT
 public:
  // Actions are added to `window` (window-wide shortcuts).
  // With `app` every action's default key comes from the keymap (Add without a key).
  explicit ShortcutManager(QWidget* window, std::optional<App> app = std::nullopt);
  struct Entry {
    QString id, description;
    QKeySequence default_key;
    QAction* action = nullptr;
  };
  // Adds an action; the key is the QSettings override when present, else `default_key`.
  // Window-wide, or, with `only_in`, only while one of those widgets (or a child) has focus
  // (e.g. Return on a canvas, so that Return in a text field or combo stays theirs).
  QAction* Add(const QString& id, const QString& description, const QKeySequence& default_key, std::function<void()> fn,
               const QList<QWidget*>& only_in = {});
  // The same with the keymap's default key for this app's `id` (throws hoi::Error for an id
  // not in the table, or when the manager was made without an app).
  QAction* Add(const QString& id, const QString& description, std::function<void()> fn,
               const QList<QWidget*>& only_in = {});
  QKeySequence Key(const QString& id) const;
  // Remaps an action and stores the override (an empty sequence unbinds it).
  void SetKey(const QString& id, const QKeySequence& key);
  // Drops every override.
  void ResetAll();
  const std::vector<Entry>& entries() const { return entries_; }
  // Multi-line "key — description" text of every action (the help overlay shows it).
  QString HelpText() const;
  void ToggleHelp();
  bool help_visible() const;
  // Modal dialog with one key editor per action.
  void ShowSettingsDialog();

 private:
  QWidget* window_;
  std::optional<App> app_;
  std::vector<Entry> entries_;
  HelpOverlay* overlay_ = nullptr;
};

// A translucent panel over its parent listing the shortcuts.
class HelpOverlay : public QWidget {
  Q_OBJECT
 public:
  explicit HelpOverlay(QWidget* parent);
  void SetText(const QString& text);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  QString text_;
};

}  // namespace hoi::gui
