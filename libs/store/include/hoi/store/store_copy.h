#pragma once
// Copying a whole store between backends (hoi-store copy): SQLite → PostgreSQL to move a
// team's store onto a server, PostgreSQL → SQLite for a file to archive or work offline.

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

}  // namespace hoi::store
