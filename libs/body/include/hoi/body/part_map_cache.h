#pragma once
// The part map of an SMPL-X model is derived once (BuildPartMap) and kept in the store by the
// model's fingerprint (store::PartMapOfModel, schemas/0009_part_maps.sql), for the apps and
// hoi-optimize where a map matching real SMPL-X bodies (10,475 vertices) is needed and only a
// model file is given. Before schema 9 each machine kept it in a folder cache beside the store
// (<store>.cache/part_maps/<fingerprint>.json); this reads such a file so that it is imported
// once instead of derived again. Both hold data derived from the (licensed) model: never in
// the repository.

#include <filesystem>
#include <optional>

#include "hoi/body/part_map.h"

namespace hoi::body {

class SmplxModel;

// Whether `map` is the one derived from `model`: its version is "hoikit-partmap/1:<the model's
// fingerprint>" (BuildPartMap's) and it has one part per vertex of the model.
bool IsPartMapOf(const PartMap& map, const SmplxModel& model);

// <dir>/<model.Fingerprint()>.json when it is there, readable and `model`'s (IsPartMapOf);
// nullopt otherwise. An unreadable or foreign file is warned about and ignored (it was only a
// cache). `dir` empty: nullopt.
std::optional<PartMap> ReadFolderCachedPartMap(const std::filesystem::path& dir, const SmplxModel& model);

}  // namespace hoi::body
