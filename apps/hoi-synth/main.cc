// hoi-synth: synthetic HOI samples in the Open3DHOI dataset layout, with ground truth; and
// overlays of meshes on a sample's photo.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "hoi/core/error.h"
#include "hoi/core/log.h"
#include "hoi/core/progress.h"
#include "hoi/core/version.h"
#include "hoi/synth/overlay.h"
#include "hoi/synth/scene.h"

int main(int argc, char** argv) {
  CLI::App app{
      "hoi-synth: writes synthetic human-object interaction samples (mannequin + procedural object, "
      "photo, masks, depth, ground-truth and perturbed coarse object poses) in the Open3DHOI layout "
      "<out>/<category>/<sample_id>/, plus <out>/models/ and <out>/synth_manifest.json. "
      "The same options give byte-identical files."};
  std::string out_dir, camera = "osx", model, log_level = "info", profile = "ideal";
  std::vector<std::string> realistic_sets;
  int count = 20, width = 640, height = 480, jobs = 0;
  std::uint64_t seed = 1;
  double contact_noise = 0;
  app.add_option("--out", out_dir, "output dataset folder (created)");
  app.add_option("--count", count, "number of samples")->check(CLI::NonNegativeNumber);
  app.add_option("--seed", seed, "random seed");
  app.add_option("--camera", camera, "camera model: osx (long focal, human 20-30 m away) or ordinary")
      ->check(CLI::IsMember({"osx", "ordinary"}));
  app.add_option("--model", model,
                 "SMPL-X .npz to pose (default: write the procedural mannequin to <out>/models/mannequin.npz)");
  app.add_option("--width", width, "image width, pixels")->check(CLI::Range(32, 8192));
  app.add_option("--height", height, "image height, pixels")->check(CLI::Range(32, 8192));
  app.add_option("--contact-noise", contact_noise,
                 "annotator noise on the contact parts, probability in [0, 1] (default 0): each true part is "
                 "dropped and each part next to a true one added with this probability; the noisy parts are a "
                 "second, later contact row by the annotator hoi-synth-noisy (the optimizer uses them; hoi-eval "
                 "--contact-annotator hoi-synth evaluates against the truth). The scenes do not change.")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--profile", profile,
                 "ideal (default: exact masks, object mesh, human and focal; a depth map with a global scale, a "
                 "small object bias and pixel noise) or realistic (the inputs a real pipeline would get: monocular "
                 "depth errors, segmenter masks, an image-to-3D object mesh, a single-image body fit, a fixed "
                 "assumed focal; the ground truth is the same scene). Sizes and defaults: docs/synth.md")
      ->check(CLI::IsMember({"ideal", "realistic"}));
  app.add_option("--realistic", realistic_sets,
                 "NAME=VALUE: one perturbation size of the realistic profile (repeatable; names in "
                 "docs/synth.md and synth_manifest.json, e.g. depth_warp=0.01)");
  app.add_option("--jobs", jobs, "samples generated in parallel (0 = all cores)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");

  CLI::App* overlay =
      app.add_subcommand("overlay", "draw body-frame meshes (h_mesh.obj frame) over a sample's photo with its camera");
  std::string sample_dir, overlay_out;
  std::vector<std::string> meshes, colors, labels;
  overlay->add_option("sample", sample_dir, "sample folder (image.jpg, calibration.json, smplx_parameters.json)")
      ->required();
  overlay->add_option("out", overlay_out, "output image (.png or .jpg)")->required();
  overlay->add_option("--mesh", meshes, "mesh files in the body frame, drawn in order")->required();
  overlay->add_option("--color", colors, "#rrggbb per mesh (default red)");
  overlay->add_option("--label", labels, "legend text per mesh (default: file name)");

  app.set_version_flag("--version", hoi::VersionText("hoi-synth"));
  CLI11_PARSE(app, argc, argv);
  try {
    hoi::InitLogging(log_level);
    if (overlay->parsed()) {
      std::vector<std::filesystem::path> paths(meshes.begin(), meshes.end());
      hoi::synth::WriteSampleOverlay(sample_dir, paths, colors, labels, overlay_out);
      std::cout << overlay_out << "\n";
      return 0;
    }
    if (out_dir.empty()) {
      std::cerr << "hoi-synth: --out is required (see --help)\n";
      return 2;
    }
    hoi::synth::SynthOptions options;
    options.count = count;
    options.seed = seed;
    options.camera = hoi::synth::ParseCameraKind(camera);
    options.model_path = model;
    options.width = width;
    options.height = height;
    options.jobs = jobs;
    options.contact_noise = contact_noise;
    options.profile = hoi::synth::ParseProfile(profile);
    if (!realistic_sets.empty() && options.profile != hoi::synth::Profile::kRealistic) {
      std::cerr << "hoi-synth: --realistic needs --profile realistic\n";
      return 2;
    }
    for (const auto& a : realistic_sets) options.realistic.Set(a);
    const auto t0 = std::chrono::steady_clock::now();
    const auto samples = hoi::synth::GenerateDataset(out_dir, options, hoi::StderrProgress("hoi-synth"));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& s : samples) {
      std::cout << s.category << "/" << s.sample_id << "\t" << s.verb << " " << s.object << "\tcontacts "
                << s.contact_parts.size();
      if (contact_noise > 0) std::cout << "\tannotated " << s.annotated_contact_part_ids.size();
      std::cout << "\n";
    }
    spdlog::info("hoi-synth: wrote {} samples to {} in {:.2f} s", samples.size(), out_dir, secs);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "hoi-synth: error: " << e.what() << "\n";
    return 1;
  }
}
