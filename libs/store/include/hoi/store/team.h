#pragma once
// Working as a team on one store (schema 8, schemas/0008_review.sql): no silent overwrite of
// another annotator's result, reviews of finished samples, work assignments, and the leases of
// a task at once.
//
// No silent overwrite: a window remembers the id of the latest record of each kind it showed
// when it opened the sample (OverwriteCheck::seen_id) and writes through CheckedWrite, which in
// ONE write transaction (BEGIN IMMEDIATE: no other writer in between) looks at the current
// latest record and refuses with OverwriteConflict when another annotator wrote it, unless the
// annotator confirmed. Of two windows that opened the same sample, the first save wins and the
// second needs a confirmation; both results stay in the history. A confirmed overwrite writes an
// audit row "confirm_overwrite" naming the record replaced.
//
// Tasks are "filter" and "align" (kTaskFilter, kTaskAlign).

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store {

inline constexpr const char* kTaskFilter = "filter";
inline constexpr const char* kTaskAlign = "align";

// --- no silent overwrite ---

// The kinds of annotation result a write can replace. kPose: the latest `fine` pose;
// kContacts: the latest contact parts written by an annotator; kObjectMask: the latest
// unrevoked object mask version.
enum class ResultKind { kPose, kHumanDecision, kObjectDecision, kContacts, kObjectMask };
std::string ToString(ResultKind kind);  // "pose", "human decision", …

struct ResultRecord {
  std::int64_t id = 0;     // row id of the record (for a mask: MaskVersion::id)
  std::string annotator;   // empty for a record written by a run only
  std::string created_at;  // ISO 8601 UTC
};

// The latest record of `kind` of the sample; nullopt when there is none.
std::optional<ResultRecord> LatestResult(const AnnotationStore& store, const std::string& sample, ResultKind kind);

struct OverwriteCheck {
  std::string annotator;     // who writes
  std::int64_t seen_id = 0;  // LatestResult(…)->id when the window opened the sample; 0: none
  bool confirmed = false;    // the annotator confirmed replacing another annotator's record
};

// A write that would replace another annotator's record without confirmation.
class OverwriteConflict : public Error {
 public:
  OverwriteConflict(const std::string& message, ResultKind kind, ResultRecord theirs, bool newer_than_seen)
      : Error(message), kind(kind), theirs(std::move(theirs)), newer_than_seen(newer_than_seen) {}
  ResultKind kind;
  ResultRecord theirs;   // the record that would be replaced
  bool newer_than_seen;  // it was written after the window opened the sample
};

// The conflict a write of `kind` by check.annotator would have: the latest record of the kind
// was written by another annotator in this store (a run's record is no conflict, nor is an
// imported one: hoi-synth's synthetic contacts and poses, authored "hoi-synth", or results
// imported from another store's export, whose audit rows are the import's), except when both
// are assigned the sample (independent double annotation, see AssignSamples). nullopt: none.
std::optional<OverwriteConflict> FindConflict(const AnnotationStore& store, const std::string& sample, ResultKind kind,
                                              const OverwriteCheck& check);

// In one write transaction: FindConflict; throws the OverwriteConflict when there is one and
// check.confirmed is false (nothing written); else runs `write` (store calls, which join the
// transaction) and, for a confirmed conflict, writes the audit row "confirm_overwrite"
// {kind, replaced_id, replaced_annotator, replaced_at, newer_than_seen, new_id}. Returns
// what `write` returned (the new record's id or version).
std::int64_t CheckedWrite(AnnotationStore& store, const std::string& sample, ResultKind kind,
                          const OverwriteCheck& check, const std::function<std::int64_t()>& write);

// --- reviews ---

enum class Verdict { kApproved, kRejected };
std::string ToString(Verdict verdict);  // "approved" / "rejected"

// Where a sample stands in review for one task.
enum class ReviewState {
  kUnfinished,  // the task's result is not complete (TaskFinished false)
  kPending,     // finished, not reviewed (or changed since its review: resubmitted)
  kApproved,
  kRejected,
};
std::string ToString(ReviewState state);  // "unfinished", "pending", "approved", "rejected"

struct Review {
  std::int64_t id = 0;
  std::string task;
  Verdict verdict = Verdict::kApproved;
  std::string reason;      // empty for an approval
  std::string result_ref;  // ResultRef at review time
  std::string annotator;   // whose result was reviewed
  std::string reviewer;
  std::string created_at;
};

// The records that make up the sample's current result of `task`, as text: align:
// "flag:<id>" (a current "cannot annotate" flag) or "pose:<id>" (latest fine pose); filter:
// "human:<id>,object:<id>[,contacts:<id>][,mask:<id>]" with the absent ones left out. Empty
// when there is no result. Throws on an unknown task.
std::string ResultRef(const AnnotationStore& store, const std::string& sample, const std::string& task);
// The annotator of the newest record in ResultRef (empty when none).
std::string ResultAuthor(const AnnotationStore& store, const std::string& sample, const std::string& task);
// The filter's "done" rule, every step of hoi-filter: human and object decided and, when both
// passed, an object mask version saved (the mask step; saving the imported mask unchanged
// confirms it) and contacts saved by an annotator (the contact step; an empty set is "no
// contact"). A deleted human or object, or an object that needs reconstruction, ends the sample:
// nothing of it is kept or annotated further, so it needs no mask and no contacts.
bool FilterStepsDone(std::optional<Decision> human, std::optional<Decision> object, bool object_mask, bool contacts);

// A task's result is complete: align: a fine pose or a "cannot annotate" flag; filter:
// FilterStepsDone of the latest decisions, object mask and annotated contacts (the apps'
// "done" rule).
bool TaskFinished(const AnnotationStore& store, const std::string& sample, const std::string& task);

// The same rule for one annotator's own records only (their latest decisions, masks and
// contacts, a fine pose or a flag of theirs): whether `annotator` has done the sample — what a doubly assigned sample's
// queue row shows to each of its annotators.
bool TaskFinishedBy(const AnnotationStore& store, const std::string& sample, const std::string& task,
                    const std::string& annotator);

// Records a verdict on the sample's current result of `task` (one transaction, audit row
// "add_review"). Throws (nothing written) when the task's result is not finished, when a
// rejection has no reason, or when the reviewer is the result's author.
std::int64_t AddReview(AnnotationStore& store, const std::string& sample, const std::string& task, Verdict verdict,
                       const std::string& reason, const std::string& reviewer);
// The latest unrevoked review of the sample for `task`.
std::optional<Review> LatestReview(const AnnotationStore& store, const std::string& sample, const std::string& task);
// Undo: revokes the latest unrevoked review when it is `only_id` (0: whichever); audit row
// "revoke_review". False when there is none or the latest is another review.
bool RevokeLastReview(AnnotationStore& store, const std::string& sample, const std::string& task,
                      const std::string& reviewer, std::int64_t only_id = 0);

struct ReviewStatus {
  ReviewState state = ReviewState::kUnfinished;
  std::optional<Review> review;  // the latest review, also when it no longer applies
  bool resubmitted = false;      // pending because the result changed after a review
};
// The latest unrevoked review of `task` of every reviewed sample, by sample name (one query).
std::map<std::string, Review> LatestReviews(const AnnotationStore& store, const std::string& task);
ReviewStatus ReviewStatusOf(const AnnotationStore& store, const std::string& sample, const std::string& task);
// Samples per review state of `task` ("unfinished", "pending", "approved", "rejected").
std::map<std::string, std::int64_t> ReviewCounts(const AnnotationStore& store, const std::string& task);

// --- assignments ---

struct AssignOptions {
  std::vector<std::string> annotators;  // at least one, distinct
  double overlap = 0;                   // fraction of the samples given to two annotators, [0, 1]
  std::uint64_t seed = 1;               // shuffles the samples
};
struct AssignResult {
  std::string batch;  // e.g. "assign seed=1 overlap=0.1"
  int samples = 0;    // samples assigned by this call
  int doubly = 0;     // of which given to two annotators
  std::map<std::string, int> per_annotator;
};
// Assigns every sample that has no assignment yet (so a later call assigns new samples only):
// the samples, by name, shuffled with `seed`, go round-robin to the annotators; the first
// round(overlap · n) of the shuffled list also go to the next annotator (needs two or more).
// One transaction, audit row "assign_samples". Throws on no annotator, a duplicate or an
// overlap outside [0, 1] (or > 0 with one annotator).
AssignResult AssignSamples(AnnotationStore& store, const AssignOptions& options, const std::string& actor);
// Sample name → its annotators (sorted).
std::map<std::string, std::vector<std::string>> Assignments(const AnnotationStore& store);
// The samples assigned to `annotator` (empty when none: the annotator's queues then list all).
std::set<std::string> AssignedSamples(const AnnotationStore& store, const std::string& annotator);

// --- leases at once ---
// The unexpired leases of `task` by sample name (one query; the queues show who holds what).
std::map<std::string, Lease> ActiveLeases(const AnnotationStore& store, const std::string& task);

}  // namespace hoi::store
