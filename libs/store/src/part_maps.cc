#include "hoi/store/part_maps.h"

#include <cstdint>
#include <vector>

#include "hoi/body/part_map_cache.h"
#include "hoi/core/error.h"
#include "hoi/core/log.h"
#include "store_internal.h"

namespace hoi::store {

std::optional<body::PartMap> StoredPartMap(const AnnotationStore& store, const std::string& fingerprint) {
  internal::Stmt s =
      internal::Prepare(store, "SELECT version, num_vertices, part_of_vertex FROM part_maps WHERE fingerprint = ?");
  s.Bind(1, fingerprint);
  if (!s.Step()) return std::nullopt;
  body::PartMap map;
  map.version = s.Text(0);
  const std::vector<std::uint8_t> parts = s.Blob(2);
  HOI_CHECK(static_cast<std::int64_t>(parts.size()) == s.Int(1),
            "store {}: the part map of model {} has {} part ids for {} vertices", store.path().string(), fingerprint,
            parts.size(), s.Int(1));
  map.part_of_vertex.resize(static_cast<Eigen::Index>(parts.size()));
  for (std::size_t v = 0; v < parts.size(); ++v) {
    HOI_CHECK(parts[v] < body::kNumParts, "store {}: the part map of model {} has part id {} at vertex {}",
              store.path().string(), fingerprint, int(parts[v]), v);
    map.part_of_vertex[static_cast<Eigen::Index>(v)] = parts[v];
  }
  return map;
}

void PutPartMap(AnnotationStore& store, const std::string& fingerprint, const body::PartMap& map) {
  const std::string p = store.path().string();
  HOI_CHECK(!fingerprint.empty() && !map.version.empty(),
            "store {}: a part map needs a model fingerprint and a version", p);
  HOI_CHECK(map.part_of_vertex.size() > 0, "store {}: the part map of model {} is empty", p, fingerprint);
  std::vector<std::uint8_t> parts(static_cast<std::size_t>(map.part_of_vertex.size()));
  for (Eigen::Index v = 0; v < map.part_of_vertex.size(); ++v) {
    const int part = map.part_of_vertex[v];
    HOI_CHECK(part >= 0 && part < body::kNumParts, "store {}: the part map of model {} has part id {} at vertex {}", p,
              fingerprint, part, v);
    parts[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(part);
  }
  store.WriteTransaction([&] {
    internal::Prepare(store,
                      "INSERT INTO part_maps(fingerprint, version, num_vertices, part_of_vertex) VALUES (?,?,?,?) "
                      "ON CONFLICT (fingerprint) DO UPDATE SET version = excluded.version, num_vertices = "
                      "excluded.num_vertices, part_of_vertex = excluded.part_of_vertex")
        .Bind(1, fingerprint)
        .Bind(2, map.version)
        .Bind(3, static_cast<std::int64_t>(parts.size()))
        .Bind(4, parts)
        .Run();
  });
}

ModelPartMap PartMapOfModel(AnnotationStore& store, const body::SmplxModel& model,
                            const std::filesystem::path& folder_cache) {
  const std::string fingerprint = model.Fingerprint();
  ModelPartMap out;
  if (auto stored = StoredPartMap(store, fingerprint)) {
    if (body::IsPartMapOf(*stored, model)) {
      out.map = std::move(*stored);
      out.source = ModelPartMap::Source::kStore;
      out.kept = true;
      return out;
    }
    spdlog::warn("store {}: the part map kept for model {} is not that model's ({}, {} vertices); derived again",
                 store.path().string(), fingerprint, stored->version, stored->part_of_vertex.size());
  }
  if (auto cached = body::ReadFolderCachedPartMap(folder_cache, model)) {
    out.map = std::move(*cached);
    out.source = ModelPartMap::Source::kFolderCache;
  } else {
    out.map = body::BuildPartMap(model);
    out.source = ModelPartMap::Source::kDerived;
  }
  try {
    PutPartMap(store, fingerprint, out.map);
    out.kept = true;
  } catch (const std::exception& e) {
    out.problem = e.what();
    spdlog::warn("store {}: the part map of model {} is not kept: {}", store.path().string(), fingerprint, e.what());
  }
  return out;
}

std::filesystem::path FolderCacheOfPartMaps(const std::string& location) {
  return LocalDir(location, "cache") / "part_maps";
}

}  // namespace hoi::store
