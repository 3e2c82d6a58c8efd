#pragma once
// The part map of an SMPL-X model, derived once (BuildPartMap) and kept in a cache folder by
// the model's fingerprint, for the apps that need a map matching real SMPL-X bodies
// (10,475 vertices) when only a model file is given. The cache holds data derived from the
// (licensed) model: it lives beside the store (store::LocalDir), never in the repository.

#include <filesystem>

#include "hoi/body/part_map.h"

namespace hoi::body {

struct CachedMap {
  PartMap map;
  bool from_cache = false;            // read from the cache (else derived now)
  std::filesystem::path cache_file;   // <cache_dir>/<fingerprint>.json (empty without a cache)
};

// The map of `model`: <cache_dir>/<Fingerprint()>.json when it is there and is this model's
// (its version names the fingerprint and its vertex count matches), else BuildPartMap, then
// written there atomically. An unreadable or foreign cache file is rebuilt and replaced (it is
// only a cache); a cache folder that cannot be written leaves the derived map in memory only
// (no error). `cache_dir` empty: no cache.
CachedMap PartMapOfModel(const SmplxModel& model, const std::filesystem::path& cache_dir);

}  // namespace hoi::body
