// hoi/core/dataset_layout.h: the version files' names as the manifest schema states them, and
// the sample-folder markers covering every photo name import accepts.

#include "hoi/core/dataset_layout.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iterator>
#include <string_view>

namespace hoi {
namespace {

TEST(DatasetLayout, VersionFilesAndSampleFolders) {
  // schemas/manifest.schema.json: masks[].file and mesh_versions[].file.
  EXPECT_EQ(DatasetLayout::MaskVersionFile("object", 3), "masks/object_mask_v3.png");
  EXPECT_EQ(DatasetLayout::MaskVersionFile("person", 12), "masks/person_mask_v12.png");
  EXPECT_EQ(DatasetLayout::ObjectMeshVersionFile(2), "object_meshes/object_mesh_v2.obj");
  EXPECT_EQ(DatasetLayout::SampleDir("/data", "chair", "c01"), std::filesystem::path("/data/chair/c01"));
  EXPECT_EQ(std::string_view(DatasetLayout::kImage), DatasetLayout::kImageNames[0]);  // the name written is read first
  const auto is_marker = [](std::string_view name) {
    return std::any_of(std::begin(DatasetLayout::kSampleMarkers), std::end(DatasetLayout::kSampleMarkers),
                       [&](const char* m) { return name == m; });
  };
  for (const char* name : DatasetLayout::kImageNames) EXPECT_TRUE(is_marker(name)) << name;
  for (const char* name : {DatasetLayout::kObjectMesh, DatasetLayout::kObjectMeshAnnotated,
                           DatasetLayout::kCoarseObjectMesh, DatasetLayout::kSmplxParameters}) {
    EXPECT_TRUE(is_marker(name)) << name;
  }
  EXPECT_FALSE(is_marker(DatasetLayout::kManifest));  // a dataset's manifest does not make its folder a sample
}

}  // namespace
}  // namespace hoi
