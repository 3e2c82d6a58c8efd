// hoi-store: create, fill, inspect and export a hoikit annotation store (.hoidb).
// Exit codes: 0 ok, 1 error, 2 usage error, 3 import / import-object finished but some samples failed,
// 4 verify found problems.

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/log.h"
#include "hoi/core/progress.h"
#include "hoi/core/version.h"
#include "hoi/store/agreement.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/predictions.h"
#include "hoi/store/reconstruction_io.h"
#include "hoi/store/runs.h"
#include "hoi/store/stats.h"
#include "hoi/store/store_copy.h"
#include "hoi/store/team.h"

namespace {

namespace fs = std::filesystem;
using hoi::store::AnnotationStore;

constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitUsage = 2;
constexpr int kExitPartial = 3;
constexpr int kExitVerifyFailed = 4;
constexpr int kExitMergeConflicts = 5;

struct FilterFlags {
  std::string category, stage, no_stage, decision, target, prefix;
  bool undecided = false;
  int limit = -1;

  void Add(CLI::App* cmd) {
    cmd->add_option("--category", category, "Only samples of this category");
    cmd->add_option("--stage", stage,
                    "Only samples with a pose of this stage (coarse, blender, fine, optimized, "
                    "ground_truth, ...)");
    cmd->add_option("--no-stage", no_stage, "Only samples without a pose of this stage");
    cmd->add_option("--decision", decision, "Only samples whose latest decision is this")
        ->check(CLI::IsMember({"pass", "delete", "needs_reconstruction"}));
    cmd->add_option("--target", target, "Decision target for --decision/--undecided (default: either/both)")
        ->check(CLI::IsMember({"human", "object"}));
    cmd->add_flag("--undecided", undecided, "Only samples without a decision (for --target, or for both targets)");
    cmd->add_option("--prefix", prefix, "Only samples whose name starts with this");
    cmd->add_option("--limit", limit, "At most this many samples (-1: all)");
  }
  hoi::store::SampleFilter Filter() const {
    hoi::store::SampleFilter f;
    if (!category.empty()) f.category = category;
    if (!stage.empty()) f.stage_present = stage;
    if (!no_stage.empty()) f.stage_absent = no_stage;
    if (!decision.empty()) f.decision = hoi::store::ParseDecision(decision);
    if (!target.empty()) f.decision_target = hoi::store::ParseDecisionTarget(target);
    f.undecided = undecided;
    f.name_prefix = prefix;
    f.limit = limit;
    return f;
  }
};

void PrintStatusText(const hoi::store::StoreStatus& st, const AnnotationStore& store) {
  fmt::print("hoi-store    {}\n", hoi::Version());
  fmt::print("store        {}\n", store.path().string());
  fmt::print("dataset root {}\n", store.dataset_root().empty() ? "(unset)" : store.dataset_root());
  fmt::print("schema       {}\n", store.schema_version());
  fmt::print("samples      {}\n", st.samples);
  for (const auto& [c, n] : st.samples_per_category) fmt::print("  category {:<20} {}\n", c, n);
  fmt::print("poses per stage (samples / poses)\n");
  for (const auto& [stage, n] : st.samples_per_stage) {
    fmt::print("  {:<20} {} / {}\n", stage, n, st.poses_per_stage.at(stage));
  }
  fmt::print("latest decisions (samples)\n");
  for (const auto& [d, n] : st.decisions) fmt::print("  {:<28} {}\n", d, n);
  fmt::print("samples with contacts {}\nsamples flagged cannot-annotate {}\nactive leases {}\nannotators {}\n",
             st.samples_with_contacts, st.samples_cannot_annotate, st.active_leases, st.annotators);
  fmt::print("runs {} (per tool and hoikit version: runs, latest start)\n", st.runs);
  for (const auto& r : hoi::store::InterruptedRuns(store))
    fmt::print("  interrupted: {} {} (process {} on {} is gone)\n", r.tool, r.id, r.owner_pid, r.owner_host);
  for (const auto& r : st.runs_per_version) {
    fmt::print("  {:<14} {:<28} {} {}\n", r.tool, r.version, r.runs, r.last_started_at);
  }
  fmt::print("review states (samples: unfinished / pending / approved / rejected)\n");
  for (const char* task : {hoi::store::kTaskFilter, hoi::store::kTaskAlign}) {
    const auto c = hoi::store::ReviewCounts(store, task);
    fmt::print("  {:<8} {} / {} / {} / {}\n", task, c.at("unfinished"), c.at("pending"), c.at("approved"),
               c.at("rejected"));
  }
}

// Writes DIR/<name>.json and DIR/<name>.md (each atomically), creating DIR; throws naming DIR
// when it cannot be made.
void WriteReport(const fs::path& dir, const std::string& name, const nlohmann::json& json,
                 const std::string& markdown) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  HOI_CHECK(fs::is_directory(dir), "--out {}: cannot create the folder ({})", dir.string(),
            ec ? ec.message() : "a file of that name exists");
  hoi::WriteFileAtomic(dir / (name + ".json"), json.dump(2) + "\n");
  hoi::WriteFileAtomic(dir / (name + ".md"), markdown);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hoi-store: the hoikit annotation store — an SQLite file (.hoidb) or a PostgreSQL database "
      "(postgresql://user@host:port/dbname, or postgresql:///dbname?host=/socket/dir; the database must "
      "exist: createdb): create it, import and export dataset folders (Open3DHOI layout), list and "
      "inspect samples, copy a store between backends.\n"
      "Exit codes: 0 ok, 1 error, 2 usage error, 3 import or import-object done but some samples failed "
      "(import-object --coarse: or hoi-coarse failed for some), 4 verify found problems, 5 merge done but some "
      "rows conflicted (listed on stderr and in the report).\n"
      "list, status, show and verify open the store read-only: they never create or migrate it, and refuse "
      "a file that is not a hoikit store."};
  app.require_subcommand(1);
  app.set_version_flag("--version", hoi::VersionText("hoi-store"));
  std::string log_level = "warn";
  int busy_timeout_ms = 5000;
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();
  app.add_option("--busy-timeout-ms", busy_timeout_ms,
                 "How long a write waits for another writer before failing with 'database is locked' (SQLite) "
                 "or 'lock timeout' (PostgreSQL; a URL's busy_timeout_ms overrides it, and its "
                 "statement_timeout_ms, reply_timeout_ms, connect_timeout bound the waits for the server: "
                 "schemas/README.md)")
      ->capture_default_str();

  std::string store_path, dataset_dir, out_dir, sample, default_category = "unknown", actor = "import", dataset_root;
  bool json_output = false, progress = false, list_runs = false;
  FilterFlags filter;

  auto* init = app.add_subcommand("init", "Create a store (no-op when it exists and is valid; migrates an old one)");
  init->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  init->add_option("--dataset-root", dataset_root,
                   "Folder that asset paths are relative to (else set on first import)");

  auto* import = app.add_subcommand(
      "import",
      "Import sample folders (<category>/<sample>/..., <sample>/..., or DATASET_DIR itself a sample). The store "
      "keeps a copy of every file of a sample (content-addressed, SHA-256; the tools never read DATASET_DIR "
      "afterwards). Each sample imports whole or not at all; failures are listed as FILE: REASON on stderr (exit code "
      "3); re-import skips "
      "samples already present with the same files (recognised by each file's path, size and modification time "
      "recorded at import, without reading them; --rehash reads and compares everything). Prints a JSON report "
      "on stdout.");
  import->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL; must exist (hoi-store init)")
      ->required();
  import->add_option("DATASET_DIR", dataset_dir, "Dataset folder")->required()->check(CLI::ExistingDirectory);
  import->add_option("--default-category", default_category, "Category of samples outside a category folder")
      ->capture_default_str();
  import->add_option("--actor", actor, "Name recorded as author of imported poses and in the audit log")
      ->capture_default_str();
  import->add_flag("--progress", progress, "Print progress on stderr");
  bool rehash = false;
  import->add_flag("--rehash", rehash,
                   "Read and hash every file of samples already in the store (default: a sample whose files have "
                   "the relative path, size and modification time recorded at its import is skipped without "
                   "reading them)");
  double max_file_mb = hoi::store::kDefaultMaxFileBytes / 1e6;
  std::int64_t max_image_pixels = hoi::image::kMaxImagePixels;
  import
      ->add_option("--max-file-mb", max_file_mb,
                   "Refuse (per sample) any file of a sample larger than this many MB (10^6 bytes)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  import
      ->add_option("--max-image-pixels", max_image_pixels,
                   "Refuse (per sample, before decoding) an image whose header declares more pixels than this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  import->footer(fmt::format(
      "Refused per sample, with the file and the reason (the rest of the batch goes on): symbolic links leading "
      "outside DATASET_DIR; category or sample folder names that are not UTF-8 or hold control characters "
      "(reported with the bytes as \\xNN); manifest.json paths (canonical_mesh, mesh_versions[].file, "
      "masks[].file) that are absolute, contain '..' or leave DATASET_DIR; files over --max-file-mb; images over "
      "--max-image-pixels; JSON nested deeper than {} levels. Limits: docs/limits.md.",
      hoi::kMaxJsonDepth));

  auto* exp = app.add_subcommand(
      "export",
      "Write the samples back in the dataset layout (meshes posed per stage: object_canonical.obj, "
      "obj_pcd_h_align.obj = latest coarse, object_mesh.obj = latest ground_truth else fine) plus manifest.json "
      "with decisions, contacts, triplets, mask versions and every pose (R, t, s).");
  exp->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  exp->add_option("OUT_DIR", out_dir,
                  "Output folder: new or empty (or a previous export with --force); never inside the store's "
                  "dataset folder. Written beside it and renamed into place: complete or not at all")
      ->required();
  bool force = false;
  exp->add_flag("--force", force,
                "Replace a previous export in OUT_DIR: only the files its manifest.json lists; other files are kept");
  filter.Add(exp);

  std::vector<std::string> recon_samples;
  auto* export_recon = app.add_subcommand(
      "export-recon",
      "Write what an inpainting + image-to-3D tool needs for every sample whose latest object decision is "
      "needs_reconstruction (or --samples): photo, object mask on its whole canvas (with offset) and cropped, an "
      "RGBA cut-out (alpha 128 magenta = mask beyond the photo's border), the box, the template, category and "
      "triplets, and recon_manifest.json naming where each new mesh is expected "
      "(<category>/<sample_id>/object_mesh.obj). OUT_DIR must not exist or be empty; it appears complete or not "
      "at all.");
  export_recon->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  export_recon->add_option("OUT_DIR", out_dir, "Output folder (must not exist, or be empty)")->required();
  export_recon->add_option("--samples", recon_samples, "Only these samples <category>/<sample_id>");

  bool run_coarse = false;
  std::string object_actor = "import-object";
  auto* import_object = app.add_subcommand(
      "import-object",
      "Take new object meshes back (DIR/<category>/<sample_id>/object_mesh.obj or .ply, any orientation and "
      "scale; the samples of DIR/recon_manifest.json, else every such folder): each becomes the sample's next "
      "object mesh version, placed where the previous version's coarse pose had the object (stage input), and "
      "the sample's object decision is revoked with the reason 'new reconstruction'. Bad meshes (empty, "
      "non-finite, over the size limits) are refused per sample (FILE: REASON on stderr, exit code 3); a mesh "
      "equal to the latest version is skipped. Prints a JSON report on stdout.");
  import_object->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  import_object->add_option("DIR", dataset_dir, "Folder of new meshes (an export-recon folder)")
      ->required()
      ->check(CLI::ExistingDirectory);
  import_object->add_option("--actor", object_actor, "Annotator name recorded for the new versions")
      ->capture_default_str();
  import_object->add_option("--samples", recon_samples, "Only these samples <category>/<sample_id>");
  import_object->add_flag("--coarse", run_coarse,
                          "Then run `hoi-coarse STORE --stale` on the imported samples (places the new versions)");

  std::string pred_stage, pred_frame = "body";
  double pred_max_rms_mm = 1.0;
  auto* import_predictions = app.add_subcommand(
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
  import_predictions->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  import_predictions->add_option("PATH", dataset_dir, "Predictions file or posed-mesh folder")->required();
  import_predictions->add_option("--stage", pred_stage, "Stage name for the poses, e.g. phosa")->required();
  import_predictions->add_option("--frame", pred_frame, "Frame of a posed-mesh folder: body or camera")
      ->capture_default_str();
  import_predictions
      ->add_option("--max-registration-rms-mm", pred_max_rms_mm,
                   "Refuse a posed mesh whose registration residual exceeds this")
      ->capture_default_str();

  auto* list = app.add_subcommand("list", "List sample names (one per line, sorted), optionally filtered");
  list->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  list->add_flag("--json", json_output, "Print a JSON array of {name, category, sample_id}");
  list->add_flag(
      "--runs", list_runs,
      "List the runs instead (oldest first: id, tool, status, hoikit version, start, end, owner process); "
      "status 'interrupted' for a run still marked running whose process on this host is gone; with "
      "--json an array of {id, tool, version, status, started_at, finished_at, owner_host, owner_pid, config}");
  filter.Add(list);

  auto* status = app.add_subcommand(
      "status",
      "Counts of samples per category, per pose stage and per latest decision; runs per tool and hoikit version; "
      "samples per review state (unfinished, pending, approved, rejected) of the filter and align tasks");
  status->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  status->add_flag("--json", json_output, "Print JSON instead of text");

  auto* verify = app.add_subcommand(
      "verify",
      "Check the store without reading the dataset folder: SQLite integrity and foreign keys, every kept file's "
      "blob (present, decompresses, SHA-256 matches), files a schema-4 migration could not pull in, and that every "
      "asset a sample names is kept. Problems are listed as FILE: REASON (sample S) on stderr and as JSON on "
      "stdout; exit code 4 when there is any.");
  verify->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();

  auto* show = app.add_subcommand("show", "Everything about one sample as JSON (poses per stage as R, t, s)");
  show->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  show->add_option("SAMPLE", sample, "Sample name <category>/<sample_id>")->required();

  std::string copy_to;
  auto* copy = app.add_subcommand(
      "copy",
      "Copy the whole store SRC into DST, any backend to any (e.g. a .hoidb file onto a PostgreSQL server, or "
      "back into a file): every row as it is — ids, authors, times, revocations, runs, metrics, kept files, the "
      "audit log — so both dump the same content. DST is created when absent and must hold no records; SRC is "
      "read from one snapshot (it may be in use). Prints rows per table as JSON.");
  copy->add_option("SRC", store_path, "Source store: a .hoidb file or a postgresql:// URL")->required();
  copy->add_option("DST", copy_to, "Destination store: a new .hoidb file or an empty PostgreSQL database")->required();

  std::vector<std::string> merge_sources;
  auto* merge = app.add_subcommand(
      "merge",
      "Merge the records of the stores SRC... into DST, one transaction per source (e.g. per-shard SQLite "
      "stores of a cluster job array, each a copy of DST when the job began). Rows are matched by what they are, "
      "not by id: samples and annotators by name, runs by id, kept files by path, mask and mesh versions by "
      "sample and number, metric values by run, sample, method and metric, the append-only records (poses, "
      "decisions, flags, contacts, audit log) by all their values; new ones are added, an undo made in a source "
      "is applied. A row whose key DST holds with other values is a conflict: listed, DST keeps its own (an "
      "annotator first seen in both is one person: the earlier time is kept). A review names the records it "
      "reviewed by DST's ids; a review of a record that conflicted is a conflict too. "
      "Merging a source again adds nothing. New records keep their times and authors and are appended in the "
      "source's order, the sources in the order given: the latest record of a kind (a sample's pose of a stage, "
      "a decision) is the one merged last. Not merged: meta and the derived queue figures. Prints a JSON "
      "report per source.");
  merge->add_option("DST", store_path, "Destination store: a .hoidb file or a postgresql:// URL (must exist)")
      ->required();
  merge->add_option("SRC", merge_sources, "Stores to merge in (.hoidb files or URLs)")->required();
  std::string assign_annotators;
  double assign_overlap = 0;
  std::uint64_t assign_seed = 1;
  auto* assign = app.add_subcommand(
      "assign",
      "Assign the samples that have no assignment yet to annotators: shuffled with --seed, round-robin; the first "
      "--overlap fraction also goes to the next annotator (doubly annotated, for `agreement`). An annotator's "
      "hoi-filter and hoi-align queues then list only their samples. Prints the split as JSON.");
  assign->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  assign->add_option("--annotators", assign_annotators, "Comma-separated annotator names, e.g. a,b,c")->required();
  assign->add_option("--overlap", assign_overlap, "Fraction of the samples given to two annotators, [0, 1]")
      ->capture_default_str();
  assign->add_option("--seed", assign_seed, "Shuffle seed")->capture_default_str();

  std::string report_dir;
  auto* agreement = app.add_subcommand(
      "agreement",
      "Inter-annotator agreement on the doubly annotated samples (each annotator's own latest record): decisions "
      "(Cohen's kappa per pair, Fleiss' kappa), contact parts (Fleiss' kappa per part, Jaccard and F1 per pair), "
      "fine poses (translation cm, rotation degrees, scale ratio, object IoU difference). Prints the JSON; with "
      "--out also writes DIR/agreement.json and DIR/agreement.md. Read-only.");
  agreement->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  agreement->add_option("--out", report_dir, "Folder for agreement.json and agreement.md (created when absent)");

  double idle_gap_s = hoi::store::StatsOptions{}.idle_gap_s;
  auto* stats = app.add_subcommand(
      "stats",
      "Annotation statistics: per annotator and per day samples done, active time per sample from the audit log "
      "(gaps between an annotator's actions above --idle-gap-s are idle and not counted), rejection rate in review; "
      "samples per category filtered, aligned and approved. Prints the JSON; with --out also writes DIR/stats.json, "
      "DIR/stats.md and DIR/stats.html (self-contained, SVG plots: progress over time, time per sample, "
      "categories). Read-only.");
  stats->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
  stats->add_option("--out", report_dir, "Folder for stats.json, stats.md and stats.html (created when absent)");
  stats->add_option("--idle-gap-s", idle_gap_s, "Longest gap (seconds) between two actions still counted as work")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  try {
    hoi::InitLogging(log_level);
    hoi::store::OpenOptions open;
    open.busy_timeout_ms = busy_timeout_ms;
    if (*init) {
      open.create = true;
      bool existed = fs::exists(store_path);
      if (hoi::store::IsPostgresLocation(store_path)) {
        try {  // a database that already holds a store (of any schema version)
          AnnotationStore::Open(store_path, {.busy_timeout_ms = busy_timeout_ms});
          existed = true;
        } catch (const hoi::Error&) {
          existed = false;
        }
      }
      auto store = AnnotationStore::Open(store_path, open);
      if (!dataset_root.empty()) {
        HOI_CHECK(fs::is_directory(dataset_root), "--dataset-root {}: not a folder", dataset_root);
        store.SetDatasetRoot(dataset_root, "hoi-store init");
      }
      fmt::print("{}\n", nlohmann::json{{"store", store.path().string()},
                                        {"created", !existed},
                                        {"schema_version", store.schema_version()},
                                        {"dataset_root", store.dataset_root()}}
                             .dump(2));
      return kExitOk;
    }
    if (*import) {
      auto store = AnnotationStore::Open(store_path, open);
      hoi::store::ImportOptions options;
      options.default_category = default_category;
      options.actor = actor;
      options.max_file_bytes = static_cast<std::uint64_t>(max_file_mb * 1e6);
      options.max_image_pixels = max_image_pixels;
      options.rehash = rehash;
      const auto report = hoi::store::ImportDataset(
          store, dataset_dir, options, progress ? hoi::StderrProgress("import", true) : hoi::ProgressCallback{});
      nlohmann::json failed = nlohmann::json::array();
      for (const auto& f : report.failed) {
        std::cerr << f.file << ": " << f.reason << " (sample " << f.sample << ")\n";
        failed.push_back({{"sample", f.sample}, {"file", f.file}, {"reason", f.reason}});
      }
      fmt::print("{}\n", nlohmann::json{{"imported", report.imported},
                                        {"skipped", report.skipped},
                                        {"skipped_by_stat", report.skipped_by_stat},
                                        {"failed", failed},
                                        {"imported_samples", report.imported_names}}
                             .dump(2));
      return report.failed.empty() ? kExitOk : kExitPartial;
    }
    if (*exp) {
      auto store = AnnotationStore::Open(store_path, open);
      const auto report = hoi::store::ExportDataset(store, out_dir, filter.Filter(), {}, {.force = force});
      fmt::print("{}\n", nlohmann::json{{"exported", report.exported}, {"manifest", report.manifest.string()}}.dump(2));
      return kExitOk;
    }
    if (*export_recon) {
      auto store = AnnotationStore::Open(store_path, open);
      const auto report = hoi::store::ExportForReconstruction(store, out_dir, recon_samples);
      fmt::print("{}\n", nlohmann::json{{"exported", report.samples.size()},
                                        {"samples", report.samples},
                                        {"manifest", report.manifest.string()}}
                             .dump(2));
      return kExitOk;
    }
    if (*import_object) {
      hoi::store::ObjectImportReport report;
      {
        auto store = AnnotationStore::Open(store_path, open);
        hoi::store::ObjectImportOptions options;
        options.actor = object_actor;
        options.samples = recon_samples;
        report = hoi::store::ImportObjectMeshes(store, dataset_dir, options);
      }
      nlohmann::json imported = nlohmann::json::array(), failed = nlohmann::json::array();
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
      for (const auto& f : report.failed) {
        std::cerr << f.file << ": " << f.reason << " (sample " << f.sample << ")\n";
        failed.push_back({{"sample", f.sample}, {"file", f.file}, {"reason", f.reason}});
      }
      int coarse_rc = -1;
      if (run_coarse && !names.empty()) coarse_rc = RunCoarse(store_path, names);
      nlohmann::json out{{"imported", imported}, {"skipped", report.skipped}, {"failed", failed}};
      if (run_coarse) out["coarse_exit_code"] = coarse_rc < 0 ? nlohmann::json(nullptr) : nlohmann::json(coarse_rc);
      fmt::print("{}\n", out.dump(2));
      if (coarse_rc > 0) return kExitPartial;
      return report.failed.empty() ? kExitOk : kExitPartial;
    }
    if (*import_predictions) {
      auto store = AnnotationStore::Open(store_path, open);
      hoi::store::PredictionOptions options;
      options.mesh_frame = hoi::store::ParsePredictionFrame(pred_frame, "--frame");
      options.max_registration_rms_m = pred_max_rms_mm / 1000;
      const auto predictions = hoi::store::ReadPredictions(store, dataset_dir, options);
      const std::string run = store.BeginRun(
          "hoi-store",
          {{"command", "import-predictions"}, {"path", dataset_dir}, {"stage", pred_stage}, {"frame", pred_frame}},
          hoi::Version());
      hoi::store::PredictionImport kept;
      try {
        kept = hoi::store::ImportPredictions(store, predictions, pred_stage, hoi::store::Author::Run(run));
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
      fmt::print("{}\n", nlohmann::json{{"stage", pred_stage},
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
    if (*assign) {
      auto store = AnnotationStore::Open(store_path, open);
      hoi::store::AssignOptions options;
      for (std::string_view rest = assign_annotators; !rest.empty();) {
        const size_t comma = rest.find(',');
        options.annotators.emplace_back(rest.substr(0, comma));
        rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
      }
      options.overlap = assign_overlap;
      options.seed = assign_seed;
      const auto r = hoi::store::AssignSamples(store, options, "hoi-store assign");
      fmt::print(
          "{}\n",
          nlohmann::json{
              {"batch", r.batch}, {"samples", r.samples}, {"doubly", r.doubly}, {"per_annotator", r.per_annotator}}
              .dump(2));
      return kExitOk;
    }
    hoi::store::OpenOptions read_only = open;
    read_only.readonly = true;
    if (*agreement) {
      auto store = AnnotationStore::Open(store_path, read_only);
      const nlohmann::json report = hoi::store::ComputeAgreement(store);
      if (!report_dir.empty()) WriteReport(report_dir, "agreement", report, hoi::store::AgreementMarkdown(report));
      fmt::print("{}\n", report.dump(2));
      return kExitOk;
    }
    if (*stats) {
      auto store = AnnotationStore::Open(store_path, read_only);
      const nlohmann::json report = hoi::store::ComputeStats(store, {.idle_gap_s = idle_gap_s});
      if (!report_dir.empty()) {
        WriteReport(report_dir, "stats", report, hoi::store::StatsMarkdown(report));
        hoi::WriteFileAtomic(fs::path(report_dir) / "stats.html", hoi::store::StatsHtml(report));
      }
      fmt::print("{}\n", report.dump(2));
      return kExitOk;
    }
    if (*verify) {
      auto store = AnnotationStore::Open(store_path, read_only);
      const auto problems = hoi::store::VerifyStore(store);
      nlohmann::json out = nlohmann::json::array();
      for (const auto& p : problems) {
        std::cerr << p.file << ": " << p.reason << (p.sample.empty() ? "" : " (sample " + p.sample + ")") << "\n";
        out.push_back({{"sample", p.sample}, {"file", p.file}, {"reason", p.reason}});
      }
      fmt::print("{}\n",
                 nlohmann::json{{"store", store.path().string()}, {"ok", problems.empty()}, {"problems", out}}.dump(2));
      return problems.empty() ? kExitOk : kExitVerifyFailed;
    }
    if (*list) {
      auto store = AnnotationStore::Open(store_path, read_only);
      if (list_runs) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& r : store.Runs()) {
          if (json_output) {
            j.push_back(hoi::store::RunToJson(r));
          } else {
            fmt::print("{}\t{}\t{}\t{}\t{}\t{}\t{}@{}\n", r.id, r.tool, r.status, r.version, r.started_at,
                       r.finished_at.empty() ? "-" : r.finished_at, r.owner_pid, r.owner_host);
          }
        }
        if (json_output) fmt::print("{}\n", j.dump(2));
        return kExitOk;
      }
      const auto samples = store.ListSamples(filter.Filter());
      if (json_output) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& s : samples)
          j.push_back({{"name", s.name}, {"category", s.category}, {"sample_id", s.sample_id}});
        fmt::print("{}\n", j.dump(2));
      } else {
        for (const auto& s : samples) fmt::print("{}\n", s.name);
      }
      return kExitOk;
    }
    if (*status) {
      auto store = AnnotationStore::Open(store_path, read_only);
      const auto st = store.Status();
      if (json_output) {
        nlohmann::json j = hoi::store::StatusToJson(st);
        j["store"] = store.path().string();
        j["dataset_root"] = store.dataset_root();
        j["schema_version"] = store.schema_version();
        j["hoikit_version"] = hoi::Version();
        j["interrupted_runs"] = nlohmann::json::array();
        for (const auto& r : hoi::store::InterruptedRuns(store))
          j["interrupted_runs"].push_back(hoi::store::RunToJson(r));
        for (const char* task : {hoi::store::kTaskFilter, hoi::store::kTaskAlign})
          j["review_states"][task] = hoi::store::ReviewCounts(store, task);
        fmt::print("{}\n", j.dump(2));
      } else {
        PrintStatusText(st, store);
      }
      return kExitOk;
    }
    if (*copy) {
      auto src = AnnotationStore::Open(store_path, read_only);
      hoi::store::OpenOptions create = open;
      create.create = true;
      auto dst = AnnotationStore::Open(copy_to, create);
      const hoi::store::CopyReport r = hoi::store::CopyStore(src, dst);
      fmt::print("{}\n",
                 nlohmann::json{
                     {"from", src.path().string()}, {"to", dst.path().string()}, {"rows", r.total}, {"tables", r.rows}}
                     .dump(2));
      return kExitOk;
    }
    if (*merge) {
      auto dst = AnnotationStore::Open(store_path, open);
      nlohmann::json out = nlohmann::json::array();
      std::size_t conflicts = 0;
      for (const std::string& source : merge_sources) {
        auto src = AnnotationStore::Open(source, read_only);
        const hoi::store::MergeReport r = hoi::store::MergeStore(dst, src);
        nlohmann::json c = nlohmann::json::array();
        for (const auto& x : r.conflicts) {
          std::cerr << "hoi-store merge: conflict in " << src.path().string() << ": " << x.table << " " << x.key << ": "
                    << x.reason << "\n";
          c.push_back({{"table", x.table}, {"key", x.key}, {"reason", x.reason}});
        }
        conflicts += r.conflicts.size();
        out.push_back({{"source", src.path().string()},
                       {"added", r.added},
                       {"unchanged", r.unchanged},
                       {"revoked", r.revoked},
                       {"conflicts", c}});
      }
      fmt::print("{}\n", nlohmann::json{{"store", dst.path().string()}, {"sources", out}}.dump(2));
      return conflicts == 0 ? kExitOk : kExitMergeConflicts;
    }
    if (*show) {
      auto store = AnnotationStore::Open(store_path, read_only);
      fmt::print("{}\n", hoi::store::SampleToJson(store, sample).dump(2));
      return kExitOk;
    }
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::cerr << "hoi-store: error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitUsage;
}
