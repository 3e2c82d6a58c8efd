// hoi-align [STORE] [--annotator NAME] [--part-map FILE] [--smplx-model NPZ] [--all] [--review]
//           [--refine-set KEY=VALUE]
// The alignment app (Qt). Needs a display (or xvfb-run). Without STORE or --annotator (a start
// from the desktop menu) it asks for them in dialogs.
#include <CLI/CLI.hpp>
#include <iostream>

#include "align_window.h"
#include "hoi/core/version.h"
#include "hoi/gui/app_main.h"

int main(int argc, char** argv) {
  CLI::App cli{
      "hoi-align: align the object mesh to the photo next to the fixed human; saves `fine` stage "
      "poses with your name, or flags a sample \"cannot annotate\" with a reason (Ctrl+K). Refine (Ctrl+R) runs "
      "the HOI-Gaussian optimizer from the current pose in the background and shows its result beside the "
      "current one to accept (Ctrl+Return) or discard (Esc). The pose in progress is "
      "autosaved at most every 0.5 s and on sample change or close (a crash loses at most the last "
      "half second)."};
  hoi::align::AlignOptions options;
  std::string store, part_map;
  int lease_minutes = 10;
  cli.add_option("store", store, "annotation store (.hoidb); without it a file dialog asks for one");
  cli.add_option("--annotator", options.annotator,
                 "your name (recorded with every saved pose); without it a dialog asks, pre-filled with your login "
                 "name");
  cli.add_option("--part-map", part_map, "34-part map JSON, for the contact readout and refine");
  cli.add_option("--smplx-model", options.smplx_model,
                 "SMPL-X .npz (else $HOI_SMPLX_MODEL): where a human mesh does not fit --part-map (a real SMPL-X "
                 "body has 10,475 vertices), its part map comes from this model: derived once and kept in the "
                 "store by the model's hash, for every annotator of the store");
  cli.add_flag("--all", options.all_samples, "queue every sample, not only those that passed filtering");
  cli.add_option("--lease-minutes", lease_minutes, "work lease length; renewed while a sample is open")
      ->capture_default_str();
  cli.add_option("--collision-samples", options.collision_samples,
                 "surface samples per mesh for the live collision readout")
      ->capture_default_str();
  cli.add_option("--refine-set", options.refine_settings,
                 "a setting of Refine's optimizer configuration (Ctrl+R: hoi-optimize's defaults with the full preset "
                 "and hoi_loss.contact.source auto), as hoi-optimize --set, e.g. --refine-set iterations.stage2=30 "
                 "(repeatable)");
  cli.add_flag("--review", options.review,
               "review mode: walk the finished samples showing the annotator's fine pose; approve (Y) or reject "
               "with a preset reason (Ctrl+1..4) or a written one (Ctrl+E); a rejected sample goes back to its "
               "annotator's queue with the reason; nothing else is changed");
  cli.set_version_flag("--version", hoi::VersionText("hoi-align"));
  cli.allow_extras();  // Qt's own options (-platform, …) pass through to QApplication
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  try {
    hoi::align::RefineConfig(options.refine_settings);  // a bad --refine-set fails now, not at Ctrl+R
  } catch (const std::exception& e) {
    std::cerr << "hoi-align: --refine-set: " << e.what() << "\n";
    return 2;
  }
  options.store = store;
  options.part_map = part_map;
  options.lease = std::chrono::minutes(lease_minutes);
  return hoi::gui::RunWindowApp<hoi::align::AlignWindow>(argc, argv, "hoi-align", options);
}
