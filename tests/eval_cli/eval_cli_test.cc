// hoi-eval end to end: a store with good and broken samples (no masks, no reference pose, an
// open object mesh, an empty object mesh), the outputs, the values recorded in the store,
// --jobs determinism, no Qt/VTK in the binary, and the sheep sample imported for real.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hoi/body/part_map.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/temp_dir.h"
#include "hoi/image/image.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/projection.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/testing/run_command.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi;
using ::testing::HasSubstr;

using hoi::testing::RunCommand;
using hoi::testing::RunResult;

std::string Eval() { return HOI_EVAL_BINARY; }

// A toy dataset: human = sphere r 0.3 at the origin (body frame), object = 0.2 m box.
// ground_truth overlaps the sphere a little, coarse is off, optimized = ground_truth.
struct ToyStore {
  ScopedTempDir tmp{"hoi_eval_cli_toy"};
  fs::path root = tmp.path(), db;
  body::PartMap map;

  explicit ToyStore(const std::string& name) : tmp("hoi_eval_cli_" + name) {
    db = root / "toy.hoidb";
    const auto human = mesh::MakeIcosphere(3, 0.3);
    const auto box = mesh::MakeBox({0.1, 0.1, 0.1});
    auto open = box;
    open.faces.conservativeResize(open.NumFaces() - 1, 3);
    mesh::WriteMesh(root / "human.obj", human);
    mesh::WriteMesh(root / "box.obj", box);
    mesh::WriteMesh(root / "open_box.obj", open);
    WriteFileAtomic(root / "empty.obj", "# no faces\nv 0 0 0\n");
    map.version = "toy-map/1";
    map.part_of_vertex.resize(human.NumVertices());
    for (int v = 0; v < human.NumVertices(); ++v) map.part_of_vertex[v] = v % body::kNumParts;
    fs::create_directories(root / "models");
    body::WritePartMap(root / "models" / "part_map.json", map);

    camera::PinholeCamera cam;
    cam.width = 96;
    cam.height = 64;
    cam.fx = cam.fy = 120;
    cam.cx = 48;
    cam.cy = 32;
    cam.cam_from_world_translation = {0, 0, 3};
    geometry::Sim3 gt, coarse;
    gt.translation = {0.38, 0, 0};
    coarse.translation = {0.5, 0.05, 0.02};
    coarse.scale = 1.1;
    // Masks = the ground-truth silhouettes, so the optimized (= ground truth) IoUs are 1.
    image::WriteImage(root / "person.png", metrics::Silhouette(cam, human));
    image::WriteImage(root / "object.png", metrics::Silhouette(cam, box.Transformed(gt)));

    store::AnnotationStore st = store::AnnotationStore::Open(db, {.create = true});
    st.SetDatasetRoot(root);
    auto add = [&](const std::string& id, const std::string& object_mesh, bool masks, bool reference) {
      store::SampleAssets a;
      a.human_mesh = "human.obj";
      a.object_mesh = object_mesh;
      if (masks) {
        a.person_mask = "person.png";
        a.object_mask = "object.png";
      }
      a.image_width = cam.width;
      a.image_height = cam.height;
      a.camera = camera::CameraToJson(cam);
      st.AddSample("toys", id, a);
      const std::string name = "toys/" + id;
      const auto author = store::Author::Annotator("test");
      if (reference) st.AddPose(name, store::kStageGroundTruth, gt, author);
      st.AddPose(name, store::kStageCoarse, coarse, author);
      st.AddPose(name, store::kStageOptimized, gt, author);
      st.SetContactParts(name, {3, 17}, map.version, author);
    };
    add("good", "box.obj", true, true);
    add("nomask", "box.obj", false, true);
    add("noref", "box.obj", true, false);
    add("open", "open_box.obj", true, true);
    add("empty", "empty.obj", true, true);
  }
};

nlohmann::json SampleRecords(const fs::path& out, const std::string& file) {
  return ReadJsonFile(out / "samples" / file)["records"];
}

const nlohmann::json& Record(const nlohmann::json& records, const std::string& method) {
  for (const auto& r : records) {
    if (r["method"] == method) return r;
  }
  static const nlohmann::json kNone;
  return kNone;
}

std::string Errors(const nlohmann::json& record) {
  std::string s;
  for (const auto& e : record["errors"]) s += e.get<std::string>() + "\n";
  return s;
}

TEST(HoiEval, ToyStoreOutputsErrorsAndRecordedRun) {
  const ToyStore toy("toy");
  const fs::path out = toy.root / "out";
  const RunResult r = RunCommand(Eval() + " " + toy.db.string() +
                                 " --methods coarse,optimized --reference ground_truth --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;                 // some metric groups could not be computed
  EXPECT_THAT(r.output, HasSubstr("hoi-eval: 5/5"));  // progress on stderr

  // The good sample: optimized = reference → every pose error exactly 0, IoUs 1.
  const auto good = SampleRecords(out, "toys_good.json");
  const auto& opt = Record(good, "optimized");
  for (const char* k : {"scale", "translation_cm", "rotation_frobenius", "rotation_deg", "chamfer_cm"}) {
    EXPECT_EQ(opt["values"][k].get<double>(), 0.0) << k;
  }
  EXPECT_EQ(opt["values"]["iou_object"].get<double>(), 1.0);
  EXPECT_EQ(opt["values"]["iou_human"].get<double>(), 1.0);
  EXPECT_GT(opt["values"]["collision"].get<double>(), 0.0);  // the box dips 2 cm into the sphere
  EXPECT_EQ(opt["values"]["intersecting_pairs"].get<double>() > 0, true);
  const double col = opt["values"]["collision"], con = opt["values"]["contact"];
  EXPECT_NEAR(opt["values"]["co2"].get<double>(), std::tanh(col / 2) + std::tanh(con / 2), 1e-12);
  EXPECT_TRUE(opt["errors"].empty()) << Errors(opt);
  const auto& co = Record(good, "coarse");
  EXPECT_NEAR(co["values"]["scale"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(co["values"]["translation_cm"].get<double>(), std::hypot(12.0, 5.0, 2.0), 1e-9);
  // The camera splits it into depth and image-plane parts that add in quadrature.
  EXPECT_NEAR(
      std::hypot(co["values"]["translation_ray_cm"].get<double>(), co["values"]["translation_image_cm"].get<double>()),
      std::hypot(12.0, 5.0, 2.0), 1e-9);
  EXPECT_EQ(co["values"]["collision"].get<double>(), 0.0);

  // Bad inputs: clear errors, the rest of each sample and of the batch goes on.
  const nlohmann::json nomask_records = SampleRecords(out, "toys_nomask.json");
  const auto& nomask = Record(nomask_records, "coarse");
  EXPECT_THAT(Errors(nomask), HasSubstr("iou: sample toys/nomask has no human (person) mask"));
  EXPECT_TRUE(nomask["values"].contains("chamfer_cm"));
  const nlohmann::json noref_records = SampleRecords(out, "toys_noref.json");
  const auto& noref = Record(noref_records, "coarse");
  EXPECT_THAT(Errors(noref), HasSubstr("has no pose of the reference stage 'ground_truth'"));
  EXPECT_FALSE(noref["values"].contains("chamfer_cm"));
  EXPECT_TRUE(noref["values"].contains("co2"));
  const nlohmann::json open_records = SampleRecords(out, "toys_open.json");
  const auto& open = Record(open_records, "coarse");
  EXPECT_THAT(Errors(open), HasSubstr("open mesh (3 boundary edges)"));
  EXPECT_TRUE(open["values"].contains("translation_cm"));
  const nlohmann::json empty_records = SampleRecords(out, "toys_empty.json");
  const auto& empty = Record(empty_records, "coarse");
  EXPECT_THAT(Errors(empty), HasSubstr("toys/empty"));
  EXPECT_TRUE(empty["values"].empty());

  // Summary: per method mean/median with counts; optimized chamfer is 0 where computed.
  const nlohmann::json summary = ReadJsonFile(out / "summary.json");
  EXPECT_EQ(summary["samples"], 5);
  EXPECT_EQ(summary["methods"]["optimized"]["chamfer_cm"]["count"], 3);  // good, nomask, open
  EXPECT_EQ(summary["methods"]["optimized"]["chamfer_cm"]["mean"], 0.0);
  EXPECT_EQ(summary["methods"]["coarse"]["scale"]["median"].get<double>(), co["values"]["scale"].get<double>());
  EXPECT_TRUE(summary["categories"].contains("toys"));
  EXPECT_EQ(summary["version"], Version());
  EXPECT_EQ(summary["schema_version"], store::SchemaVersion());

  const std::string csv = ReadFileToString(out / "samples.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 5 * 2);
  EXPECT_THAT(csv, HasSubstr("sample,category,method,size_m,scale,translation_cm"));
  const std::string md = ReadFileToString(out / "report.md");
  EXPECT_EQ(md.substr(0, md.find(". Store `")),
            fmt::format("# hoi-eval report\n\nhoikit {}, store schema version {}", Version(), store::SchemaVersion()));
  EXPECT_THAT(md, HasSubstr("| Method | N | Scale↓ | Translation (cm)↓ | along ray (cm)↓ | across (cm)↓ | Rotation↓ | "
                            "Rotation (°)↓ | Cf Distance (cm)↓ |"));
  EXPECT_THAT(md, HasSubstr("| Method | N | Co²↓ | Collision↓ | Contact↓ |"));
  EXPECT_THAT(md, HasSubstr("### toys"));
  EXPECT_THAT(md, HasSubstr("| optimized | 3 | 0.000 | 0.00 | 0.00 | 0.00 | 0.000 | 0.00 | 0.00 |"));
  const std::string svg = ReadFileToString(out / "errors.svg");
  EXPECT_THAT(svg, HasSubstr("<svg xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_THAT(svg, HasSubstr("id=\"chamfer_cm\""));

  // The run and its values are in the store.
  store::AnnotationStore st = store::AnnotationStore::Open(toy.db);
  const auto runs = st.Runs();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].tool, "hoi-eval");
  EXPECT_EQ(runs[0].status, "ok_with_errors");
  EXPECT_EQ(runs[0].config["reference"], "ground_truth");
  int found = 0;
  for (const auto& m : st.Metrics(runs[0].id)) {
    if (m.sample == "toys/good" && m.method == "coarse" && m.metric == "translation_cm") {
      EXPECT_NEAR(m.value, std::hypot(12.0, 5.0, 2.0), 1e-9);
      ++found;
    }
  }
  EXPECT_EQ(found, 1);
}

TEST(HoiEval, JobsDoNotChangeValuesAndFiltersWork) {
  const ToyStore toy("jobs");
  const std::string base = Eval() + " " + toy.db.string() + " --no-record --methods coarse,optimized --out ";
  ASSERT_EQ(RunCommand(base + (toy.root / "j1").string() + " --jobs 1").status, 2);
  ASSERT_EQ(RunCommand(base + (toy.root / "j2").string() + " --jobs 2").status, 2);
  EXPECT_EQ(ReadFileToString(toy.root / "j1" / "samples.csv"), ReadFileToString(toy.root / "j2" / "samples.csv"));
  const RunResult one = RunCommand(base + (toy.root / "one").string() + " --samples toys/good");
  EXPECT_EQ(one.status, 0) << one.output;
  EXPECT_EQ(ReadJsonFile(toy.root / "one" / "summary.json")["samples"], 1);
  EXPECT_TRUE(store::AnnotationStore::Open(toy.db).Runs().empty());  // --no-record
}

TEST(HoiEval, FatalErrorsNameTheProblem) {
  const ToyStore toy("fatal");
  RunResult r =
      RunCommand(Eval() + " " + (toy.root / "missing.hoidb").string() + " --out " + (toy.root / "o").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("missing.hoidb does not exist"));
  r = RunCommand(Eval() + " " + toy.db.string() + " --samples toys/nothere --out " + (toy.root / "o").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("toys/nothere"));
  r = RunCommand(Eval() + " " + toy.db.string() + " --squash tanh --out " + (toy.root / "o").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("unknown squash 'tanh'"));
}

TEST(HoiEval, LinksNeitherQtNorVtk) {
  const RunResult r = RunCommand("ldd " + Eval());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("libsqlite3"));  // ldd really listed the dependencies
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("libQt")));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("libvtk")));
  // (libX11 does appear, pulled in by OpenCV's imgcodecs → GDAL; nothing of ours opens a display.)
}

TEST(HoiEval, SheepImportedCoarseAgainstAnnotated) {
  const fs::path sheep = fs::path(HOI_TESTDATA_DIR) / "open3dhoi" / "sheep";
  if (!fs::exists(sheep / "obj_annot1.obj")) GTEST_SKIP() << "shared test data absent: " << sheep;
  const ScopedTempDir dir_tmp("hoi_eval_cli_sheep");
  const fs::path& dir = dir_tmp.path();
  {
    store::AnnotationStore st = store::AnnotationStore::Open(dir / "sheep.hoidb", {.create = true});
    store::ImportOptions options;
    options.default_category = "animal";
    const store::ImportReport rep = store::ImportDataset(st, sheep, options);
    ASSERT_EQ(rep.imported, 1) << (rep.failed.empty() ? "" : rep.failed[0].reason);
  }
  const RunResult r = RunCommand(Eval() + " " + (dir / "sheep.hoidb").string() +
                                 " --methods coarse --reference ground_truth --out " + (dir / "out").string());
  ASSERT_NE(r.status, 1) << r.output;
  const nlohmann::json rows = ReadJsonFile(dir / "out" / "samples.json");
  ASSERT_EQ(rows.size(), 1u);
  const auto& v = rows[0]["values"];
  EXPECT_NEAR(v["translation_cm"].get<double>(), 23.553, 0.002);
  EXPECT_NEAR(v["rotation_deg"].get<double>(), 0.0294, 0.002);
  EXPECT_NEAR(v["scale"].get<double>(), 1.88e-4, 0.01e-4);
  EXPECT_NEAR(v["chamfer_cm"].get<double>(), 19.83, 0.3);
  EXPECT_NEAR(v["iou_human"].get<double>(), 0.6841, 0.002);
  EXPECT_NEAR(v["iou_object"].get<double>(), 0.5433, 0.002);
  EXPECT_NEAR(v["iou_human_object"].get<double>(), 0.6361, 0.002);
  EXPECT_EQ(v["intersecting_pairs"].get<double>(), 0.0);
  EXPECT_EQ(v["collision"].get<double>(), 0.0);
}

}  // namespace
