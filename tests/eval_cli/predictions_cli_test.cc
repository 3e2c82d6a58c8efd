// hoi-eval on predictions read from files (issue 16): exact figures on constructed predictions
// (a 10 cm shift, a 30° rotation about the centroid, the same pose as JSON, as JSONL in the
// camera frame and as a posed mesh), `hoi-eval validate` catching each listed problem, coverage
// and --require-coverage, the CI gates (--fail-if, --baseline), --compare, contact predictions,
// `hoi-store import-predictions`, SMPL-X human predictions (MPJPE/MPVPE, PA-, human IoU),
// per-vertex contact labels, symmetries, and the HTML report rendered by headless Chromium.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "hoi/body/mannequin.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/geometry/chamfer.h"
#include "hoi/geometry/mesh_geodesic.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/image/image.h"
#include "hoi/mesh/primitives.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/projection.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/stage_predictions.h"
#include "hoi/testing/headless_chromium.h"
#include "hoi/testing/run_command.h"

namespace {

namespace fs = std::filesystem;
using namespace hoi;
using ::testing::HasSubstr;
using ::testing::Not;

using hoi::testing::RunCommand;
using hoi::testing::RunResult;

const std::string kEval = HOI_EVAL_BINARY;
const std::string kStoreTool =
    (fs::path(HOI_EVAL_BINARY).parent_path().parent_path() / "hoi-store" / "hoi-store").string();

geometry::Sim3 Rotation(double deg, const Eigen::Vector3d& axis) {
  geometry::Sim3 s;
  s.rotation = Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix();
  return s;
}

// An asymmetric closed object (a deformed icosphere: registration has one answer), centred so
// that its vertex centroid is the origin of the canonical frame.
mesh::TriangleMesh AsymmetricObject() {
  mesh::TriangleMesh m = mesh::MakeIcosphere(2, 0.1);
  for (int i = 0; i < m.NumVertices(); ++i) {
    const Eigen::Vector3d v = m.vertices.row(i).transpose();
    m.vertices.row(i) = Eigen::RowVector3d(1.6 * v.x() + 3 * v.z() * v.z(), v.y() + 2 * v.x() * v.x(), 0.6 * v.z());
  }
  const Eigen::RowVector3d c = m.vertices.colwise().mean();
  m.vertices.rowwise() -= c;
  return m;
}

// A store of `n` samples toys/s0 … : human = sphere r 0.3 at the body origin (or, with a SMPL-X
// `model`, the model posed by human_params, which are then the samples' smplx_parameters), camera ≈ 25 m away
// with a rotated extrinsic and a cam_trans (so body and camera frames differ by more than a
// shift), ground truth next to the sphere, masks = the ground-truth silhouettes, contact parts
// annotated, one HOI triplet per sample.
struct PredStore {
  ScopedTempDir tmp;
  fs::path root, db;
  body::PartMap map;
  mesh::TriangleMesh object = AsymmetricObject();
  camera::PinholeCamera cam;  // extrinsic as stored (world = camera frame of the dataset)
  Eigen::Vector3d cam_trans{0.05, -0.1, 0.5};
  geometry::Sim3 cam_from_body;  // extrinsic ∘ (+cam_trans)
  std::vector<geometry::Sim3> gt;
  int n;
  body::SmplxParams human_params;  // with a model: every sample's reference human
  mesh::TriangleMesh human;

  explicit PredStore(const std::string& name, int count = 4, const body::SmplxModel* model = nullptr,
                     const mesh::TriangleMesh* object_mesh = nullptr)
      : tmp("hoi_pred_cli_" + name), n(count) {
    root = tmp.path();
    db = root / "toy.hoidb";
    if (object_mesh) object = *object_mesh;
    if (model) {
      human_params.root_pose = {0.1, 0.25, -0.05};
      for (int k = 0; k < 63; ++k) human_params.body_pose[k] = 0.08 * std::sin(1.7 * k);
      human_params.betas[0] = 0.6;
      human_params.betas[3] = -0.4;
      human = model->PosedMesh(human_params);
    } else {
      human = mesh::MakeIcosphere(3, 0.3);
    }
    mesh::WriteMesh(root / "human.obj", human);
    mesh::WriteMesh(root / "object.obj", object);
    map.version = "toy-map/1";
    map.part_of_vertex.resize(human.NumVertices());
    for (int v = 0; v < human.NumVertices(); ++v) map.part_of_vertex[v] = v % body::kNumParts;
    fs::create_directories(root / "models");
    body::WritePartMap(root / "models" / "part_map.json", map);
    cam.width = 96;
    cam.height = 64;
    cam.fx = cam.fy = 1500;
    cam.cx = 48;
    cam.cy = 32;
    cam.cam_from_world_rotation = Rotation(8, {1, 0.3, 0}).rotation;
    cam.cam_from_world_translation = {0.02, 0.01, 24.5};
    cam_from_body.rotation = cam.cam_from_world_rotation;
    cam_from_body.translation = cam.cam_from_world_translation + cam.cam_from_world_rotation * cam_trans;
    camera::PinholeCamera cam_body = cam;
    cam_body.cam_from_world_translation = cam_from_body.translation;
    image::WriteImage(root / "person.png", metrics::Silhouette(cam_body, human));

    store::AnnotationStore st = store::AnnotationStore::Open(db, {.create = true});
    st.SetDatasetRoot(root);
    const auto author = store::Author::Annotator("test");
    for (int i = 0; i < n; ++i) {
      geometry::Sim3 g = Rotation(20 + 3 * i, {0.2, 1, 0.4});
      g.translation = {0.36 + 0.01 * i, 0.02, -0.03};
      g.scale = 1.1;
      gt.push_back(g);
      const std::string mask = fmt::format("object{}.png", i);
      image::WriteImage(root / mask, metrics::Silhouette(cam_body, object.Transformed(g)));
      store::SampleAssets a;
      a.human_mesh = "human.obj";
      a.object_mesh = "object.obj";
      a.person_mask = "person.png";
      a.object_mask = mask;
      a.image_width = cam.width;
      a.image_height = cam.height;
      a.camera = camera::CameraToJson(cam);
      a.smplx_params = model ? body::ParamsToJson(human_params, cam_trans)
                             : nlohmann::json{{"cam_trans", {cam_trans.x(), cam_trans.y(), cam_trans.z()}}};
      st.AddSample("toys", fmt::format("s{}", i), a);
      const std::string sample = Name(i);
      st.AddPose(sample, store::kStageGroundTruth, g, author);
      geometry::Sim3 coarse = g;
      coarse.translation += Eigen::Vector3d(0.02 * (i + 1), 0, 0.05);
      st.AddPose(sample, store::kStageCoarse, coarse, author);
      st.SetContactParts(sample, {3, 17}, map.version, author);
      st.AddTriplet(sample, i % 2 ? "ride" : "hold", "thing", "test");
    }
  }
  static std::string Name(int i) { return fmt::format("toys/s{}", i); }

  // A predictions .json file of poses (body frame unless `frame` says otherwise).
  fs::path WriteJson(const std::string& file, const std::vector<nlohmann::json>& entries,
                     const std::string& frame = "body") const {
    nlohmann::json doc = {{"format", "hoikit-predictions"}, {"version", 1}, {"frame", frame}, {"predictions", entries}};
    WriteFileAtomic(root / file, doc.dump(2));
    return root / file;
  }
  std::string Eval(const std::string& args) const { return fmt::format("{} {} {}", kEval, db.string(), args); }
};

nlohmann::json PoseEntry(const std::string& sample, const geometry::Sim3& pose) {
  nlohmann::json j = store::Sim3ToJson(pose);
  j["sample"] = sample;
  return j;
}

// The record of `method` for `sample` in OUT/samples.json.
nlohmann::json Record(const fs::path& out, const std::string& sample, const std::string& method) {
  for (const auto& r : ReadJsonFile(out / "samples.json")) {
    if (r["sample"] == sample && r["method"] == method) return r;
  }
  ADD_FAILURE() << "no record " << sample << " / " << method;
  return {};
}

double Value(const nlohmann::json& record, const std::string& key) {
  if (!record.contains("values") || !record["values"].contains(key)) {
    ADD_FAILURE() << "no value " << key << " in " << record.dump();
    return NAN;
  }
  return record["values"][key].get<double>();
}

TEST(Predictions, ShiftedAndRotatedGroundTruthGiveExactFigures) {
  const PredStore s("exact", 2);
  // Sample 0: ground truth shifted 10 cm along x (body frame). Sample 1: rotated 30° about its
  // centroid (the canonical centroid is the origin, so the posed centroid is t).
  geometry::Sim3 shifted = s.gt[0];
  shifted.translation.x() += 0.10;
  geometry::Sim3 rotated = s.gt[1];
  rotated.rotation = Rotation(30, {0.3, -0.5, 1}).rotation * s.gt[1].rotation;
  const fs::path file =
      s.WriteJson("exact.json", {PoseEntry(PredStore::Name(0), shifted), PoseEntry(PredStore::Name(1), rotated)});
  const fs::path out = s.root / "out";
  const RunResult r = RunCommand(
      s.Eval(fmt::format("--predictions {} --method exact --out {} --no-record", file.string(), out.string())));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto r0 = Record(out, PredStore::Name(0), "exact");
  EXPECT_NEAR(Value(r0, "translation_cm"), 10.0, 1e-9);
  EXPECT_NEAR(Value(r0, "rotation_deg"), 0.0, 1e-9);
  EXPECT_NEAR(Value(r0, "scale"), 0.0, 1e-12);
  // Chamfer of the moved canonical samples, by an independent route (two point sets, brute KD).
  const geometry::Points samples = mesh::SampleSurface(s.object, 10000, 20250601).points;
  const double chamfer = 100 * geometry::ChamferDistance(shifted.Apply(samples), s.gt[0].Apply(samples));
  EXPECT_NEAR(Value(r0, "chamfer_cm"), chamfer, 1e-6);
  EXPECT_GT(chamfer, 5.0);  // ≈ 10 cm: a 10 cm shift of a 0.3 m object
  EXPECT_LT(chamfer, 15.0);
  const auto r1 = Record(out, PredStore::Name(1), "exact");
  EXPECT_NEAR(Value(r1, "rotation_deg"), 30.0, 1e-7);
  EXPECT_NEAR(Value(r1, "translation_cm"), 0.0, 1e-9);
  // The split along the viewing ray: a shift along body x has both parts, summing in squares.
  EXPECT_NEAR(std::hypot(Value(r0, "translation_ray_cm"), Value(r0, "translation_image_cm")), 10.0, 1e-9);
  // The summary's coverage: both samples predicted.
  const auto summary = ReadJsonFile(out / "summary.json");
  EXPECT_EQ(summary["coverage"]["exact"]["covered"], 2);
  EXPECT_DOUBLE_EQ(summary["coverage"]["exact"]["fraction"].get<double>(), 1.0);
}

TEST(Predictions, JsonCameraFrameJsonlFourByFourAndPosedMeshGiveTheSameMetrics) {
  const PredStore s("same", 3);
  std::vector<nlohmann::json> body_entries;
  std::string jsonl;
  const fs::path meshes = s.root / "posed_meshes";
  std::vector<geometry::Sim3> preds;
  for (int i = 0; i < s.n; ++i) {
    geometry::Sim3 p = s.gt[i];
    p.translation += Eigen::Vector3d(0.03 * i, -0.02, 0.04);
    p.rotation = Rotation(5 + 4 * i, {1, 0, 0.2}).rotation * p.rotation;
    p.scale = 1.1 * (1 + 0.02 * i);
    preds.push_back(p);
    body_entries.push_back(PoseEntry(PredStore::Name(i), p));
    // Camera frame, as a 4×4 T, one JSONL line each.
    const Eigen::Matrix4d t = (s.cam_from_body * p).ToMatrix();
    nlohmann::json line = {{"sample", PredStore::Name(i)}, {"frame", "camera"}};
    for (int r = 0; r < 4; ++r) line["T"].push_back({t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
    jsonl += line.dump() + "\n";
    mesh::WriteMesh(meshes / "toys" / fmt::format("s{}", i) / "object_mesh.obj", s.object.Transformed(p));
  }
  const fs::path json = s.WriteJson("body.json", body_entries);
  WriteFileAtomic(s.root / "camera.jsonl", jsonl);
  const fs::path out_json = s.root / "out_json", out_jsonl = s.root / "out_jsonl", out_mesh = s.root / "out_mesh";
  ASSERT_EQ(
      RunCommand(s.Eval(fmt::format("--predictions {} --method m --out {}", json.string(), out_json.string()))).status,
      0);
  const RunResult rl = RunCommand(s.Eval(
      fmt::format("--predictions {} --method m --out {}", (s.root / "camera.jsonl").string(), out_jsonl.string())));
  ASSERT_EQ(rl.status, 0) << rl.output;
  const RunResult rm =
      RunCommand(s.Eval(fmt::format("--predictions {} --method m --out {}", meshes.string(), out_mesh.string())));
  ASSERT_EQ(rm.status, 0) << rm.output;
  for (int i = 0; i < s.n; ++i) {
    const auto a = Record(out_json, PredStore::Name(i), "m");
    const auto b = Record(out_jsonl, PredStore::Name(i), "m");
    const auto c = Record(out_mesh, PredStore::Name(i), "m");
    for (const char* k : {"translation_cm", "rotation_deg", "chamfer_cm", "scale", "co2", "iou_object"}) {
      SCOPED_TRACE(fmt::format("sample {} {}", i, k));
      EXPECT_NEAR(Value(b, k), Value(a, k), 1e-7 * std::max(1.0, std::abs(Value(a, k))));
      EXPECT_NEAR(Value(c, k), Value(a, k), 1e-4 * std::max(1.0, std::abs(Value(a, k))));
    }
    EXPECT_LT(Value(c, "registration_rms_mm"), 1e-3);  // posed copies: residual of the OBJ's rounding
    EXPECT_GT(Value(a, "rotation_deg"), 1.0);          // the figures compared are not trivially 0
  }
  // The store keeps them too: import-predictions as a stage, then evaluate the stage.
  const RunResult imp =
      RunCommand(fmt::format("{} import-predictions {} {} --stage phosa", kStoreTool, s.db.string(), json.string()));
  ASSERT_EQ(imp.status, 0) << imp.output;
  EXPECT_THAT(imp.output, HasSubstr("\"poses\": 3"));
  const fs::path out_stage = s.root / "out_stage";
  ASSERT_EQ(RunCommand(s.Eval(fmt::format("--methods phosa --out {}", out_stage.string()))).status, 0);
  for (int i = 0; i < s.n; ++i) {
    EXPECT_NEAR(Value(Record(out_stage, PredStore::Name(i), "phosa"), "translation_cm"),
                Value(Record(out_json, PredStore::Name(i), "m"), "translation_cm"), 1e-9);
  }
}

// One problem each: the validator names the sample and the problem and exits 3.
class Validator : public ::testing::Test {
 protected:
  PredStore s{"validate", 3};
  std::vector<nlohmann::json> Good() const {
    std::vector<nlohmann::json> e;
    for (int i = 0; i < s.n; ++i) e.push_back(PoseEntry(PredStore::Name(i), s.gt[i]));
    return e;
  }
  RunResult Validate(const fs::path& file) const {
    return RunCommand(fmt::format("{} validate {} --predictions {}", kEval, s.db.string(), file.string()));
  }
  void ExpectProblem(const fs::path& file, const std::string& sample, const std::string& message) const {
    const RunResult r = Validate(file);
    EXPECT_EQ(r.status, 3) << r.output;
    EXPECT_THAT(r.output, HasSubstr(sample + ": " + file.string()));
    EXPECT_THAT(r.output, HasSubstr(message));
  }
};

TEST_F(Validator, AValidFilePasses) {
  const RunResult r = Validate(s.WriteJson("good.json", Good()));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("3 entries accepted, 0 problems, 0 of 3 samples missing (coverage 1.0000); valid"));
}

TEST_F(Validator, MissingSample) {
  auto e = Good();
  e.pop_back();
  const RunResult r = Validate(s.WriteJson("missing.json", e));
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("toys/s2: missing"));
  EXPECT_THAT(r.output, HasSubstr("coverage 0.6667"));
}

TEST_F(Validator, ExtraSample) {
  auto e = Good();
  e.push_back(PoseEntry("toys/nope", s.gt[0]));
  ExpectProblem(s.WriteJson("extra.json", e), "toys/nope", "extra sample: the store has no sample of this name");
}

TEST_F(Validator, NanAndInfinity) {
  auto e = Good();
  e[1]["t"][2] = nullptr;  // how a writer without NaN support spells NaN
  const fs::path f = s.WriteJson("nan.json", e);
  ExpectProblem(f, "toys/s1", "/t/2: not a finite number (NaN/Infinity are refused), got null");
  // Python's json.dumps writes bare NaN / Infinity: refused per entry, not the whole file.
  std::string text = ReadFileToString(f);
  std::string row = fmt::format(
      "{{\"sample\": \"toys/s0\", \"frame\": \"body\", \"R\": [[1,0,0],[0,1,0],[0,0,1]], "
      "\"t\": [Infinity, 0, 0], \"s\": 1}}\n");
  WriteFileAtomic(s.root / "inf.jsonl", row);
  ExpectProblem(s.root / "inf.jsonl", "toys/s0",
                "/t/0: not a finite number (NaN/Infinity are refused), got \"Infinity\"");
}

TEST_F(Validator, NonOrthonormalRotation) {
  auto e = Good();
  e[0]["R"][0][0] = e[0]["R"][0][0].get<double>() * 1.2;
  ExpectProblem(s.WriteJson("orth.json", e), "toys/s0", "R is not orthonormal");
  auto m = Good();
  m[2]["R"] = {{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  ExpectProblem(s.WriteJson("mirror.json", m), "toys/s2", "R is a reflection");
}

TEST_F(Validator, NonPositiveScale) {
  auto e = Good();
  e[1]["s"] = -0.5;
  ExpectProblem(s.WriteJson("scale.json", e), "toys/s1", "scale s = -0.5 is not positive");
}

TEST_F(Validator, WrongVertexCountAndNotAPosedCopy) {
  const fs::path meshes = s.root / "bad_meshes";
  mesh::TriangleMesh fewer = mesh::MakeIcosphere(1, 0.1);
  mesh::WriteMesh(meshes / "toys" / "s0" / "object_mesh.obj", fewer);
  mesh::TriangleMesh bent = s.object.Transformed(s.gt[1]);
  bent.vertices.col(0) *= 1.3;  // same vertex count, not a similarity of the canonical mesh
  mesh::WriteMesh(meshes / "toys" / "s1" / "object_mesh.obj", bent);
  mesh::WriteMesh(meshes / "toys" / "s2" / "object_mesh.obj", s.object.Transformed(s.gt[2]));
  const RunResult r = Validate(meshes);
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr(fmt::format("toys/s0: {}: wrong vertex count: {} vertices, the store's object mesh "
                                              "(version 1) has {}",
                                              (meshes / "toys" / "s0" / "object_mesh.obj").string(),
                                              fewer.NumVertices(), s.object.NumVertices())));
  EXPECT_THAT(r.output, HasSubstr("toys/s1: "));
  EXPECT_THAT(r.output, HasSubstr("not a posed copy of the store's object mesh (version 1): registration residual"));
  EXPECT_THAT(r.output, Not(HasSubstr("toys/s2: ")));
}

TEST_F(Validator, FrameMismatch) {
  // Camera-frame poses in a file that says "body": the object lands ≈ 25 m from the body.
  auto e = Good();
  e[2] = PoseEntry(PredStore::Name(2), s.cam_from_body * s.gt[2]);
  ExpectProblem(s.WriteJson("frame.json", e), "toys/s2", "frame mismatch: the object is 2");
  // The same poses declared as camera frame are fine.
  std::vector<nlohmann::json> cam;
  for (int i = 0; i < s.n; ++i) cam.push_back(PoseEntry(PredStore::Name(i), s.cam_from_body * s.gt[i]));
  EXPECT_EQ(Validate(s.WriteJson("frame_ok.json", cam, "camera")).status, 0);
}

TEST_F(Validator, DuplicateEntries) {
  auto e = Good();
  e.push_back(PoseEntry(PredStore::Name(1), s.gt[0]));
  const fs::path f = s.WriteJson("dup.json", e);
  ExpectProblem(f, "toys/s1", fmt::format("duplicate entry (first at {}:predictions[1])", f.string()));
  // A duplicated sample is used by neither entry: evaluation counts it as not covered.
  const fs::path out = s.root / "dup_out";
  const RunResult r = RunCommand(
      s.Eval(fmt::format("--predictions {} --method d --out {} --require-coverage 0.9", f.string(), out.string())));
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_THAT(r.output, HasSubstr("coverage of d is 0.6667 (2 of 3 samples), below the required 0.9"));
}

TEST_F(Validator, MalformedFileIsAFatalErrorNamingIt) {
  WriteFileAtomic(s.root / "broken.json", "{\"frame\": \"body\", \"predictions\": [");
  const RunResult r = Validate(s.root / "broken.json");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr((s.root / "broken.json").string() + ": malformed JSON"));
  WriteFileAtomic(s.root / "noframe.json", "{\"predictions\": []}");
  EXPECT_THAT(Validate(s.root / "noframe.json").output, HasSubstr("expected an object with \"frame\""));
}

TEST(Predictions, CoverageBelowTheBoundFailsTheRunAndAtTheBoundPasses) {
  const PredStore s("coverage", 4);
  std::vector<nlohmann::json> e;
  for (int i = 0; i < 3; ++i) e.push_back(PoseEntry(PredStore::Name(i), s.gt[i]));  // 3 of 4
  const fs::path f = s.WriteJson("three.json", e);
  const RunResult low = RunCommand(
      s.Eval(fmt::format("--predictions {} --out {} --require-coverage 0.98", f.string(), (s.root / "a").string())));
  EXPECT_EQ(low.status, 4) << low.output;
  EXPECT_THAT(low.output, HasSubstr("coverage of three is 0.7500 (3 of 4 samples), below the required 0.98"));
  EXPECT_THAT(Record(s.root / "a", PredStore::Name(3), "three")["errors"][0].get<std::string>(),
              HasSubstr("no prediction for sample toys/s3"));
  const RunResult ok = RunCommand(
      s.Eval(fmt::format("--predictions {} --out {} --require-coverage 0.75", f.string(), (s.root / "b").string())));
  EXPECT_EQ(ok.status, 2) << ok.output;  // passes the bound; the missing sample is still "not computed"
  EXPECT_THAT(ok.output, Not(HasSubstr("below the required")));
}

TEST(Predictions, GatesFailOnAConstructedRegressionAndPassWithout) {
  const PredStore s("gates", 3);
  auto entries = [&](double shift) {
    std::vector<nlohmann::json> e;
    for (int i = 0; i < s.n; ++i) {
      geometry::Sim3 p = s.gt[i];
      p.translation.x() += shift;
      e.push_back(PoseEntry(PredStore::Name(i), p));
    }
    return e;
  };
  const fs::path good = s.WriteJson("m.json", entries(0.02));
  const fs::path out1 = s.root / "run1";
  const RunResult first = RunCommand(s.Eval(
      fmt::format("--predictions {} --out {} --fail-if 'translation_cm.mean > 3'", good.string(), out1.string())));
  ASSERT_EQ(first.status, 0) << first.output;
  // The same again against its own summary: no regression.
  const RunResult same =
      RunCommand(s.Eval(fmt::format("--predictions {} --out {} --baseline {} --tolerance 0.01", good.string(),
                                    (s.root / "run2").string(), (out1 / "summary.json").string())));
  EXPECT_EQ(same.status, 0) << same.output;
  // 2 cm → 4 cm: both gates fail with the offending figures; exit 3.
  const fs::path worse = s.root / "worse" / "m.json";
  fs::create_directories(worse.parent_path());
  fs::copy_file(s.WriteJson("m_worse.json", entries(0.04)), worse);
  const RunResult bad =
      RunCommand(s.Eval(fmt::format("--predictions {} --out {} --fail-if 'translation_cm.mean > 3' "
                                    "--fail-if 'm.rotation_deg.mean > 1 or m.translation_cm.median >= 3.5' "
                                    "--baseline {} --tolerance 0.01",
                                    worse.string(), (s.root / "run3").string(), (out1 / "summary.json").string())));
  EXPECT_EQ(bad.status, 3) << bad.output;
  EXPECT_THAT(bad.output,
              HasSubstr("gate failed: --fail-if 'translation_cm.mean > 3'\n  m: translation_cm.mean = 4 > 3"));
  EXPECT_THAT(bad.output, HasSubstr("m: translation_cm.median = 4 >= 3.5"));
  EXPECT_THAT(bad.output, HasSubstr("m: translation_cm.mean = 4, baseline 2 (+100%, tolerance 1%)"));
  const RunResult typo = RunCommand(s.Eval(fmt::format("--predictions {} --out {} --fail-if 'translation_cm.mean >> 3'",
                                                       good.string(), (s.root / "run4").string())));
  EXPECT_EQ(typo.status, 1) << typo.output;
  EXPECT_THAT(typo.output, HasSubstr("--fail-if 'translation_cm.mean >> 3'"));
}

TEST(Predictions, ContactPredictionsAndPairedComparison) {
  const PredStore s("contact", 3);  // annotated parts {3, 17} everywhere
  std::vector<nlohmann::json> e;
  const std::vector<std::vector<int>> predicted = {{3, 17}, {3, 5, 9}, {}};
  for (int i = 0; i < s.n; ++i) {
    nlohmann::json j = PoseEntry(PredStore::Name(i), s.gt[i]);
    j["contact_parts"] = predicted[i];
    e.push_back(j);
  }
  const fs::path f = s.WriteJson("c.json", e);
  const fs::path out = s.root / "out";
  const RunResult r = RunCommand(
      s.Eval(fmt::format("--methods coarse --predictions {} --method c --out {} --compare c,coarse --bootstrap 200",
                         f.string(), out.string())));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto a = Record(out, PredStore::Name(0), "c"), b = Record(out, PredStore::Name(1), "c"),
             c = Record(out, PredStore::Name(2), "c");
  EXPECT_DOUBLE_EQ(Value(a, "contact_f1"), 1.0);
  EXPECT_DOUBLE_EQ(Value(b, "contact_precision"), 1.0 / 3);  // TP 1, FP 2
  EXPECT_DOUBLE_EQ(Value(b, "contact_recall"), 0.5);         // FN 1
  EXPECT_DOUBLE_EQ(Value(b, "contact_f1"), 0.4);             // 2·1 / (2 + 2 + 1)
  EXPECT_DOUBLE_EQ(Value(c, "contact_precision"), 0.0);      // predicted nothing, truth has parts
  EXPECT_DOUBLE_EQ(Value(c, "contact_recall"), 0.0);
  const auto summary = ReadJsonFile(out / "summary.json");
  const auto& micro = summary["contact_micro"]["c"];
  EXPECT_DOUBLE_EQ(micro["precision"].get<double>(), 3.0 / 5);                                       // TP 3, FP 2
  EXPECT_DOUBLE_EQ(micro["recall"].get<double>(), 3.0 / 6);                                          // FN 3
  EXPECT_DOUBLE_EQ(summary["methods"]["c"]["contact_f1"]["mean"].get<double>(), (1 + 0.4 + 0) / 3);  // macro
  // c = ground truth beats coarse on every sample's translation: 3 wins, exact p = 2/2³.
  const auto& cmp = summary["comparisons"]["c vs coarse"]["translation_cm"];
  EXPECT_EQ(cmp["wins"], 3);
  EXPECT_EQ(cmp["losses"], 0);
  EXPECT_DOUBLE_EQ(cmp["wilcoxon_p"].get<double>(), 0.25);
  EXPECT_TRUE(summary["methods"]["c"]["translation_cm"].contains("mean_ci_low"));
  EXPECT_EQ(summary["verbs"].size(), 2u);  // hold, ride
  EXPECT_THAT(ReadFileToString(out / "report.md"), HasSubstr("## Paired comparison: c vs coarse"));
}

TEST(Predictions, HtmlReportRendersInHeadlessChromium) {
  const std::string chromium = hoi::testing::FindChromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup.sh installs it)";
  const PredStore s("html", 4);
  const fs::path out = s.root / "out";
  ASSERT_EQ(
      RunCommand(s.Eval(fmt::format("--methods coarse,ground_truth --out {} --bootstrap 100", out.string()))).status,
      0);
  const hoi::testing::RenderedPage page =
      hoi::testing::RenderInChromium(chromium, out / "report.html", s.root / "chromium-profile");
  ASSERT_EQ(page.run.status, 0) << page.run.output;
  ASSERT_TRUE(page.facts.is_object()) << page.run.output.substr(0, 2000);
  const nlohmann::json& facts = page.facts;
  // The leaderboard: both methods, laid out with a real size.
  bool leaderboard = false;
  for (const auto& t : facts["tables"]) {
    if (t["id"] == "leaderboard-table") {
      leaderboard = true;
      EXPECT_EQ(t["rows"], 2);
      EXPECT_GT(t["w"].get<int>(), 200);
      EXPECT_GT(t["h"].get<int>(), 30);
    }
  }
  EXPECT_TRUE(leaderboard) << facts.dump();
  std::map<std::string, nlohmann::json> plots;
  for (const auto& p : facts["plots"]) plots[p["id"].get<std::string>()] = p;
  for (const char* id :
       {"cdf-translation_cm", "cdf-rotation_deg", "cdf-chamfer_cm", "co2-vs-translation", "category-bars"}) {
    SCOPED_TRACE(id);
    ASSERT_TRUE(plots.count(id)) << facts.dump();
    EXPECT_GT(plots[id]["w"].get<int>(), 100);
    EXPECT_GT(plots[id]["h"].get<int>(), 50);
  }
  // Two CDF lines (one per method), drawn; 8 scatter points (4 samples × 2 methods); one bar per method.
  EXPECT_EQ(plots["cdf-translation_cm"]["marks"], 2);
  EXPECT_EQ(plots["cdf-translation_cm"]["drawn"], 2);
  EXPECT_EQ(plots["co2-vs-translation"]["marks"], 8);
  EXPECT_EQ(plots["co2-vs-translation"]["drawn"], 8);
  EXPECT_EQ(plots["category-bars"]["marks"], 2);
  EXPECT_EQ(plots["category-bars"]["drawn"], 2);
  // The leaderboard ranks by mean Co² (lower first), as summary.json has them.
  const auto summary = ReadJsonFile(out / "summary.json");
  const bool gt_first = summary["methods"]["ground_truth"]["co2"]["mean"].get<double>() <=
                        summary["methods"]["coarse"]["co2"]["mean"].get<double>();
  const std::string& dom = page.run.output;
  const std::size_t lb = dom.find("id=\"leaderboard-table\"");
  ASSERT_NE(lb, std::string::npos);
  EXPECT_EQ(dom.find("data-method=\"ground_truth\"", lb) < dom.find("data-method=\"coarse\"", lb), gt_first);
}

// hoikit's mannequin, written once for the human-prediction tests (the file is what --smplx-model takes).
struct MannequinModel {
  ScopedTempDir dir{"hoi_pred_cli_mannequin"};
  fs::path path = dir.path() / "mannequin.npz";
  body::SmplxModel model;
  MannequinModel() : model((body::WriteMannequinModel(path), body::SmplxModel::Load(path))) {}
};
const MannequinModel& Mannequin() {
  static const MannequinModel m;
  return m;
}

// A "smplx" entry in the dataset's key layout (body frame unless the file says otherwise).
nlohmann::json HumanEntry(const std::string& sample, const body::SmplxParams& p,
                          const std::optional<Eigen::Vector3d>& cam_trans) {
  nlohmann::json h = body::ParamsToJson(p, cam_trans.value_or(Eigen::Vector3d::Zero()));
  if (!cam_trans) h.erase("cam_trans");
  return {{"sample", sample}, {"smplx", h}};
}

// Mean distance of corresponding rows, mm (the test's own arithmetic).
double MeanRowDistanceMm(const geometry::Points& a, const geometry::Points& b) {
  return 1000 * (a - b).rowwise().norm().mean();
}

TEST(Predictions, SmplxHumanGivesExactMpjpeMpvpeAndProcrustesErrors) {
  const MannequinModel& mq = Mannequin();
  const PredStore s("human", 4, &mq.model);
  const body::SmplxParams& g = s.human_params;
  // s0: the reference body moved 5 cm along x (cam_trans + 5 cm, body frame).
  // s1: the reference parameters, no cam_trans (the forward pass is the body frame).
  // s2: the reference parameters in the camera frame with cam_trans c: a rigid motion of the body.
  // s3: the left elbow (body joint 18, pose entries 51–53) bent by 0.6 rad more.
  const Eigen::Vector3d c2(0.1, -0.2, 24.0);
  body::SmplxParams bent = g;
  bent.body_pose[3 * 17 + 1] += 0.6;
  const nlohmann::json doc_body = {
      {"frame", "body"},
      {"predictions",
       {HumanEntry(PredStore::Name(0), g, s.cam_trans + Eigen::Vector3d(0.05, 0, 0)),
        HumanEntry(PredStore::Name(1), g, std::nullopt), HumanEntry(PredStore::Name(3), bent, s.cam_trans)}}};
  nlohmann::json line2 = HumanEntry(PredStore::Name(2), g, c2);
  line2["frame"] = "camera";
  std::string jsonl;
  for (const auto& e : doc_body["predictions"]) {
    nlohmann::json l = e;
    l["frame"] = "body";
    jsonl += l.dump() + "\n";
  }
  jsonl += line2.dump() + "\n";
  WriteFileAtomic(s.root / "human.jsonl", jsonl);
  const fs::path out = s.root / "out";
  const RunResult r =
      RunCommand(s.Eval(fmt::format("--predictions {} --method h --smplx-model {} --out {} --human-samples 2000",
                                    (s.root / "human.jsonl").string(), mq.path.string(), out.string())));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto r0 = Record(out, PredStore::Name(0), "h"), r1 = Record(out, PredStore::Name(1), "h"),
             r2 = Record(out, PredStore::Name(2), "h"), r3 = Record(out, PredStore::Name(3), "h");
  EXPECT_NEAR(Value(r0, "human_mpjpe_mm"), 50.0, 1e-6);
  EXPECT_NEAR(Value(r0, "human_mpvpe_mm"), 50.0, 1e-6);
  EXPECT_NEAR(Value(r0, "human_pa_mpjpe_mm"), 0.0, 1e-6);
  EXPECT_NEAR(Value(r0, "human_pa_mpvpe_mm"), 0.0, 1e-6);
  for (const char* k : {"human_mpjpe_mm", "human_mpvpe_mm", "human_pa_mpjpe_mm", "human_pa_mpvpe_mm"}) {
    EXPECT_NEAR(Value(r1, k), 0.0, 1e-9) << k;
  }
  // The reference human's own silhouette against the mask drawn from it; 5 cm at 25 m (f = 1500)
  // is 3 px off.
  EXPECT_GT(Value(r1, "iou_human_pred"), 0.98);
  EXPECT_LT(Value(r0, "iou_human_pred"), Value(r1, "iou_human_pred") - 0.02);
  // Camera frame: body = cam_from_body⁻¹(F(g) + c2), computed here independently.
  const body::SmplxOutput fg = mq.model.Forward(g);
  geometry::Sim3 plus_c2;
  plus_c2.translation = c2;
  const geometry::Sim3 body_from_cam = s.cam_from_body.Inverse() * plus_c2;
  EXPECT_NEAR(Value(r2, "human_mpjpe_mm"),
              MeanRowDistanceMm(body_from_cam.Apply(fg.joints.topRows(22)), fg.joints.topRows(22)), 1e-6);
  EXPECT_GT(Value(r2, "human_mpjpe_mm"), 100.0);           // the rotated extrinsic moves the body far
  EXPECT_NEAR(Value(r2, "human_pa_mpjpe_mm"), 0.0, 1e-6);  // a rigid motion
  EXPECT_NEAR(Value(r2, "human_pa_mpvpe_mm"), 0.0, 1e-6);
  // The bent elbow: the errors of the 22 body joints by hand; Procrustes can only lower them.
  const body::SmplxOutput fb = mq.model.Forward(bent);
  const double mpjpe = MeanRowDistanceMm(fb.joints.topRows(22), fg.joints.topRows(22));
  EXPECT_NEAR(Value(r3, "human_mpjpe_mm"), mpjpe, 1e-9);
  EXPECT_NEAR(Value(r3, "human_mpvpe_mm"), MeanRowDistanceMm(fb.vertices, fg.vertices), 1e-9);
  EXPECT_GT(mpjpe, 2.0);  // of the 22 joints only the left wrist moves
  // Procrustes spreads the wrist's error over the joints: above 0, and at most the RMS error
  // before alignment (the least-squares fit cannot raise it; the mean error can rise).
  const double rms = 1000 * std::sqrt((fb.joints.topRows(22) - fg.joints.topRows(22)).rowwise().squaredNorm().mean());
  EXPECT_GT(Value(r3, "human_pa_mpjpe_mm"), 0.5);
  EXPECT_LE(Value(r3, "human_pa_mpjpe_mm"), rms);
  // A human-only prediction is covered (no pose error); the summary and reports carry the table.
  const auto summary = ReadJsonFile(out / "summary.json");
  EXPECT_EQ(summary["coverage"]["h"]["covered"], 4);
  EXPECT_NEAR(summary["methods"]["h"]["human_pa_mpjpe_mm"]["median"].get<double>(), 0.0, 1e-6);
  EXPECT_EQ(summary["config"]["smplx_model"], mq.path.string());
  EXPECT_THAT(ReadFileToString(out / "report.md"),
              HasSubstr("## Human (predicted SMPL-X against the sample's, means)"));
  EXPECT_THAT(ReadFileToString(out / "report.html"), HasSubstr("id=\"human-table\""));

  // Without --smplx-model and $HOI_SMPLX_MODEL: the mannequin, the same figures.
  const fs::path out2 = s.root / "out2";
  const RunResult m =
      RunCommand("env -u HOI_SMPLX_MODEL " +
                 s.Eval(fmt::format("--predictions {} --method h --out {} --no-record --human-samples 2000",
                                    (s.root / "human.jsonl").string(), out2.string())));
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(ReadJsonFile(out2 / "summary.json")["config"]["smplx_model"], "mannequin");
  EXPECT_NEAR(Value(Record(out2, PredStore::Name(3), "h"), "human_mpjpe_mm"), mpjpe, 1e-9);
  // A model file that is not there is a fatal error naming it.
  const RunResult bad = RunCommand(s.Eval(
      fmt::format("--predictions {} --method h --smplx-model {} --out {} --human-samples 2000",
                  (s.root / "human.jsonl").string(), (s.root / "none.npz").string(), (s.root / "out3").string())));
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("none.npz"));
}

TEST(Predictions, SmplxHumanValidation) {
  const MannequinModel& mq = Mannequin();
  const PredStore s("human_validate", 3, &mq.model);
  std::vector<nlohmann::json> e;
  for (int i = 0; i < s.n; ++i) e.push_back(HumanEntry(PredStore::Name(i), s.human_params, std::nullopt));
  e[0]["smplx"]["body_pose"] = std::vector<double>(62, 0.0);       // a wrong shape
  e[1]["smplx"]["root_pose"] = {{0.1, nullptr, 0.0}};              // NaN as a writer without NaN spells it
  e[2]["smplx"]["lhand_pose"] = {{0.1, 0.2, 0.3, 0.4, 0.5, 0.6}};  // PCA coefficients, not 45 axis-angles
  const fs::path f = s.WriteJson("human_bad.json", e);
  const RunResult r = RunCommand(fmt::format("{} validate {} --predictions {}", kEval, s.db.string(), f.string()));
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("toys/s0: " + f.string() + ":predictions[0]: smplx: /body_pose: has 62 values, expected 63"));
  EXPECT_THAT(
      r.output,
      HasSubstr("toys/s1: " + f.string() +
                ":predictions[1]: smplx: /root_pose/0/1: not a finite number (NaN/Infinity are refused), got null"));
  EXPECT_THAT(r.output, HasSubstr("toys/s2: " + f.string() +
                                  ":predictions[2]: smplx: key 'lhand_pose' has 6 values, expected 45"));
}

TEST(Predictions, PerVertexContactLabelsGivePrecisionRecallF1AgainstTheReferenceContact) {
  const PredStore s("vertex_contact", 3);
  // The reference contact, computed here: human vertices within 3 cm of the reference-posed
  // object's surface or inside it (the object overlaps the sphere).
  std::vector<std::vector<bool>> truth;
  for (int i = 0; i < s.n; ++i) {
    const mesh::TriangleMesh posed = s.object.Transformed(s.gt[i]);
    const geometry::MeshQuery q(posed.vertices, posed.faces);
    std::vector<bool> t(s.human.NumVertices());
    int count = 0;
    for (int v = 0; v < s.human.NumVertices(); ++v) {
      const Eigen::Vector3d p = s.human.vertices.row(v).transpose();
      t[v] = (q.Closest(p).point - p).norm() <= 0.03 || q.WindingNumberExact(p) > 0.5;
      count += t[v];
    }
    ASSERT_GT(count, 10) << "sample " << i;
    ASSERT_LT(count, s.human.NumVertices() / 2);
    truth.push_back(t);
  }
  auto labels = [](const std::vector<bool>& b) {
    nlohmann::json j = nlohmann::json::array();
    for (bool x : b) j.push_back(x ? 1 : 0);
    return j;
  };
  // s0 exact; s1: 4 contact vertices missed, 6 non-contact ones predicted (as probabilities);
  // s2: nothing predicted.
  std::vector<bool> p1 = truth[1];
  int missed = 0, extra = 0;
  for (std::size_t v = 0; v < p1.size(); ++v) {
    if (p1[v] && missed < 4) {
      p1[v] = false;
      ++missed;
    } else if (!p1[v] && !truth[1][v] && extra < 6 && v % 7 == 0) {
      p1[v] = true;
      ++extra;
    }
  }
  ASSERT_EQ(missed, 4);
  ASSERT_EQ(extra, 6);
  nlohmann::json l1 = nlohmann::json::array();
  for (bool x : p1) l1.push_back(x ? 0.75 : 0.2);
  const int t1 = static_cast<int>(std::count(truth[1].begin(), truth[1].end(), true));
  const fs::path f =
      s.WriteJson("vertices.json",
                  {{{"sample", PredStore::Name(0)}, {"contact_vertices", labels(truth[0])}},
                   {{"sample", PredStore::Name(1)}, {"contact_vertices", l1}},
                   {{"sample", PredStore::Name(2)}, {"contact_vertices", labels(std::vector<bool>(truth[2].size()))}}});
  const fs::path out = s.root / "out";
  const RunResult r = RunCommand(s.Eval(
      fmt::format("--predictions {} --method v --out {} --contact-vertex-threshold-cm 3", f.string(), out.string())));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto a = Record(out, PredStore::Name(0), "v"), b = Record(out, PredStore::Name(1), "v"),
             c = Record(out, PredStore::Name(2), "v");
  EXPECT_DOUBLE_EQ(Value(a, "contact_vertex_f1"), 1.0);
  EXPECT_DOUBLE_EQ(Value(b, "contact_vertex_tp"), t1 - 4);
  EXPECT_DOUBLE_EQ(Value(b, "contact_vertex_fp"), 6);
  EXPECT_DOUBLE_EQ(Value(b, "contact_vertex_fn"), 4);
  EXPECT_DOUBLE_EQ(Value(b, "contact_vertex_precision"), (t1 - 4.0) / (t1 + 2.0));
  EXPECT_DOUBLE_EQ(Value(b, "contact_vertex_recall"), (t1 - 4.0) / t1);
  EXPECT_DOUBLE_EQ(Value(b, "contact_vertex_f1"), 2.0 * (t1 - 4) / (2.0 * (t1 - 4) + 10));
  // DECO's geodesic error, over the human's surface (exact figures on constructed meshes in
  // libs/metrics/tests/contact_test.cc): exact labels 0 both ways; s1's six extra vertices
  // averaged over the 2 + t1 predicted ones (the rest are at 0), its four misses over t1; s2
  // predicts nothing, so P is every vertex (DECO's rule) and nothing is missed.
  EXPECT_DOUBLE_EQ(Value(a, "contact_vertex_geodesic_cm"), 0.0);
  EXPECT_DOUBLE_EQ(Value(a, "contact_vertex_geodesic_missed_cm"), 0.0);
  {
    std::vector<int> g1, p1v, g2;
    for (int v = 0; v < s.human.NumVertices(); ++v) {
      if (truth[1][v]) g1.push_back(v);
      if (p1[v]) p1v.push_back(v);
      if (truth[2][v]) g2.push_back(v);
    }
    const std::vector<double> to_g1 = geometry::FastMarchingDistances(s.human.vertices, s.human.faces, g1);
    const std::vector<double> to_p1 = geometry::FastMarchingDistances(s.human.vertices, s.human.faces, p1v);
    const std::vector<double> to_g2 = geometry::FastMarchingDistances(s.human.vertices, s.human.faces, g2);
    double extra_cm = 0, missed_cm = 0, all_cm = 0;
    for (int v : p1v) extra_cm += 100 * to_g1[v];
    for (int v : g1) missed_cm += 100 * to_p1[v];
    for (double d : to_g2) all_cm += 100 * d;
    EXPECT_GT(extra_cm, 6.0);  // six vertices, each at least a cm away
    EXPECT_NEAR(Value(b, "contact_vertex_geodesic_cm"), extra_cm / (t1 + 2), 1e-9);
    EXPECT_NEAR(Value(b, "contact_vertex_geodesic_missed_cm"), missed_cm / t1, 1e-9);
    EXPECT_NEAR(Value(c, "contact_vertex_geodesic_cm"), all_cm / s.human.NumVertices(), 1e-9);
    EXPECT_DOUBLE_EQ(Value(c, "contact_vertex_geodesic_missed_cm"), 0.0);
  }
  EXPECT_DOUBLE_EQ(Value(c, "contact_vertex_precision"), 0.0);  // P = ∅, G ≠ ∅ (docs/metrics.md §8)
  EXPECT_DOUBLE_EQ(Value(c, "contact_vertex_recall"), 0.0);
  EXPECT_DOUBLE_EQ(Value(c, "contact_vertex_f1"), 0.0);
  const auto summary = ReadJsonFile(out / "summary.json");
  EXPECT_NEAR(summary["methods"]["v"]["contact_vertex_geodesic_cm"]["mean"].get<double>(),
              (Value(a, "contact_vertex_geodesic_cm") + Value(b, "contact_vertex_geodesic_cm") +
               Value(c, "contact_vertex_geodesic_cm")) /
                  3,
              1e-9);
  EXPECT_THAT(ReadFileToString(out / "report.md"), HasSubstr("Geodesic (cm)↓"));
  EXPECT_THAT(ReadFileToString(out / "samples.csv"), HasSubstr("contact_vertex_geodesic_cm"));
  const int t0 = static_cast<int>(std::count(truth[0].begin(), truth[0].end(), true));
  const int t2 = static_cast<int>(std::count(truth[2].begin(), truth[2].end(), true));
  const auto& micro = summary["contact_vertex_micro"]["v"];
  EXPECT_DOUBLE_EQ(micro["precision"].get<double>(), (t0 + t1 - 4.0) / (t0 + t1 + 2.0));
  EXPECT_DOUBLE_EQ(micro["recall"].get<double>(), (t0 + t1 - 4.0) / (t0 + t1 + t2));
  // The threshold matters: at 0 only the vertices inside the object count, fewer than at 3 cm.
  const RunResult r0 =
      RunCommand(s.Eval(fmt::format("--predictions {} --method v --out {} --no-record "
                                    "--contact-vertex-threshold-cm 0",
                                    f.string(), (s.root / "o0").string())));
  ASSERT_EQ(r0.status, 0) << r0.output;
  EXPECT_LT(Value(Record(s.root / "o0", PredStore::Name(0), "v"), "contact_vertex_precision"), 1.0);
  // The validator checks the label count against the human mesh.
  const fs::path short_file =
      s.WriteJson("short.json", {{{"sample", PredStore::Name(0)}, {"contact_vertices", {1, 0, 1}}},
                                 {{"sample", PredStore::Name(1)}, {"contact_vertices", labels(truth[1])}},
                                 {{"sample", PredStore::Name(2)}, {"contact_vertices", {0.5, 2.0}}}});
  const RunResult v =
      RunCommand(fmt::format("{} validate {} --predictions {}", kEval, s.db.string(), short_file.string()));
  EXPECT_EQ(v.status, 3) << v.output;
  EXPECT_THAT(v.output,
              HasSubstr(fmt::format("toys/s0: {}:predictions[0]: wrong vertex count: contact_vertices has 3 labels, "
                                    "the sample's human mesh has {} vertices",
                                    short_file.string(), s.human.NumVertices())));
  EXPECT_THAT(v.output, HasSubstr("toys/s2: " + short_file.string() +
                                  ":predictions[2]: contact_vertices[1] = 2 is outside [0, 1]"));
  EXPECT_THAT(v.output, Not(HasSubstr("toys/s1: ")));
  // import-predictions keeps the labels; the stage scores as the file did.
  const RunResult imp =
      RunCommand(fmt::format("{} import-predictions {} {} --stage v", kStoreTool, s.db.string(), f.string()));
  EXPECT_EQ(imp.status, 0) << imp.output;
  EXPECT_THAT(imp.output, HasSubstr("\"contact_vertices\": 3"));
  EXPECT_THAT(imp.output, HasSubstr("\"poses\": 0"));
  const fs::path out_stage = s.root / "out_stage";
  ASSERT_EQ(RunCommand(s.Eval(fmt::format("--methods v --out {} --no-record --contact-vertex-threshold-cm 3",
                                          out_stage.string())))
                .status,
            0);
  EXPECT_DOUBLE_EQ(Value(Record(out_stage, PredStore::Name(1), "v"), "contact_vertex_f1"),
                   Value(b, "contact_vertex_f1"));
}

// hoi-store import-predictions keeps humans, contact parts and per-vertex labels beside the poses;
// hoi-eval --methods STAGE then gives every figure the file gave, and an entry whose labels do not
// fit the human mesh is refused whole at import, naming the file and line.
TEST(Predictions, ImportedHumansAndContactsScoreFromTheStoreAsFromTheFile) {
  const MannequinModel& mq = Mannequin();
  const PredStore s("import_kept", 4, &mq.model);
  const body::SmplxParams& g = s.human_params;
  body::SmplxParams bent = g;
  bent.body_pose[3 * 17 + 1] += 0.6;
  const int nv = s.human.NumVertices();
  auto labels = [&](int every) {
    nlohmann::json j = nlohmann::json::array();
    for (int v = 0; v < nv; ++v) j.push_back(every > 0 && v % every == 0 ? 0.9 : 0.1);
    return j;
  };
  geometry::Sim3 shifted = s.gt[0];
  shifted.translation.x() += 0.1;
  // s0: body frame, pose, human, parts, labels; s1: camera frame (pose and human), no labels
  // contact; s2: contact parts only (none); s3: labels of the wrong count (refused at import).
  nlohmann::json e0 = HumanEntry(PredStore::Name(0), g, s.cam_trans + Eigen::Vector3d(0.05, 0, 0));
  e0.update(store::Sim3ToJson(shifted));
  e0["frame"] = "body";
  e0["contact_parts"] = {3, 5};
  e0["contact_vertices"] = labels(13);
  nlohmann::json e1 = HumanEntry(PredStore::Name(1), bent, Eigen::Vector3d(0.1, -0.2, 24.0));
  e1.update(store::Sim3ToJson(s.cam_from_body * s.gt[1]));
  e1["frame"] = "camera";
  e1["contact_vertices"] = labels(0);
  const nlohmann::json e2 = {
      {"sample", PredStore::Name(2)}, {"frame", "body"}, {"contact_parts", nlohmann::json::array()}};
  nlohmann::json e3 = PoseEntry(PredStore::Name(3), s.gt[3]);
  e3["frame"] = "body";
  e3["contact_vertices"] = {1, 0, 1};
  const fs::path f = s.root / "m.jsonl";
  WriteFileAtomic(f, e0.dump() + "\n" + e1.dump() + "\n" + e2.dump() + "\n" + e3.dump() + "\n");
  const std::string common = fmt::format("--smplx-model {} --human-samples 2000 --no-record", mq.path.string());
  const fs::path out_file = s.root / "out_file", out_store = s.root / "out_store";
  const RunResult rf =
      RunCommand(s.Eval(fmt::format("--predictions {} --method m --out {} {}", f.string(), out_file.string(), common)));
  EXPECT_EQ(rf.status, 2) << rf.output;  // s3's labels: not computed

  const std::string before = [&] {
    store::AnnotationStore st = store::AnnotationStore::Open(s.db, {.readonly = true});
    return st.ContentDump();
  }();
  const RunResult imp =
      RunCommand(fmt::format("{} import-predictions {} {} --stage m", kStoreTool, s.db.string(), f.string()));
  EXPECT_EQ(imp.status, 3) << imp.output;
  EXPECT_THAT(imp.output, HasSubstr(fmt::format("{}:4: wrong vertex count: contact_vertices has 3 labels, the sample's "
                                                "human mesh has {} vertices (sample toys/s3)",
                                                f.string(), nv)));
  for (const char* k :
       {"\"poses\": 2", "\"humans\": 2", "\"contact_parts\": 2", "\"contact_vertices\": 2", "\"entries\": 3"})
    EXPECT_THAT(imp.output, HasSubstr(k));
  {
    store::AnnotationStore st = store::AnnotationStore::Open(s.db, {.readonly = true});
    EXPECT_FALSE(st.LatestPose(PredStore::Name(3), "m").has_value());  // nothing of the refused entry
    EXPECT_FALSE(store::LatestStagePrediction(st, PredStore::Name(3), "m").has_value());
    EXPECT_FALSE(st.LatestPose(PredStore::Name(2), "m").has_value());
    EXPECT_EQ(store::LatestStagePrediction(st, PredStore::Name(2), "m")->contact_parts, std::vector<int>{});
    EXPECT_NE(st.ContentDump(), before);
  }
  const RunResult rs = RunCommand(s.Eval(fmt::format("--methods m --out {} {}", out_store.string(), common)));
  EXPECT_EQ(rs.status, 2) << rs.output;  // s3: no pose of stage m
  for (int i = 0; i < 3; ++i) {
    const auto a = Record(out_file, PredStore::Name(i), "m"), b = Record(out_store, PredStore::Name(i), "m");
    ASSERT_EQ(a["values"].size(), b["values"].size()) << a.dump() << "\n" << b.dump();
    for (const auto& [k, v] : a["values"].items()) {
      SCOPED_TRACE(fmt::format("sample {} {}", i, k));
      EXPECT_NEAR(Value(b, k), v.get<double>(), 1e-12 * std::max(1.0, std::abs(v.get<double>())));
    }
  }
  // The figures compared are the human and contact ones, and not trivially 0.
  const auto s0 = Record(out_store, PredStore::Name(0), "m"), s1 = Record(out_store, PredStore::Name(1), "m");
  EXPECT_NEAR(Value(s0, "human_mpjpe_mm"), 50.0, 1e-6);
  EXPECT_GT(Value(s1, "human_pa_mpjpe_mm"), 0.5);
  EXPECT_NEAR(Value(s0, "translation_cm"), 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(Value(s0, "contact_precision"), 0.5);
  EXPECT_GT(Value(s0, "contact_vertex_fp"), 10);
  EXPECT_DOUBLE_EQ(Value(s1, "contact_vertex_tp"), 0);
  EXPECT_DOUBLE_EQ(Value(Record(out_store, PredStore::Name(2), "m"), "contact_recall"), 0.0);
  const auto summary = ReadJsonFile(out_store / "summary.json");
  EXPECT_EQ(summary["coverage"]["m"]["covered"], 3);
  EXPECT_EQ(summary["config"]["smplx_model"], mq.path.string());
}

// Bad entries are refused one by one at import, naming the file and line (or mesh file), and
// nothing of a refused entry reaches the store; the good ones are kept.
TEST(Predictions, ImportRefusesNanAndWrongVertexCountsNamingTheEntryAndKeepsNothingOfThem) {
  const PredStore s("import_refused", 3);
  const int nv = s.human.NumVertices();
  nlohmann::json good = PoseEntry(PredStore::Name(1), s.gt[1]);
  good["frame"] = "body";
  good["contact_vertices"] = std::vector<int>(nv, 0);
  nlohmann::json nan_human = PoseEntry(PredStore::Name(0), s.gt[0]);
  nan_human["frame"] = "body";
  nan_human["smplx"] = {{"root_pose", {0.1, 0.2, 0.3}}};
  std::string line0 = nan_human.dump();
  line0.replace(line0.find("0.2"), 3, "NaN");  // Python's json.dumps of float('nan')
  const fs::path f = s.root / "bad.jsonl";
  WriteFileAtomic(f, line0 + "\n" + good.dump() + "\n");
  const RunResult imp =
      RunCommand(fmt::format("{} import-predictions {} {} --stage m", kStoreTool, s.db.string(), f.string()));
  EXPECT_EQ(imp.status, 3) << imp.output;
  EXPECT_THAT(imp.output,
              HasSubstr(f.string() + ":1: smplx: /root_pose/1: not a finite number (NaN/Infinity are refused)"));
  EXPECT_THAT(imp.output, HasSubstr("(sample toys/s0)"));
  EXPECT_THAT(imp.output, HasSubstr("\"poses\": 1"));
  EXPECT_THAT(imp.output, HasSubstr("\"contact_vertices\": 1"));
  // A posed-mesh folder whose mesh has the wrong vertex count.
  const fs::path meshes = s.root / "meshes";
  mesh::WriteMesh(meshes / "toys" / "s2" / "object_mesh.obj", mesh::MakeIcosphere(1, 0.1));
  const RunResult imp2 =
      RunCommand(fmt::format("{} import-predictions {} {} --stage m", kStoreTool, s.db.string(), meshes.string()));
  EXPECT_EQ(imp2.status, 3) << imp2.output;
  EXPECT_THAT(imp2.output, HasSubstr((meshes / "toys" / "s2" / "object_mesh.obj").string() + ": wrong vertex count"));
  EXPECT_THAT(imp2.output, HasSubstr("\"poses\": 0"));
  store::AnnotationStore st = store::AnnotationStore::Open(s.db, {.readonly = true});
  for (int i : {0, 2}) {
    EXPECT_FALSE(st.LatestPose(PredStore::Name(i), "m").has_value()) << i;
    EXPECT_FALSE(store::LatestStagePrediction(st, PredStore::Name(i), "m").has_value()) << i;
  }
  EXPECT_TRUE(st.LatestPose(PredStore::Name(1), "m").has_value());
  EXPECT_EQ(store::LatestStagePrediction(st, PredStore::Name(1), "m")->contact_vertex_count, nv);
}

TEST(Predictions, SymmetricObjectTurnedByItsSymmetryScoresZeroOnlyWithSymmetry) {
  // A square box (4-fold about its z axis, centred: the canonical centroid is the origin).
  const mesh::TriangleMesh box = mesh::MakeBox({0.08, 0.08, 0.2});
  const PredStore s("symmetry", 2, nullptr, &box);
  std::vector<nlohmann::json> e;
  for (int i = 0; i < s.n; ++i) {
    geometry::Sim3 p = s.gt[i];
    p.rotation = s.gt[i].rotation * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    e.push_back(PoseEntry(PredStore::Name(i), p));
  }
  const fs::path f = s.WriteJson("turned.json", e);
  WriteFileAtomic(s.root / "sym.json", R"({"toys": {"axis": [0, 0, 1], "order": 4}})");
  const fs::path with = s.root / "with", without = s.root / "without";
  ASSERT_EQ(RunCommand(s.Eval(fmt::format("--predictions {} --method t --out {} --no-record --symmetry {}", f.string(),
                                          with.string(), (s.root / "sym.json").string())))
                .status,
            0);
  ASSERT_EQ(
      RunCommand(s.Eval(fmt::format("--predictions {} --method t --out {} --no-record", f.string(), without.string())))
          .status,
      0);
  for (int i = 0; i < s.n; ++i) {
    EXPECT_NEAR(Value(Record(with, PredStore::Name(i), "t"), "rotation_deg"), 0.0, 1e-6);
    EXPECT_NEAR(Value(Record(with, PredStore::Name(i), "t"), "mssd_cm"), 0.0, 1e-7);
    EXPECT_NEAR(Value(Record(without, PredStore::Name(i), "t"), "rotation_deg"), 90.0, 1e-6);
    EXPECT_GT(Value(Record(without, PredStore::Name(i), "t"), "mssd_cm"), 5.0);
  }
}

}  // namespace
