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

TEST(PartMapOfModel, DerivedOnceThenReadFromTheCacheByFingerprint) {
  ScopedTempDir tmp("hoi_part_map_cache");
  const fs::path dir = tmp.path() / "part_maps";
  const CachedMap first = PartMapOfModel(Synthetic(), dir);
  EXPECT_FALSE(first.from_cache);
  EXPECT_EQ(first.cache_file, dir / (Synthetic().Fingerprint() + ".json"));
  ASSERT_TRUE(fs::exists(first.cache_file));
  EXPECT_EQ(first.map.part_of_vertex.size(), Synthetic().NumVertices());
  EXPECT_EQ(first.map.part_of_vertex, BuildPartMap(Synthetic()).part_of_vertex);

  const CachedMap second = PartMapOfModel(Synthetic(), dir);
  EXPECT_TRUE(second.from_cache);
  EXPECT_EQ(second.map.version, first.map.version);
  EXPECT_EQ(second.map.part_of_vertex, first.map.part_of_vertex);
}

TEST(PartMapOfModel, AForeignOrBrokenCacheFileIsDerivedAgain) {
  ScopedTempDir tmp("hoi_part_map_cache");
  const fs::path dir = tmp.path();
  const fs::path file = dir / (Synthetic().Fingerprint() + ".json");
  {
    std::ofstream(file) << "{not json";
  }
  const CachedMap broken = PartMapOfModel(Synthetic(), dir);
  EXPECT_FALSE(broken.from_cache);
  EXPECT_TRUE(PartMapOfModel(Synthetic(), dir).from_cache);  // replaced by a good one

  // Another model's map under this name (e.g. a file copied by hand): not used.
  PartMap other = broken.map;
  other.version = "hoikit-partmap/1:0123456789abcdef";
  WritePartMap(file, other);
  const CachedMap again = PartMapOfModel(Synthetic(), dir);
  EXPECT_FALSE(again.from_cache);
  EXPECT_EQ(again.map.version, broken.map.version);
}

TEST(PartMapOfModel, NoCacheFolderMeansNoFile) {
  const CachedMap m = PartMapOfModel(Synthetic(), {});
  EXPECT_FALSE(m.from_cache);
  EXPECT_TRUE(m.cache_file.empty());
  EXPECT_EQ(m.map.part_of_vertex.size(), Synthetic().NumVertices());
}

}  // namespace
}  // namespace hoi::body
