#include "hoi/body/part_map_cache.h"

#include <system_error>

#include "hoi/body/smplx_model.h"
#include "hoi/core/log.h"

namespace hoi::body {

CachedMap PartMapOfModel(const SmplxModel& model, const std::filesystem::path& cache_dir) {
  CachedMap out;
  const std::string fingerprint = model.Fingerprint();
  const std::string version = "hoikit-partmap/1:" + fingerprint;
  if (!cache_dir.empty()) {
    out.cache_file = cache_dir / (fingerprint + ".json");
    std::error_code ec;
    if (std::filesystem::exists(out.cache_file, ec)) {
      try {
        PartMap cached = ReadPartMap(out.cache_file);
        if (cached.version == version && cached.part_of_vertex.size() == model.NumVertices()) {
          out.map = std::move(cached);
          out.from_cache = true;
          return out;
        }
        spdlog::warn("{}: a part map of another model ({}); derived again", out.cache_file.string(), cached.version);
      } catch (const std::exception& e) {
        spdlog::warn("{}: unreadable cached part map ({}); derived again", out.cache_file.string(), e.what());
      }
    }
  }
  out.map = BuildPartMap(model);
  if (!cache_dir.empty()) {
    try {
      std::filesystem::create_directories(cache_dir);
      WritePartMap(out.cache_file, out.map);
    } catch (const std::exception& e) {
      spdlog::warn("part map of {} not cached in {}: {}", model.SourcePath().string(), cache_dir.string(), e.what());
      out.cache_file.clear();
    }
  }
  return out;
}

}  // namespace hoi::body
