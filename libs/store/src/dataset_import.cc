// hoi-store import: a dataset folder (DatasetLayout) into the store, every file checked before
// it is read and every sample validated before its transaction.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>

#include "dataset_internal.h"
#include "db.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/dataset_layout.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/hash.h"
#include "hoi/core/json.h"
#include "hoi/core/log.h"
#include "hoi/core/text.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/registration.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/sample_masks.h"
#include "store_internal.h"

namespace hoi::store {

namespace fs = std::filesystem;
using internal::IsUnder;
using internal::Normalized;
using nlohmann::json;

namespace {

// A problem with one file of one sample.
struct SampleProblem {
  std::string file;
  std::string reason;
};

[[noreturn]] void Problem(const fs::path& file, const std::string& reason) {
  throw SampleProblem{file.string(), reason};
}

bool IsSampleFolder(const fs::path& dir) {
  for (const char* name : DatasetLayout::kSampleMarkers) {
    if (fs::is_regular_file(dir / name)) return true;
  }
  return false;
}

struct SampleFolder {
  fs::path dir;
  std::string category, sample_id;
  std::string Name() const { return category + "/" + sample_id; }
};

std::vector<fs::path> SortedSubdirs(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory()) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Runs `f`, turning a hoi::Error into a SampleProblem on `file`.
template <typename F>
auto OnFile(const fs::path& file, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const SampleProblem&) {
    throw;
  } catch (const std::exception& e) {
    Problem(file, e.what());
  }
}

// Where import may read from and how much: every file and folder is checked before it is read.
struct InputGuard {
  fs::path root;  // the dataset folder, symbolic links resolved
  std::uint64_t max_file_bytes = kDefaultMaxFileBytes;
  std::int64_t max_image_pixels = image::kMaxImagePixels;
  int max_json_depth = kMaxJsonDepth;
  fs::path manifest_file;  // the dataset's manifest.json (named in errors about its fields)

  // `path` (a file or folder) must really lie inside root (symbolic links followed); a file
  // must be within the size limit.
  void Check(const fs::path& path) const {
    std::error_code ec;
    const fs::path real = fs::weakly_canonical(path, ec);
    if (ec) Problem(path, "cannot resolve the path: " + ec.message());
    if (!IsUnder(real, root)) {
      Problem(path, fmt::format("symbolic link leads outside the dataset folder {} (to {}); refused", root.string(),
                                real.string()));
    }
    if (fs::is_regular_file(real, ec)) {
      const std::uintmax_t size = fs::file_size(real, ec);
      if (!ec && size > max_file_bytes) {
        Problem(path, fmt::format("file of {:.1f} MB is over the limit of {:g} MB (--max-file-mb); refused", size / 1e6,
                                  max_file_bytes / 1e6));
      }
    }
  }

  // A path named by `field` of `manifest_file`, relative to the sample folder `dir`: refused
  // when empty, absolute, with a '..' component, not clean UTF-8, or leading outside root.
  fs::path Field(const fs::path& dir, const std::string& rel, const fs::path& manifest_file,
                 const std::string& field) const {
    if (rel.empty()) Problem(manifest_file, fmt::format("{} is empty", field));
    if (!IsCleanName(rel)) {
      Problem(manifest_file,
              fmt::format("{} '{}' is not valid UTF-8 or holds control characters; refused", field, EscapeBytes(rel)));
    }
    const fs::path p(rel);
    if (p.is_absolute()) {
      Problem(manifest_file,
              fmt::format("{} '{}' is an absolute path; paths must stay inside the sample folder", field, rel));
    }
    for (const auto& part : p) {
      if (part == "..") {
        Problem(manifest_file,
                fmt::format("{} '{}' has a '..' component; paths must stay inside the sample folder", field, rel));
      }
    }
    const fs::path file = dir / p;
    Check(file);
    return file;
  }
};

// Parses a JSON file; NaN/Infinity literals (which Python's json writes) are reported as such.
json ReadCheckedJson(const fs::path& file, const InputGuard& guard) {
  if (!fs::is_regular_file(file)) Problem(file, "missing file");
  guard.Check(file);
  const std::string text = OnFile(file, [&] { return ReadFileToString(file); });
  if (JsonNestingDepth(text, guard.max_json_depth) > guard.max_json_depth) {
    Problem(file, fmt::format("JSON nested deeper than {} levels (arrays/objects); refused", guard.max_json_depth));
  }
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    static const std::regex kNonFinite(R"((^|[^A-Za-z"])-?(NaN|Infinity|nan|inf)([^A-Za-z"]|$))");
    if (std::regex_search(text, kNonFinite)) Problem(file, "non-finite value (NaN/Infinity) in parameters");
    try {
      [[maybe_unused]] const json parsed = json::parse(text);
    } catch (const json::out_of_range& e) {
      Problem(file, fmt::format("non-finite value (number overflow) in parameters: {}", e.what()));
    } catch (const json::exception& e) {
      Problem(file, fmt::format("malformed JSON: {}", e.what()));
    }
    Problem(file, "malformed JSON");
  }
  if (const auto at = FindNonFinite(j)) Problem(file, fmt::format("non-finite value (NaN/Inf) at {}", *at));
  return j;
}

// The numbers of `doc[key]`, list wrapping removed (hoi/core/json.h); expected >= 0: that many.
// An error names the key's JSON pointer and becomes a problem of `file`.
std::vector<double> FlatNumbers(const json& doc, const fs::path& file, const std::string& key, int expected = -1) {
  return OnFile(file, [&] { return ReadFlatNumbers(JsonView(doc).At(key), expected); });
}

void CheckSmplxParams(const json& j, const fs::path& file) {
  if (!j.is_object()) Problem(file, "expected a JSON object of SMPL-X parameters");
  const std::map<std::string, int> sizes = {{"root_pose", 3}, {"body_pose", 63}, {"jaw_pose", 3},  {"cam_trans", 3},
                                            {"focal", 2},     {"princpt", 2},    {"leye_pose", 3}, {"reye_pose", 3}};
  for (const char* key : {"root_pose", "body_pose"}) {
    if (!j.contains(key)) Problem(file, fmt::format("missing key '{}'", key));
  }
  if (!j.contains("shape") && !j.contains("betas")) Problem(file, "missing key 'shape' (or 'betas')");
  for (const auto& [key, n] : sizes) {
    if (j.contains(key)) FlatNumbers(j, file, key, n);
  }
  for (const char* key : {"lhand_pose", "rhand_pose", "shape", "betas", "expr", "exp"}) {
    if (j.contains(key)) FlatNumbers(j, file, key);
  }
}

std::optional<std::array<double, 4>> ReadBox(const json& j, const char* key, const fs::path& file) {
  if (!j.contains(key)) return std::nullopt;
  const auto v = FlatNumbers(j, file, key);
  if (v.size() != 4) Problem(file, fmt::format("'{}' must be [x1, y1, x2, y2], got {} values", key, v.size()));
  return std::array<double, 4>{v[0], v[1], v[2], v[3]};
}

mesh::TriangleMesh ReadCheckedMesh(const fs::path& file, const InputGuard& guard) {
  if (!fs::is_regular_file(file)) Problem(file, "missing file");
  guard.Check(file);
  return OnFile(file, [&] {
    mesh::TriangleMesh m = mesh::ReadMesh(file);
    m.Validate(file.string());
    HOI_CHECK(m.NumVertices() >= 3 && m.NumFaces() >= 1, "{}: mesh has {} vertices and {} faces", file.string(),
              m.NumVertices(), m.NumFaces());
    return m;
  });
}

std::string HashFiles(const std::vector<fs::path>& files, const std::string& extra, const InputGuard& guard) {
  std::uint64_t h = Fnv1a64(extra.data(), extra.size());
  for (const auto& f : files) {
    const std::string name = f.filename().string();
    h = Fnv1a64(name.data(), name.size() + 1, h);
    guard.Check(f);
    const std::string bytes = OnFile(f, [&] { return ReadFileToString(f); });
    h = Fnv1a64(bytes.data(), bytes.size(), h);
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

// Mean and max nearest-neighbour distance from each row of `a` to the point set `b`.
std::pair<double, double> NnResidual(const geometry::Points& a, const geometry::Points& b) {
  geometry::KdTree tree(b);
  Eigen::VectorXi idx;
  Eigen::VectorXd dist;
  tree.NearestAll(a, &idx, &dist);
  return {dist.mean(), dist.maxCoeff()};
}

// Everything needed to write one sample, read and validated before the transaction.
struct PreparedSample {
  SampleFolder folder;
  SampleAssets assets;
  std::vector<ObjectPose> poses;                           // from the meshes (no manifest)
  const json* manifest = nullptr;                          // the sample's manifest entry
  std::vector<MaskVersion> masks;                          // from the manifest
  std::vector<std::pair<std::string, std::string>> files;  // kept in the store: (path under root, bytes)
};

std::string FirstExisting(const fs::path& dir, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    if (fs::is_regular_file(dir / n)) return n;
  }
  return {};
}

PreparedSample Prepare(const SampleFolder& folder, const fs::path& root, const json* manifest, const std::string& actor,
                       double depth_metres_per_unit, const InputGuard& guard) {
  PreparedSample out;
  out.folder = folder;
  out.manifest = manifest;
  const fs::path& dir = folder.dir;
  SampleAssets& a = out.assets;
  // Paths as named under the dataset folder (symbolic links inside it not followed, so each
  // sample keeps its own files; guard.Check has made sure they really lie inside).
  auto rel = [&](const fs::path& p) {
    const fs::path r = Normalized(p).lexically_relative(Normalized(root));
    if (r.empty() || *r.begin() == "..") Problem(p, fmt::format("not under the dataset root {}", root.string()));
    return r.generic_string();
  };
  const fs::path& manifest_file = guard.manifest_file;

  // Image and its size.
  std::string image_name;
  for (const char* n : DatasetLayout::kImageNames) {
    if (fs::is_regular_file(dir / n)) {
      image_name = n;
      break;
    }
  }
  if (image_name.empty()) Problem(dir / DatasetLayout::kImage, "missing file (required: image.jpg or image.png)");
  guard.Check(dir / image_name);
  const cv::Mat image =
      OnFile(dir / image_name, [&] { return image::ReadRgb(dir / image_name, guard.max_image_pixels); });
  a.image = rel(dir / image_name);
  a.image_width = image.cols;
  a.image_height = image.rows;

  // Masks of the image's size.
  const bool refine_is_edit = manifest && manifest->value("object_mask_refine_from_version", 0) > 0;
  for (const char* n : {DatasetLayout::kPersonMask, DatasetLayout::kObjectMask, DatasetLayout::kObjectMaskRefine}) {
    const fs::path p = dir / n;
    const bool optional = std::string_view(n) == DatasetLayout::kObjectMaskRefine;
    if (!fs::is_regular_file(p)) {
      if (optional) continue;
      Problem(p, "missing file (required)");
    }
    guard.Check(p);
    OnFile(p, [&] { return image::ReadMask(p, a.image_width, a.image_height, guard.max_image_pixels); });
    if (std::string_view(n) == DatasetLayout::kPersonMask) a.person_mask = rel(p);
    if (std::string_view(n) == DatasetLayout::kObjectMask) a.object_mask = rel(p);
    if (optional && !refine_is_edit) a.object_mask_refine = rel(p);
  }
  if (fs::is_regular_file(dir / DatasetLayout::kDepth)) {
    const fs::path p = dir / DatasetLayout::kDepth;
    guard.Check(p);
    OnFile(p, [&] {
      const cv::Mat d = image::ReadDepth(p, image::DepthEncoding{depth_metres_per_unit}, guard.max_image_pixels);
      image::CheckSameSize(d, a.image_width, a.image_height, p.string());
      return 0;
    });
    a.depth = rel(p);
  }

  // Parameters, boxes, camera.
  const fs::path params_file = dir / DatasetLayout::kSmplxParameters;
  a.smplx_params = ReadCheckedJson(params_file, guard);
  CheckSmplxParams(a.smplx_params, params_file);
  a.smplx_parameters_file = rel(params_file);
  if (fs::is_regular_file(dir / DatasetLayout::kBoxes)) {
    const fs::path p = dir / DatasetLayout::kBoxes;
    const json boxes = ReadCheckedJson(p, guard);
    if (!boxes.is_object()) Problem(p, "expected {\"obj\": [x1,y1,x2,y2], \"human\": [x1,y1,x2,y2]}");
    a.object_box = ReadBox(boxes, "obj", p);
    a.human_box = ReadBox(boxes, "human", p);
  }
  const fs::path calib = dir / DatasetLayout::kCalibration;
  const fs::path extr = dir / DatasetLayout::kExtrinsic;
  if (fs::is_regular_file(calib)) {
    ReadCheckedJson(calib, guard);
    if (fs::is_regular_file(extr)) ReadCheckedJson(extr, guard);
    const auto cam = OnFile(calib, [&] {
      return camera::CameraFromCalibration(calib, fs::is_regular_file(extr) ? extr : fs::path(), a.image_width,
                                           a.image_height);
    });
    a.camera = camera::CameraToJson(cam);
  } else {
    const auto cam = OnFile(params_file, [&] {
      return camera::CameraFromSmplxParameters(a.smplx_params, a.image_width, a.image_height, params_file.string());
    });
    a.camera = camera::CameraToJson(cam);
  }
  if (fs::is_regular_file(dir / DatasetLayout::kHumanMesh)) {
    ReadCheckedMesh(dir / DatasetLayout::kHumanMesh, guard);
    a.human_mesh = rel(dir / DatasetLayout::kHumanMesh);
  }

  // Object: canonical mesh + poses.
  const std::string coarse_name =
      fs::is_regular_file(dir / DatasetLayout::kCoarseObjectMesh) ? DatasetLayout::kCoarseObjectMesh : "";
  const std::string annotated_name =
      FirstExisting(dir, {DatasetLayout::kObjectMesh, DatasetLayout::kObjectMeshAnnotated});
  if (manifest) {
    const std::string canonical = manifest->value("canonical_mesh", std::string());
    if (canonical.empty()) Problem(manifest_file, "sample entry has no canonical_mesh");
    const fs::path canonical_file = guard.Field(dir, canonical, manifest_file, "canonical_mesh");
    ReadCheckedMesh(canonical_file, guard);
    a.object_mesh = rel(canonical_file);
    // With object mesh versions (schema 4), version 1's file is the sample's imported mesh.
    int index = 0;
    for (const auto& v : manifest->value("mesh_versions", json::array())) {
      const fs::path file =
          guard.Field(dir, v.value("file", ""), manifest_file, fmt::format("mesh_versions[{}].file", index++));
      ReadCheckedMesh(file, guard);
      if (v.value("version", 0) == 1) a.object_mesh = rel(file);
    }
    // The posed copies are validated too (they are part of the sample).
    if (!coarse_name.empty()) ReadCheckedMesh(dir / coarse_name, guard);
    if (!annotated_name.empty()) ReadCheckedMesh(dir / annotated_name, guard);
  } else if (!coarse_name.empty()) {
    const mesh::TriangleMesh coarse = ReadCheckedMesh(dir / coarse_name, guard);
    a.object_mesh = rel(dir / coarse_name);
    out.poses.push_back(ObjectPose{0, kStageCoarse, geometry::Sim3::Identity(), Author::Annotator(actor), {}});
    if (!annotated_name.empty()) {
      const fs::path ap = dir / annotated_name;
      const mesh::TriangleMesh annotated = ReadCheckedMesh(ap, guard);
      if (annotated.NumVertices() != coarse.NumVertices()) {
        Problem(ap, fmt::format("has {} vertices but {} has {}: not two poses of one mesh", annotated.NumVertices(),
                                coarse_name, coarse.NumVertices()));
      }
      const geometry::Sim3 gt = OnFile(ap, [&] {
        return geometry::RegisterSimilarity(coarse.vertices, coarse.HasColors() ? &coarse.colors : nullptr,
                                            annotated.vertices, annotated.HasColors() ? &annotated.colors : nullptr);
      });
      const auto [mean_res, max_res] = NnResidual(gt.Apply(coarse.vertices), annotated.vertices);
      const Eigen::Vector3d extent = coarse.vertices.colwise().maxCoeff() - coarse.vertices.colwise().minCoeff();
      if (!(mean_res <= 1e-3 * extent.norm())) {
        Problem(ap, fmt::format("is not a similarity copy of {} (mean residual {:.3g} m after registration)",
                                coarse_name, mean_res));
      }
      out.poses.push_back(ObjectPose{0, kStageGroundTruth, gt, Author::Annotator(actor), {}});
      (void)max_res;
    }
  } else if (!annotated_name.empty()) {
    ReadCheckedMesh(dir / annotated_name, guard);
    a.object_mesh = rel(dir / annotated_name);
    out.poses.push_back(ObjectPose{0, kStageGroundTruth, geometry::Sim3::Identity(), Author::Annotator(actor), {}});
  } else {
    Problem(dir / DatasetLayout::kObjectMesh,
            "missing file (required: object_mesh.obj, obj_annot1.obj or obj_pcd_h_align.obj)");
  }

  // Manifest records that need files (mask versions).
  if (manifest && manifest->contains("masks")) {
    int index = 0;
    for (const auto& m : manifest->at("masks")) {
      MaskVersion mv;
      mv.kind = m.value("kind", "");
      mv.version = m.value("version", 0);
      mv.annotator = m.value("annotator", "");
      mv.created_at = m.value("created_at", "");
      mv.offset_x = m.value("offset_x", 0);
      mv.offset_y = m.value("offset_y", 0);
      mv.revoked_at = m.value("revoked_at", "");
      mv.revoked_by = m.value("revoked_by", "");
      const fs::path file =
          guard.Field(dir, m.value("file", ""), manifest_file, fmt::format("masks[{}].file", index++));
      if (!fs::is_regular_file(file)) Problem(file, "missing file (mask version listed in manifest.json)");
      OnFile(file, [&] {
        const cv::Mat canvas = image::ReadMask(file, guard.max_image_pixels);
        if (mv.offset_x == 0 && mv.offset_y == 0) {
          image::CheckSameSize(canvas, a.image_width, a.image_height, file.string());
        } else {
          CropMaskCanvas(canvas, mv.offset_x, mv.offset_y, a.image_width, a.image_height);
        }
        return canvas;
      });
      const auto bytes = OnFile(file, [&] { return ReadFileToBytes(file); });
      mv.png.assign(bytes.begin(), bytes.end());
      out.masks.push_back(std::move(mv));
    }
  }

  // Every file the store keeps (schema 5): the folder's files and the asset paths (a
  // manifest's object mesh may lie in a subfolder); mask versions are kept as bytes above.
  std::set<fs::path> keep;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) keep.insert(e.path());
  }
  for (const std::string* r : {&a.image, &a.person_mask, &a.object_mask, &a.object_mask_refine, &a.depth, &a.human_mesh,
                               &a.object_mesh, &a.smplx_parameters_file}) {
    if (!r->empty()) keep.insert(root / *r);
  }
  for (const fs::path& f : keep) {
    guard.Check(f);
    out.files.emplace_back(rel(f), OnFile(f, [&] { return ReadFileToString(f); }));
  }
  return out;
}

// Every file of the folder that import reads (sorted), with the manifest's mask files.
std::vector<fs::path> HashedFiles(const SampleFolder& folder, const json* manifest, const InputGuard& guard) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder.dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  if (manifest && manifest->contains("masks")) {
    const fs::path& manifest_file = guard.manifest_file;
    int index = 0;
    for (const auto& m : manifest->at("masks")) {
      const fs::path f =
          guard.Field(folder.dir, m.value("file", ""), manifest_file, fmt::format("masks[{}].file", index++));
      if (fs::is_regular_file(f)) files.push_back(f);
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The hash covers every file of the folder that import reads, plus the manifest entry.
std::string SampleHash(const std::vector<fs::path>& files, const json* manifest, const InputGuard& guard) {
  return HashFiles(files, manifest ? manifest->dump() : std::string(), guard);
}

// The quick check of re-import: the same files' paths (relative to the sample folder), sizes
// and modification times, plus the manifest entry; stat() only.
std::string StatSignature(const SampleFolder& folder, const std::vector<fs::path>& files, const json* manifest) {
  std::string text = manifest ? manifest->dump() : std::string();
  for (const fs::path& f : files) {
    text += fmt::format("\n{}\t{}\t{}", f.lexically_relative(folder.dir).generic_string(), fs::file_size(f),
                        fs::last_write_time(f).time_since_epoch().count());
  }
  return internal::HashBytes(text);
}

std::vector<SampleFolder> FindSampleFolders(const fs::path& dataset_dir, const std::string& default_category,
                                            fs::path* root) {
  std::vector<SampleFolder> out;
  if (IsSampleFolder(dataset_dir)) {
    *root = dataset_dir.parent_path();
    out.push_back({dataset_dir, default_category, dataset_dir.filename().string()});
    return out;
  }
  *root = dataset_dir;
  for (const auto& d : SortedSubdirs(dataset_dir)) {
    if (IsSampleFolder(d)) {
      out.push_back({d, default_category, d.filename().string()});
      continue;
    }
    for (const auto& e : SortedSubdirs(d)) {
      if (IsSampleFolder(e)) out.push_back({e, d.filename().string(), e.filename().string()});
    }
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

ImportReport ImportDataset(AnnotationStore& store, const fs::path& dataset_dir_in, const ImportOptions& options,
                           const ProgressCallback& progress) {
  HOI_CHECK(fs::is_directory(dataset_dir_in), "import: dataset folder {} does not exist or is not a folder",
            dataset_dir_in.string());
  const fs::path dataset_dir = Normalized(dataset_dir_in);
  fs::path root;
  const std::vector<SampleFolder> folders = FindSampleFolders(dataset_dir, options.default_category, &root);
  root = Normalized(root);

  const std::string existing_root = store.dataset_root();
  if (existing_root.empty()) {
    store.SetDatasetRoot(root, options.actor);
  } else if (!IsUnder(dataset_dir, existing_root)) {
    HOI_THROW("import: {} is outside the dataset root {} of store {}; import it into a separate store",
              dataset_dir.string(), existing_root, store.path().string());
  }
  const fs::path store_root = store.dataset_root();
  InputGuard guard;
  {
    std::error_code ec;
    guard.root = fs::weakly_canonical(root, ec);
    HOI_CHECK(!ec, "import: cannot resolve the dataset folder {}: {}", root.string(), ec.message());
  }
  guard.max_file_bytes = options.max_file_bytes;
  guard.max_image_pixels = options.max_image_pixels;
  guard.max_json_depth = options.max_json_depth;
  guard.manifest_file = root / DatasetLayout::kManifest;

  // Manifest of an export (optional).
  json manifest;
  std::map<std::string, const json*> manifest_entries;
  const fs::path manifest_path = root / DatasetLayout::kManifest;
  if (fs::is_regular_file(manifest_path)) {
    CheckFileSize(manifest_path, options.max_file_bytes, "--max-file-mb");
    manifest = ReadJsonFile(manifest_path, options.max_json_depth);
    HOI_CHECK(manifest.is_object() && manifest.value("format", "") == DatasetLayout::kManifestFormat,
              "{}: not a hoikit manifest (expected \"format\": \"{}\")", manifest_path.string(),
              DatasetLayout::kManifestFormat);
    if (manifest.contains("samples")) {
      for (const auto& s : manifest["samples"]) manifest_entries[s.value("name", "")] = &s;
    }
    internal::RestoreManifestRuns(store, manifest, manifest_path, options.actor);
  }

  ImportReport report;
  // Every reported text is valid UTF-8, whatever bytes the names held.
  const auto fail = [&](const std::string& sample, const std::string& file, const std::string& reason) {
    report.failed.push_back({EscapeBytes(sample), EscapeBytes(file), EscapeBytes(reason)});
    spdlog::warn("import: {}: {}: {}", report.failed.back().sample, report.failed.back().file,
                 report.failed.back().reason);
  };
  // Re-import's quick check: signatures recorded at import (none when --rehash); signatures to
  // record for samples recognised by their hash, written in batches.
  const std::map<std::string, std::string> signatures =
      options.rehash ? std::map<std::string, std::string>() : store.ImportStatSignatures();
  std::vector<std::pair<std::string, std::string>> new_signatures;
  const auto flush_signatures = [&] {
    store.SetImportStatSignatures(new_signatures);
    new_signatures.clear();
  };
  for (std::size_t i = 0; i < folders.size(); ++i) {
    if (options.cancel.Cancelled()) break;
    if (new_signatures.size() >= 256) flush_signatures();
    const SampleFolder& folder = folders[i];
    const std::string name = folder.Name();
    if (progress) progress(i, folders.size(), name);
    const json* entry = manifest_entries.count(name) ? manifest_entries[name] : nullptr;
    PreparedSample prepared;
    std::string signature;
    try {
      for (const std::string& part : {folder.category, folder.sample_id}) {
        if (!IsCleanName(part)) {
          Problem(folder.dir, fmt::format("folder name '{}' is not valid UTF-8 or holds control characters; "
                                          "rename it",
                                          EscapeBytes(part)));
        }
      }
      guard.Check(folder.dir);
      const std::vector<fs::path> files = HashedFiles(folder, entry, guard);
      signature = StatSignature(folder, files, entry);
      if (const auto it = signatures.find(name); it != signatures.end() && it->second == signature) {
        ++report.skipped;
        ++report.skipped_by_stat;
        continue;
      }
      const std::string hash = SampleHash(files, entry, guard);
      if (store.FindSample(name)) {
        const SampleAssets existing = store.GetAssets(name);
        if (existing.content_hash == hash) {
          ++report.skipped;
          new_signatures.emplace_back(name, signature);  // quick next time
        } else {
          fail(name, folder.dir.string(),
               fmt::format("already in the store with different file content ({} vs {}); left unchanged",
                           existing.content_hash, hash));
        }
        continue;
      }
      prepared = Prepare(folder, store_root, entry, options.actor, options.depth_metres_per_unit, guard);
      prepared.assets.content_hash = hash;
    } catch (const SampleProblem& p) {
      fail(name, p.file, p.reason);
      continue;
    } catch (const internal::DatabaseError&) {
      throw;
    } catch (const std::exception& e) {  // anything else about this sample's input (bad_alloc included)
      fail(name, folder.dir.string(), e.what());
      continue;
    }
    // Write phase: one transaction per sample. Database errors (e.g. "database is locked")
    // abort the import; the current sample is rolled back, earlier ones stay. Any other error
    // (a manifest record that does not convert) refuses this sample only.
    enum class Outcome { kImported, kSkipped, kConflict } outcome = Outcome::kImported;
    std::string existing_hash;
    try {
      store.WriteTransaction([&] {
        // Re-check under the write lock: another process may have imported it meanwhile.
        if (store.FindSample(name)) {
          existing_hash = store.GetAssets(name).content_hash;
          outcome = existing_hash == prepared.assets.content_hash ? Outcome::kSkipped : Outcome::kConflict;
          return;
        }
        store.AddSample(folder.category, folder.sample_id, prepared.assets, options.actor);
        for (const auto& [rel, bytes] : prepared.files) store.AddSampleFile(name, rel, bytes);
        for (const auto& pose : prepared.poses)
          store.AddPose(name, pose.stage, pose.object_from_canonical, pose.author);
        store.SetImportStatSignatures({{name, signature}});
        if (prepared.manifest) {
          internal::RestoreManifestRecords(store, name, *prepared.manifest, prepared.folder.dir, prepared.masks,
                                           options.actor);
        }
        internal::RestoreManifestMetrics(store, manifest, name);
      });
    } catch (const internal::DatabaseError&) {
      throw;
    } catch (const std::exception& e) {
      fail(name, prepared.manifest ? manifest_path.string() : folder.dir.string(), e.what());
      continue;
    }
    if (outcome == Outcome::kSkipped) {
      ++report.skipped;
      continue;
    }
    if (outcome == Outcome::kConflict) {
      fail(name, folder.dir.string(),
           fmt::format("already in the store with different file content ({} vs {}); left unchanged", existing_hash,
                       prepared.assets.content_hash));
      continue;
    }
    ++report.imported;
    report.imported_names.push_back(EscapeBytes(name));
  }
  flush_signatures();
  if (progress) progress(folders.size(), folders.size(), "");
  return report;
}

}  // namespace hoi::store
