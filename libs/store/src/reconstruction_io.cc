#include "hoi/store/reconstruction_io.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/log.h"
#include "hoi/geometry/registration.h"
#include "hoi/image/image.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"
#include "store_internal.h"

namespace hoi::store {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kReconFormat = "hoikit-recon/1";
constexpr const char* kMeshNames[] = {"object_mesh.obj", "object_mesh.ply"};

void WritePng(const fs::path& file, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  HOI_CHECK(cv::imencode(".png", image, bytes), "{}: PNG encoding failed", file.string());
  WriteFileAtomic(file, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// BGRA cut-out of the canvas (see reconstruction_io.h); `out_of_frame` gets 255 where the mask
// lies beyond the photo.
cv::Mat CutOut(const cv::Mat& photo_rgb, const MaskCanvas& canvas, cv::Mat* out_of_frame) {
  const cv::Mat& m = canvas.mask;
  cv::Mat bgra(m.size(), CV_8UC4, cv::Scalar(0, 0, 0, 0));
  *out_of_frame = cv::Mat::zeros(m.size(), CV_8UC1);
  for (int cy = 0; cy < m.rows; ++cy) {
    for (int cx = 0; cx < m.cols; ++cx) {
      if (m.at<std::uint8_t>(cy, cx) == 0) continue;
      const int x = cx + canvas.offset_x, y = cy + canvas.offset_y;
      if (x >= 0 && y >= 0 && x < photo_rgb.cols && y < photo_rgb.rows) {
        const cv::Vec3b rgb = photo_rgb.at<cv::Vec3b>(y, x);
        bgra.at<cv::Vec4b>(cy, cx) = cv::Vec4b(rgb[2], rgb[1], rgb[0], 255);
      } else {
        bgra.at<cv::Vec4b>(cy, cx) = cv::Vec4b(255, 0, 255, 128);
        out_of_frame->at<std::uint8_t>(cy, cx) = 255;
      }
    }
  }
  return bgra;
}

json BoxJson(const std::optional<std::array<double, 4>>& box, double dx = 0, double dy = 0) {
  if (!box) return nullptr;
  return json{(*box)[0] + dx, (*box)[1] + dy, (*box)[2] + dx, (*box)[3] + dy};
}

json ExportSample(const AnnotationStore& store, const Sample& s, const fs::path& root) {
  const SampleAssets a = store.GetAssets(s.name);
  const std::string folder = s.category + "/" + s.sample_id;
  const fs::path dir = root / s.category / s.sample_id;
  fs::create_directories(dir);
  HOI_CHECK(!a.image.empty(), "export-recon: sample {} has no photo", s.name);
  const fs::path photo_file = store.Resolve(a.image);
  HOI_CHECK(fs::is_regular_file(photo_file), "export-recon: sample {}: photo {} is missing", s.name,
            photo_file.string());
  const cv::Mat photo = image::ReadRgb(photo_file);
  const std::string image_name = "image" + photo_file.extension().string();
  WriteFileAtomic(dir / image_name, ReadFileToString(photo_file));

  const MaskCanvas canvas = LoadCurrentMaskCanvas(store, s.name, a, "object");
  HOI_CHECK(!canvas.mask.empty(), "export-recon: sample {} has no object mask", s.name);
  WritePng(dir / "object_mask_canvas.png", canvas.mask);
  WritePng(dir / "object_mask.png",
           CropMaskCanvas(canvas.mask, canvas.offset_x, canvas.offset_y, a.image_width, a.image_height));
  cv::Mat out_of_frame;
  WritePng(dir / "object_rgba.png", CutOut(photo, canvas, &out_of_frame));
  WritePng(dir / "object_out_of_frame.png", out_of_frame);

  json tmpl = nullptr;
  if (const auto t = store.LatestTemplate(s.name)) {
    tmpl = json{{"template_path", t->template_path}, {"annotator", t->annotator}, {"file", nullptr}};
    if (!t->template_sha256.empty()) {  // the store keeps its bytes (schema 11)
      const std::string name = "template" + fs::path(t->template_path).extension().string();
      WriteFileAtomic(dir / name, store.ReadTemplate(s.name, *t));
      tmpl["file"] = folder + "/" + name;
    } else {
      spdlog::warn("export-recon: sample {}: template {} is not kept in the store; only its path is listed", s.name,
                   t->template_path);
    }
  }
  json triplets = json::array();
  for (const auto& t : store.Triplets(s.name)) triplets.push_back({{"verb", t.verb}, {"object", t.object}});
  const auto decision = store.LatestDecision(s.name, DecisionTarget::kObject);
  const int version = LatestMeshVersion(store, s.name);
  return json{
      {"name", s.name},
      {"category", s.category},
      {"sample_id", s.sample_id},
      {"folder", folder},
      {"image", folder + "/" + image_name},
      {"image_size", {a.image_width, a.image_height}},
      {"mask_canvas",
       {{"file", folder + "/object_mask_canvas.png"},
        {"offset", {canvas.offset_x, canvas.offset_y}},
        {"size", {canvas.mask.cols, canvas.mask.rows}},
        {"mask_version", canvas.version},
        {"pixels_beyond_photo", cv::countNonZero(out_of_frame)}}},
      {"mask", folder + "/object_mask.png"},
      {"cutout", folder + "/object_rgba.png"},
      {"out_of_frame", folder + "/object_out_of_frame.png"},
      {"object_box", BoxJson(a.object_box)},
      {"object_box_in_canvas", BoxJson(a.object_box, -canvas.offset_x, -canvas.offset_y)},
      {"human_box", BoxJson(a.human_box)},
      {"template", tmpl},
      {"triplets", triplets},
      {"object_decision", decision ? json{{"decision", ToString(decision->decision)},
                                          {"annotator", decision->annotator},
                                          {"created_at", decision->created_at}}
                                   : json(nullptr)},
      {"current_mesh_version", version},
      {"expected_mesh", folder + "/" + kMeshNames[0]},
  };
}

// The folder a mesh of `sample` is expected in, and the mesh file found there (empty: none).
fs::path FindMesh(const fs::path& dir, const std::string& sample) {
  for (const char* n : kMeshNames) {
    if (fs::is_regular_file(dir / sample / n)) return dir / sample / n;
  }
  return {};
}

std::vector<std::string> SamplesToImport(const fs::path& dir, const ObjectImportOptions& options) {
  if (!options.samples.empty()) return options.samples;
  const fs::path manifest = dir / kReconManifestName;
  std::vector<std::string> out;
  if (fs::is_regular_file(manifest)) {
    const json m = ReadJsonFile(manifest);
    HOI_CHECK(m.is_object() && m.value("format", "") == kReconFormat && m.contains("samples"),
              "{}: not a hoikit recon manifest (expected \"format\": \"{}\" and \"samples\")", manifest.string(),
              kReconFormat);
    for (const auto& s : m["samples"]) out.push_back(s.value("name", ""));
    return out;
  }
  for (const auto& c : fs::directory_iterator(dir)) {
    if (!c.is_directory()) continue;
    for (const auto& e : fs::directory_iterator(c.path())) {
      if (!e.is_directory()) continue;
      const std::string name = c.path().filename().string() + "/" + e.path().filename().string();
      if (!FindMesh(dir, name).empty()) out.push_back(name);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Refusal {
  std::string file, reason;
};

mesh::TriangleMesh ReadNewMesh(const fs::path& file, const ObjectImportOptions& o) {
  const auto bytes = fs::file_size(file);
  if (static_cast<std::int64_t>(bytes) > o.max_file_bytes) {
    throw Refusal{file.string(), fmt::format("mesh file is {} bytes, over the limit of {}", bytes, o.max_file_bytes)};
  }
  mesh::TriangleMesh m;
  try {
    m = mesh::ReadMesh(file);
  } catch (const std::exception& e) {
    throw Refusal{file.string(), e.what()};
  }
  if (m.NumVertices() < 3 || m.NumFaces() < 1) {
    throw Refusal{file.string(), fmt::format("empty mesh ({} vertices, {} faces)", m.NumVertices(), m.NumFaces())};
  }
  try {
    m.Validate(file.string());
  } catch (const std::exception& e) {
    throw Refusal{file.string(), e.what()};
  }
  if (m.NumVertices() > o.max_vertices || m.NumFaces() > o.max_faces) {
    throw Refusal{file.string(), fmt::format("mesh has {} vertices and {} faces, over the limits of {} and {}",
                                             m.NumVertices(), m.NumFaces(), o.max_vertices, o.max_faces)};
  }
  const double area = mesh::SurfaceArea(m);
  if (!(area > 0) || !std::isfinite(area)) {
    throw Refusal{file.string(), fmt::format("mesh has no surface (area {})", area)};
  }
  return m;
}

}  // namespace

ReconExportReport ExportForReconstruction(const AnnotationStore& store, const fs::path& out_dir,
                                          const std::vector<std::string>& names) {
  if (fs::exists(out_dir)) {
    HOI_CHECK(fs::is_directory(out_dir) && fs::is_empty(out_dir),
              "export-recon: {} exists and is not an empty folder; refusing to overwrite it", out_dir.string());
  }
  std::vector<Sample> samples;
  if (names.empty()) {
    SampleFilter f;
    f.decision_target = DecisionTarget::kObject;
    f.decision = Decision::kNeedsReconstruction;
    samples = store.ListSamples(f);
    HOI_CHECK(!samples.empty(), "export-recon: store {}: no sample's latest object decision is needs_reconstruction",
              store.path().string());
  } else {
    for (const auto& n : names) samples.push_back(store.GetSample(n));
  }
  const fs::path target = fs::absolute(out_dir).lexically_normal();
  const fs::path parent = target.parent_path();
  fs::create_directories(parent);
  const fs::path tmp = parent / fmt::format(".{}.partial-{}", target.filename().string(), NewId());
  ReconExportReport report;
  try {
    fs::create_directories(tmp);
    json entries = json::array();
    for (const Sample& s : samples) {
      entries.push_back(ExportSample(store, s, tmp));
      report.samples.push_back(s.name);
    }
    const json manifest{{"format", kReconFormat},
                        {"hoikit_version", Version()},
                        {"exported_at", NowIso8601()},
                        {"store", store.path().string()},
                        {"cutout_legend",
                         {{"alpha_255", "object pixel, colour from the photo"},
                          {"alpha_128_rgb_255_0_255", "object area beyond the photo's border (to inpaint)"},
                          {"alpha_0", "background"}}},
                        {"expected_mesh",
                         "one mesh per sample at <category>/<sample_id>/object_mesh.obj (or .ply), any "
                         "orientation and scale; import with `hoi-store import-object STORE DIR`"},
                        {"samples", entries}};
    WriteJsonFile(tmp / kReconManifestName, manifest);
    if (fs::exists(target)) fs::remove(target);  // empty (checked above)
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  report.manifest = target / kReconManifestName;
  return report;
}

ObjectImportReport ImportObjectMeshes(AnnotationStore& store, const fs::path& dir, const ObjectImportOptions& o) {
  HOI_CHECK(fs::is_directory(dir), "import-object: {} does not exist or is not a folder", dir.string());
  ObjectImportReport report;
  for (const std::string& name : SamplesToImport(dir, o)) {
    ObjectImportResult r;
    std::string obj_text, hash;
    try {
      if (!store.FindSample(name)) throw Refusal{(dir / name).string(), "no such sample in the store"};
      const fs::path file = FindMesh(dir, name);
      if (file.empty()) {
        throw Refusal{(dir / name / kMeshNames[0]).string(), "missing file (the new mesh is expected here)"};
      }
      const mesh::TriangleMesh m = ReadNewMesh(file, o);
      hash = internal::HashBytes(ReadFileToString(file));
      const auto latest = store.LatestObjectMeshVersion(name);
      if (latest && latest->content_hash == hash) {
        report.skipped.push_back(name);
        continue;
      }
      // Where the previous version had the object.
      r.sample = name;
      r.file = file.string();
      r.previous_version = LatestMeshVersion(store, name);
      std::optional<ObjectPose> previous;
      for (const char* stage : {kStageCoarse, kStageInput}) {
        if ((previous = store.LatestPose(name, stage, r.previous_version))) {
          r.previous_stage = stage;
          break;
        }
      }
      if (!previous) {
        throw Refusal{file.string(), fmt::format("mesh version {} of the sample has no coarse or input pose to "
                                                 "place the new mesh at",
                                                 r.previous_version)};
      }
      const mesh::TriangleMesh old_mesh = LoadObjectMesh(store, name, r.previous_version);
      const geometry::Points src = mesh::SampleSurface(m, o.registration_samples, 1).points;
      const geometry::Points dst =
          previous->object_from_canonical.Apply(mesh::SampleSurface(old_mesh, o.registration_samples, 2).points);
      geometry::RegistrationOptions ro;
      ro.with_scale = true;
      ro.try_principal_axes = true;
      const geometry::RegistrationResult reg = geometry::RegisterSimilarityDetailed(src, nullptr, dst, nullptr, ro);
      r.input_pose = reg.dst_from_src;
      r.registration_rms_m = reg.rms;
      if (!r.input_pose.IsValid()) throw Refusal{file.string(), "placement failed (no valid similarity)"};
      obj_text = mesh::FormatObjText(m);
    } catch (const Refusal& e) {
      spdlog::warn("import-object: {}: {}: {}", name, e.file, e.reason);
      report.failed.push_back({name, e.file, e.reason});
      continue;
    } catch (const Error& e) {  // e.g. the previous version's mesh is unreadable
      report.failed.push_back({name, (dir / name).string(), e.what()});
      continue;
    }
    // One transaction per sample; store errors (e.g. "database is locked") abort the import.
    store.WriteTransaction([&] {
      r.version = store.AddObjectMeshVersion(name, obj_text, kMeshSourceReconstruction, r.file, hash,
                                             Author::Annotator(o.actor));
      store.AddPose(name, kStageInput, r.input_pose, Author::Annotator(o.actor), r.version);
      store.RevokeDecisions(name, DecisionTarget::kObject, kReasonNewReconstruction, o.actor);
    });
    report.imported.push_back(r);
  }
  return report;
}

}  // namespace hoi::store
