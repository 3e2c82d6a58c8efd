#include "hoi/gui/keymap.h"

#include "hoi/core/error.h"

namespace hoi::gui {

namespace {

QKeySequence K(int key) { return QKeySequence(key); }
constexpr int kCtrl = Qt::CTRL, kShift = Qt::SHIFT;

}  // namespace

const std::vector<KeyBinding>& Keymap() {
  // clang-format off
  static const std::vector<KeyBinding> table = {
      // Both apps.
      {K(Qt::Key_F1), "show or hide the shortcut help", "help", "help"},
      {K(kCtrl | Qt::Key_Q), "quit (drafts kept, lease released)", "quit", "quit"},
      {K(kCtrl | Qt::Key_Comma), "keyboard shortcut settings", "settings", "settings"},
      {K(Qt::Key_PageDown), "next sample", "next", "next"},
      {K(Qt::Key_PageUp), "previous sample", "previous", "previous"},
      {K(Qt::Key_N), "next sample not done yet", "next_unfinished", "next_unannotated"},
      {K(kCtrl | Qt::Key_S), "save (a mask version / the fine pose)", "mask_save", "save"},
      {K(kCtrl | Qt::Key_Z), "undo a step of the editor (brush stroke / pose step)", "mask_undo", "undo"},
      {K(kCtrl | kShift | Qt::Key_Z), "redo a step of the editor", "mask_redo", "redo"},
      {K(kCtrl | Qt::Key_R), "run the assistant (mask assist / refine)", "mask_assist_run", "refine"},
      {K(kCtrl | Qt::Key_Return), "accept the assistant's candidate (one undo step)", "mask_assist_accept", "refine_accept"},
      {K(Qt::Key_Escape), "discard the assistant's candidate (on the canvas; align: cancel a running refine)", "mask_assist_discard", "refine_discard"},
      {K(kCtrl | Qt::Key_0), "fit the pictures (after zooming with the wheel)", "zoom_fit", "zoom_fit"},
      {K(kCtrl | Qt::Key_L), "show or hide the sample list (kept for the next start)", "toggle_queue", "toggle_queue"},
      {K(Qt::Key_Y), "review: approve", "review_approve", "review_approve"},
      {K(kCtrl | Qt::Key_1), "review: reject with preset reason 1", "review_reject_1", "review_reject_1"},
      {K(kCtrl | Qt::Key_2), "review: reject with preset reason 2", "review_reject_2", "review_reject_2"},
      {K(kCtrl | Qt::Key_3), "review: reject with preset reason 3", "review_reject_3", "review_reject_3"},
      {K(kCtrl | Qt::Key_4), "review: reject with preset reason 4", "review_reject_4", "review_reject_4"},
      {K(kCtrl | Qt::Key_E), "review: write a rejection reason", "review_reason", "review_reason"},
      // hoi-filter only.
      {K(Qt::Key_P), "pass (human or object, by screen)", "pass", ""},
      {K(Qt::Key_Delete), "delete (human or object, by screen)", "delete", ""},
      {K(Qt::Key_R), "object needs reconstruction", "needs_reconstruction", ""},
      {K(Qt::Key_V), "object: previous / new mesh version", "flip_mesh_version", ""},
      {K(kCtrl | Qt::Key_U), "undo the last saved decision (writes a revocation)", "undo_decision", ""},
      {K(Qt::Key_H), "show/hide the human overlay", "toggle_human", ""},
      {K(Qt::Key_1), "screen 1 (human)", "screen1", ""},
      {K(Qt::Key_2), "screen 2 (object)", "screen2", ""},
      {K(Qt::Key_3), "screen 3 (mask)", "screen3", ""},
      {K(Qt::Key_4), "screen 4 (template)", "screen4", ""},
      {K(Qt::Key_5), "screen 5 (contacts)", "screen5", ""},
      {K(Qt::Key_B), "mask: brush", "brush", ""},
      {K(kShift | Qt::Key_B), "mask: eraser", "eraser", ""},
      {K(Qt::Key_BracketLeft), "mask: smaller brush", "brush_smaller", ""},
      {K(Qt::Key_BracketRight), "mask: larger brush", "brush_larger", ""},
      {K(Qt::Key_M), "mask assist: mark object / background on or off", "mask_assist_mark", ""},
      {K(kCtrl | Qt::Key_T), "assign the selected template", "assign_template", ""},
      // hoi-align only: movement (Shift: coarse steps).
      {K(Qt::Key_A), "translate -x (left)", "", "translate_minus_x"},
      {K(Qt::Key_D), "translate +x (right)", "", "translate_plus_x"},
      {K(Qt::Key_W), "translate -y (up)", "", "translate_minus_y"},
      {K(Qt::Key_S), "translate +y (down)", "", "translate_plus_y"},
      {K(Qt::Key_Q), "translate -z (toward the camera)", "", "translate_minus_z"},
      {K(Qt::Key_E), "translate +z (away from the camera)", "", "translate_plus_z"},
      {K(Qt::Key_I), "rotate -x", "", "rotate_minus_x"},
      {K(Qt::Key_K), "rotate +x", "", "rotate_plus_x"},
      {K(Qt::Key_J), "rotate -y", "", "rotate_minus_y"},
      {K(Qt::Key_L), "rotate +y", "", "rotate_plus_y"},
      {K(Qt::Key_U), "rotate -z", "", "rotate_minus_z"},
      {K(Qt::Key_O), "rotate +z", "", "rotate_plus_z"},
      {K(Qt::Key_Minus), "scale down", "", "scale_down"},
      {K(Qt::Key_Equal), "scale up", "", "scale_up"},
      {K(kShift | Qt::Key_A), "translate -x (coarse)", "", "translate_minus_x_coarse"},
      {K(kShift | Qt::Key_D), "translate +x (coarse)", "", "translate_plus_x_coarse"},
      {K(kShift | Qt::Key_W), "translate -y (coarse)", "", "translate_minus_y_coarse"},
      {K(kShift | Qt::Key_S), "translate +y (coarse)", "", "translate_plus_y_coarse"},
      {K(kShift | Qt::Key_Q), "translate -z (coarse)", "", "translate_minus_z_coarse"},
      {K(kShift | Qt::Key_E), "translate +z (coarse)", "", "translate_plus_z_coarse"},
      {K(kShift | Qt::Key_I), "rotate -x (coarse)", "", "rotate_minus_x_coarse"},
      {K(kShift | Qt::Key_K), "rotate +x (coarse)", "", "rotate_plus_x_coarse"},
      {K(kShift | Qt::Key_J), "rotate -y (coarse)", "", "rotate_minus_y_coarse"},
      {K(kShift | Qt::Key_L), "rotate +y (coarse)", "", "rotate_plus_y_coarse"},
      {K(kShift | Qt::Key_U), "rotate -z (coarse)", "", "rotate_minus_z_coarse"},
      {K(kShift | Qt::Key_O), "rotate +z (coarse)", "", "rotate_plus_z_coarse"},
      {K(kShift | Qt::Key_Minus), "scale down (coarse)", "", "scale_down_coarse"},
      {K(kShift | Qt::Key_Equal), "scale up (coarse)", "", "scale_up_coarse"},
      {K(kCtrl | Qt::Key_Backspace), "reset to the starting pose", "", "reset"},
      // Return saves the step on screen and goes on, in both apps.
      {K(Qt::Key_Return), "save the step (align: the fine pose, on the photo or a view; filter: the contact set on the contact screen, none ticked = no contact, then the next step or sample not done)", "contacts_confirm", "save_return"},
      {K(Qt::Key_Enter), "the same as Return (keypad)", "contacts_confirm_enter", "save_enter"},
      {K(kCtrl | Qt::Key_K), "cannot annotate (a reason)", "", "cannot_annotate"},
      {K(Qt::Key_X), "camera / object axes", "", "toggle_axes"},
      {K(Qt::Key_G), "show/hide wireframes", "", "toggle_wire"},
      {K(Qt::Key_T), "show/hide silhouettes", "", "toggle_silhouette"},
  };
  // clang-format on
  return table;
}

QKeySequence DefaultKey(App app, const QString& id) {
  for (const KeyBinding& b : Keymap()) {
    if (id == QLatin1String(app == App::kFilter ? b.filter_id : b.align_id)) return b.key;
  }
  HOI_THROW("keymap: {} has no action '{}' in the table (hoi/gui/keymap.h)",
            app == App::kFilter ? "hoi-filter" : "hoi-align", id.toStdString());
}

}  // namespace hoi::gui
