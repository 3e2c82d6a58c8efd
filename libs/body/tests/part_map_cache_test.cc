#include "hoi/body/part_map_cache.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "hoi/body/smplx_model.h"
#include "hoi/core/temp_dir.h"
#include "hoi/testing/test_data.h"

namespace hoi::body {
namespace {

namespace fs = std::filesystem;

const SmplxModel& Synthetic() {
  static const SmplxModel m = SmplxModel::Load(hoi::testing::TestData("smplx") / "model_stored.npz");
  return m;
}

TEST(PartMapOfModel, TheDerivedMapIsTheModels) {
  const PartMap map = BuildPartMap(Synthetic());
  EXPECT_TRUE(IsPartMapOf(map, Synthetic()));
  PartMap other = map;
  other.version = "hoikit-partmap/1:0123456789abcdef";
  EXPECT_FALSE(IsPartMapOf(other, Synthetic()));
  PartMap shorter = map;
  shorter.part_of_vertex.conservativeResize(map.part_of_vertex.size() - 1);
  EXPECT_FALSE(IsPartMapOf(shorter, Synthetic()));
}

// An older hoikit's folder cache (<dir>/<fingerprint>.json) is read when it holds this model's
// map; a missing, broken or foreign file is not used.
TEST(PartMapOfModel, TheFolderCacheOfAnOlderHoikitIsReadWhenItIsTheModels) {
  ScopedTempDir tmp("hoi_part_map_cache");
  const fs::path dir = tmp.path();
  EXPECT_FALSE(ReadFolderCachedPartMap(dir, Synthetic()).has_value());
  EXPECT_FALSE(ReadFolderCachedPartMap({}, Synthetic()).has_value());
  const fs::path file = dir / (Synthetic().Fingerprint() + ".json");
  const PartMap map = BuildPartMap(Synthetic());
  WritePartMap(file, map);
  const auto read = ReadFolderCachedPartMap(dir, Synthetic());
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->version, map.version);
  EXPECT_EQ(read->part_of_vertex, map.part_of_vertex);

  { std::ofstream(file) << "{not json"; }
  EXPECT_FALSE(ReadFolderCachedPartMap(dir, Synthetic()).has_value());
  // Another model's map under this name (e.g. a file copied by hand): not used.
  PartMap other = map;
  other.version = "hoikit-partmap/1:0123456789abcdef";
  WritePartMap(file, other);
  EXPECT_FALSE(ReadFolderCachedPartMap(dir, Synthetic()).has_value());
}

}  // namespace
}  // namespace hoi::body
