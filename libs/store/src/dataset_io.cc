#include "hoi/store/dataset_io.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <regex>
#include <set>

#include "db.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/hash.h"
#include "hoi/core/ids.h"
#include "hoi/core/log.h"
#include "hoi/core/text.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/registration.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"
#include "hoi/store/stage_predictions.h"
#include "store_internal.h"

namespace hoi::store {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kManifestFormat = "hoikit-manifest/1";
constexpr const char* kImageNames[] = {"image.jpg", "image.jpeg", "image.png"};
constexpr const char* kAnnotatedNames[] = {"object_mesh.obj", "obj_annot1.obj"};
constexpr const char* kCoarseName = "obj_pcd_h_align.obj";
constexpr const char* kCanonicalName = "object_canonical.obj";
// Files whose presence makes a folder a sample folder.
constexpr const char* kMarkerNames[] = {"image.jpg",
                                        "image.jpeg",
                                        "image.png",
                                        "object_mesh.obj",
                                        "obj_annot1.obj",
                                        "obj_pcd_h_align.obj",
                                        "smplx_parameters.json",
                                        "h_mesh.obj",
                                        "object_mask.png",
                                        "person_mask.png"};

// A problem with one file of one sample.
struct SampleProblem {
  std::string file;
  std::string reason;
};

[[noreturn]] void Problem(const fs::path& file, const std::string& reason) {
  throw SampleProblem{file.string(), reason};
}

bool IsSampleFolder(const fs::path& dir) {
  for (const char* name : kMarkerNames) {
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

fs::path Normalized(const fs::path& p) {
  std::string s = fs::absolute(p).lexically_normal().generic_string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return fs::path(s);
}

bool IsUnder(const fs::path& p, const fs::path& root) {
  const std::string ps = Normalized(p).generic_string();
  const std::string rs = Normalized(root).generic_string();
  return ps == rs || (ps.size() > rs.size() && ps.compare(0, rs.size(), rs) == 0 && ps[rs.size()] == '/');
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

void CheckFiniteJson(const json& j, const fs::path& file, const std::string& where) {
  if (j.is_number_float()) {
    if (!std::isfinite(j.get<double>())) Problem(file, fmt::format("non-finite value (NaN/Inf) at {}", where));
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) CheckFiniteJson(j[i], file, fmt::format("{}[{}]", where, i));
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) CheckFiniteJson(it.value(), file, where + "/" + it.key());
  }
}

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
  CheckFiniteJson(j, file, "");
  return j;
}

// Flattened number list of a value that may be wrapped in lists ([[...]] → [...]).
std::vector<double> FlatNumbers(const json& j, const fs::path& file, const std::string& key) {
  std::vector<double> out;
  std::function<void(const json&)> rec = [&](const json& v) {
    if (v.is_array()) {
      for (const auto& x : v) rec(x);
    } else if (v.is_number()) {
      out.push_back(v.get<double>());
    } else {
      Problem(file, fmt::format("'{}' holds a non-number", key));
    }
  };
  rec(j);
  return out;
}

void CheckSmplxParams(const json& j, const fs::path& file) {
  if (!j.is_object()) Problem(file, "expected a JSON object of SMPL-X parameters");
  const std::map<std::string, std::size_t> sizes = {{"root_pose", 3}, {"body_pose", 63}, {"jaw_pose", 3},
                                                    {"cam_trans", 3}, {"focal", 2},      {"princpt", 2},
                                                    {"leye_pose", 3}, {"reye_pose", 3}};
  for (const char* key : {"root_pose", "body_pose"}) {
    if (!j.contains(key)) Problem(file, fmt::format("missing key '{}'", key));
  }
  if (!j.contains("shape") && !j.contains("betas")) Problem(file, "missing key 'shape' (or 'betas')");
  for (const auto& [key, n] : sizes) {
    if (!j.contains(key)) continue;
    const auto v = FlatNumbers(j[key], file, key);
    if (v.size() != n) Problem(file, fmt::format("'{}' has {} values, expected {}", key, v.size(), n));
  }
  for (const char* key : {"lhand_pose", "rhand_pose", "shape", "betas", "expr", "exp"}) {
    if (j.contains(key)) FlatNumbers(j[key], file, key);
  }
}

std::optional<std::array<double, 4>> ReadBox(const json& j, const char* key, const fs::path& file) {
  if (!j.contains(key)) return std::nullopt;
  const auto v = FlatNumbers(j[key], file, key);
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

Author AuthorFromJson(const json& j) {
  Author a;
  if (j.is_object()) {
    a.annotator = j.value("annotator", "");
    a.run_id = j.value("run_id", "");
  }
  return a;
}

json AuthorToJson(const Author& a) { return internal::AuthorJson(a); }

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
  for (const char* n : kImageNames) {
    if (fs::is_regular_file(dir / n)) {
      image_name = n;
      break;
    }
  }
  if (image_name.empty()) Problem(dir / "image.jpg", "missing file (required: image.jpg or image.png)");
  guard.Check(dir / image_name);
  const cv::Mat image =
      OnFile(dir / image_name, [&] { return image::ReadRgb(dir / image_name, guard.max_image_pixels); });
  a.image = rel(dir / image_name);
  a.image_width = image.cols;
  a.image_height = image.rows;

  // Masks of the image's size.
  const bool refine_is_edit = manifest && manifest->value("object_mask_refine_from_version", 0) > 0;
  for (const char* n : {"person_mask.png", "object_mask.png", "object_mask_refine.png"}) {
    const fs::path p = dir / n;
    const bool optional = std::string(n) == "object_mask_refine.png";
    if (!fs::is_regular_file(p)) {
      if (optional) continue;
      Problem(p, "missing file (required)");
    }
    guard.Check(p);
    OnFile(p, [&] { return image::ReadMask(p, a.image_width, a.image_height, guard.max_image_pixels); });
    if (std::string(n) == "person_mask.png") a.person_mask = rel(p);
    if (std::string(n) == "object_mask.png") a.object_mask = rel(p);
    if (optional && !refine_is_edit) a.object_mask_refine = rel(p);
  }
  if (fs::is_regular_file(dir / "depth.png")) {
    const fs::path p = dir / "depth.png";
    guard.Check(p);
    OnFile(p, [&] {
      const cv::Mat d = image::ReadDepth(p, image::DepthEncoding{depth_metres_per_unit}, guard.max_image_pixels);
      image::CheckSameSize(d, a.image_width, a.image_height, p.string());
      return 0;
    });
    a.depth = rel(p);
  }

  // Parameters, boxes, camera.
  const fs::path params_file = dir / "smplx_parameters.json";
  a.smplx_params = ReadCheckedJson(params_file, guard);
  CheckSmplxParams(a.smplx_params, params_file);
  a.smplx_parameters_file = rel(params_file);
  if (fs::is_regular_file(dir / "box_annotation.json")) {
    const fs::path p = dir / "box_annotation.json";
    const json boxes = ReadCheckedJson(p, guard);
    if (!boxes.is_object()) Problem(p, "expected {\"obj\": [x1,y1,x2,y2], \"human\": [x1,y1,x2,y2]}");
    a.object_box = ReadBox(boxes, "obj", p);
    a.human_box = ReadBox(boxes, "human", p);
  }
  const fs::path calib = dir / "calibration.json";
  const fs::path extr = dir / "extrinsic.json";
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
  if (fs::is_regular_file(dir / "h_mesh.obj")) {
    ReadCheckedMesh(dir / "h_mesh.obj", guard);
    a.human_mesh = rel(dir / "h_mesh.obj");
  }

  // Object: canonical mesh + poses.
  const std::string coarse_name = fs::is_regular_file(dir / kCoarseName) ? kCoarseName : "";
  const std::string annotated_name = FirstExisting(dir, {kAnnotatedNames[0], kAnnotatedNames[1]});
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
    Problem(dir / "object_mesh.obj", "missing file (required: object_mesh.obj, obj_annot1.obj or obj_pcd_h_align.obj)");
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

void WriteManifestRecords(AnnotationStore& store, const std::string& name, const PreparedSample& p,
                          const std::string& actor) {
  const json& m = *p.manifest;
  const std::string what = "manifest.json sample " + name;
  internal::RestoreMeshVersions(store, name, m, p.folder.dir, actor);
  if (m.contains("poses")) {
    std::vector<ObjectPose> poses;
    for (auto it = m["poses"].begin(); it != m["poses"].end(); ++it) {
      for (const auto& entry : it.value()) {
        ObjectPose pose;
        pose.stage = it.key();
        pose.object_from_canonical = Sim3FromJson(entry, what + " pose " + it.key());
        pose.author = AuthorFromJson(entry.value("author", json::object()));
        if (pose.author.annotator.empty() && pose.author.run_id.empty()) pose.author.annotator = actor;
        pose.created_at = entry.value("created_at", "");
        pose.id = entry.value("order", 0);
        pose.mesh_version = entry.value("mesh_version", 1);
        poses.push_back(pose);
      }
    }
    // Restore in the original global order (ids), so "latest" stays the same.
    std::stable_sort(poses.begin(), poses.end(), [](const ObjectPose& x, const ObjectPose& y) { return x.id < y.id; });
    for (const auto& pose : poses) internal::RestorePose(store, name, pose, actor);
  }
  if (m.contains("decisions")) {
    for (const auto& d : m["decisions"]) {
      internal::DecisionRow row{ParseDecisionTarget(d.value("target", "")),
                                ParseDecision(d.value("decision", "")),
                                d.value("annotator", actor),
                                d.value("created_at", ""),
                                d.value("revoked_at", ""),
                                d.value("revoked_by", ""),
                                d.value("revoke_reason", "")};
      internal::RestoreDecision(store, name, row, actor);
    }
  }
  if (m.contains("templates")) {
    for (const auto& t : m["templates"]) {
      // The template's bytes, when the export wrote them beside the sample's files (kept files
      // of the folder, read and checked with them).
      std::optional<std::string_view> bytes;
      const std::string file = t.value("file", "");
      if (!file.empty()) {
        for (const auto& [path, content] : p.files) {
          if (fs::path(path).filename() == file && fs::path(path).parent_path().filename() == p.folder.sample_id)
            bytes = content;
        }
        HOI_CHECK(bytes, "{}: template file {} is not in the sample folder", what, file);
      }
      internal::RestoreTemplate(
          store, name,
          TemplateAssignment{0, t.value("template_path", ""), t.value("annotator", actor), t.value("created_at", ""),
                             t.value("revoked_at", ""), t.value("revoked_by", ""), t.value("sha256", "")},
          actor, bytes);
    }
  }
  if (m.contains("cannot_annotate")) {
    for (const auto& f : m["cannot_annotate"]) {
      internal::RestoreCannotAnnotate(
          store, name,
          CannotAnnotateFlag{0, f.value("reason", ""), f.value("annotator", actor), f.value("created_at", ""),
                             f.value("revoked_at", ""), f.value("revoked_by", "")},
          actor);
    }
  }
  for (const auto& mask : p.masks) internal::RestoreMask(store, name, mask, actor);
  if (m.contains("contacts")) {
    for (const auto& c : m["contacts"]) {
      ContactParts cp;
      cp.part_ids = c.value("parts", std::vector<int>{});
      cp.part_map_version = c.value("part_map_version", "");
      cp.author = AuthorFromJson(c.value("author", json::object()));
      if (cp.author.annotator.empty() && cp.author.run_id.empty()) cp.author.annotator = actor;
      cp.created_at = c.value("created_at", "");
      internal::RestoreContact(store, name, cp, actor);
    }
  }
  if (m.contains("stage_predictions")) {
    for (const auto& j : m["stage_predictions"]) {
      const StagePrediction p = StagePredictionFromJson(j, what);
      AddStagePrediction(store, name, p, p.author, actor);
    }
  }
  if (m.contains("triplets")) {
    for (const auto& t : m["triplets"]) {
      internal::RestoreTriplet(store, name,
                               HoiTriplet{t.value("verb", ""), t.value("object", ""), t.value("annotator", actor),
                                          t.value("created_at", "")},
                               actor);
    }
  }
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
  guard.manifest_file = root / "manifest.json";

  // Manifest of an export (optional).
  json manifest;
  std::map<std::string, const json*> manifest_entries;
  const fs::path manifest_path = root / "manifest.json";
  if (fs::is_regular_file(manifest_path)) {
    CheckFileSize(manifest_path, options.max_file_bytes, "--max-file-mb");
    manifest = ReadJsonFile(manifest_path, options.max_json_depth);
    HOI_CHECK(manifest.is_object() && manifest.value("format", "") == kManifestFormat,
              "{}: not a hoikit manifest (expected \"format\": \"{}\")", manifest_path.string(), kManifestFormat);
    if (manifest.contains("samples")) {
      for (const auto& s : manifest["samples"]) manifest_entries[s.value("name", "")] = &s;
    }
    if (manifest.contains("runs")) {
      store.WriteTransaction([&] {
        for (const auto& r : manifest["runs"]) {
          Run run;
          run.id = r.value("id", "");
          run.tool = r.value("tool", "");
          run.config = r.value("config", json::object());
          run.version = r.value("version", "");
          run.started_at = r.value("started_at", "");
          run.finished_at = r.value("finished_at", "");
          run.status = r.value("status", "");
          HOI_CHECK(!run.id.empty(), "{}: a run without id", manifest_path.string());
          internal::RestoreRun(store, run, options.actor);
        }
      });
    }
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
        if (prepared.manifest) WriteManifestRecords(store, name, prepared, options.actor);
        if (manifest.contains("runs")) {
          for (const auto& r : manifest["runs"]) {
            if (!r.contains("metrics")) continue;
            for (const auto& mv : r["metrics"]) {
              if (mv.value("sample", "") != name) continue;
              internal::RestoreMetric(store, MetricValue{r.value("id", ""), name, mv.value("method", ""),
                                                         mv.value("metric", ""), mv.value("value", 0.0)});
            }
          }
        }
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

// ---------------------------------------------------------------------------------------------
// Export

namespace {

void CopyFileAtomic(const fs::path& from, const fs::path& to) {
  HOI_CHECK(fs::is_regular_file(from), "export: source file {} is missing", from.string());
  WriteFileAtomic(to, ReadFileToString(from));
}

void WriteBytes(const fs::path& to, const std::vector<std::uint8_t>& bytes) {
  WriteFileAtomic(to, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// `order`: position of the pose among all poses of its sample (restores "latest" on import).
json PoseToJson(const ObjectPose& p, int order) {
  json j = Sim3ToJson(p.object_from_canonical);
  j["author"] = AuthorToJson(p.author);
  j["created_at"] = p.created_at;
  j["order"] = order;
  j["mesh_version"] = p.mesh_version;
  return j;
}

}  // namespace

namespace {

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
  const fs::path m = dir / "manifest.json";
  HOI_CHECK(fs::is_regular_file(m),
            "export: {} is not empty and holds no manifest.json of a previous export; --force only replaces a "
            "previous export; choose an empty or new folder",
            dir.string());
  const json manifest = ReadJsonFile(m);
  HOI_CHECK(manifest.is_object() && manifest.value("format", "") == kManifestFormat && manifest.contains("files") &&
                manifest["files"].is_array(),
            "export: {} is not the manifest of a previous export (no \"format\": \"{}\" with \"files\"); --force "
            "only replaces a previous export",
            m.string(), kManifestFormat);
  std::set<std::string> files{"manifest.json"};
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
    report.manifest = out_dir / "manifest.json";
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
  json manifest{{"format", kManifestFormat},
                {"hoikit_version", Version()},
                {"exported_at", NowIso8601()},
                {"store", store.path().string()},
                {"schema_version", store.schema_version()}};
  json runs = json::array();
  for (const Run& r : store.Runs()) {
    json metrics = json::array();
    for (const auto& m : store.Metrics(r.id)) {
      metrics.push_back({{"sample", m.sample}, {"method", m.method}, {"metric", m.metric}, {"value", m.value}});
    }
    runs.push_back({{"id", r.id},
                    {"tool", r.tool},
                    {"config", r.config},
                    {"version", r.version},
                    {"started_at", r.started_at},
                    {"finished_at", r.finished_at},
                    {"status", r.status},
                    {"metrics", metrics}});
  }
  manifest["runs"] = runs;
  json entries = json::array();
  ExportReport report;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (progress) progress(i, samples.size(), s.name);
    const SampleAssets a = store.GetAssets(s.name);
    const fs::path dir = out_dir / s.category / s.sample_id;
    fs::create_directories(dir);
    auto copy = [&](const std::string& rel, const std::string& name) {
      if (!rel.empty()) CopyFileAtomic(store.Resolve(rel), dir / name);
    };
    copy(a.image, fs::path(a.image).filename().string());
    copy(a.person_mask, "person_mask.png");
    copy(a.object_mask, "object_mask.png");
    copy(a.depth, "depth.png");
    copy(a.human_mesh, "h_mesh.obj");
    if (!a.smplx_parameters_file.empty() && fs::is_regular_file(store.Resolve(a.smplx_parameters_file))) {
      copy(a.smplx_parameters_file, "smplx_parameters.json");
    } else {
      WriteJsonFile(dir / "smplx_parameters.json", a.smplx_params);
    }
    if (a.object_box || a.human_box) {
      json boxes = json::object();
      if (a.object_box) boxes["obj"] = *a.object_box;
      if (a.human_box) boxes["human"] = *a.human_box;
      WriteJsonFile(dir / "box_annotation.json", boxes, -1);
    }
    if (!a.camera.is_null()) {
      const camera::PinholeCamera cam = camera::CameraFromJson(a.camera);
      json k = json::array();
      const Eigen::Matrix3d K = cam.K();
      for (int r = 0; r < 3; ++r) k.push_back({K(r, 0), K(r, 1), K(r, 2)});
      WriteJsonFile(dir / "calibration.json", json{{"K", k}}, -1);
      json rot = json::array();
      for (int r = 0; r < 3; ++r) {
        rot.push_back(
            {cam.cam_from_world_rotation(r, 0), cam.cam_from_world_rotation(r, 1), cam.cam_from_world_rotation(r, 2)});
      }
      const auto& t = cam.cam_from_world_translation;
      WriteJsonFile(dir / "extrinsic.json", json{{"rotation", rot}, {"translation", {t.x(), t.y(), t.z()}}}, -1);
    }

    // Object meshes: the latest mesh version and its poses (every version is in object_meshes/).
    const int mesh_version = LatestMeshVersion(store, s.name);
    if (mesh_version == 1 && !a.object_mesh.empty()) {
      const fs::path canonical_src = store.Resolve(a.object_mesh);
      HOI_CHECK(fs::is_regular_file(canonical_src), "export: canonical object mesh {} of sample '{}' is missing",
                canonical_src.string(), s.name);
    }
    const mesh::TriangleMesh canonical = LoadObjectMesh(store, s.name, mesh_version);
    mesh::WriteMesh(dir / kCanonicalName, canonical);
    const auto latest = internal::LatestPosesOfVersion(store, s.name, mesh_version);
    if (auto it = latest.find(kStageCoarse); it != latest.end()) {
      mesh::WriteMesh(dir / kCoarseName, canonical.Transformed(it->second.object_from_canonical));
    }
    const ObjectPose* annotated = nullptr;
    if (auto it = latest.find(kStageGroundTruth); it != latest.end()) {
      annotated = &it->second;
    } else if (auto f = latest.find(kStageFine); f != latest.end()) {
      annotated = &f->second;
    }
    if (annotated) mesh::WriteMesh(dir / "object_mesh.obj", canonical.Transformed(annotated->object_from_canonical));

    json entry{{"name", s.name},
               {"category", s.category},
               {"sample_id", s.sample_id},
               {"folder", s.category + "/" + s.sample_id},
               {"canonical_mesh", kCanonicalName}};
    json poses = json::object();
    int order = 0;
    for (const auto& p : internal::AllPoses(store, s.name)) poses[p.stage].push_back(PoseToJson(p, order++));
    entry["poses"] = poses;
    entry["mesh_versions"] = internal::ExportMeshVersions(store, s.name, dir);
    json decisions = json::array();
    for (const auto& d : internal::AllDecisions(store, s.name)) {
      json dj{{"target", ToString(d.target)},
              {"decision", ToString(d.decision)},
              {"annotator", d.annotator},
              {"created_at", d.created_at}};
      if (!d.revoked_at.empty()) {
        dj["revoked_at"] = d.revoked_at;
        dj["revoked_by"] = d.revoked_by;
      }
      if (!d.revoke_reason.empty()) dj["revoke_reason"] = d.revoke_reason;
      decisions.push_back(dj);
    }
    entry["decisions"] = decisions;
    json latest_decisions = json::object();
    for (auto target : {DecisionTarget::kHuman, DecisionTarget::kObject}) {
      const auto d = store.LatestDecision(s.name, target);
      latest_decisions[ToString(target)] = d ? json(ToString(d->decision)) : json(nullptr);
    }
    entry["latest_decisions"] = latest_decisions;
    json templates = json::array();
    auto revocation = [](json& j, const std::string& revoked_at, const std::string& revoked_by) {
      if (revoked_at.empty()) return;
      j["revoked_at"] = revoked_at;
      j["revoked_by"] = revoked_by;
    };
    for (const auto& t : internal::AllTemplates(store, s.name)) {
      json tj{{"template_path", t.template_path}, {"annotator", t.annotator}, {"created_at", t.created_at}};
      if (!t.template_sha256.empty()) {
        // The kept bytes beside the sample's files (schema 11), named by their content.
        const std::string file =
            "template_" + t.template_sha256.substr(0, 16) + fs::path(t.template_path).extension().string();
        WriteFileAtomic(dir / file, store.ReadTemplate(s.name, t));
        tj["file"] = file;
        tj["sha256"] = t.template_sha256;
      }
      revocation(tj, t.revoked_at, t.revoked_by);
      templates.push_back(tj);
    }
    entry["templates"] = templates;
    json flags = json::array();
    for (const auto& f : internal::AllCannotAnnotate(store, s.name)) {
      json fj{{"reason", f.reason}, {"annotator", f.annotator}, {"created_at", f.created_at}};
      revocation(fj, f.revoked_at, f.revoked_by);
      flags.push_back(fj);
    }
    if (!flags.empty()) entry["cannot_annotate"] = flags;
    json masks = json::array();
    for (const char* kind : {"object", "person"}) {
      for (const auto& m : internal::AllMasks(store, s.name, kind)) {
        std::vector<std::uint8_t> bytes = m.png;
        if (bytes.empty()) bytes = ReadFileToBytes(store.Resolve(m.path));
        const std::string file = fmt::format("masks/{}_mask_v{}.png", kind, m.version);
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
        revocation(mj, m.revoked_at, m.revoked_by);
        masks.push_back(mj);
      }
    }
    // The dataset's refined object mask: the current edited version, cropped to the photo.
    const auto current_object = store.LatestMask(s.name, "object");
    const int refine_version = current_object ? current_object->version : 0;
    if (current_object) {
      const cv::Mat refined = LoadCurrentMask(store, s.name, a, "object");
      image::WriteImage(dir / "object_mask_refine.png", refined);
    } else {
      copy(a.object_mask_refine, "object_mask_refine.png");
    }
    entry["masks"] = masks;
    if (refine_version > 0) entry["object_mask_refine_from_version"] = refine_version;
    json contacts = json::array();
    for (const auto& c : store.ContactHistory(s.name)) {
      contacts.push_back({{"parts", c.part_ids},
                          {"part_map_version", c.part_map_version},
                          {"author", AuthorToJson(c.author)},
                          {"created_at", c.created_at}});
    }
    entry["contacts"] = contacts;
    json stage_predictions = json::array();
    for (const auto& p : StagePredictionHistory(store, s.name)) stage_predictions.push_back(StagePredictionToJson(p));
    if (!stage_predictions.empty()) entry["stage_predictions"] = stage_predictions;
    json triplets = json::array();
    for (const auto& t : store.Triplets(s.name)) {
      triplets.push_back(
          {{"verb", t.verb}, {"object", t.object}, {"annotator", t.annotator}, {"created_at", t.created_at}});
    }
    entry["triplets"] = triplets;
    entries.push_back(entry);
    ++report.exported;
  }
  manifest["samples"] = entries;
  manifest["files"] = FilesUnder(out_dir);  // what --force may replace next time
  report.manifest = out_dir / "manifest.json";
  WriteJsonFile(report.manifest, manifest);
  if (progress) progress(samples.size(), samples.size(), "");
  return report;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// verify

std::vector<VerifyProblem> VerifyStore(const AnnotationStore& store, const ProgressCallback& progress) {
  std::vector<VerifyProblem> out;
  for (const std::string& p : store.CheckDatabase()) out.push_back({"", store.path().string(), p});
  if (!out.empty()) return out;  // a damaged file: the rows below cannot be trusted
  for (const auto& p : store.VerifyFiles()) out.push_back({EscapeBytes(p.sample), EscapeBytes(p.path), p.reason});
  // Every asset a sample names must be kept (a store of schema >= 5 never reads the dataset).
  const auto samples = store.ListSamples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (progress) progress(i, samples.size(), s.name);
    const SampleAssets a = store.GetAssets(s.name);
    const auto kept = store.SampleFiles(s.name);
    for (const std::string* rel : {&a.image, &a.person_mask, &a.object_mask, &a.object_mask_refine, &a.depth,
                                   &a.human_mesh, &a.object_mesh, &a.smplx_parameters_file}) {
      if (rel->empty() || fs::path(*rel).is_absolute() || kept.count(*rel)) continue;
      const bool flagged = std::any_of(out.begin(), out.end(), [&](const VerifyProblem& p) {
        return p.sample == EscapeBytes(s.name) && p.file == EscapeBytes(*rel);
      });
      if (!flagged) out.push_back({EscapeBytes(s.name), EscapeBytes(*rel), "asset is not kept in the store"});
    }
  }
  if (progress) progress(samples.size(), samples.size(), "");
  return out;
}

// ---------------------------------------------------------------------------------------------
// show / status JSON

nlohmann::json SampleToJson(const AnnotationStore& store, const std::string& name) {
  const Sample s = store.GetSample(name);
  const SampleAssets a = store.GetAssets(name);
  json j{{"name", s.name}, {"category", s.category}, {"sample_id", s.sample_id}, {"created_at", s.created_at}};
  json files = json::object();
  const auto kept = store.SampleFiles(name);
  auto add = [&](const char* key, const std::string& rel) {
    if (rel.empty()) return;
    files[key] = {{"path", rel}, {"resolved", store.Resolve(rel).string()}};
    if (auto it = kept.find(rel); it != kept.end()) files[key]["sha256"] = it->second;
  };
  add("image", a.image);
  add("person_mask", a.person_mask);
  add("object_mask", a.object_mask);
  add("object_mask_refine", a.object_mask_refine);
  add("depth", a.depth);
  add("human_mesh", a.human_mesh);
  add("object_mesh", a.object_mesh);
  add("smplx_parameters", a.smplx_parameters_file);
  j["files"] = files;
  j["image_size"] = {a.image_width, a.image_height};
  j["camera"] = a.camera;
  j["smplx_parameters"] = a.smplx_params;
  j["boxes"] = {{"obj", a.object_box ? json(*a.object_box) : json(nullptr)},
                {"human", a.human_box ? json(*a.human_box) : json(nullptr)}};
  j["content_hash"] = a.content_hash;
  json poses = json::object();
  for (const auto& stage : store.Stages(name)) {
    const auto history = store.PoseHistory(name, stage);
    json h = json::array();
    for (const auto& p : history) {
      json pj = Sim3ToJson(p.object_from_canonical);
      pj["author"] = AuthorToJson(p.author);
      pj["created_at"] = p.created_at;
      pj["id"] = p.id;
      pj["mesh_version"] = p.mesh_version;
      h.push_back(pj);
    }
    poses[stage] = {{"latest", h.back()}, {"history", h}};
  }
  j["poses"] = poses;
  json versions = json::array();
  for (const auto& v : store.ObjectMeshVersions(name)) {
    versions.push_back({{"version", v.version},
                        {"source", v.source},
                        {"author", AuthorToJson(v.author)},
                        {"created_at", v.created_at},
                        {"content_hash", v.content_hash},
                        {"stored", v.path.empty() ? "in the store" : v.path}});
  }
  j["mesh_versions"] = versions;
  json decisions = json::object();
  for (auto target : {DecisionTarget::kHuman, DecisionTarget::kObject}) {
    json h = json::array();
    for (const auto& d : store.DecisionHistory(name, target)) {
      h.push_back({{"decision", ToString(d.decision)}, {"annotator", d.annotator}, {"created_at", d.created_at}});
    }
    const auto latest = store.LatestDecision(name, target);
    decisions[ToString(target)] = {{"latest", latest ? json(ToString(latest->decision)) : json(nullptr)},
                                   {"history", h}};
  }
  j["decisions"] = decisions;
  const auto tmpl = store.LatestTemplate(name);
  j["template"] = tmpl ? json{{"template_path", tmpl->template_path},
                              {"annotator", tmpl->annotator},
                              {"created_at", tmpl->created_at}}
                       : json(nullptr);
  json masks = json::array();
  for (const char* kind : {"object", "person"}) {
    for (const auto& m : store.MaskHistory(name, kind)) {
      json mj{{"kind", kind},
              {"version", m.version},
              {"annotator", m.annotator},
              {"created_at", m.created_at},
              {"offset", {m.offset_x, m.offset_y}}};
      if (!m.path.empty())
        mj["path"] = m.path;
      else
        mj["bytes"] = m.png.size();
      masks.push_back(mj);
    }
  }
  j["masks"] = masks;
  const auto flag = store.CannotAnnotate(name);
  j["cannot_annotate"] =
      flag ? json{{"reason", flag->reason}, {"annotator", flag->annotator}, {"created_at", flag->created_at}}
           : json(nullptr);
  const auto contacts = store.LatestContactParts(name);
  j["contacts"] = contacts ? json{{"parts", contacts->part_ids},
                                  {"part_map_version", contacts->part_map_version},
                                  {"author", AuthorToJson(contacts->author)},
                                  {"created_at", contacts->created_at}}
                           : json(nullptr);
  json triplets = json::array();
  for (const auto& t : store.Triplets(name)) {
    triplets.push_back({{"verb", t.verb}, {"object", t.object}, {"annotator", t.annotator}});
  }
  j["triplets"] = triplets;
  json stage_predictions = json::array();
  for (const auto& p : StagePredictionHistory(store, name)) {
    json pj{
        {"stage", p.stage}, {"run_id", p.author.run_id}, {"created_at", p.created_at}, {"human", p.smplx.has_value()}};
    if (p.smplx) pj["human_frame"] = p.human_frame;
    if (p.contact_parts) pj["contact_parts"] = *p.contact_parts;
    if (p.contact_vertices) {
      pj["contact_vertices"] = p.contact_vertices->size();
      pj["contact_vertex_count"] = p.contact_vertex_count;
    }
    stage_predictions.push_back(pj);
  }
  j["stage_predictions"] = stage_predictions;
  json metrics = json::array();
  for (const auto& r : store.Runs()) {
    for (const auto& m : store.Metrics(r.id)) {
      if (m.sample != name) continue;
      metrics.push_back(
          {{"run_id", m.run_id}, {"tool", r.tool}, {"method", m.method}, {"metric", m.metric}, {"value", m.value}});
    }
  }
  j["metrics"] = metrics;
  return j;
}

namespace {

json RunVersionsToJson(const StoreStatus& st) {
  json out = json::array();
  for (const auto& r : st.runs_per_version) {
    out.push_back({{"tool", r.tool}, {"version", r.version}, {"runs", r.runs}, {"last_started_at", r.last_started_at}});
  }
  return out;
}

}  // namespace

nlohmann::json StatusToJson(const StoreStatus& st) {
  return json{{"samples", st.samples},
              {"samples_per_category", st.samples_per_category},
              {"samples_per_stage", st.samples_per_stage},
              {"poses_per_stage", st.poses_per_stage},
              {"decisions", st.decisions},
              {"samples_with_contacts", st.samples_with_contacts},
              {"samples_cannot_annotate", st.samples_cannot_annotate},
              {"active_leases", st.active_leases},
              {"runs", st.runs},
              {"runs_per_version", RunVersionsToJson(st)},
              {"annotators", st.annotators}};
}

}  // namespace hoi::store
