#pragma once
// hoi-store's subcommands: each one's options (a struct), what registers them on the command
// line (Add<Command>) and what runs it (Run<Command>, in the .cc of its family):
// dataset_commands.cc (init, import, export, export-recon, import-object, import-predictions),
// inspect_commands.cc (list, status, verify, show), copy_commands.cc (copy, merge) and
// team_commands.cc (assign, agreement, stats). main.cc parses and runs the chosen one.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "hoi/store/annotation_store.h"

namespace hoi::store_cli {

// Exit codes (--help lists them).
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitPartial = 3;
inline constexpr int kExitVerifyFailed = 4;
inline constexpr int kExitMergeConflicts = 5;

// The options before the subcommand.
struct GlobalOptions {
  std::string log_level = "warn";
  int busy_timeout_ms = 5000;

  // How the subcommands open a store: read-write, or read-only (list, status, show, verify, the
  // reports and a copy's source), both with --busy-timeout-ms.
  store::OpenOptions Open() const {
    store::OpenOptions open;
    open.busy_timeout_ms = busy_timeout_ms;
    return open;
  }
  store::OpenOptions ReadOnly() const {
    store::OpenOptions read_only = Open();
    read_only.readonly = true;
    return read_only;
  }
};

// A subcommand on the command line (`cli`, set when it was chosen) and what running it does:
// returns the exit code; throws on an error (main prints it, exit code 1).
struct Subcommand {
  CLI::App* cli = nullptr;
  std::function<int(const GlobalOptions&)> run;
};

// The Subcommand of `cli` that runs `run` on the options `args` it filled.
template <typename Args>
Subcommand Bind(CLI::App* cli, std::shared_ptr<Args> args, int (*run)(const Args&, const GlobalOptions&)) {
  return {cli, [args, run](const GlobalOptions& global) { return run(*args, global); }};
}

// The positional STORE argument of the subcommands that take one store.
inline void AddStoreArgument(CLI::App* cmd, std::string& store_path) {
  cmd->add_option("STORE", store_path, "Store: a .hoidb file or a postgresql:// URL")->required();
}

// The sample selection of export and list.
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
  store::SampleFilter Filter() const {
    store::SampleFilter f;
    if (!category.empty()) f.category = category;
    if (!stage.empty()) f.stage_present = stage;
    if (!no_stage.empty()) f.stage_absent = no_stage;
    if (!decision.empty()) f.decision = store::ParseDecision(decision);
    if (!target.empty()) f.decision_target = store::ParseDecisionTarget(target);
    f.undecided = undecided;
    f.name_prefix = prefix;
    f.limit = limit;
    return f;
  }
};

Subcommand AddInit(CLI::App& app);
Subcommand AddImport(CLI::App& app);
Subcommand AddExport(CLI::App& app);
Subcommand AddExportRecon(CLI::App& app);
Subcommand AddImportObject(CLI::App& app);
Subcommand AddImportPredictions(CLI::App& app);
Subcommand AddList(CLI::App& app);
Subcommand AddStatus(CLI::App& app);
Subcommand AddVerify(CLI::App& app);
Subcommand AddShow(CLI::App& app);
Subcommand AddCopy(CLI::App& app);
Subcommand AddMerge(CLI::App& app);
Subcommand AddAssign(CLI::App& app);
Subcommand AddAgreement(CLI::App& app);
Subcommand AddStats(CLI::App& app);

}  // namespace hoi::store_cli
