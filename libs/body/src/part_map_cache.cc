#include "hoi/body/part_map_cache.h"

#include <system_error>

#include "hoi/body/smplx_model.h"
#include "hoi/core/log.h"

namespace hoi::body {

bool IsPartMapOf(const PartMap& map, const SmplxModel& model) {
  return map.version == "hoikit-partmap/1:" + model.Fingerprint() && map.part_of_vertex.size() == model.NumVertices();
}

std::optional<PartMap> ReadFolderCachedPartMap(const std::filesystem::path& dir, const SmplxModel& model) {
  if (dir.empty()) return std::nullopt;
  const std::filesystem::path file = dir / (model.Fingerprint() + ".json");
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return std::nullopt;
  try {
    PartMap cached = ReadPartMap(file);
    if (IsPartMapOf(cached, model)) return cached;
    spdlog::warn("{}: a part map of another model ({}, {} vertices); not used", file.string(), cached.version,
                 cached.part_of_vertex.size());
  } catch (const std::exception& e) {
    spdlog::warn("{}: unreadable cached part map ({}); not used", file.string(), e.what());
  }
  return std::nullopt;
}

}  // namespace hoi::body
