#pragma once
// The 34-part maps derived from SMPL-X models, kept in the store by the model's fingerprint
// (schemas/0009_part_maps.sql): derived once per model for every machine working on the store
// (about a second on the real 10,475-vertex model), so that all of them pick contact parts on
// the same map. hoi-filter and hoi-align (--smplx-model, gui::BodyPartMaps) and hoi-optimize
// (--model / --smplx-model without --part-map) take their maps from here. Derived data: no
// audit row; carried by hoi-store copy, merge and the content dump.

#include <filesystem>
#include <optional>
#include <string>

#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store {

// The map kept for `fingerprint` (body::SmplxModel::Fingerprint), when there is one.
std::optional<body::PartMap> StoredPartMap(const AnnotationStore& store, const std::string& fingerprint);

// Keeps `map` for `fingerprint`, replacing a map kept for it before (one transaction). Throws
// hoi::Error naming the store on an empty fingerprint or version, an empty map or a part id
// outside [0, 34).
void PutPartMap(AnnotationStore& store, const std::string& fingerprint, const body::PartMap& map);

struct ModelPartMap {
  body::PartMap map;
  enum class Source { kStore, kFolderCache, kDerived };
  Source source = Source::kDerived;  // where it came from
  // Kept in the store now or before; false: the store could not be written (read-only, a lost
  // server), and `problem` says why; the map is then only in memory.
  bool kept = false;
  std::string problem;
};

// The part map of `model` for `store`: the store's when it holds this model's
// (body::IsPartMapOf), else an older hoikit's folder cache file in `folder_cache`
// (<store>.cache/part_maps, FolderCacheOfPartMaps; empty: none) when it is this model's, else
// derived now (body::BuildPartMap); either of the last two is then kept in the store. A stored
// map that is not this model's (a row written by hand) is derived again and replaced.
ModelPartMap PartMapOfModel(AnnotationStore& store, const body::SmplxModel& model,
                            const std::filesystem::path& folder_cache);

// Where hoikit before schema 9 cached a store's part maps on this machine:
// LocalDir(location, "cache") / "part_maps".
std::filesystem::path FolderCacheOfPartMaps(const std::string& location);

}  // namespace hoi::store
