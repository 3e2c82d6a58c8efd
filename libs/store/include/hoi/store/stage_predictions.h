#pragma once
// Another method's predictions beyond its object poses, kept per stage (schemas/0010): the
// predicted human as SMPL-X parameters, the predicted 34-part contact set and per-vertex contact
// labels. `hoi-store import-predictions` writes them (hoi::store::ImportPredictions) beside the
// stage's poses; hoi-eval scores a stage from them exactly as from the predictions file
// (StoredPredictionEntry in predictions.h). Records of a run only (a method's output is never an
// annotation); append-only: the latest record (highest id) of a (sample, stage) is the stage's.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::store {

struct StagePrediction {
  std::int64_t id = 0;  // set on read
  std::string stage;
  // The entry's "smplx" object as given (the keys of smplx_parameters.json; hoi::body::
  // ParamsFromJson reads it) and the frame it was stated in ("body" or "camera"); both or neither.
  std::optional<nlohmann::json> smplx;
  std::string human_frame;
  std::optional<std::vector<int>> contact_parts;  // 34-part ids, sorted, unique
  // Per-vertex labels: the vertices labelled contact (sorted, unique indices < contact_vertex_count)
  // out of contact_vertex_count, the human mesh's vertex count.
  std::optional<std::vector<int>> contact_vertices;
  int contact_vertex_count = 0;
  Author author;           // a run (set on read)
  std::string created_at;  // ISO 8601 UTC; empty on write: now
};

// Records `p` for `sample` by `author` (a run: author.annotator empty) in one transaction (joins
// an open one) with an audit row "add_stage_prediction" by the run, or, with `restored_by` (the
// import of an export, p.created_at kept), "restore_stage_prediction" by that actor. Throws hoi::Error naming the store
// and sample, writing nothing, when: the stage is empty, the author is not a run or the run unknown, nothing is
// predicted, smplx is not an object or holds a non-finite number, human_frame is not body/camera (or given without
// smplx), a part id is outside [0, 34), a vertex index is outside [0, contact_vertex_count) or contact_vertex_count <=
// 0 with labels. Returns the record's id.
std::int64_t AddStagePrediction(AnnotationStore& store, const std::string& sample, const StagePrediction& p,
                                const Author& author, const std::string& restored_by = "");
// The stage's latest record for `sample`; nullopt when it has none.
std::optional<StagePrediction> LatestStagePrediction(const AnnotationStore& store, const std::string& sample,
                                                     const std::string& stage);
// Every record of `sample`, every stage, by id (export).
std::vector<StagePrediction> StagePredictionHistory(const AnnotationStore& store, const std::string& sample);
// Whether any record of `stage` has a human (hoi-eval then loads an SMPL-X model).
bool StageHasHumanPredictions(const AnnotationStore& store, const std::string& stage);

// Manifest form of a record (hoi-store export / import): {"stage", "run_id", "created_at",
// "smplx", "human_frame", "contact_parts", "contact_vertices", "contact_vertex_count"} with the
// absent ones left out. FromJson throws hoi::Error naming `what` on a malformed object.
nlohmann::json StagePredictionToJson(const StagePrediction& p);
StagePrediction StagePredictionFromJson(const nlohmann::json& j, const std::string& what);

}  // namespace hoi::store
