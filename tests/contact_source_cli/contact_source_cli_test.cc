// hoi-optimize's contact source rule on a hoi-synth sample: the store holds the generator's
// contact parts (an annotator's row) and, later, parts written by a run (as hoi-optimize writes
// its predictions). The source auto must use the annotator's row and never the
// run's; predicted ignores it; without a part map, or on a sample without an annotated row,
// auto falls back to predicted and an explicit annotated fails that sample with a message
// naming it. result.json records the source used.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "hoi/body/part_map.h"
#include "hoi/core/file.h"
#include "hoi/store/annotation_store.h"
#include "hoi/testing/run_command.h"
#include "hoi/testing/temp_dirs.h"

namespace fs = std::filesystem;

namespace {

fs::path Root() { return hoi::testing::ProcessTempDir(); }

int Shell(const std::string& cmd) { return hoi::testing::RunLogged(cmd, Root() / "last.log"); }

std::string Log() { return hoi::ReadFileToString(Root() / "last.log"); }

class ContactSourceCli : public ::testing::Test {
 protected:
  void TearDown() override { fs::remove_all(Root()); }
};

TEST_F(ContactSourceCli, AnnotatedRowsDriveTheContactTermRunRowsNever) {
  const fs::path ds = Root() / "dataset", db = Root() / "store.hoidb";
  ASSERT_EQ(Shell(fmt::format("{} --out {} --count 1 --seed 3 --width 320 --height 240", HOI_SYNTH_EXE, ds.string())),
            0)
      << Log();
  ASSERT_EQ(Shell(fmt::format("{} init {}", HOI_STORE_EXE, db.string())), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} import {} {}", HOI_STORE_EXE, db.string(), ds.string())), 0) << Log();
  std::string name;
  std::vector<int> annotated;
  {
    auto st = hoi::store::AnnotationStore::Open(db);
    const auto samples = st.ListSamples({});
    ASSERT_EQ(samples.size(), 1u);
    name = samples[0].name;
    const auto a = st.LatestAnnotatedContactParts(name);
    ASSERT_TRUE(a.has_value());
    annotated = a->part_ids;
    ASSERT_FALSE(annotated.empty());
    // A later row written by a run, with parts the annotator did not mark.
    const std::string run = st.BeginRun("test-predictor", {{"what", "a run's contact prediction"}}, "test");
    const std::vector<int> predicted = {hoi::body::PartId("head"), hoi::body::PartId("left_foot")};
    ASSERT_NE(predicted, annotated);
    st.SetContactParts(name, predicted, a->part_map_version, hoi::store::Author::Run(run));
    ASSERT_EQ(st.LatestContactParts(name)->part_ids, predicted);
  }
  const std::string common = fmt::format(
      "env -u HOI_SMPLX_MODEL {} {} --set iterations.stage1=8 --set iterations.stage2=4 "
      "--set init.object_gaussians=300 --set image_long_side=96 --set threads=2 --log-level warn "
      "--set hoi_loss.contact.source=auto",
      HOI_OPTIMIZE_EXE, db.string());
  const std::string part_map = "--part-map " + (ds / "models" / "part_map.json").string();
  auto result = [&](const std::string& out) { return hoi::ReadJsonFile(Root() / out / name / "result.json"); };

  ASSERT_EQ(Shell(fmt::format("{} {} --out {} --stage opt_auto", common, part_map, (Root() / "auto").string())), 0)
      << Log();
  const nlohmann::json a = result("auto");
  EXPECT_EQ(a["contact_source"], "annotated");
  EXPECT_EQ(a["annotated_contact"]["part_ids"].get<std::vector<int>>(), annotated);
  EXPECT_EQ(a["annotated_contact"]["annotator"], "hoi-synth");
  EXPECT_TRUE(a["annotated_contact"]["usable"].get<bool>());
  EXPECT_GT(a["contact_region_vertices"].get<int>(), 0);

  ASSERT_EQ(Shell(fmt::format("{} {} --out {} --stage opt_pred --set hoi_loss.contact.source=predicted", common,
                              part_map, (Root() / "pred").string())),
            0)
      << Log();
  EXPECT_EQ(result("pred")["contact_source"], "predicted");

  ASSERT_EQ(Shell(fmt::format("{} {} --out {} --stage opt_both --set hoi_loss.contact.source=both", common, part_map,
                              (Root() / "both").string())),
            0)
      << Log();
  const nlohmann::json b = result("both");
  EXPECT_EQ(b["contact_source"], "both");
  EXPECT_LT(b["contact_region_vertices"].get<int>(), a["contact_region_vertices"].get<int>());

  // No part map: auto cannot use the annotation (warned), annotated fails the sample.
  ASSERT_EQ(Shell(fmt::format("{} --out {} --stage opt_nomap", common, (Root() / "nomap").string())), 0) << Log();
  EXPECT_EQ(result("nomap")["contact_source"], "predicted");
  EXPECT_FALSE(result("nomap")["annotated_contact"]["usable"].get<bool>());
  EXPECT_EQ(Shell(fmt::format("{} --out {} --stage opt_nomap_annotated --set hoi_loss.contact.source=annotated", common,
                              (Root() / "nomap_annotated").string())),
            1);
  EXPECT_NE(Log().find(name), std::string::npos) << Log();
  EXPECT_NE(Log().find("no annotated contact parts"), std::string::npos) << Log();
}

// A sample imported without any contact row: auto is the predicted region.
TEST_F(ContactSourceCli, WithoutAnAnnotationAutoIsPredicted) {
  const fs::path ds = Root() / "dataset", db = Root() / "store.hoidb";
  ASSERT_EQ(Shell(fmt::format("{} --out {} --count 1 --seed 4 --width 320 --height 240", HOI_SYNTH_EXE, ds.string())),
            0)
      << Log();
  nlohmann::json manifest = hoi::ReadJsonFile(ds / "manifest.json");
  for (auto& s : manifest["samples"]) s.erase("contacts");
  hoi::WriteJsonFile(ds / "manifest.json", manifest);
  ASSERT_EQ(Shell(fmt::format("{} init {}", HOI_STORE_EXE, db.string())), 0) << Log();
  ASSERT_EQ(Shell(fmt::format("{} import {} {}", HOI_STORE_EXE, db.string(), ds.string())), 0) << Log();
  const std::string name = manifest["samples"][0]["name"];
  const std::string common = fmt::format(
      "env -u HOI_SMPLX_MODEL {} {} --part-map {} --set iterations.stage1=8 --set iterations.stage2=4 "
      "--set init.object_gaussians=300 --set image_long_side=96 --set threads=2 --log-level warn "
      "--set hoi_loss.contact.source=auto",
      HOI_OPTIMIZE_EXE, db.string(), (ds / "models" / "part_map.json").string());
  ASSERT_EQ(Shell(fmt::format("{} --out {}", common, (Root() / "auto").string())), 0) << Log();
  const nlohmann::json r = hoi::ReadJsonFile(Root() / "auto" / name / "result.json");
  EXPECT_EQ(r["contact_source"], "predicted");
  EXPECT_TRUE(r["annotated_contact"].is_null());
  // The run's summary: both stages as configured, the last stage-2 total the final_loss.
  EXPECT_EQ(r["summary"]["termination"], "completed");
  EXPECT_EQ(r["summary"]["stages"][0]["iterations"], 8);
  EXPECT_EQ(r["summary"]["stages"][1]["iterations"], 4);
  EXPECT_EQ(r["summary"]["contact_source"], "predicted");
  EXPECT_EQ(r["summary"]["num_object_gaussians"], 300);
  EXPECT_GT(r["summary"]["stages"][1]["final_terms"]["total"].get<double>(), 0.0);
  EXPECT_EQ(Shell(fmt::format("{} --out {} --stage opt_annotated --set hoi_loss.contact.source=annotated", common,
                              (Root() / "annotated").string())),
            1);
  EXPECT_NE(Log().find("no annotated contact parts"), std::string::npos) << Log();
}

}  // namespace
