#include "hoi/store/object_meshes.h"

#include <fmt/format.h>

#include <algorithm>

#include "hoi/core/dataset_layout.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/mesh/obj_text.h"
#include "store_internal.h"

namespace hoi::store {

int LatestMeshVersion(const AnnotationStore& store, const std::string& sample) {
  const auto latest = store.LatestObjectMeshVersion(sample);
  return latest ? latest->version : 1;
}

mesh::TriangleMesh LoadObjectMesh(const AnnotationStore& store, const std::string& sample, int version) {
  const auto versions = store.ObjectMeshVersions(sample);
  if (versions.empty()) {
    // A sample without a recorded version (no object mesh): only version 1 can be asked for.
    HOI_CHECK(version <= 1, "sample {}: no object mesh version {}", sample, version);
    const SampleAssets a = store.GetAssets(sample);
    HOI_CHECK(!a.object_mesh.empty(), "sample {}: no object mesh recorded", sample);
    return mesh::ReadMesh(store.Resolve(a.object_mesh));
  }
  const int wanted = version == 0 ? versions.back().version : version;
  for (const ObjectMeshVersion& v : versions) {
    if (v.version != wanted) continue;
    if (!v.path.empty()) return mesh::ReadMesh(store.Resolve(v.path));
    return mesh::ParseObjText(store.ObjectMeshText(sample, wanted), fmt::format("{} object mesh v{}", sample, wanted));
  }
  HOI_THROW("sample {}: no object mesh version {} (latest: {})", sample, wanted, versions.back().version);
}

}  // namespace hoi::store

// ---------------------------------------------------------------------------------------------
// Manifest support (export / import of dataset folders).

namespace hoi::store::internal {

nlohmann::json AuthorJson(const Author& a) {
  nlohmann::json j = nlohmann::json::object();
  if (!a.annotator.empty()) j["annotator"] = a.annotator;
  if (!a.run_id.empty()) j["run_id"] = a.run_id;
  return j;
}

nlohmann::json ExportMeshVersions(const AnnotationStore& store, const std::string& sample,
                                  const std::filesystem::path& dir) {
  nlohmann::json out = nlohmann::json::array();
  for (const ObjectMeshVersion& v : store.ObjectMeshVersions(sample)) {
    const std::string file = DatasetLayout::ObjectMeshVersionFile(v.version);
    if (!v.path.empty()) {
      const std::filesystem::path src = store.Resolve(v.path);
      HOI_CHECK(std::filesystem::is_regular_file(src), "export: object mesh v{} {} of sample '{}' is missing",
                v.version, src.string(), sample);
      if (src.extension() == ".obj") {
        WriteFileAtomic(dir / file, ReadFileToString(src));
      } else {
        mesh::WriteMesh(dir / file, mesh::ReadMesh(src));
      }
    } else {
      WriteFileAtomic(dir / file, store.ObjectMeshText(sample, v.version));
    }
    nlohmann::json j{{"version", v.version},
                     {"file", file},
                     {"source", v.source},
                     {"content_hash", v.content_hash},
                     {"author", AuthorJson(v.author)},
                     {"created_at", v.created_at}};
    if (!v.source_file.empty()) j["source_file"] = v.source_file;
    out.push_back(j);
  }
  return out;
}

void RestoreMeshVersions(AnnotationStore& store, const std::string& sample, const nlohmann::json& entry,
                         const std::filesystem::path& dir, const std::string& actor) {
  std::vector<nlohmann::json> versions;
  for (const auto& v : entry.value("mesh_versions", nlohmann::json::array())) versions.push_back(v);
  std::sort(versions.begin(), versions.end(), [](const nlohmann::json& x, const nlohmann::json& y) {
    return x.value("version", 0) < y.value("version", 0);
  });
  for (const auto& j : versions) {
    ObjectMeshVersion v;
    v.version = j.value("version", 0);
    v.source = j.value("source", "");
    v.content_hash = j.value("content_hash", "");
    v.source_file = j.value("source_file", "");
    const auto author = j.value("author", nlohmann::json::object());
    v.author.annotator = author.value("annotator", "");
    v.author.run_id = author.value("run_id", "");
    v.created_at = j.value("created_at", "");
    const std::filesystem::path file = dir / j.value("file", "");
    // Version 1 is the re-imported file itself (AddSample); only its record is restored.
    RestoreObjectMeshVersion(store, sample, v,
                             v.version == 1 ? std::string() : mesh::FormatObjText(mesh::ReadMesh(file)), actor);
  }
}

std::map<std::string, ObjectPose> LatestPosesOfVersion(const AnnotationStore& store, const std::string& sample,
                                                       int mesh_version) {
  std::map<std::string, ObjectPose> out;
  for (const ObjectPose& p : AllPoses(store, sample)) {
    if (p.mesh_version == mesh_version) out[p.stage] = p;
  }
  return out;
}

}  // namespace hoi::store::internal
