// hoi-store: one store into another: copy (any backend to any), merge (shard stores into one).

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "hoi/store/store_copy.h"
#include "store_cli.h"

namespace hoi::store_cli {

namespace {

namespace fs = std::filesystem;
using hoi::store::AnnotationStore;

struct CopyArgs {
  std::string store_path;
  std::string copy_to;
};

int RunCopy(const CopyArgs& a, const GlobalOptions& g) {
  auto src = AnnotationStore::Open(a.store_path, g.ReadOnly());
  hoi::store::OpenOptions create = g.Open();
  create.create = true;
  auto dst = AnnotationStore::Open(a.copy_to, create);
  const hoi::store::CopyReport r = hoi::store::CopyStore(src, dst);
  fmt::print(
      "{}\n",
      nlohmann::json{{"from", src.path().string()}, {"to", dst.path().string()}, {"rows", r.total}, {"tables", r.rows}}
          .dump(2));
  return kExitOk;
}

struct MergeArgs {
  std::string store_path;
  std::vector<std::string> merge_sources;
};

int RunMerge(const MergeArgs& a, const GlobalOptions& g) {
  auto dst = AnnotationStore::Open(a.store_path, g.Open());
  nlohmann::json out = nlohmann::json::array();
  std::size_t conflicts = 0;
  for (const std::string& source : a.merge_sources) {
    auto src = AnnotationStore::Open(source, g.ReadOnly());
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

}  // namespace

Subcommand AddCopy(CLI::App& app) {
  auto a = std::make_shared<CopyArgs>();
  auto* cmd = app.add_subcommand(
      "copy",
      "Copy the whole store SRC into DST, any backend to any (e.g. a .hoidb file onto a PostgreSQL server, or "
      "back into a file): every row as it is — ids, authors, times, revocations, runs, metrics, kept files, the "
      "audit log — so both dump the same content. DST is created when absent and must hold no records; SRC is "
      "read from one snapshot (it may be in use). Prints rows per table as JSON.");
  cmd->add_option("SRC", a->store_path, "Source store: a .hoidb file or a postgresql:// URL")->required();
  cmd->add_option("DST", a->copy_to, "Destination store: a new .hoidb file or an empty PostgreSQL database")
      ->required();
  return Bind(cmd, a, RunCopy);
}

Subcommand AddMerge(CLI::App& app) {
  auto a = std::make_shared<MergeArgs>();
  auto* cmd = app.add_subcommand(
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
  cmd->add_option("DST", a->store_path, "Destination store: a .hoidb file or a postgresql:// URL (must exist)")
      ->required();
  cmd->add_option("SRC", a->merge_sources, "Stores to merge in (.hoidb files or URLs)")->required();
  return Bind(cmd, a, RunMerge);
}

}  // namespace hoi::store_cli
