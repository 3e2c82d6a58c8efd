// hoi-filter [STORE] [--annotator NAME] [--templates DIR] [--part-map FILE] [--smplx-model NPZ] [--review]
// The filtering app (Qt). Needs a display (or xvfb-run). Without STORE or --annotator (a start
// from the desktop menu) it asks for them in dialogs.
#include <CLI/CLI.hpp>

#include "filter_window.h"
#include "hoi/core/version.h"
#include "hoi/gui/app_main.h"

int main(int argc, char** argv) {
  CLI::App cli{
      "hoi-filter: check coarse reconstructions (human, object), edit the object mask, assign "
      "templates and pick the body parts in contact. Every decision is saved to the store at once."};
  hoi::filter::FilterOptions options;
  std::string store, templates, part_map;
  int lease_minutes = 10;
  cli.add_option("store", store, "annotation store (.hoidb); without it a file dialog asks for one");
  cli.add_option("--annotator", options.annotator,
                 "your name (recorded with every decision); without it a dialog asks, pre-filled with your login name");
  cli.add_option("--templates", templates, "template library folder <category>/*.ply|obj");
  cli.add_option("--part-map", part_map, "34-part map JSON for the contact picker (hoi-body writes one)");
  cli.add_option("--smplx-model", options.smplx_model,
                 "SMPL-X .npz (else $HOI_SMPLX_MODEL): where a human mesh does not fit --part-map (a real SMPL-X "
                 "body has 10,475 vertices), its part map is derived from this model once and kept in the store by "
                 "the model's hash, for every annotator of the store (an older cache folder <store>.cache/part_maps "
                 "is read and imported)");
  cli.add_option("--lease-minutes", lease_minutes, "work lease length; renewed while a sample is open")
      ->capture_default_str();
  cli.add_option("--mask-margin", options.mask_margin,
                 "mask canvas pixels beyond each photo border (more where a saved mask version reaches "
                 "further; the whole canvas is saved with each version)")
      ->capture_default_str();
  cli.add_flag("--review", options.review,
               "review mode: walk the finished samples showing the annotator's decisions, mask and contacts; approve "
               "(Y) or reject "
               "with a preset reason (Ctrl+1..4) or a written one (Ctrl+E); a rejected sample goes back to its "
               "annotator's queue with the reason; nothing else is changed");
  cli.set_version_flag("--version", hoi::VersionText("hoi-filter"));
  cli.allow_extras();  // Qt's own options (-platform, …) pass through to QApplication
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  options.store = store;
  options.templates = templates;
  options.part_map = part_map;
  options.lease = std::chrono::minutes(lease_minutes);
  return hoi::gui::RunWindowApp<hoi::filter::FilterWindow>(argc, argv, "hoi-filter", options);
}
