// hoi-store export: the store's samples as a dataset folder (DatasetLayout) with a manifest,
// written beside the destination and renamed into place.

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <set>

#include "dataset_internal.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/dataset_layout.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/version.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"
#include "store_internal.h"

namespace hoi::store {

namespace fs = std::filesystem;
using internal::IsUnder;
using internal::Normalized;
using nlohmann::json;

namespace {

void CopyFileAtomic(const fs::path& from, const fs::path& to) {
  HOI_CHECK(fs::is_regular_file(from), "export: source file {} is missing", from.string());
  WriteFileAtomic(to, ReadFileToString(from));
}

void WriteBytes(const fs::path& to, const std::vector<std::uint8_t>& bytes) {
  WriteFileAtomic(to, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// The files under `dir` (recursive), as generic relative paths, sorted.
std::vector<std::string> FilesUnder(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_directory()) out.push_back(e.path().lexically_relative(dir).generic_string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// What a previous export wrote into `dir` (its manifest's "files"); throws when `dir` holds no
// export of ours.
std::set<std::string> PreviousExportFiles(const fs::path& dir) {
  const fs::path m = dir / DatasetLayout::kManifest;
  HOI_CHECK(fs::is_regular_file(m),
            "export: {} is not empty and holds no manifest.json of a previous export; --force only replaces a "
            "previous export; choose an empty or new folder",
            dir.string());
  const json manifest = ReadJsonFile(m);
  HOI_CHECK(manifest.is_object() && manifest.value("format", "") == DatasetLayout::kManifestFormat &&
                manifest.contains("files") && manifest["files"].is_array(),
            "export: {} is not the manifest of a previous export (no \"format\": \"{}\" with \"files\"); --force "
            "only replaces a previous export",
            m.string(), DatasetLayout::kManifestFormat);
  std::set<std::string> files{DatasetLayout::kManifest};
  for (const auto& f : manifest["files"]) files.insert(f.get<std::string>());
  return files;
}

// Writes the export into `tmp` (a fresh folder beside the destination).
ExportReport WriteExport(const AnnotationStore& store, const fs::path& out_dir, const SampleFilter& filter,
                         const ProgressCallback& progress);

}  // namespace

ExportReport ExportDataset(const AnnotationStore& store, const fs::path& out_dir_in, const SampleFilter& filter,
                           const ProgressCallback& progress, const ExportOptions& options) {
  const fs::path out_dir = Normalized(out_dir_in);
  std::error_code ec;
  const fs::path real_out = fs::weakly_canonical(out_dir, ec);
  HOI_CHECK(!ec, "export: cannot resolve {}: {}", out_dir.string(), ec.message());
  if (!store.dataset_root().empty()) {
    const fs::path root = fs::weakly_canonical(store.dataset_root(), ec);
    if (!ec && (IsUnder(real_out, root) || IsUnder(root, real_out))) {
      HOI_THROW(
          "export: {} lies inside (or contains) the dataset folder {} that store {} reads its files from; "
          "exporting there would overwrite them; choose a folder outside it",
          out_dir.string(), root.string(), store.path().string());
    }
  }
  std::set<std::string> previous;  // files of a previous export that --force replaces
  bool exists = fs::exists(out_dir);
  if (exists) {
    HOI_CHECK(fs::is_directory(out_dir), "export: {} exists and is not a folder", out_dir.string());
    if (!fs::is_empty(out_dir)) {
      HOI_CHECK(options.force,
                "export: {} is not empty; refusing to overwrite (use --force to replace a previous export, or choose "
                "an empty or new folder)",
                out_dir.string());
      previous = PreviousExportFiles(out_dir);
    }
  }
  const fs::path tmp =
      out_dir.parent_path() / fmt::format(".{}.export-tmp.{}", out_dir.filename().string(), ::getpid());
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp);
  try {
    ExportReport report = WriteExport(store, tmp, filter, progress);
    if (!previous.empty()) {
      // Files in the destination that the previous export did not write are kept.
      const std::vector<std::string> written = FilesUnder(tmp);
      for (const std::string& f : FilesUnder(out_dir)) {
        if (previous.count(f)) continue;
        HOI_CHECK(!std::binary_search(written.begin(), written.end(), f),
                  "export: {} was not written by the previous export and the new one would overwrite it; move it "
                  "away first",
                  (out_dir / f).string());
        fs::create_directories((tmp / f).parent_path());
        fs::copy(out_dir / f, tmp / f, fs::copy_options::copy_symlinks);
      }
    }
    if (exists) {
      const fs::path old =
          out_dir.parent_path() / fmt::format(".{}.export-old.{}", out_dir.filename().string(), ::getpid());
      fs::rename(out_dir, old);
      try {
        fs::rename(tmp, out_dir);
      } catch (...) {
        fs::rename(old, out_dir, ec);
        throw;
      }
      fs::remove_all(old, ec);
    } else {
      fs::rename(tmp, out_dir);
    }
    report.manifest = out_dir / DatasetLayout::kManifest;
    return report;
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

namespace {

ExportReport WriteExport(const AnnotationStore& store, const fs::path& out_dir, const SampleFilter& filter,
                         const ProgressCallback& progress) {
  const auto samples = store.ListSamples(filter);
  json manifest{{"format", DatasetLayout::kManifestFormat},
                {"hoikit_version", Version()},
                {"exported_at", NowIso8601()},
                {"store", store.path().string()},
                {"schema_version", store.schema_version()}};
  manifest["runs"] = internal::ManifestRuns(store);
  json entries = json::array();
  ExportReport report;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (progress) progress(i, samples.size(), s.name);
    const SampleAssets a = store.GetAssets(s.name);
    const fs::path dir = DatasetLayout::SampleDir(out_dir, s.category, s.sample_id);
    fs::create_directories(dir);
    auto copy = [&](const std::string& rel, const std::string& name) {
      if (!rel.empty()) CopyFileAtomic(store.Resolve(rel), dir / name);
    };
    copy(a.image, fs::path(a.image).filename().string());
    copy(a.person_mask, DatasetLayout::kPersonMask);
    copy(a.object_mask, DatasetLayout::kObjectMask);
    copy(a.depth, DatasetLayout::kDepth);
    copy(a.human_mesh, DatasetLayout::kHumanMesh);
    if (!a.smplx_parameters_file.empty() && fs::is_regular_file(store.Resolve(a.smplx_parameters_file))) {
      copy(a.smplx_parameters_file, DatasetLayout::kSmplxParameters);
    } else {
      WriteJsonFile(dir / DatasetLayout::kSmplxParameters, a.smplx_params);
    }
    if (a.object_box || a.human_box) {
      json boxes = json::object();
      if (a.object_box) boxes["obj"] = *a.object_box;
      if (a.human_box) boxes["human"] = *a.human_box;
      WriteJsonFile(dir / DatasetLayout::kBoxes, boxes, -1);
    }
    if (!a.camera.is_null()) {
      const camera::PinholeCamera cam = camera::CameraFromJson(a.camera);
      json k = json::array();
      const Eigen::Matrix3d K = cam.K();
      for (int r = 0; r < 3; ++r) k.push_back({K(r, 0), K(r, 1), K(r, 2)});
      WriteJsonFile(dir / DatasetLayout::kCalibration, json{{"K", k}}, -1);
      json rot = json::array();
      for (int r = 0; r < 3; ++r) {
        rot.push_back(
            {cam.cam_from_world_rotation(r, 0), cam.cam_from_world_rotation(r, 1), cam.cam_from_world_rotation(r, 2)});
      }
      const auto& t = cam.cam_from_world_translation;
      WriteJsonFile(dir / DatasetLayout::kExtrinsic, json{{"rotation", rot}, {"translation", {t.x(), t.y(), t.z()}}},
                    -1);
    }

    // Object meshes: the latest mesh version and its poses (every version is in object_meshes/).
    const int mesh_version = LatestMeshVersion(store, s.name);
    if (mesh_version == 1 && !a.object_mesh.empty()) {
      const fs::path canonical_src = store.Resolve(a.object_mesh);
      HOI_CHECK(fs::is_regular_file(canonical_src), "export: canonical object mesh {} of sample '{}' is missing",
                canonical_src.string(), s.name);
    }
    const mesh::TriangleMesh canonical = LoadObjectMesh(store, s.name, mesh_version);
    mesh::WriteMesh(dir / DatasetLayout::kCanonicalObjectMesh, canonical);
    const auto latest = internal::LatestPosesOfVersion(store, s.name, mesh_version);
    if (auto it = latest.find(kStageCoarse); it != latest.end()) {
      mesh::WriteMesh(dir / DatasetLayout::kCoarseObjectMesh, canonical.Transformed(it->second.object_from_canonical));
    }
    const ObjectPose* annotated = nullptr;
    if (auto it = latest.find(kStageGroundTruth); it != latest.end()) {
      annotated = &it->second;
    } else if (auto f = latest.find(kStageFine); f != latest.end()) {
      annotated = &f->second;
    }
    if (annotated)
      mesh::WriteMesh(dir / DatasetLayout::kObjectMesh, canonical.Transformed(annotated->object_from_canonical));

    json entry{{"name", s.name},
               {"category", s.category},
               {"sample_id", s.sample_id},
               {"folder", s.category + "/" + s.sample_id},
               {"canonical_mesh", DatasetLayout::kCanonicalObjectMesh}};
    internal::AddManifestRecords(store, s, entry);
    for (const auto& t : internal::AllTemplates(store, s.name)) {
      if (!t.template_sha256.empty())
        WriteFileAtomic(dir / internal::TemplateExportFile(t), store.ReadTemplate(s.name, t));
    }
    entry["mesh_versions"] = internal::ExportMeshVersions(store, s.name, dir);
    json masks = json::array();
    for (const char* kind : {"object", "person"}) {
      for (const auto& m : internal::AllMasks(store, s.name, kind)) {
        std::vector<std::uint8_t> bytes = m.png;
        if (bytes.empty()) bytes = ReadFileToBytes(store.Resolve(m.path));
        const std::string file = DatasetLayout::MaskVersionFile(kind, m.version);
        WriteBytes(dir / file, bytes);
        json mj{{"kind", kind},
                {"version", m.version},
                {"file", file},
                {"annotator", m.annotator},
                {"created_at", m.created_at}};
        if (m.offset_x != 0 || m.offset_y != 0) {
          mj["offset_x"] = m.offset_x;
          mj["offset_y"] = m.offset_y;
        }
        internal::AddRevocation(mj, m.revoked_at, m.revoked_by);
        masks.push_back(mj);
      }
    }
    // The dataset's refined object mask: the current edited version, cropped to the photo.
    const auto current_object = store.LatestMask(s.name, "object");
    const int refine_version = current_object ? current_object->version : 0;
    if (current_object) {
      const cv::Mat refined = LoadCurrentMask(store, s.name, a, "object");
      image::WriteImage(dir / DatasetLayout::kObjectMaskRefine, refined);
    } else {
      copy(a.object_mask_refine, DatasetLayout::kObjectMaskRefine);
    }
    entry["masks"] = masks;
    if (refine_version > 0) entry["object_mask_refine_from_version"] = refine_version;
    entries.push_back(entry);
    ++report.exported;
  }
  manifest["samples"] = entries;
  manifest["files"] = FilesUnder(out_dir);  // what --force may replace next time
  report.manifest = out_dir / DatasetLayout::kManifest;
  WriteJsonFile(report.manifest, manifest);
  if (progress) progress(samples.size(), samples.size(), "");
  return report;
}

}  // namespace

}  // namespace hoi::store
