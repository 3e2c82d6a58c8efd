#include "hoi/store/predictions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/json.h"
#include "hoi/geometry/registration.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/stage_predictions.h"

namespace hoi::store {

namespace fs = std::filesystem;

namespace {

constexpr int kNumParts = 34;  // hoi::body::kNumParts (the 34-part map)

// An entry that cannot be used; caught per entry.
struct Refusal {
  std::string message;
};

// JSON has no NaN/Infinity, but Python's json.dumps writes them: turn the bare tokens (outside
// strings) into strings, so the entry is refused as non-finite instead of the whole file as
// malformed.
std::string QuoteNonFiniteTokens(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size())
        out += text[++i];
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
      out += c;
      continue;
    }
    bool replaced = false;
    for (const char* token : {"-Infinity", "Infinity", "NaN"}) {
      const std::size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0) {
        out += fmt::format("\"{}\"", token);
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

// The readers of hoi/core/json.h (errors name the value's JSON pointer in the entry), their
// hoi::Error turned into a Refusal of the entry.
template <typename F>
auto Refusing(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error& e) {
    throw Refusal{e.what()};
  }
}

double Number(const JsonView& v) {
  return Refusing([&] { return ReadFinite(v); });
}

Eigen::MatrixXd Matrix(const JsonView& v, int rows, int cols) {
  return Refusing([&] { return ReadMatrixN(v, rows, cols); });
}

// Checks the parts of a similarity one by one, so the message says which is wrong.
geometry::Sim3 CheckedSim3(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, double s) {
  if (!(s > 0)) throw Refusal{fmt::format("scale s = {} is not positive", s)};
  const double orth = (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-6) {
    throw Refusal{fmt::format("R is not orthonormal (max |R·Rᵀ − I| = {:.3g} > 1e-6)", orth)};
  }
  if (r.determinant() < 0) throw Refusal{"R is a reflection (det R = −1), not a rotation"};
  geometry::Sim3 out;
  out.rotation = r;
  out.translation = t;
  out.scale = s;
  return out;
}

// Pose of one entry: {R, t, s} or {T} (4×4, [s·R t; 0 0 0 1]).
std::optional<geometry::Sim3> PoseOfEntry(const nlohmann::json& e) {
  const JsonView entry(e);
  if (e.contains("T")) {
    if (e.contains("R") || e.contains("t") || e.contains("s")) throw Refusal{"give either T or R, t, s, not both"};
    const Eigen::MatrixXd m = Matrix(entry.At("T"), 4, 4);
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
      throw Refusal{"T's last row must be [0, 0, 0, 1]"};
    }
    const Eigen::Matrix3d sr = m.topLeftCorner<3, 3>();
    const double det = sr.determinant();
    if (!(std::abs(det) > 0)) throw Refusal{"T's 3×3 block is singular (scale 0)"};
    const double s = std::cbrt(std::abs(det));
    Eigen::Matrix3d r = sr / s;
    if (det < 0) throw Refusal{"T's 3×3 block is a reflection (det < 0), not s·R"};
    return CheckedSim3(r, m.topRightCorner<3, 1>(), s);
  }
  const bool any = e.contains("R") || e.contains("t") || e.contains("s");
  if (!any) return std::nullopt;
  if (!e.contains("R") || !e.contains("t") || !e.contains("s")) throw Refusal{"a pose needs R (3×3), t (3) and s"};
  const Eigen::Matrix3d r = Matrix(entry.At("R"), 3, 3);
  const Eigen::Vector3d t = Matrix(entry.At("t"), 3, 1);
  const double s = Number(entry.At("s"));
  return CheckedSim3(r, t, s);
}

std::vector<int> ContactPartsOfEntry(const nlohmann::json& j) {
  if (!j.is_array()) throw Refusal{"contact_parts must be an array of part ids"};
  std::set<int> parts;
  for (const auto& v : j) {
    if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() >= kNumParts) {
      throw Refusal{fmt::format("contact_parts: {} is not a part id in [0, {})", v.dump(), kNumParts)};
    }
    parts.insert(v.get<int>());
  }
  return {parts.begin(), parts.end()};
}

// Per-vertex contact labels: numbers in [0, 1] (0/1 labels or probabilities; >= 0.5 is contact).
std::vector<bool> ContactVerticesOfEntry(const nlohmann::json& j) {
  if (!j.is_array() || j.empty())
    throw Refusal{"contact_vertices must be a non-empty array, one label per human vertex"};
  std::vector<bool> out(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    const double v = Number(JsonView(j, "", "/contact_vertices").At(i));
    if (v < 0 || v > 1) throw Refusal{fmt::format("contact_vertices[{}] = {} is outside [0, 1]", i, v)};
    out[i] = v >= 0.5;
  }
  return out;
}

// SMPL-X parameters in the dataset's key layout (body::ParamsFromJson), hands as 45 axis-angle
// values (PCA coefficients are not accepted: their meaning depends on the model's components).
HumanPrediction HumanOfEntry(const nlohmann::json& j) {
  if (!j.is_object()) throw Refusal{"smplx must be an object with the keys of smplx_parameters.json"};
  HumanPrediction h;
  h.given = j;
  try {
    h.params = body::ParamsFromJson(j, "smplx");
    if (j.contains("cam_trans")) h.cam_trans = body::CamTranslation(j, "smplx");
  } catch (const Error& e) {
    throw Refusal{e.what()};
  }
  for (const auto& [key, v] :
       {std::pair{"lhand_pose", &h.params.lhand_pose}, std::pair{"rhand_pose", &h.params.rhand_pose}}) {
    if (v->size() != 45) {
      throw Refusal{
          fmt::format("smplx: key '{}' has {} values, expected 45 (axis-angle of 15 joints)", key, v->size())};
    }
  }
  for (const auto& [key, v] : {std::pair{"shape", &h.params.betas}, std::pair{"expr", &h.params.expression}}) {
    if (v->size() > 300)
      throw Refusal{fmt::format("smplx: key '{}' has {} values, more than any model has", key, v->size())};
  }
  return h;
}

geometry::Sim3 ToBodyFrame(const AnnotationStore& store, const std::string& sample, const geometry::Sim3& pose,
                           PredictionFrame frame) {
  if (frame == PredictionFrame::kBody) return pose;
  const auto cam_from_body = CamFromBody(store.GetAssets(sample), sample);
  if (!cam_from_body) throw Refusal{"frame camera: the sample has no camera to convert with"};
  return cam_from_body->Inverse() * pose;
}

// Collects accepted entries; a second entry for a sample refuses both (which one is meant?).
struct Collector {
  Predictions& out;
  std::set<std::string> known;                      // the store's sample names
  std::map<std::string, std::string> first_source;  // sample → source of its first entry
  std::set<std::string> duplicated;

  void Add(PredictionEntry entry) {
    auto [it, fresh] = first_source.emplace(entry.sample, entry.source);
    if (!fresh) {
      out.problems.push_back({entry.sample, entry.source, fmt::format("duplicate entry (first at {})", it->second)});
      duplicated.insert(entry.sample);
      return;
    }
    out.entries[entry.sample] = std::move(entry);
  }
  void Finish() {
    for (const auto& s : duplicated) out.entries.erase(s);
  }
};

void ReadJsonEntries(const AnnotationStore& store, const fs::path& path, Collector& collector) {
  const bool jsonl = path.extension() == ".jsonl";
  const std::string text = QuoteNonFiniteTokens(ReadFileToString(path));
  struct Item {
    nlohmann::json value;
    std::string source;
    std::optional<PredictionFrame> frame;
  };
  std::vector<Item> items;
  if (jsonl) {
    std::size_t start = 0;
    int line = 0;
    while (start <= text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      ++line;
      const std::string row = text.substr(start, end - start);
      start = end + 1;
      if (row.find_first_not_of(" \t\r") == std::string::npos) {
        if (end == text.size()) break;
        continue;
      }
      const std::string source = fmt::format("{}:{}", path.string(), line);
      try {
        items.push_back({nlohmann::json::parse(row), source, std::nullopt});
      } catch (const nlohmann::json::parse_error& e) {
        HOI_THROW("{}: malformed JSON: {}", source, e.what());
      }
      if (end == text.size()) break;
    }
  } else {
    nlohmann::json doc;
    try {
      doc = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      HOI_THROW("{}: malformed JSON: {}", path.string(), e.what());
    }
    HOI_CHECK(doc.is_object() && doc.contains("frame") && doc["frame"].is_string() && doc.contains("predictions") &&
                  doc["predictions"].is_array(),
              "{}: expected an object with \"frame\" (\"body\" or \"camera\") and a \"predictions\" array "
              "(schemas/predictions.schema.json)",
              path.string());
    const PredictionFrame frame = ParsePredictionFrame(doc["frame"].get<std::string>(), path.string());
    for (std::size_t i = 0; i < doc["predictions"].size(); ++i) {
      items.push_back({doc["predictions"][i], fmt::format("{}:predictions[{}]", path.string(), i), frame});
    }
  }
  for (const auto& item : items) {
    std::string sample;
    try {
      const auto& e = item.value;
      if (!e.is_object()) throw Refusal{"an entry must be a JSON object"};
      if (!e.contains("sample") || !e["sample"].is_string() || e["sample"].get<std::string>().empty()) {
        throw Refusal{"an entry needs \"sample\": \"<category>/<sample_id>\""};
      }
      sample = e["sample"].get<std::string>();
      PredictionEntry entry;
      entry.sample = sample;
      entry.source = item.source;
      if (item.frame) {
        entry.frame = *item.frame;
        if (e.contains("frame")) throw Refusal{"the frame is stated once, at the top of a .json file"};
      } else {
        if (!e.contains("frame") || !e["frame"].is_string()) {
          throw Refusal{"every .jsonl line states its \"frame\" (\"body\" or \"camera\")"};
        }
        try {
          entry.frame = ParsePredictionFrame(e["frame"].get<std::string>(), item.source);
        } catch (const Error& err) {
          throw Refusal{err.what()};
        }
      }
      if (e.contains("mesh_version")) {
        if (!e["mesh_version"].is_number_integer() || e["mesh_version"].get<int>() < 1) {
          throw Refusal{"mesh_version must be an integer >= 1"};
        }
        entry.mesh_version = e["mesh_version"].get<int>();
      }
      if (!collector.known.count(sample)) throw Refusal{"extra sample: the store has no sample of this name"};
      if (auto pose = PoseOfEntry(e)) entry.object_from_canonical = ToBodyFrame(store, sample, *pose, entry.frame);
      if (e.contains("contact_parts")) entry.contact_parts = ContactPartsOfEntry(e["contact_parts"]);
      if (e.contains("contact_vertices")) entry.contact_vertices = ContactVerticesOfEntry(e["contact_vertices"]);
      if (e.contains("smplx")) {
        entry.human = HumanOfEntry(e["smplx"]);
        if (entry.frame == PredictionFrame::kCamera && !CamFromBody(store.GetAssets(sample), sample)) {
          throw Refusal{"frame camera: the sample has no camera to convert the human with"};
        }
      }
      if (!entry.object_from_canonical && !entry.contact_parts && !entry.contact_vertices && !entry.human) {
        throw Refusal{
            "the entry predicts nothing (no pose: R, t, s or T; no contact_parts, contact_vertices or smplx)"};
      }
      collector.Add(std::move(entry));
    } catch (const Refusal& r) {
      collector.out.problems.push_back({sample, item.source, r.message});
    }
  }
}

void ReadMeshFolder(const AnnotationStore& store, const fs::path& root, const PredictionOptions& options,
                    Collector& collector) {
  std::vector<fs::path> files;
  for (const auto& cat : fs::directory_iterator(root)) {
    if (!cat.is_directory()) continue;
    for (const auto& dir : fs::directory_iterator(cat.path())) {
      if (!dir.is_directory()) continue;
      for (const char* name : {"object_mesh.obj", "object_mesh.ply"}) {
        if (fs::exists(dir.path() / name)) files.push_back(dir.path() / name);
      }
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    const std::string sample =
        file.parent_path().parent_path().filename().string() + "/" + file.parent_path().filename().string();
    try {
      if (!collector.known.count(sample)) throw Refusal{"extra sample: the store has no sample of this name"};
      PredictionEntry entry;
      entry.sample = sample;
      entry.source = file.string();
      entry.frame = options.mesh_frame;
      entry.mesh_version = LatestMeshVersion(store, sample);
      mesh::TriangleMesh posed;
      try {
        posed = mesh::ReadMesh(file);
      } catch (const Error& e) {
        throw Refusal{e.what()};
      }
      const mesh::TriangleMesh canonical = LoadObjectMesh(store, sample, entry.mesh_version);
      if (posed.NumVertices() != canonical.NumVertices()) {
        throw Refusal{fmt::format("wrong vertex count: {} vertices, the store's object mesh (version {}) has {}",
                                  posed.NumVertices(), entry.mesh_version, canonical.NumVertices())};
      }
      if (!posed.vertices.allFinite()) throw Refusal{"a vertex is not finite (NaN/Inf)"};
      geometry::RegistrationOptions ro;
      ro.num_threads = options.registration_threads;
      const bool colours = posed.HasColors() && canonical.HasColors();
      const geometry::RegistrationResult reg =
          geometry::RegisterSimilarityDetailed(canonical.vertices, colours ? &canonical.colors : nullptr,
                                               posed.vertices, colours ? &posed.colors : nullptr, ro);
      if (!reg.dst_from_src.IsValid() || !(reg.rms <= options.max_registration_rms_m)) {
        throw Refusal{
            fmt::format("not a posed copy of the store's object mesh (version {}): registration residual "
                        "{:.3g} mm > {:.3g} mm",
                        entry.mesh_version, 1000 * reg.rms, 1000 * options.max_registration_rms_m)};
      }
      entry.registration_rms_m = reg.rms;
      entry.object_from_canonical = ToBodyFrame(store, sample, reg.dst_from_src, entry.frame);
      collector.Add(std::move(entry));
    } catch (const Refusal& r) {
      collector.out.problems.push_back({sample, file.string(), r.message});
    }
  }
}

Eigen::Vector3d VertexCentroid(const mesh::TriangleMesh& m) { return m.vertices.colwise().mean().transpose(); }

}  // namespace

PredictionFrame ParsePredictionFrame(const std::string& s, const std::string& what) {
  if (s == "body") return PredictionFrame::kBody;
  if (s == "camera") return PredictionFrame::kCamera;
  HOI_THROW("{}: frame '{}' is neither \"body\" nor \"camera\"", what, s);
}

std::optional<geometry::Sim3> CamFromBody(const SampleAssets& assets, const std::string& sample) {
  if (assets.camera.is_null()) return std::nullopt;
  const camera::PinholeCamera cam = camera::CameraFromJson(assets.camera);
  const Eigen::Vector3d cam_trans =
      assets.smplx_params.is_null() ? Eigen::Vector3d::Zero() : body::CamTranslation(assets.smplx_params, sample);
  geometry::Sim3 out;
  out.rotation = cam.cam_from_world_rotation;
  out.translation = cam.cam_from_world_translation + cam.cam_from_world_rotation * cam_trans;
  return out;
}

geometry::Sim3 HumanBodyFromPrediction(const SampleAssets& assets, const std::string& sample,
                                       const HumanPrediction& human, PredictionFrame frame) {
  geometry::Sim3 out;  // identity
  if (frame == PredictionFrame::kBody) {
    if (human.cam_trans) {
      const Eigen::Vector3d sample_cam_trans =
          assets.smplx_params.is_null() ? Eigen::Vector3d::Zero() : body::CamTranslation(assets.smplx_params, sample);
      out.translation = *human.cam_trans - sample_cam_trans;
    }
    return out;
  }
  const auto cam_from_body = CamFromBody(assets, sample);
  HOI_CHECK(cam_from_body, "sample {}: a camera-frame human needs the sample's camera, and it has none", sample);
  if (human.cam_trans) out.translation = *human.cam_trans;
  return cam_from_body->Inverse() * out;
}

Predictions ReadPredictions(const AnnotationStore& store, const fs::path& path, const PredictionOptions& options) {
  HOI_CHECK(fs::exists(path), "predictions {}: not found", path.string());
  Predictions out;
  out.path = path;
  Collector collector{out, {}, {}, {}};
  for (const auto& s : store.ListSamples()) collector.known.insert(s.name);
  if (fs::is_directory(path)) {
    ReadMeshFolder(store, path, options, collector);
  } else {
    HOI_CHECK(path.extension() == ".json" || path.extension() == ".jsonl",
              "predictions {}: expected a .json or .jsonl file or a folder of posed meshes", path.string());
    ReadJsonEntries(store, path, collector);
  }
  collector.Finish();
  return out;
}

std::vector<std::string> ValidationReport::Lines() const {
  std::vector<std::string> lines;
  for (const auto& m : missing) lines.push_back(m + ": missing");
  for (const auto& p : problems) {
    lines.push_back(fmt::format("{}: {}: {}", p.sample.empty() ? "(no sample)" : p.sample, p.source, p.message));
  }
  return lines;
}

ValidationReport ValidatePredictions(const AnnotationStore& store, const Predictions& predictions,
                                     const std::vector<Sample>& expected, const PredictionOptions& options) {
  ValidationReport report;
  report.expected = expected.size();
  report.problems = predictions.problems;
  std::set<std::string> refused;
  for (const auto& p : predictions.problems) refused.insert(p.sample);
  for (const auto& s : expected) {
    const auto it = predictions.entries.find(s.name);
    if (it == predictions.entries.end()) {
      if (!refused.count(s.name)) report.missing.push_back(s.name);
      continue;
    }
    const PredictionEntry& e = it->second;
    if (!e.object_from_canonical && !e.contact_vertices) continue;
    try {
      const SampleAssets assets = store.GetAssets(s.name);
      HOI_CHECK(!assets.human_mesh.empty(), "sample {}: no human mesh recorded", s.name);
      const mesh::TriangleMesh human_mesh = mesh::ReadMesh(store.Resolve(assets.human_mesh));
      if (e.contact_vertices) {
        if (auto problem = LabelCountProblem(e.contact_vertices->size(), human_mesh.NumVertices()))
          report.problems.push_back({s.name, e.source, *problem});
      }
      if (!e.object_from_canonical) continue;
      const Eigen::Vector3d human = VertexCentroid(human_mesh);
      const Eigen::Vector3d object =
          *e.object_from_canonical * VertexCentroid(LoadObjectMesh(store, s.name, e.mesh_version));
      const double d = (object - human).norm();
      if (!(d <= options.max_body_distance_m)) {
        report.problems.push_back(
            {s.name, e.source,
             fmt::format("frame mismatch: the object is {:.1f} m from the body in the body frame (> {:g} m); "
                         "is the pose in the camera frame?",
                         d, options.max_body_distance_m)});
      }
    } catch (const Error& err) {
      report.problems.push_back({s.name, e.source, err.what()});
    }
  }
  return report;
}

std::optional<std::string> LabelCountProblem(std::size_t labels, int human_vertices) {
  if (static_cast<int>(labels) == human_vertices) return std::nullopt;
  return fmt::format("wrong vertex count: contact_vertices has {} labels, the sample's human mesh has {} vertices",
                     labels, human_vertices);
}

PredictionImport ImportPredictions(AnnotationStore& store, const Predictions& predictions, const std::string& stage,
                                   const Author& author) {
  HOI_CHECK(!stage.empty(), "import-predictions: the stage name is empty");
  PredictionImport out;
  std::vector<const PredictionEntry*> entries;
  for (const auto& [name, e] : predictions.entries) {
    if (e.contact_vertices) {
      std::optional<std::string> problem;
      try {
        const SampleAssets assets = store.GetAssets(name);
        HOI_CHECK(!assets.human_mesh.empty(), "sample {}: no human mesh recorded", name);
        problem = LabelCountProblem(e.contact_vertices->size(),
                                    mesh::ReadMesh(store.Resolve(assets.human_mesh)).NumVertices());
      } catch (const Error& err) {
        problem = err.what();
      }
      if (problem) {
        out.refused.push_back({name, e.source, *problem});
        continue;
      }
    }
    entries.push_back(&e);
  }
  // One transaction: all or nothing.
  store.WriteTransaction([&] {
    for (const PredictionEntry* e : entries) {
      if (e->object_from_canonical) {
        store.AddPose(e->sample, stage, *e->object_from_canonical, author, e->mesh_version);
        ++out.poses;
      }
      if (!e->human && !e->contact_parts && !e->contact_vertices) continue;
      StagePrediction p;
      p.stage = stage;
      if (e->human) {
        p.smplx = e->human->given;
        p.human_frame = e->frame == PredictionFrame::kBody ? "body" : "camera";
        ++out.humans;
      }
      if (e->contact_parts) {
        p.contact_parts = *e->contact_parts;
        ++out.contact_parts;
      }
      if (e->contact_vertices) {
        p.contact_vertices.emplace();
        for (std::size_t i = 0; i < e->contact_vertices->size(); ++i) {
          if ((*e->contact_vertices)[i]) p.contact_vertices->push_back(static_cast<int>(i));
        }
        p.contact_vertex_count = static_cast<int>(e->contact_vertices->size());
        ++out.contact_vertices;
      }
      AddStagePrediction(store, e->sample, p, author);
    }
  });
  return out;
}

std::optional<PredictionEntry> StoredPredictionEntry(const AnnotationStore& store, const std::string& sample,
                                                     const std::string& stage, int mesh_version) {
  const std::optional<ObjectPose> pose = store.LatestPose(sample, stage, mesh_version);
  const std::optional<StagePrediction> kept = LatestStagePrediction(store, sample, stage);
  if (!pose && !kept) return std::nullopt;
  PredictionEntry e;
  e.sample = sample;
  e.source = fmt::format("store stage '{}'", stage);
  if (pose) {
    e.object_from_canonical = pose->object_from_canonical;
    e.mesh_version = pose->mesh_version;
  }
  if (!kept) return e;
  e.contact_parts = kept->contact_parts;
  if (kept->contact_vertices) {
    e.contact_vertices.emplace(static_cast<std::size_t>(kept->contact_vertex_count), false);
    for (int v : *kept->contact_vertices) (*e.contact_vertices)[static_cast<std::size_t>(v)] = true;
  }
  if (kept->smplx) {
    e.frame = ParsePredictionFrame(kept->human_frame, e.source);
    try {
      e.human = HumanOfEntry(*kept->smplx);
    } catch (const Refusal& r) {
      HOI_THROW("sample {}: the human of {} is unreadable: {}", sample, e.source, r.message);
    }
  }
  return e;
}

}  // namespace hoi::store
