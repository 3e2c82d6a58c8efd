#pragma once
// Internal: record-level inserts with given times (used by import of a manifest, so that an
// export → import round trip restores authors and times) and full histories for export.

#include <optional>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::store::internal {

struct DecisionRow {
  DecisionTarget target;
  Decision decision;
  std::string annotator, created_at, revoked_at, revoked_by;
};

// All calls must run inside store.WriteTransaction; each writes an audit row "restore_*".
void RestorePose(AnnotationStore& store, const std::string& sample, const ObjectPose& pose, const std::string& actor);
void RestoreDecision(AnnotationStore& store, const std::string& sample, const DecisionRow& row, const std::string& actor);
void RestoreTemplate(AnnotationStore& store, const std::string& sample, const TemplateAssignment& t, const std::string& actor);
void RestoreMask(AnnotationStore& store, const std::string& sample, const MaskVersion& mask, const std::string& actor);
void RestoreContact(AnnotationStore& store, const std::string& sample, const ContactParts& c, const std::string& actor);
void RestoreCannotAnnotate(AnnotationStore& store, const std::string& sample, const CannotAnnotateFlag& f,
                           const std::string& actor);
void RestoreTriplet(AnnotationStore& store, const std::string& sample, const HoiTriplet& t, const std::string& actor);
// Inserts the run when its id is new; true when inserted.
bool RestoreRun(AnnotationStore& store, const Run& run, const std::string& actor);
void RestoreMetric(AnnotationStore& store, const MetricValue& m);

std::vector<DecisionRow> AllDecisions(const AnnotationStore& store, const std::string& sample);  // incl. revoked
std::vector<TemplateAssignment> AllTemplates(const AnnotationStore& store, const std::string& sample);  // incl. revoked
std::vector<MaskVersion> AllMasks(const AnnotationStore& store, const std::string& sample, const std::string& kind);  // incl. revoked, by version
std::vector<CannotAnnotateFlag> AllCannotAnnotate(const AnnotationStore& store, const std::string& sample);  // incl. revoked
std::vector<ObjectPose> AllPoses(const AnnotationStore& store, const std::string& sample);  // by id

// FNV-1a 64-bit, continuing from `seed`.
std::uint64_t Fnv1a64(const void* data, std::size_t n, std::uint64_t seed = 1469598103934665603ULL);

}  // namespace hoi::store::internal
