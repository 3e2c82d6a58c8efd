#include "gui_fixture.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hoi/body/mannequin.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/npz.h"
#include "hoi/image/image.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/sample_masks.h"

namespace hoi::gui_test {

namespace fs = std::filesystem;

mesh::TriangleMesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n) {
  mesh::TriangleMesh m;
  std::vector<Eigen::Vector3d> verts;
  std::vector<Eigen::Vector3i> faces;
  // Six sides: fixed axis, sign; a grid of (n+1)² vertices each (shared edges duplicated).
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int base = static_cast<int>(verts.size());
      for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
          Eigen::Vector3d p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = lo[u] + (hi[u] - lo[u]) * i / n;
          p[v] = lo[v] + (hi[v] - lo[v]) * j / n;
          verts.push_back(p);
        }
      }
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const int a = base + j * (n + 1) + i, b = a + 1, c = a + (n + 1), d = c + 1;
          // u × v points along +axis: counter-clockwise seen from +axis for side 1.
          if (side) {
            faces.push_back({a, b, d});
            faces.push_back({a, d, c});
          } else {
            faces.push_back({a, d, b});
            faces.push_back({a, c, d});
          }
        }
      }
    }
  }
  m.vertices.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = verts[i].transpose();
  m.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) m.faces.row(static_cast<Eigen::Index>(i)) = faces[i].transpose();
  return m;
}

namespace {

void Append(mesh::TriangleMesh& into, std::vector<int>& parts, const mesh::TriangleMesh& box, int part) {
  const int off = into.NumVertices();
  mesh::TriangleMesh out;
  out.vertices.resize(off + box.NumVertices(), 3);
  if (off) out.vertices.topRows(off) = into.vertices;
  out.vertices.bottomRows(box.NumVertices()) = box.vertices;
  out.faces.resize(into.NumFaces() + box.NumFaces(), 3);
  if (into.NumFaces()) out.faces.topRows(into.NumFaces()) = into.faces;
  out.faces.bottomRows(box.NumFaces()) = box.faces.array() + off;
  into = out;
  parts.insert(parts.end(), box.NumVertices(), part);
}

void WriteJson(const fs::path& p, const nlohmann::json& j) { WriteJsonFile(p, j); }

}  // namespace

GuiFixture MakeGuiFixture(const fs::path& root, int num_samples, const mesh::TriangleMesh* human, int human_from) {
  GuiFixture fx;
  fx.root = root;
  fs::remove_all(root);
  fs::create_directories(root / "dataset" / "box");
  fx.store = root / "store.hoidb";
  fx.part_map = root / "part_map.json";
  fx.templates = root / "templates";
  fx.cam_trans = Eigen::Vector3d(0.0, 0.05, 4.0);

  // Humanoid in the body frame (metres, y down as in the camera).
  std::vector<int> parts;
  mesh::TriangleMesh& h = fx.human_body;
  Append(h, parts, MakeBox({-0.1, -0.86, -0.1}, {0.1, -0.64, 0.1}, 4), body::PartId("head"));
  Append(h, parts, MakeBox({-0.2, -0.62, -0.12}, {0.2, 0.0, 0.12}, 6), body::PartId("torso"));
  Append(h, parts, MakeBox({0.22, -0.6, -0.05}, {0.31, -0.02, 0.05}, 4), body::PartId("left_upper_arm"));
  Append(h, parts, MakeBox({-0.31, -0.6, -0.05}, {-0.22, -0.02, 0.05}, 4), body::PartId("right_upper_arm"));
  Append(h, parts, MakeBox({0.03, 0.02, -0.08}, {0.18, 0.86, 0.08}, 5), body::PartId("left_upper_leg"));
  Append(h, parts, MakeBox({-0.18, 0.02, -0.08}, {-0.03, 0.86, 0.08}, 5), body::PartId("right_upper_leg"));
  fx.part_of_vertex = Eigen::Map<Eigen::VectorXi>(parts.data(), static_cast<Eigen::Index>(parts.size()));
  for (int p : parts) HOI_CHECK(p >= 0, "fixture: unknown part name");

  body::PartMap pm;
  pm.version = "hoikit-partmap/1:gui-test-humanoid";
  pm.part_of_vertex = fx.part_of_vertex;
  body::WritePartMap(fx.part_map, pm);

  const int width = 640, height = 480;
  const double f = 1000, cx = 320, cy = 240;
  camera::PinholeCamera cam;
  cam.width = width, cam.height = height, cam.fx = cam.fy = f, cam.cx = cx, cam.cy = cy;
  geometry::Sim3 world_from_body;
  world_from_body.translation = fx.cam_trans;
  for (int s = 0; s < num_samples; ++s) {
    const mesh::TriangleMesh& sample_body = (human && s >= human_from) ? *human : h;
    const mesh::TriangleMesh human_world = sample_body.Transformed(world_from_body);
    const std::string id = "s" + std::string(s < 10 ? "00" : "0") + std::to_string(s);
    const fs::path dir = root / "dataset" / "box" / id;
    fs::create_directories(dir);
    // Coarse (= canonical) object: a 30 cm box right of the human; the truth is shifted.
    mesh::TriangleMesh obj = MakeBox({0.42, -0.45, -0.15}, {0.72, -0.15, 0.15}, 4);
    obj.colors.resize(obj.NumVertices(), 3);
    for (int v = 0; v < obj.NumVertices(); ++v) {
      obj.colors.row(v) << 0.2f + 0.6f * static_cast<float>(v % 7) / 6.0f, 0.5f, 0.9f - 0.1f * (v % 3);
    }
    geometry::Sim3 truth;
    truth.translation = Eigen::Vector3d(0.06 + 0.01 * s, 0.03, 0.0);
    fx.truth.push_back(truth);
    const mesh::TriangleMesh obj_truth_world = obj.Transformed(world_from_body * truth);

    // Photo: a textured background with the shaded scene; masks from the z-buffer.
    cv::Mat bg(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        bg.at<cv::Vec3b>(y, x) = cv::Vec3b(90 + (x * 7 + y * 3) % 40, 110 + (y / 8) % 30, 80 + s * 20);
    const cv::Mat photo = camera::RenderShaded(cam, {&human_world, &obj_truth_world}, bg,
                                               {cv::Vec3b(220, 180, 150), cv::Vec3b(80, 140, 220)});
    const camera::MultiRasterBuffers rb = camera::RasterizeMany(cam, {&human_world, &obj_truth_world});
    cv::Mat person = rb.mesh_id == 0, object = rb.mesh_id == 1;
    image::WriteImage(dir / "image.jpg", photo);
    image::WriteImage(dir / "person_mask.png", person);
    image::WriteImage(dir / "object_mask.png", object);
    mesh::WriteMesh(dir / "h_mesh.obj", sample_body);
    mesh::WriteMesh(dir / "obj_pcd_h_align.obj", obj);
    nlohmann::json params;
    params["root_pose"] = std::vector<double>(3, 0.0);
    params["body_pose"] = std::vector<double>(63, 0.0);
    params["lhand_pose"] = std::vector<double>(45, 0.0);
    params["rhand_pose"] = std::vector<double>(45, 0.0);
    params["jaw_pose"] = std::vector<double>(3, 0.0);
    params["shape"] = std::vector<double>(10, 0.0);
    params["expr"] = std::vector<double>(10, 0.0);
    params["cam_trans"] = {fx.cam_trans.x(), fx.cam_trans.y(), fx.cam_trans.z()};
    params["focal"] = {f, f};
    params["princpt"] = {cx, cy};
    WriteJson(dir / "smplx_parameters.json", params);
    WriteJson(dir / "calibration.json", {{"K", {{f, 0, cx}, {0, f, cy}, {0, 0, 1}}}});
    const cv::Rect ob = cv::boundingRect(object), hb = cv::boundingRect(person);
    WriteJson(dir / "box_annotation.json", {{"obj", {ob.x, ob.y, ob.x + ob.width - 1, ob.y + ob.height - 1}},
                                            {"human", {hb.x, hb.y, hb.x + hb.width - 1, hb.y + hb.height - 1}}});
    fx.samples.push_back("box/" + id);
  }

  store::OpenOptions create;
  create.create = true;
  store::AnnotationStore st = store::AnnotationStore::Open(fx.store, create);
  const store::ImportReport report = store::ImportDataset(st, root / "dataset");
  std::string failures;
  for (const auto& fl : report.failed) failures += fl.file + ": " + fl.reason + "; ";
  HOI_CHECK(report.imported == num_samples, "fixture: imported {} of {} samples: {}", report.imported, num_samples,
            failures);
  for (int s = 0; s < num_samples; ++s) {
    st.AddPose(fx.samples[s], store::kStageGroundTruth, fx.truth[s], store::Author::Annotator("fixture"));
  }

  // Template library: two boxes for category "box".
  fs::create_directories(fx.templates / "box");
  mesh::WriteMesh(fx.templates / "box" / "cube.obj", MakeBox({-0.15, -0.15, -0.15}, {0.15, 0.15, 0.15}, 2));
  mesh::WriteMesh(fx.templates / "box" / "tall.obj", MakeBox({-0.1, -0.3, -0.1}, {0.1, 0.3, 0.1}, 2));
  return fx;
}

SmplxTestBody WriteSmplxTestBody(const fs::path& dir) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  SmplxTestBody out;
  out.npz = WriteSmplxModelWithVertices(dir / "smplx_10475.npz", 10475);
  out.body = body::SmplxModel::Load(out.npz).PosedMesh(body::SmplxParams{});
  out.body.vertices.col(1) *= -1.0;  // SMPL-X's y up, z forward -> the fixture's y down, facing the camera
  out.body.vertices.col(2) *= -1.0;
  return out;
}

fs::path WriteSmplxModelWithVertices(const fs::path& npz_path, int num_vertices) {
  const fs::path mannequin = npz_path.parent_path() / (npz_path.stem().string() + ".mannequin.npz");
  body::WriteMannequinModel(mannequin);
  const NpzFile in = NpzFile::Read(mannequin);
  const NpyArray& f = in.Get("f");
  const std::int64_t V = in.Get("v_template").shape[0], F = f.shape[0];
  const std::int64_t added = num_vertices - V;
  HOI_CHECK(added >= 0 && added <= F, "fixture: cannot make {} vertices from the mannequin's {} ({} faces)",
            num_vertices, V, F);
  std::vector<std::int64_t> faces = f.ToInt64s();
  // Face k < added is split at its centroid (vertex V + k) into three.
  std::vector<std::int64_t> new_faces = faces;
  for (std::int64_t k = 0; k < added; ++k) {
    const std::int64_t a = faces[3 * k], b = faces[3 * k + 1], c = faces[3 * k + 2], n = V + k;
    new_faces[3 * k + 2] = n;
    new_faces.insert(new_faces.end(), {b, c, n, c, a, n});
  }
  std::vector<std::pair<std::string, NpyArray>> out;
  for (const std::string& key : in.Keys()) {
    const NpyArray& arr = in.Get(key);
    if (key == "f" || key == "ft") {
      std::vector<std::uint32_t> u(new_faces.begin(), new_faces.end());
      out.emplace_back(key, NpyArray::FromUInt32s({static_cast<std::int64_t>(u.size() / 3), 3}, u));
    } else if (key == "v_template" || key == "weights" || key == "posedirs" || key == "shapedirs" || key == "vt") {
      // Per-vertex rows: a centroid vertex gets the mean of its face's corners.
      const std::vector<double> v = arr.ToDoubles();
      const std::int64_t row = static_cast<std::int64_t>(v.size()) / V;
      std::vector<double> grown = v;
      grown.resize(static_cast<std::size_t>((V + added) * row));
      for (std::int64_t k = 0; k < added; ++k)
        for (std::int64_t j = 0; j < row; ++j)
          grown[(V + k) * row + j] =
              (v[faces[3 * k] * row + j] + v[faces[3 * k + 1] * row + j] + v[faces[3 * k + 2] * row + j]) / 3.0;
      std::vector<std::int64_t> shape = arr.shape;
      shape[0] = V + added;
      if (arr.type == NpyType::kFloat32) {
        std::vector<float> fl(grown.begin(), grown.end());
        out.emplace_back(key, NpyArray::FromFloats(shape, fl));
      } else {
        out.emplace_back(key, NpyArray::FromDoubles(shape, grown));
      }
    } else if (key == "J_regressor") {
      const std::vector<double> v = arr.ToDoubles();  // 55 × V
      const std::int64_t rows = arr.shape[0];
      std::vector<double> grown(static_cast<std::size_t>(rows * (V + added)), 0.0);
      for (std::int64_t r = 0; r < rows; ++r)
        for (std::int64_t c = 0; c < V; ++c) grown[r * (V + added) + c] = v[r * V + c];
      out.emplace_back(key, NpyArray::FromDoubles({rows, V + added}, grown));
    } else {
      out.emplace_back(key, arr);
    }
  }
  WriteNpz(npz_path, out, NpzCompression::kDeflate);
  fs::remove(mannequin);
  return npz_path;
}

void SaveMaskAndContacts(const fs::path& store, const std::string& sample, const std::string& annotator,
                         const std::vector<int>& parts) {
  auto st = store::AnnotationStore::Open(store);
  const store::MaskCanvas canvas = store::LoadCurrentMaskCanvas(st, sample, st.GetAssets(sample), "object");
  HOI_CHECK(!canvas.mask.empty(), "{}: {} has no object mask to save", store.string(), sample);
  std::vector<std::uint8_t> png;
  HOI_CHECK(cv::imencode(".png", canvas.mask, png), "{}: cannot encode the mask of {}", store.string(), sample);
  st.AddMaskVersion(sample, "object", png, annotator, canvas.offset_x, canvas.offset_y);
  st.SetContactParts(sample, parts, "gui-fixture/1", store::Author::Annotator(annotator));
}

}  // namespace hoi::gui_test
