#include "hoi/store/stage_predictions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "hoi/core/error.h"
#include "hoi/core/ids.h"
#include "hoi/core/json.h"
#include "store_internal.h"

namespace hoi::store {

namespace {

using internal::Stmt;

constexpr int kNumParts = 34;  // hoi::body::kNumParts (the 34-part map)

// Sorted, unique; every value in [0, end). `what` names the list in the message.
std::vector<int> CheckedIndices(std::vector<int> ids, int end, const std::string& where, const char* what) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  for (int id : ids) HOI_CHECK(id >= 0 && id < end, "{}: {} {} is outside [0, {})", where, what, id, end);
  return ids;
}

constexpr const char* kSelect =
    "SELECT id, stage, human_frame, smplx_json, contact_parts_json, contact_vertex_count, contact_vertices_json, "
    "run_id, created_at FROM stage_predictions WHERE sample_id = ? ";

StagePrediction FromRow(const Stmt& s) {
  StagePrediction p;
  p.id = s.Int(0);
  p.stage = s.Text(1);
  p.human_frame = s.Text(2);
  if (!s.IsNull(3)) p.smplx = nlohmann::json::parse(s.Text(3));
  if (!s.IsNull(4)) p.contact_parts = nlohmann::json::parse(s.Text(4)).get<std::vector<int>>();
  if (!s.IsNull(6)) {
    p.contact_vertex_count = static_cast<int>(s.Int(5));
    p.contact_vertices = nlohmann::json::parse(s.Text(6)).get<std::vector<int>>();
  }
  p.author = Author::Run(s.Text(7));
  p.created_at = s.Text(8);
  return p;
}

}  // namespace

std::int64_t AddStagePrediction(AnnotationStore& store, const std::string& sample, const StagePrediction& p,
                                const Author& author, const std::string& restored_by) {
  const std::string where = fmt::format("store {}: stage prediction of sample '{}'", store.path().string(), sample);
  HOI_CHECK(!p.stage.empty(), "{}: the stage name is empty", where);
  HOI_CHECK(author.annotator.empty() && !author.run_id.empty(),
            "{}: written by a run only (a method's prediction is never an annotation), not by '{}'", where,
            author.ToString());
  HOI_CHECK(p.smplx || p.contact_parts || p.contact_vertices,
            "{}: predicts nothing (no smplx, contact parts or labels)", where);
  HOI_CHECK(p.smplx.has_value() == !p.human_frame.empty(), "{}: a human needs its frame and a frame its human", where);
  if (p.smplx) {
    HOI_CHECK(p.smplx->is_object(), "{}: smplx must be an object with the keys of smplx_parameters.json", where);
    const auto non_finite = FindNonFinite(*p.smplx);
    HOI_CHECK(!non_finite, "{}: smplx holds a value that is not finite (NaN/Inf) at {}", where,
              non_finite.value_or(""));
    HOI_CHECK(p.human_frame == "body" || p.human_frame == "camera",
              "{}: human frame '{}' is neither \"body\" nor \"camera\"", where, p.human_frame);
  }
  std::optional<std::vector<int>> parts, vertices;
  if (p.contact_parts) parts = CheckedIndices(*p.contact_parts, kNumParts, where, "contact part id");
  if (p.contact_vertices) {
    HOI_CHECK(p.contact_vertex_count > 0, "{}: per-vertex labels need the human mesh's vertex count (got {})", where,
              p.contact_vertex_count);
    vertices = CheckedIndices(*p.contact_vertices, p.contact_vertex_count, where, "contact vertex");
  }
  std::int64_t id = 0;
  store.WriteTransaction([&] {
    Stmt run = internal::Prepare(store, "SELECT 1 FROM runs WHERE id = ?");
    run.Bind(1, author.run_id);
    HOI_CHECK(run.Step(), "{}: unknown run id '{}'", where, author.run_id);
    const std::int64_t sid = internal::SampleIdOf(store, sample);
    Stmt s = internal::Prepare(store,
                               "INSERT INTO stage_predictions(sample_id, stage, human_frame, smplx_json, "
                               "contact_parts_json, contact_vertex_count, contact_vertices_json, run_id, created_at) "
                               "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) RETURNING id");
    s.Bind(1, sid).Bind(2, p.stage).BindTextOrNull(3, p.human_frame);
    if (p.smplx)
      s.Bind(4, p.smplx->dump());
    else
      s.BindNull(4);
    if (parts)
      s.Bind(5, nlohmann::json(*parts).dump());
    else
      s.BindNull(5);
    if (vertices) {
      s.Bind(6, p.contact_vertex_count).Bind(7, nlohmann::json(*vertices).dump());
    } else {
      s.BindNull(6).BindNull(7);
    }
    s.Bind(8, author.run_id).Bind(9, p.created_at.empty() ? NowIso8601() : p.created_at);
    HOI_CHECK(s.Step(), "{}: the INSERT returned no id", where);
    id = s.Int(0);
    s.Run();
    nlohmann::json details{{"id", id}, {"stage", p.stage}, {"human", p.smplx.has_value()}};
    if (parts) details["contact_parts"] = *parts;
    if (vertices) details["contact_vertices"] = vertices->size();
    if (restored_by.empty()) {
      internal::WriteAudit(store, author.ToString(), "add_stage_prediction", sid, details);
    } else {
      internal::WriteAudit(store, restored_by, "restore_stage_prediction", sid, details);
    }
  });
  return id;
}

std::optional<StagePrediction> LatestStagePrediction(const AnnotationStore& store, const std::string& sample,
                                                     const std::string& stage) {
  Stmt s = internal::Prepare(store, std::string(kSelect) + "AND stage = ? ORDER BY id DESC LIMIT 1");
  s.Bind(1, internal::SampleIdOf(store, sample)).Bind(2, stage);
  if (!s.Step()) return std::nullopt;
  StagePrediction p = FromRow(s);
  s.Run();
  return p;
}

std::vector<StagePrediction> StagePredictionHistory(const AnnotationStore& store, const std::string& sample) {
  Stmt s = internal::Prepare(store, std::string(kSelect) + "ORDER BY id");
  s.Bind(1, internal::SampleIdOf(store, sample));
  std::vector<StagePrediction> out;
  while (s.Step()) out.push_back(FromRow(s));
  return out;
}

bool StageHasHumanPredictions(const AnnotationStore& store, const std::string& stage) {
  Stmt s = internal::Prepare(store,
                             "SELECT 1 FROM stage_predictions WHERE stage = ? AND smplx_json IS NOT NULL "
                             "LIMIT 1");
  s.Bind(1, stage);
  const bool any = s.Step();
  s.Run();
  return any;
}

nlohmann::json StagePredictionToJson(const StagePrediction& p) {
  nlohmann::json j{{"stage", p.stage}, {"run_id", p.author.run_id}, {"created_at", p.created_at}};
  if (p.smplx) {
    j["smplx"] = *p.smplx;
    j["human_frame"] = p.human_frame;
  }
  if (p.contact_parts) j["contact_parts"] = *p.contact_parts;
  if (p.contact_vertices) {
    j["contact_vertices"] = *p.contact_vertices;
    j["contact_vertex_count"] = p.contact_vertex_count;
  }
  return j;
}

StagePrediction StagePredictionFromJson(const nlohmann::json& j, const std::string& what) {
  HOI_CHECK(
      j.is_object() && j.contains("stage") && j["stage"].is_string() && j.contains("run_id") && j["run_id"].is_string(),
      "{}: a stage prediction needs \"stage\" and \"run_id\"", what);
  StagePrediction p;
  p.stage = j["stage"].get<std::string>();
  p.author = Author::Run(j["run_id"].get<std::string>());
  p.created_at = j.value("created_at", "");
  try {
    if (j.contains("smplx")) {
      p.smplx = j["smplx"];
      p.human_frame = j.value("human_frame", "");
    }
    if (j.contains("contact_parts")) p.contact_parts = j["contact_parts"].get<std::vector<int>>();
    if (j.contains("contact_vertices")) {
      p.contact_vertices = j["contact_vertices"].get<std::vector<int>>();
      p.contact_vertex_count = j.value("contact_vertex_count", 0);
    }
  } catch (const nlohmann::json::exception& e) {
    HOI_THROW("{}: stage prediction of stage '{}': {}", what, p.stage, e.what());
  }
  return p;
}

}  // namespace hoi::store
