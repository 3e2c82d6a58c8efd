// hoi-store: a team's work: assign, agreement, stats.

#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string_view>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/store/agreement.h"
#include "hoi/store/stats.h"
#include "hoi/store/team.h"
#include "store_cli.h"

namespace hoi::store_cli {

namespace {

namespace fs = std::filesystem;
using hoi::store::AnnotationStore;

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

struct AssignArgs {
  std::string store_path;
  std::string assign_annotators;
  double assign_overlap = 0;
  std::uint64_t assign_seed = 1;
};

int RunAssign(const AssignArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.Open());
  hoi::store::AssignOptions options;
  for (std::string_view rest = a.assign_annotators; !rest.empty();) {
    const size_t comma = rest.find(',');
    options.annotators.emplace_back(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
  }
  options.overlap = a.assign_overlap;
  options.seed = a.assign_seed;
  const auto r = hoi::store::AssignSamples(store, options, "hoi-store assign");
  fmt::print("{}\n",
             nlohmann::json{
                 {"batch", r.batch}, {"samples", r.samples}, {"doubly", r.doubly}, {"per_annotator", r.per_annotator}}
                 .dump(2));
  return kExitOk;
}

struct AgreementArgs {
  std::string store_path;
  std::string report_dir;
};

int RunAgreement(const AgreementArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.ReadOnly());
  const nlohmann::json report = hoi::store::ComputeAgreement(store);
  if (!a.report_dir.empty()) WriteReport(a.report_dir, "agreement", report, hoi::store::AgreementMarkdown(report));
  fmt::print("{}\n", report.dump(2));
  return kExitOk;
}

struct StatsArgs {
  std::string store_path;
  std::string report_dir;
  double idle_gap_s = hoi::store::StatsOptions{}.idle_gap_s;
};

int RunStats(const StatsArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.ReadOnly());
  const nlohmann::json report = hoi::store::ComputeStats(store, {.idle_gap_s = a.idle_gap_s});
  if (!a.report_dir.empty()) {
    WriteReport(a.report_dir, "stats", report, hoi::store::StatsMarkdown(report));
    hoi::WriteFileAtomic(fs::path(a.report_dir) / "stats.html", hoi::store::StatsHtml(report));
  }
  fmt::print("{}\n", report.dump(2));
  return kExitOk;
}

}  // namespace

Subcommand AddAssign(CLI::App& app) {
  auto a = std::make_shared<AssignArgs>();
  auto* cmd = app.add_subcommand(
      "assign",
      "Assign the samples that have no assignment yet to annotators: shuffled with --seed, round-robin; the first "
      "--overlap fraction also goes to the next annotator (doubly annotated, for `agreement`). An annotator's "
      "hoi-filter and hoi-align queues then list only their samples. Prints the split as JSON.");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("--annotators", a->assign_annotators, "Comma-separated annotator names, e.g. a,b,c")->required();
  cmd->add_option("--overlap", a->assign_overlap, "Fraction of the samples given to two annotators, [0, 1]")
      ->capture_default_str();
  cmd->add_option("--seed", a->assign_seed, "Shuffle seed")->capture_default_str();
  return Bind(cmd, a, RunAssign);
}

Subcommand AddAgreement(CLI::App& app) {
  auto a = std::make_shared<AgreementArgs>();
  auto* cmd = app.add_subcommand(
      "agreement",
      "Inter-annotator agreement on the doubly annotated samples (each annotator's own latest record): decisions "
      "(Cohen's kappa per pair, Fleiss' kappa), contact parts (Fleiss' kappa per part, Jaccard and F1 per pair), "
      "fine poses (translation cm, rotation degrees, scale ratio, object IoU difference). Prints the JSON; with "
      "--out also writes DIR/agreement.json and DIR/agreement.md. Read-only.");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("--out", a->report_dir, "Folder for agreement.json and agreement.md (created when absent)");
  return Bind(cmd, a, RunAgreement);
}

Subcommand AddStats(CLI::App& app) {
  auto a = std::make_shared<StatsArgs>();
  auto* cmd = app.add_subcommand(
      "stats",
      "Annotation statistics: per annotator and per day samples done, active time per sample from the audit log "
      "(gaps between an annotator's actions above --idle-gap-s are idle and not counted), rejection rate in review; "
      "samples per category filtered, aligned and approved. Prints the JSON; with --out also writes DIR/stats.json, "
      "DIR/stats.md and DIR/stats.html (self-contained, SVG plots: progress over time, time per sample, "
      "categories). Read-only.");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("--out", a->report_dir, "Folder for stats.json, stats.md and stats.html (created when absent)");
  cmd->add_option("--idle-gap-s", a->idle_gap_s, "Longest gap (seconds) between two actions still counted as work")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  return Bind(cmd, a, RunStats);
}

}  // namespace hoi::store_cli
