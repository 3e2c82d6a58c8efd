#include "hoi/core/error.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/embedded_migrations.h"

namespace hoi::store {

int SchemaVersion() {
  int version = 0;
  for (const auto& m : internal::kEmbeddedMigrations) version = std::max(version, m.version);
  return version;
}

std::string ToString(DecisionTarget target) { return target == DecisionTarget::kHuman ? "human" : "object"; }

std::string ToString(Decision decision) {
  switch (decision) {
    case Decision::kPass:
      return "pass";
    case Decision::kDelete:
      return "delete";
    case Decision::kNeedsReconstruction:
      return "needs_reconstruction";
  }
  return "pass";
}

DecisionTarget ParseDecisionTarget(const std::string& text) {
  if (text == "human") return DecisionTarget::kHuman;
  if (text == "object") return DecisionTarget::kObject;
  HOI_THROW("unknown decision target '{}' (expected human or object)", text);
}

Decision ParseDecision(const std::string& text) {
  if (text == "pass") return Decision::kPass;
  if (text == "delete") return Decision::kDelete;
  if (text == "needs_reconstruction" || text == "needs-reconstruction") {
    return Decision::kNeedsReconstruction;
  }
  HOI_THROW("unknown decision '{}' (expected pass, delete or needs_reconstruction)", text);
}

std::string Author::ToString() const {
  if (run_id.empty()) return annotator;
  if (annotator.empty()) return "run:" + run_id;
  return annotator + " (run:" + run_id + ")";
}

}  // namespace hoi::store
