#pragma once
// Copying a whole store between backends (hoi-store copy): SQLite → PostgreSQL to move a
// team's store onto a server, PostgreSQL → SQLite for a file to archive or work offline; and
// merging stores that were copies of one store and grew apart (hoi-store merge: per-shard
// SQLite stores of a cluster job array without a database server).

#include <cstdint>
#include <map>
#include <string>

#include "hoi/store/annotation_store.h"

namespace hoi::store {

struct CopyReport {
  std::map<std::string, std::int64_t> rows;  // table → rows copied
  std::int64_t total = 0;
};

// Copies every row of every table of `src` into `dst` as it is: ids, authors, times,
// revocations, runs, metrics, kept files (blobs), the audit log and the derived queue figures
// and import signatures, so that dst.ContentDump() equals src.ContentDump(). Reads one
// snapshot of `src` (a store in use copies consistently) and writes in one transaction of
// `dst`, tables in foreign-key order. `dst` must hold no records yet (a store just created by
// `hoi-store init`: its own meta and migration rows are replaced by the source's); both must be
// of this build's schema version. Throws hoi::Error naming both stores otherwise, with `dst`
// unchanged.
CopyReport CopyStore(const AnnotationStore& src, AnnotationStore& dst);

struct MergeConflict {
  std::string table;
  std::string key;     // the row's identity, e.g. "sample=chair/s00 kind=object version=2"
  std::string reason;  // what differs, with both values
};
struct MergeReport {
  std::map<std::string, std::int64_t> added;  // table → rows added to the destination
  std::int64_t unchanged = 0;                 // rows the destination already had
  std::int64_t revoked = 0;                   // records the source had revoked since (undo), now revoked here too
  std::vector<MergeConflict> conflicts;       // rows of the source not merged: the destination's differ
};

// Merges the records of `src` into `dst`, in one transaction of `dst`. Rows are matched by
// what they are, not by their ids (the ids of two grown-apart copies collide): samples and
// annotators by name, runs by id, kept files by path and SHA-256, mask and mesh versions by
// (sample, kind, version) and (sample, version), triplets and leases and metric values and
// run claims by their keys, and the append-only records (poses, decisions, templates, flags,
// contacts, the audit log) by all their values. A row `dst` has is left alone; a new one is
// added (with a new id, references translated); a record the source has revoked since is
// revoked here too (and one revoked here stays revoked: revocations are never taken back); a row whose key `dst` has
// with other values is a conflict: reported, `dst` keeps its own. Merging the same source again adds nothing
// (idempotent). The new records are appended in the source's own order (ids ascending) with their times and authors as
// they were, so the latest record of a kind (the highest id, as everywhere in the store) is, after merging sources one
// after the other, the last one received: the same merges in the same order give the same store, and where two sources
// changed the same result the later source's is the latest (see README, "A team on many machines"). Not merged: meta
// and the derived queue figures and import signatures (each store keeps its own). Both stores of this build's schema
// version.
MergeReport MergeStore(AnnotationStore& dst, const AnnotationStore& src);

}  // namespace hoi::store
