// The manifest's records (hoikit-manifest/1, DatasetLayout::kManifest) to and from the store,
// and the JSON of `hoi-store show` and `status`.

#include <algorithm>

#include "dataset_internal.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/stage_predictions.h"
#include "store_internal.h"

namespace hoi::store {

using nlohmann::json;

namespace internal {

namespace fs = std::filesystem;

namespace {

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

Author AuthorFromJson(const json& j) {
  Author a;
  if (j.is_object()) {
    a.annotator = j.value("annotator", "");
    a.run_id = j.value("run_id", "");
  }
  return a;
}

json AuthorToJson(const Author& a) { return AuthorJson(a); }

void AddRevocation(json& j, const std::string& revoked_at, const std::string& revoked_by) {
  if (revoked_at.empty()) return;
  j["revoked_at"] = revoked_at;
  j["revoked_by"] = revoked_by;
}

void AddManifestRecords(const AnnotationStore& store, const Sample& s, json& entry) {
  json poses = json::object();
  int order = 0;
  for (const auto& p : AllPoses(store, s.name)) poses[p.stage].push_back(PoseToJson(p, order++));
  entry["poses"] = poses;
  json decisions = json::array();
  for (const auto& d : AllDecisions(store, s.name)) {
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
  for (const auto& t : AllTemplates(store, s.name)) {
    json tj{{"template_path", t.template_path}, {"annotator", t.annotator}, {"created_at", t.created_at}};
    if (!t.template_sha256.empty()) {  // its bytes: export writes them beside the sample's files
      tj["file"] = TemplateExportFile(t);
      tj["sha256"] = t.template_sha256;
    }
    AddRevocation(tj, t.revoked_at, t.revoked_by);
    templates.push_back(tj);
  }
  entry["templates"] = templates;
  json flags = json::array();
  for (const auto& f : AllCannotAnnotate(store, s.name)) {
    json fj{{"reason", f.reason}, {"annotator", f.annotator}, {"created_at", f.created_at}};
    AddRevocation(fj, f.revoked_at, f.revoked_by);
    flags.push_back(fj);
  }
  if (!flags.empty()) entry["cannot_annotate"] = flags;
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
}

std::string TemplateExportFile(const TemplateAssignment& t) {
  return "template_" + t.template_sha256.substr(0, 16) + fs::path(t.template_path).extension().string();
}

void RestoreManifestRecords(AnnotationStore& store, const std::string& name, const json& m, const fs::path& sample_dir,
                            const std::vector<MaskVersion>& masks, const std::string& actor) {
  const std::string what = "manifest.json sample " + name;
  RestoreMeshVersions(store, name, m, sample_dir, actor);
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
    for (const auto& pose : poses) RestorePose(store, name, pose, actor);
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
      RestoreDecision(store, name, row, actor);
    }
  }
  if (m.contains("templates")) {
    for (const auto& t : m["templates"]) {
      // The template's bytes, when the export wrote them beside the sample's files: a file of
      // the sample folder itself (a plain name), whose SHA-256 RestoreTemplate checks.
      std::optional<std::string> bytes;
      const std::string file = t.value("file", "");
      if (!file.empty()) {
        HOI_CHECK(fs::path(file).filename() == fs::path(file) && file != ".." && file != ".",
                  "{}: template file '{}' is not a file name of the sample folder", what, file);
        HOI_CHECK(fs::is_regular_file(sample_dir / file) && !fs::is_symlink(sample_dir / file),
                  "{}: template file {} is missing", what, (sample_dir / file).string());
        bytes = ReadFileToString(sample_dir / file);
      }
      RestoreTemplate(
          store, name,
          TemplateAssignment{0, t.value("template_path", ""), t.value("annotator", actor), t.value("created_at", ""),
                             t.value("revoked_at", ""), t.value("revoked_by", ""), t.value("sha256", "")},
          actor, bytes ? std::optional<std::string_view>(*bytes) : std::nullopt);
    }
  }
  if (m.contains("cannot_annotate")) {
    for (const auto& f : m["cannot_annotate"]) {
      RestoreCannotAnnotate(
          store, name,
          CannotAnnotateFlag{0, f.value("reason", ""), f.value("annotator", actor), f.value("created_at", ""),
                             f.value("revoked_at", ""), f.value("revoked_by", "")},
          actor);
    }
  }
  for (const auto& mask : masks) RestoreMask(store, name, mask, actor);
  if (m.contains("contacts")) {
    for (const auto& c : m["contacts"]) {
      ContactParts cp;
      cp.part_ids = c.value("parts", std::vector<int>{});
      cp.part_map_version = c.value("part_map_version", "");
      cp.author = AuthorFromJson(c.value("author", json::object()));
      if (cp.author.annotator.empty() && cp.author.run_id.empty()) cp.author.annotator = actor;
      cp.created_at = c.value("created_at", "");
      RestoreContact(store, name, cp, actor);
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
      RestoreTriplet(store, name,
                     HoiTriplet{t.value("verb", ""), t.value("object", ""), t.value("annotator", actor),
                                t.value("created_at", "")},
                     actor);
    }
  }
}

json ManifestRuns(const AnnotationStore& store) {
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
  return runs;
}

void RestoreManifestRuns(AnnotationStore& store, const json& manifest, const fs::path& manifest_path,
                         const std::string& actor) {
  if (!manifest.contains("runs")) return;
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
      RestoreRun(store, run, actor);
    }
  });
}

void RestoreManifestMetrics(AnnotationStore& store, const json& manifest, const std::string& name) {
  if (!manifest.contains("runs")) return;
  for (const auto& r : manifest["runs"]) {
    if (!r.contains("metrics")) continue;
    for (const auto& mv : r["metrics"]) {
      if (mv.value("sample", "") != name) continue;
      RestoreMetric(store, MetricValue{r.value("id", ""), name, mv.value("method", ""), mv.value("metric", ""),
                                       mv.value("value", 0.0)});
    }
  }
}

}  // namespace internal

using internal::AuthorToJson;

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
