#pragma once
// The one keymap of hoi-filter and hoi-align: each row is a default key and what it means, with
// the id of the action it triggers in each app (empty where the app has no such action). A key
// is one row, so it means one thing in both apps (a letter never deletes in one and moves in
// the other); where the apps do the same kind of thing (next sample, save, undo a step, run
// the assistant and accept or discard its candidate, fit the view, help, quit) the key is the
// same. Users remap keys per action (ShortcutManager, QSettings); this is the default set.
// README "Keyboard" lists it.

#include <QKeySequence>
#include <QString>
#include <vector>

namespace hoi::gui {

enum class App { kFilter, kAlign };

struct KeyBinding {
  QKeySequence key;
  const char* meaning;    // what the key does, in both apps' words
  const char* filter_id;  // ShortcutManager id in hoi-filter ("" = none)
  const char* align_id;   // ShortcutManager id in hoi-align ("" = none)
};

// Every row (keys unique; the window-wide help and quit of ShortcutManager included).
const std::vector<KeyBinding>& Keymap();
// The default key of action `id` of `app`; throws hoi::Error naming the app and the id when
// the table has no such action (an action must be added to the table first).
QKeySequence DefaultKey(App app, const QString& id);

}  // namespace hoi::gui
