// hoi-store: reading a store: list, status, verify, show (each opens it read-only).

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "hoi/core/version.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/runs.h"
#include "hoi/store/team.h"
#include "store_cli.h"

namespace hoi::store_cli {

namespace {

namespace fs = std::filesystem;
using hoi::store::AnnotationStore;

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

struct ListArgs {
  std::string store_path;
  bool json_output = false;
  bool list_runs = false;
  FilterFlags filter;
};

int RunList(const ListArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.ReadOnly());
  if (a.list_runs) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& r : store.Runs()) {
      if (a.json_output) {
        j.push_back(hoi::store::RunToJson(r));
      } else {
        fmt::print("{}\t{}\t{}\t{}\t{}\t{}\t{}@{}\n", r.id, r.tool, r.status, r.version, r.started_at,
                   r.finished_at.empty() ? "-" : r.finished_at, r.owner_pid, r.owner_host);
      }
    }
    if (a.json_output) fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  const auto samples = store.ListSamples(a.filter.Filter());
  if (a.json_output) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& s : samples) j.push_back({{"name", s.name}, {"category", s.category}, {"sample_id", s.sample_id}});
    fmt::print("{}\n", j.dump(2));
  } else {
    for (const auto& s : samples) fmt::print("{}\n", s.name);
  }
  return kExitOk;
}

struct StatusArgs {
  std::string store_path;
  bool json_output = false;
};

int RunStatus(const StatusArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.ReadOnly());
  const auto st = store.Status();
  if (a.json_output) {
    nlohmann::json j = hoi::store::StatusToJson(st);
    j["store"] = store.path().string();
    j["dataset_root"] = store.dataset_root();
    j["schema_version"] = store.schema_version();
    j["hoikit_version"] = hoi::Version();
    j["interrupted_runs"] = nlohmann::json::array();
    for (const auto& r : hoi::store::InterruptedRuns(store)) j["interrupted_runs"].push_back(hoi::store::RunToJson(r));
    for (const char* task : {hoi::store::kTaskFilter, hoi::store::kTaskAlign})
      j["review_states"][task] = hoi::store::ReviewCounts(store, task);
    fmt::print("{}\n", j.dump(2));
  } else {
    PrintStatusText(st, store);
  }
  return kExitOk;
}

struct VerifyArgs {
  std::string store_path;
};

int RunVerify(const VerifyArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.ReadOnly());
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

struct ShowArgs {
  std::string store_path;
  std::string sample;
};

int RunShow(const ShowArgs& a, const GlobalOptions& g) {
  auto store = AnnotationStore::Open(a.store_path, g.ReadOnly());
  fmt::print("{}\n", hoi::store::SampleToJson(store, a.sample).dump(2));
  return kExitOk;
}

}  // namespace

Subcommand AddList(CLI::App& app) {
  auto a = std::make_shared<ListArgs>();
  auto* cmd = app.add_subcommand("list", "List sample names (one per line, sorted), optionally filtered");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_flag("--json", a->json_output, "Print a JSON array of {name, category, sample_id}");
  cmd->add_flag(
      "--runs", a->list_runs,
      "List the runs instead (oldest first: id, tool, status, hoikit version, start, end, owner process); "
      "status 'interrupted' for a run still marked running whose process on this host is gone; with "
      "--json an array of {id, tool, version, status, started_at, finished_at, owner_host, owner_pid, config}");
  a->filter.Add(cmd);
  return Bind(cmd, a, RunList);
}

Subcommand AddStatus(CLI::App& app) {
  auto a = std::make_shared<StatusArgs>();
  auto* cmd = app.add_subcommand(
      "status",
      "Counts of samples per category, per pose stage and per latest decision; runs per tool and hoikit version; "
      "samples per review state (unfinished, pending, approved, rejected) of the filter and align tasks");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_flag("--json", a->json_output, "Print JSON instead of text");
  return Bind(cmd, a, RunStatus);
}

Subcommand AddVerify(CLI::App& app) {
  auto a = std::make_shared<VerifyArgs>();
  auto* cmd = app.add_subcommand(
      "verify",
      "Check the store without reading the dataset folder: SQLite integrity and foreign keys, every kept file's "
      "blob (present, decompresses, SHA-256 matches), files a schema-4 migration could not pull in, and that every "
      "asset a sample names is kept. Problems are listed as FILE: REASON (sample S) on stderr and as JSON on "
      "stdout; exit code 4 when there is any.");
  AddStoreArgument(cmd, a->store_path);
  return Bind(cmd, a, RunVerify);
}

Subcommand AddShow(CLI::App& app) {
  auto a = std::make_shared<ShowArgs>();
  auto* cmd = app.add_subcommand("show", "Everything about one sample as JSON (poses per stage as R, t, s)");
  AddStoreArgument(cmd, a->store_path);
  cmd->add_option("SAMPLE", a->sample, "Sample name <category>/<sample_id>")->required();
  return Bind(cmd, a, RunShow);
}

}  // namespace hoi::store_cli
