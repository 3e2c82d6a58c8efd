#pragma once
// Annotation statistics of a store (hoi-store stats): per annotator and per day, samples done,
// active time per sample from the audit log, rejection rate in review; category coverage; as
// JSON, Markdown and a self-contained HTML page with SVG plots.
//
// An annotator's audit rows (actor = the annotator's name; lease renewals, which a timer writes
// while a sample is merely open, are not activity) are taken in time order; the gap between two
// consecutive rows counts as active time when it is at most StatsOptions::idle_gap_s (longer
// gaps are idle: a break, a night), and goes to the sample open during it: the earlier row's
// sample, or the later one's when the earlier row released a lease. Time before an annotator's
// first row of a session is not seen by the log and not counted.
//
// A sample is "done" by an annotator when they finished one of its tasks by the apps' one done
// rule (TaskFinishedBy: for filter, every step by store::FilterStepsDone — both decisions and,
// where both passed, a mask version and contacts of theirs; for align, a fine pose or a
// "cannot annotate" flag of theirs). It counts at the time of their latest result row of it
// (set_decision, add_pose of stage fine, set_contact_parts, add_mask_version,
// set_cannot_annotate, assign_template), on that day (UTC). An annotator with result rows but
// nothing done yet is listed with 0.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::store {

struct StatsOptions {
  double idle_gap_s = 300;  // gaps between an annotator's actions above this are idle
};

// Active seconds per sample of each annotator (annotator → sample → seconds) from audit rows in
// time order (AuditEntry::time ISO 8601 UTC; rows of other actors are ignored). Throws naming
// the row on an unreadable time.
std::map<std::string, std::map<std::string, double>> ActiveSeconds(const std::vector<AuditEntry>& log,
                                                                   const std::vector<std::string>& annotators,
                                                                   double idle_gap_s);

// The statistics as JSON: {"store", "idle_gap_s", "annotators": [{"name", "samples_done",
// "active_s", "median_active_s_per_sample", "mean_active_s_per_sample", "reviews_received",
// "rejected", "rejection_rate" (null without reviews), "reviews_given"}], "days": [{"day",
// "annotator", "samples_done", "active_s"}], "progress": [{"annotator", "points": [[ISO time,
// cumulative samples done]]}], "categories": [{"category", "samples", "filtered", "aligned",
// "approved"}]} (filtered/aligned: the filter/align task finished, hoi/store/team.h; approved: the
// align result approved in review).
nlohmann::json ComputeStats(const AnnotationStore& store, const StatsOptions& options = {});
std::string StatsMarkdown(const nlohmann::json& stats);
// Self-contained page (no external resource): tables and three SVG plots — "progress"
// (cumulative samples done over time, one line per annotator), "time-per-sample" (median active
// minutes per sample, one bar per annotator) and "categories" (samples per category with the
// aligned share: a bar per category, and one over it for its aligned samples when there are any) — with
// hoi::HtmlRenderCheck.
std::string StatsHtml(const nlohmann::json& stats);

}  // namespace hoi::store
