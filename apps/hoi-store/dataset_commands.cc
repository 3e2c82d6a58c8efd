// hoi-store: the dataset folder and predictions in and out: init, import, export, export-recon,
// import-object, import-predictions.

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/progress.h"
#include "hoi/core/version.h"
#include "hoi/image/image.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/predictions.h"
#include "hoi/store/reconstruction_io.h"
#include "store_cli.h"

namespace hoi::store_cli {

namespace {

namespace fs = std::filesystem;
using hoi::store::AnnotationStore;

// Prints each failure as FILE: REASON (sample S) on stderr and returns them as JSON
// [{sample, file, reason}] (import's and import-object's reports).
template <typename Failures>
nlohmann::json ReportFailures(const Failures& failed) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& f : failed) {
    std::cerr << f.file << ": " << f.reason << " (sample " << f.sample << ")\n";
    out.push_back({{"sample", f.sample}, {"file", f.file}, {"reason", f.reason}});
  }
  return out;
}

// Runs `hoi-coarse STORE --stale SAMPLE...` and returns its exit code. The binary: next to this
// one (an installation), else ../hoi-coarse/hoi-coarse (the build tree), else on PATH.
int RunCoarse(const std::string& store_path, const std::vector<std::string>& samples) {
  std::error_code ec;
  const fs::path here = fs::read_symlink("/proc/self/exe", ec).parent_path();
  fs::path coarse = "hoi-coarse";
  for (const fs::path& candidate : {here / "hoi-coarse", here.parent_path() / "hoi-coarse" / "hoi-coarse"}) {
    if (!ec && fs::is_regular_file(candidate)) {
      coarse = candidate;
      break;
    }
  }
  std::vector<std::string> args = {coarse.string(), store_path, "--stale"};
  args.insert(args.end(), samples.begin(), samples.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  const pid_t pid = fork();
  HOI_CHECK(pid >= 0, "--coarse: cannot start {}", coarse.string());
  if (pid == 0) {
    dup2(STDERR_FILENO, STDOUT_FILENO);  // keep our stdout one JSON document
    execvp(argv[0], argv.data());
    std::perror(("hoi-store: cannot run " + args[0]).c_str());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

struct InitArgs {
  std::string store_path;
  std::string dataset_root;
};

int RunInit(const InitArgs& a, const GlobalOptions& g) {
  hoi::store::OpenOptions open = g.Open();
  open.create = true;
  bool existed = fs::exists(a.store_path);
  if (hoi::store::IsPostgresLocation(a.store_path)) {
    try {  // a database that already holds a store (of any schema version)
      AnnotationStore::Open(a.store_path, {.busy_timeout_ms = g.busy_timeout_ms});
      existed = true;
    } catch (const hoi::Error&) {
      existed = false;
    }
  }
  auto store = AnnotationStore::Open(a.store_path, open);
  if (!a.dataset_root.empty()) {
    HOI_CHECK(fs::is_directory(a.dataset_root), "--dataset-root {}: not a folder", a.dataset_root);
    store.SetDatasetRoot(a.dataset_root, "hoi-store init");
  }
  fmt::print("{}\n", nlohmann::json{{"store", store.path().string()},
                                    {"created", !existed},
                                    {"schema_version", store.schema_version()},
                                    {"dataset_root", store.dataset_root()}}
                         .dump(2));
  return kExitOk;
}

struct ImportArgs {
  std::string store_path;
  std::string dataset_dir;
  std::string default_category = "unknown";
  std::string actor = "import";
  bool progress = false;
  bool rehash = false;
  double max_file_mb = hoi::store::kDefaultMaxFileBytes / 1e6;
  std::int64_t max_image_pixels = hoi::image::kMaxImagePixels;
};

int RunImport(const ImportArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.Open());
  hoi::store::ImportOptions options;
  options.default_category = a.default_category;
  options.actor = a.actor;
  options.max_file_bytes = static_cast<std::uint64_t>(a.max_file_mb * 1e6);
  options.max_image_pixels = a.max_image_pixels;
  options.rehash = a.rehash;
  const auto report = hoi::store::ImportDataset(
      store, a.dataset_dir, options, a.progress ? hoi::StderrProgress("import", true) : hoi::ProgressCallback{});
  const nlohmann::json failed = ReportFailures(report.failed);
  fmt::print("{}\n", nlohmann::json{{"imported", report.imported},
                                    {"skipped", report.skipped},
                                    {"skipped_by_stat", report.skipped_by_stat},
                                    {"failed", failed},
                                    {"imported_samples", report.imported_names}}
                         .dump(2));
  return report.failed.empty() ? kExitOk : kExitPartial;
}

struct ExportArgs {
  std::string store_path;
  std::string out_dir;
  bool force = false;
  FilterFlags filter;
};

int RunExport(const ExportArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.Open());
  const auto report = hoi::store::ExportDataset(store, a.out_dir, a.filter.Filter(), {}, {.force = a.force});
  fmt::print("{}\n", nlohmann::json{{"exported", report.exported}, {"manifest", report.manifest.string()}}.dump(2));
  return kExitOk;
}

struct ExportReconArgs {
  std::string store_path;
  std::string out_dir;
  std::vector<std::string> recon_samples;
};

int RunExportRecon(const ExportReconArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.Open());
  const auto report = hoi::store::ExportForReconstruction(store, a.out_dir, a.recon_samples);
  fmt::print("{}\n", nlohmann::json{{"exported", report.samples.size()},
                                    {"samples", report.samples},
                                    {"manifest", report.manifest.string()}}
                         .dump(2));
  return kExitOk;
}

struct ImportObjectArgs {
  std::string store_path;
  std::string dataset_dir;
  std::string object_actor = "import-object";
  std::vector<std::string> recon_samples;
  bool run_coarse = false;
};

int RunImportObject(const ImportObjectArgs& a, const GlobalOptions& g) {
  hoi::store::ObjectImportReport report;
  {
    auto store = AnnotationStore::Open(a.store_path, g.Open());
    hoi::store::ObjectImportOptions options;
    options.actor = a.object_actor;
    options.samples = a.recon_samples;
    report = hoi::store::ImportObjectMeshes(store, a.dataset_dir, options);
  }
  nlohmann::json imported = nlohmann::json::array();
  std::vector<std::string> names;
  for (const auto& r : report.imported) {
    names.push_back(r.sample);
    imported.push_back({{"sample", r.sample},
                        {"version", r.version},
                        {"file", r.file},
                        {"placed_on", {{"version", r.previous_version}, {"stage", r.previous_stage}}},
                        {"registration_rms_m", r.registration_rms_m},
                        {"input_pose", hoi::store::Sim3ToJson(r.input_pose)}});
  }
  const nlohmann::json failed = ReportFailures(report.failed);
  int coarse_rc = -1;
  if (a.run_coarse && !names.empty()) coarse_rc = RunCoarse(a.store_path, names);
  nlohmann::json out{{"imported", imported}, {"skipped", report.skipped}, {"failed", failed}};
  if (a.run_coarse) out["coarse_exit_code"] = coarse_rc < 0 ? nlohmann::json(nullptr) : nlohmann::json(coarse_rc);
  fmt::print("{}\n", out.dump(2));
  if (coarse_rc > 0) return kExitPartial;
  return report.failed.empty() ? kExitOk : kExitPartial;
}

struct ImportPredictionsArgs {
  std::string store_path;
  std::string dataset_dir;
  std::string pred_stage;
  std::string pred_frame = "body";
  double pred_max_rms_mm = 1.0;
};

int RunImportPredictions(const ImportPredictionsArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.Open());
  hoi::store::PredictionOptions options;
  options.mesh_frame = hoi::store::ParsePredictionFrame(a.pred_frame, "--frame");
  options.max_registration_rms_m = a.pred_max_rms_mm / 1000;
  const auto predictions = hoi::store::ReadPredictions(store, a.dataset_dir, options);
  const std::string run = store.BeginRun(
      "hoi-store",
      {{"command", "import-predictions"}, {"path", a.dataset_dir}, {"stage", a.pred_stage}, {"frame", a.pred_frame}},
      hoi::Version());
  hoi::store::PredictionImport kept;
  try {
    kept = hoi::store::ImportPredictions(store, predictions, a.pred_stage, hoi::store::Author::Run(run));
  } catch (...) {
    store.FinishRun(run, "failed");
    throw;
  }
  std::vector<hoi::store::PredictionProblem> problems = predictions.problems;
  problems.insert(problems.end(), kept.refused.begin(), kept.refused.end());
  nlohmann::json refused = nlohmann::json::array();
  for (const auto& p : problems) {
    std::cerr << p.source << ": " << p.message << (p.sample.empty() ? "" : " (sample " + p.sample + ")") << "\n";
    refused.push_back({{"sample", p.sample}, {"source", p.source}, {"reason", p.message}});
  }
  store.FinishRun(run, problems.empty() ? "ok" : "ok_with_errors");
  fmt::print("{}\n", nlohmann::json{{"stage", a.pred_stage},
                                    {"poses", kept.poses},
                                    {"humans", kept.humans},
                                    {"contact_parts", kept.contact_parts},
                                    {"contact_vertices", kept.contact_vertices},
                                    {"entries", predictions.entries.size() - kept.refused.size()},
                                    {"refused", refused},
                                    {"run", run}}
                         .dump(2));
  return problems.empty() ? kExitOk : kExitPartial;
}

}  // namespace

Subcommand AddInit(CLI::App& app) {
  auto a = std::make_shared<InitArgs>();
  auto* cmd = app.add_subcommand("init", "Create a store (no-op when it exists and is valid; migrates an old one)");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("--dataset-root", a->dataset_root,
                  "Folder that asset paths are relative to (else set on first import)");
  return Bind(cmd, a, RunInit);
}

Subcommand AddImport(CLI::App& app) {
  auto a = std::make_shared<ImportArgs>();
  auto* cmd = app.add_subcommand(
      "import",
      "Import sample folders (<category>/<sample>/..., <sample>/..., or DATASET_DIR itself a sample). The store "
      "keeps a copy of every file of a sample (content-addressed, SHA-256; the tools never read DATASET_DIR "
      "afterwards). Each sample imports whole or not at all; failures are listed as FILE: REASON on stderr (exit code "
      "3); re-import skips "
      "samples already present with the same files (recognised by each file's path, size and modification time "
      "recorded at import, without reading them; --rehash reads and compares everything). Prints a JSON report "
      "on stdout.");
  cmd->add_option("STORE", a->store_path, "Store: a .hoidb file or a postgresql:// URL; must exist (hoi-store init)")
      ->required();
  cmd->add_option("DATASET_DIR", a->dataset_dir, "Dataset folder")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--default-category", a->default_category, "Category of samples outside a category folder")
      ->capture_default_str();
  cmd->add_option("--actor", a->actor, "Name recorded as author of imported poses and in the audit log")
      ->capture_default_str();
  cmd->add_flag("--progress", a->progress, "Print progress on stderr");
  cmd->add_flag("--rehash", a->rehash,
                "Read and hash every file of samples already in the store (default: a sample whose files have "
                "the relative path, size and modification time recorded at its import is skipped without "
                "reading them)");
  cmd->add_option("--max-file-mb", a->max_file_mb,
                  "Refuse (per sample) any file of a sample larger than this many MB (10^6 bytes)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-image-pixels", a->max_image_pixels,
                  "Refuse (per sample, before decoding) an image whose header declares more pixels than this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->footer(fmt::format(
      "Refused per sample, with the file and the reason (the rest of the batch goes on): symbolic links leading "
      "outside DATASET_DIR; category or sample folder names that are not UTF-8 or hold control characters "
      "(reported with the bytes as \\xNN); manifest.json paths (canonical_mesh, mesh_versions[].file, "
      "masks[].file) that are absolute, contain '..' or leave DATASET_DIR; files over --max-file-mb; images over "
      "--max-image-pixels; JSON nested deeper than {} levels. Limits: docs/limits.md.",
      hoi::kMaxJsonDepth));
  return Bind(cmd, a, RunImport);
}

Subcommand AddExport(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand(
      "export",
      "Write the samples back in the dataset layout (meshes posed per stage: object_canonical.obj, "
      "obj_pcd_h_align.obj = latest coarse, object_mesh.obj = latest ground_truth else fine) plus manifest.json "
      "with decisions, contacts, triplets, mask versions and every pose (R, t, s).");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("OUT_DIR", a->out_dir,
                  "Output folder: new or empty (or a previous export with --force); never inside the store's "
                  "dataset folder. Written beside it and renamed into place: complete or not at all")
      ->required();
  cmd->add_flag("--force", a->force,
                "Replace a previous export in OUT_DIR: only the files its manifest.json lists; other files are kept");
  a->filter.Add(cmd);
  return Bind(cmd, a, RunExport);
}

Subcommand AddExportRecon(CLI::App& app) {
  auto a = std::make_shared<ExportReconArgs>();
  auto* cmd = app.add_subcommand(
      "export-recon",
      "Write what an inpainting + image-to-3D tool needs for every sample whose latest object decision is "
      "needs_reconstruction (or --samples): photo, object mask on its whole canvas (with offset) and cropped, an "
      "RGBA cut-out (alpha 128 magenta = mask beyond the photo's border), the box, the template, category and "
      "triplets, and recon_manifest.json naming where each new mesh is expected "
      "(<category>/<sample_id>/object_mesh.obj). OUT_DIR must not exist or be empty; it appears complete or not "
      "at all.");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("OUT_DIR", a->out_dir, "Output folder (must not exist, or be empty)")->required();
  cmd->add_option("--samples", a->recon_samples, "Only these samples <category>/<sample_id>");
  return Bind(cmd, a, RunExportRecon);
}

Subcommand AddImportObject(CLI::App& app) {
  auto a = std::make_shared<ImportObjectArgs>();
  auto* cmd = app.add_subcommand(
      "import-object",
      "Take new object meshes back (DIR/<category>/<sample_id>/object_mesh.obj or .ply, any orientation and "
      "scale; the samples of DIR/recon_manifest.json, else every such folder): each becomes the sample's next "
      "object mesh version, placed where the previous version's coarse pose had the object (stage input), and "
      "the sample's object decision is revoked with the reason 'new reconstruction'. Bad meshes (empty, "
      "non-finite, over the size limits) are refused per sample (FILE: REASON on stderr, exit code 3); a mesh "
      "equal to the latest version is skipped. Prints a JSON report on stdout.");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("DIR", a->dataset_dir, "Folder of new meshes (an export-recon folder)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--actor", a->object_actor, "Annotator name recorded for the new versions")->capture_default_str();
  cmd->add_option("--samples", a->recon_samples, "Only these samples <category>/<sample_id>");
  cmd->add_flag("--coarse", a->run_coarse,
                "Then run `hoi-coarse STORE --stale` on the imported samples (places the new versions)");
  return Bind(cmd, a, RunImportObject);
}

Subcommand AddImportPredictions(CLI::App& app) {
  auto a = std::make_shared<ImportPredictionsArgs>();
  auto* cmd = app.add_subcommand(
      "import-predictions",
      "Keep another method's predictions as a stage: a .json or .jsonl file (schemas/predictions.schema.json) of "
      "poses (R, t, s or a 4×4 T, frame stated in the file), 34-part contact sets, per-vertex contact labels and "
      "SMPL-X humans, or a folder <category>/<sample>/object_mesh.obj|.ply of posed meshes (pose recovered by "
      "registration against the store's object mesh). Poses go to the stage's poses; humans (the SMPL-X parameters "
      "as given, with the file's frame), contact parts and labels to its stage predictions, so `hoi-eval STORE "
      "--methods STAGE` scores them as `hoi-eval --predictions PATH` does. Recorded as one run of hoi-store (a "
      "method's output, never an annotation), all or nothing. Refused entries (also per-vertex labels whose count "
      "is not the human mesh's vertex count) are listed as SOURCE: REASON on stderr, nothing of them kept (exit "
      "code 3). Prints a JSON report: poses, humans, contact_parts, contact_vertices kept.");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("PATH", a->dataset_dir, "Predictions file or posed-mesh folder")->required();
  cmd->add_option("--stage", a->pred_stage, "Stage name for the poses, e.g. phosa")->required();
  cmd->add_option("--frame", a->pred_frame, "Frame of a posed-mesh folder: body or camera")->capture_default_str();
  cmd->add_option("--max-registration-rms-mm", a->pred_max_rms_mm,
                  "Refuse a posed mesh whose registration residual exceeds this")
      ->capture_default_str();
  return Bind(cmd, a, RunImportPredictions);
}

}  // namespace hoi::store_cli
