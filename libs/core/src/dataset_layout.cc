#include "hoi/core/dataset_layout.h"

#include <fmt/format.h>

namespace hoi {

std::string DatasetLayout::MaskVersionFile(const std::string& kind, int version) {
  return fmt::format("masks/{}_mask_v{}.png", kind, version);
}

std::string DatasetLayout::ObjectMeshVersionFile(int version) {
  return fmt::format("object_meshes/object_mesh_v{}.obj", version);
}

std::filesystem::path DatasetLayout::SampleDir(const std::filesystem::path& root, const std::string& category,
                                               const std::string& sample_id) {
  return root / category / sample_id;
}

}  // namespace hoi
