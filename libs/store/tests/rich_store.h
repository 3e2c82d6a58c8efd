#pragma once
// A store holding every kind of record (for copy and merge tests): two imported samples with
// their kept files, poses by an annotator and by a run, decisions and an undo, a template and
// its undo, an edited mask, a "cannot annotate" flag set and cleared, contacts, triplets, a
// lease, a finished run with metrics, a second object mesh version, queue figures and a part
// map derived from a model.
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "fake_dataset.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/dataset_io.h"
#include "hoi/store/part_maps.h"
#include "hoi/store/stage_predictions.h"

namespace hoi::store::testing {

// The part map FillRichStore keeps for the model fingerprint "feedface": 68 vertices, parts 0…33.
inline body::PartMap RichPartMap() {
  body::PartMap map;
  map.version = "hoikit-partmap/1:feedface";
  map.part_of_vertex = Eigen::VectorXi::LinSpaced(68, 0, 33);
  return map;
}

inline void FillRichStore(AnnotationStore& st, const fs::path& data, const std::string& category = "chair") {
  WriteDataset(data, category, 2);
  WriteTemplateLibrary(data);
  ASSERT_EQ(ImportDataset(st, data).imported, 2);
  const std::string a = category + "/s00", b = category + "/s01";
  st.AddPose(a, "fine",
             geometry::Sim3{geometry::RotationFromAxisAngle(Eigen::Vector3d(0.1, -0.2, 0.3)),
                            Eigen::Vector3d(0.25, -1.5, 3.125), 1.0 / 3.0},
             Author::Annotator("ann"));
  st.SetDecision(a, DecisionTarget::kHuman, Decision::kPass, "ann");
  st.SetDecision(a, DecisionTarget::kObject, Decision::kDelete, "ann");
  st.RevokeLastDecision(a, DecisionTarget::kObject, "ann");
  st.SetDecision(b, DecisionTarget::kObject, Decision::kNeedsReconstruction, "bob");
  st.AssignTemplate(b, "templates/chair.obj", "bob");
  st.RevokeLastTemplate(b, "bob");
  std::vector<std::uint8_t> png;
  cv::imencode(".png", RectMask(kWidth, kHeight, 3, 4, 20, 30), png);
  st.AddMaskVersion(a, "object", png, "ann");
  st.SetCannotAnnotate(b, "object unrecognisable", "bob");
  st.ClearCannotAnnotate(b, "bob");
  st.SetCannotAnnotate(b, "reconstruction unusable", "bob");
  st.SetContactParts(a, {3, 1, 7}, "v1", Author::Annotator("ann"));
  st.AddTriplet(a, "sit_on", "chair", "ann");
  st.AddTriplet(a, "hold", "chair", "ann");
  st.RemoveTriplet(a, "hold", "chair", "ann");
  ASSERT_TRUE(st.TryClaim(b, "align", "ann", std::chrono::hours(1)));
  const std::string run = st.BeginRun("hoi-optimize", {{"preset", "fast"}, {"seed", 3}}, "0.9");
  st.AddPose(b, "optimized", geometry::Sim3::Identity(), Author::Run(run));
  st.SetContactParts(b, {2}, "v1", Author{"ann", run});
  StagePrediction kept;
  kept.stage = "phosa";
  kept.smplx = nlohmann::json{{"root_pose", {0.1, 0.2, 0.1 + 0.2}}, {"shape", {-1.0 / 3}}};
  kept.human_frame = "body";
  kept.contact_parts = {4};
  kept.contact_vertices = {1, 2};
  kept.contact_vertex_count = 5;
  AddStagePrediction(st, b, kept, Author::Run(run));
  st.AddMetrics(run, {{run, a, "optimized", "chamfer_cm", 1.25}, {run, b, "optimized", "chamfer_cm", 0.1 + 0.2}});
  st.FinishRun(run, "ok");
  st.AddObjectMeshVersion(b, mesh::FormatObjText(MakeObjectMesh(4, 6, 0.1, 3)), kMeshSourceReconstruction,
                          "recon/b.obj", "", Author::Annotator("bob"));
  st.PutQueueScores("align", {{a, {"basis-a", 0.5, {}}}, {b, {"basis-b", -1, {}}}});
  PutPartMap(st, "feedface", RichPartMap());
}

}  // namespace hoi::store::testing
