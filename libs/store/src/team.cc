#include "hoi/store/team.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "hoi/core/ids.h"
#include "store_internal.h"

namespace hoi::store {

using internal::Stmt;

namespace {

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void CheckTask(const AnnotationStore& store, const std::string& task) {
  HOI_CHECK(task == kTaskFilter || task == kTaskAlign, "store {}: unknown task '{}' (filter or align)",
            store.path().string(), task);
}

ResultRecord FromDecision(const DecisionRecord& d) { return {d.id, d.annotator, d.created_at}; }

// The audit action of a write of `kind` (the row its author writes with it).
const char* WriteAction(ResultKind kind) {
  switch (kind) {
    case ResultKind::kPose:
      return "add_pose";
    case ResultKind::kHumanDecision:
    case ResultKind::kObjectDecision:
      return "set_decision";
    case ResultKind::kContacts:
      return "set_contact_parts";
    case ResultKind::kObjectMask:
      return "add_mask_version";
  }
  return "";
}

// Whether `annotator` wrote a record of `kind` of the sample in this store themselves: an
// audit row of theirs (actor = their name) with the kind's write action. A record that came in
// through an import (hoi-store import of a manifest: hoi-synth's synthetic contacts and poses
// under the author "hoi-synth", or another store's export) was written by the import (audit
// actor "import", action restore_*) and is no one's work in this store.
bool WroteHere(const AnnotationStore& store, const std::string& sample, const std::string& annotator, ResultKind kind) {
  Stmt s = internal::Prepare(store, "SELECT 1 FROM audit_log WHERE sample_id = ? AND actor = ? AND action = ? LIMIT 1");
  s.Bind(1, internal::SampleIdOf(store, sample)).Bind(2, annotator).Bind(3, WriteAction(kind));
  return s.Step();
}

}  // namespace

std::string ToString(ResultKind kind) {
  switch (kind) {
    case ResultKind::kPose:
      return "pose";
    case ResultKind::kHumanDecision:
      return "human decision";
    case ResultKind::kObjectDecision:
      return "object decision";
    case ResultKind::kContacts:
      return "contacts";
    case ResultKind::kObjectMask:
      return "object mask";
  }
  return "?";
}

std::optional<ResultRecord> LatestResult(const AnnotationStore& store, const std::string& sample, ResultKind kind) {
  switch (kind) {
    case ResultKind::kPose:
      if (auto p = store.LatestPose(sample, kStageFine)) return ResultRecord{p->id, p->author.annotator, p->created_at};
      return std::nullopt;
    case ResultKind::kHumanDecision:
      if (auto d = store.LatestDecision(sample, DecisionTarget::kHuman)) return FromDecision(*d);
      return std::nullopt;
    case ResultKind::kObjectDecision:
      if (auto d = store.LatestDecision(sample, DecisionTarget::kObject)) return FromDecision(*d);
      return std::nullopt;
    case ResultKind::kContacts:
      if (auto c = store.LatestAnnotatedContactParts(sample))
        return ResultRecord{c->id, c->author.annotator, c->created_at};
      return std::nullopt;
    case ResultKind::kObjectMask:
      if (auto m = store.LatestMask(sample, "object")) return ResultRecord{m->id, m->annotator, m->created_at};
      return std::nullopt;
  }
  return std::nullopt;
}

std::optional<OverwriteConflict> FindConflict(const AnnotationStore& store, const std::string& sample, ResultKind kind,
                                              const OverwriteCheck& check) {
  HOI_CHECK(!check.annotator.empty(), "store {}: a checked write needs an annotator", store.path().string());
  const auto latest = LatestResult(store, sample, kind);
  if (!latest || latest->annotator.empty() || latest->annotator == check.annotator) return std::nullopt;
  if (!WroteHere(store, sample, latest->annotator, kind)) return std::nullopt;  // imported (e.g. hoi-synth's)
  const auto assigned = Assignments(store);
  if (const auto it = assigned.find(sample); it != assigned.end()) {
    const auto& who = it->second;
    const auto has = [&who](const std::string& a) { return std::find(who.begin(), who.end(), a) != who.end(); };
    if (has(check.annotator) && has(latest->annotator)) return std::nullopt;  // independent double annotation
  }
  const bool newer = latest->id != check.seen_id;
  return OverwriteConflict(
      fmt::format("{}: the {} was {} by {} at {}; replacing it needs a confirmation", sample, ToString(kind),
                  newer ? "saved meanwhile" : "saved", latest->annotator, latest->created_at),
      kind, *latest, newer);
}

std::int64_t CheckedWrite(AnnotationStore& store, const std::string& sample, ResultKind kind,
                          const OverwriteCheck& check, const std::function<std::int64_t()>& write) {
  std::int64_t id = 0;
  store.WriteTransaction([&] {
    const auto conflict = FindConflict(store, sample, kind, check);
    if (conflict && !check.confirmed) throw *conflict;
    id = write();
    if (conflict) {
      internal::WriteAudit(store, check.annotator, "confirm_overwrite", internal::SampleIdOf(store, sample),
                           {{"kind", ToString(kind)},
                            {"replaced_id", conflict->theirs.id},
                            {"replaced_annotator", conflict->theirs.annotator},
                            {"replaced_at", conflict->theirs.created_at},
                            {"newer_than_seen", conflict->newer_than_seen},
                            {"new_id", id}});
    }
  });
  return id;
}

// --- reviews ---

std::string ToString(Verdict verdict) { return verdict == Verdict::kApproved ? "approved" : "rejected"; }

std::string ToString(ReviewState state) {
  switch (state) {
    case ReviewState::kUnfinished:
      return "unfinished";
    case ReviewState::kPending:
      return "pending";
    case ReviewState::kApproved:
      return "approved";
    case ReviewState::kRejected:
      return "rejected";
  }
  return "?";
}

namespace {

// The records of a task's result: (label, record), in ResultRef order.
std::vector<std::pair<std::string, ResultRecord>> ResultRecords(const AnnotationStore& store, const std::string& sample,
                                                                const std::string& task) {
  CheckTask(store, task);
  std::vector<std::pair<std::string, ResultRecord>> out;
  if (task == kTaskAlign) {
    if (auto f = store.CannotAnnotate(sample)) {
      out.emplace_back("flag", ResultRecord{f->id, f->annotator, f->created_at});
    } else if (auto p = LatestResult(store, sample, ResultKind::kPose)) {
      out.emplace_back("pose", *p);
    }
    return out;
  }
  const std::pair<const char*, ResultKind> kinds[] = {{"human", ResultKind::kHumanDecision},
                                                      {"object", ResultKind::kObjectDecision},
                                                      {"contacts", ResultKind::kContacts},
                                                      {"mask", ResultKind::kObjectMask}};
  for (const auto& [label, kind] : kinds) {
    if (auto r = LatestResult(store, sample, kind)) out.emplace_back(label, *r);
  }
  return out;
}

Review ReviewFromRow(const Stmt& s) {
  Review r;
  r.id = s.Int(0);
  r.task = s.Text(1);
  r.verdict = s.Text(2) == "approved" ? Verdict::kApproved : Verdict::kRejected;
  r.reason = s.Text(3);
  r.result_ref = s.Text(4);
  r.annotator = s.Text(5);
  r.reviewer = s.Text(6);
  r.created_at = s.Text(7);
  return r;
}

constexpr const char* kReviewSelect =
    "SELECT r.id, r.task, r.verdict, r.reason, r.result_ref, coalesce(a.name, ''), v.name, r.created_at "
    "FROM reviews r LEFT JOIN annotators a ON a.id = r.annotator_id JOIN annotators v ON v.id = r.reviewer_id "
    "WHERE r.sample_id = ? AND r.task = ? AND r.revoked_at IS NULL ORDER BY r.id DESC LIMIT 1";

}  // namespace

std::string ResultRef(const AnnotationStore& store, const std::string& sample, const std::string& task) {
  std::string out;
  for (const auto& [label, record] : ResultRecords(store, sample, task)) {
    out += fmt::format("{}{}:{}", out.empty() ? "" : ",", label, record.id);
  }
  return out;
}

std::string ResultAuthor(const AnnotationStore& store, const std::string& sample, const std::string& task) {
  std::string author, newest;
  for (const auto& [label, record] : ResultRecords(store, sample, task)) {
    if (!record.annotator.empty() && record.created_at >= newest) author = record.annotator, newest = record.created_at;
  }
  return author;
}

bool FilterStepsDone(std::optional<Decision> human, std::optional<Decision> object, bool object_mask, bool contacts) {
  if (human == Decision::kDelete || object == Decision::kDelete) return true;
  if (!human || !object) return false;
  if (*human != Decision::kPass || *object != Decision::kPass) return true;  // needs reconstruction
  return object_mask && contacts;
}

bool TaskFinished(const AnnotationStore& store, const std::string& sample, const std::string& task) {
  CheckTask(store, task);
  if (task == kTaskAlign) return store.CannotAnnotate(sample) || store.LatestPose(sample, kStageFine);
  const auto h = store.LatestDecision(sample, DecisionTarget::kHuman);
  const auto o = store.LatestDecision(sample, DecisionTarget::kObject);
  return FilterStepsDone(h ? std::optional(h->decision) : std::nullopt, o ? std::optional(o->decision) : std::nullopt,
                         store.LatestMask(sample, "object").has_value(),
                         store.LatestAnnotatedContactParts(sample).has_value());
}

bool TaskFinishedBy(const AnnotationStore& store, const std::string& sample, const std::string& task,
                    const std::string& annotator) {
  CheckTask(store, task);
  if (task == kTaskAlign) {
    if (auto f = store.CannotAnnotate(sample); f && f->annotator == annotator) return true;
    for (const ObjectPose& p : store.PoseHistory(sample, kStageFine))
      if (p.author.annotator == annotator && p.author.run_id.empty()) return true;
    return false;
  }
  std::optional<Decision> h, o;
  for (const DecisionRecord& d : store.DecisionHistory(sample, DecisionTarget::kHuman))
    if (d.annotator == annotator) h = d.decision;
  for (const DecisionRecord& d : store.DecisionHistory(sample, DecisionTarget::kObject))
    if (d.annotator == annotator) o = d.decision;
  const auto mine = [&](const auto& history, auto&& of) {
    return std::any_of(history.begin(), history.end(), [&](const auto& r) { return of(r) == annotator; });
  };
  const bool mask = mine(store.MaskHistory(sample, "object"), [](const MaskVersion& m) { return m.annotator; });
  const bool contacts = mine(store.ContactHistory(sample), [](const ContactParts& c) {
    return c.author.run_id.empty() ? c.author.annotator : std::string();
  });
  return FilterStepsDone(h, o, mask, contacts);
}

std::int64_t AddReview(AnnotationStore& store, const std::string& sample, const std::string& task, Verdict verdict,
                       const std::string& reason, const std::string& reviewer) {
  CheckTask(store, task);
  const std::string path = store.path().string();
  HOI_CHECK(!reviewer.empty(), "store {}: a review needs a reviewer", path);
  HOI_CHECK(verdict == Verdict::kApproved || !reason.empty(), "store {}: rejecting {} needs a reason", path, sample);
  std::int64_t id = 0;
  store.WriteTransaction([&] {
    HOI_CHECK(TaskFinished(store, sample, task), "store {}: {} has no finished {} result to review", path, sample,
              task);
    const std::string ref = ResultRef(store, sample, task);
    const std::string author = ResultAuthor(store, sample, task);
    HOI_CHECK(author != reviewer, "store {}: {} cannot review their own {} result of {}", path, reviewer, task, sample);
    const std::int64_t sid = internal::SampleIdOf(store, sample);
    const std::int64_t reviewer_id = internal::AnnotatorIdOf(store, reviewer, reviewer);
    Stmt s = internal::Prepare(store,
                               "INSERT INTO reviews(sample_id, task, verdict, reason, result_ref, annotator_id, "
                               "reviewer_id, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    s.Bind(1, sid).Bind(2, task).Bind(3, ToString(verdict)).Bind(4, reason).Bind(5, ref);
    if (author.empty()) {
      s.BindNull(6);
    } else {
      s.Bind(6, internal::AnnotatorIdOf(store, author, reviewer));
    }
    s.Bind(7, reviewer_id).Bind(8, NowIso8601());
    s.Run();
    Stmt last = internal::Prepare(store, "SELECT max(id) FROM reviews WHERE sample_id = ?");
    last.Bind(1, sid);
    last.Step();
    id = last.Int(0);
    internal::WriteAudit(store, reviewer, "add_review", sid,
                         {{"review_id", id},
                          {"task", task},
                          {"verdict", ToString(verdict)},
                          {"reason", reason},
                          {"result_ref", ref},
                          {"annotator", author}});
  });
  return id;
}

std::optional<Review> LatestReview(const AnnotationStore& store, const std::string& sample, const std::string& task) {
  CheckTask(store, task);
  Stmt s = internal::Prepare(store, kReviewSelect);
  s.Bind(1, internal::SampleIdOf(store, sample)).Bind(2, task);
  if (!s.Step()) return std::nullopt;
  return ReviewFromRow(s);
}

bool RevokeLastReview(AnnotationStore& store, const std::string& sample, const std::string& task,
                      const std::string& reviewer, std::int64_t only_id) {
  bool done = false;
  store.WriteTransaction([&] {
    const auto latest = LatestReview(store, sample, task);
    if (!latest || (only_id != 0 && latest->id != only_id)) return;
    const std::int64_t reviewer_id = internal::AnnotatorIdOf(store, reviewer, reviewer);
    internal::Prepare(store, "UPDATE reviews SET revoked_at = ?, revoked_by = ? WHERE id = ?")
        .Bind(1, NowIso8601())
        .Bind(2, reviewer_id)
        .Bind(3, latest->id)
        .Run();
    internal::WriteAudit(store, reviewer, "revoke_review", internal::SampleIdOf(store, sample),
                         {{"review_id", latest->id}, {"task", task}, {"verdict", ToString(latest->verdict)}});
    done = true;
  });
  return done;
}

std::map<std::string, Review> LatestReviews(const AnnotationStore& store, const std::string& task) {
  CheckTask(store, task);
  std::map<std::string, Review> out;
  Stmt s = internal::Prepare(
      store,
      "SELECT r.id, r.task, r.verdict, r.reason, r.result_ref, coalesce(a.name, ''), v.name, r.created_at, s.name "
      "FROM reviews r LEFT JOIN annotators a ON a.id = r.annotator_id JOIN annotators v ON v.id = r.reviewer_id "
      "JOIN samples s ON s.id = r.sample_id WHERE r.task = ? AND r.revoked_at IS NULL ORDER BY r.id");
  s.Bind(1, task);
  while (s.Step()) out[s.Text(8)] = ReviewFromRow(s);  // later rows replace earlier ones
  return out;
}

ReviewStatus ReviewStatusOf(const AnnotationStore& store, const std::string& sample, const std::string& task) {
  ReviewStatus out;
  out.review = LatestReview(store, sample, task);
  if (!TaskFinished(store, sample, task)) return out;
  if (!out.review || out.review->result_ref != ResultRef(store, sample, task)) {
    out.state = ReviewState::kPending;
    out.resubmitted = out.review.has_value();
    return out;
  }
  out.state = out.review->verdict == Verdict::kApproved ? ReviewState::kApproved : ReviewState::kRejected;
  return out;
}

std::map<std::string, std::int64_t> ReviewCounts(const AnnotationStore& store, const std::string& task) {
  std::map<std::string, std::int64_t> out;
  for (ReviewState s :
       {ReviewState::kUnfinished, ReviewState::kPending, ReviewState::kApproved, ReviewState::kRejected})
    out[ToString(s)] = 0;
  for (const Sample& s : store.ListSamples()) ++out[ToString(ReviewStatusOf(store, s.name, task).state)];
  return out;
}

// --- assignments ---

AssignResult AssignSamples(AnnotationStore& store, const AssignOptions& options, const std::string& actor) {
  const std::string path = store.path().string();
  const auto& who = options.annotators;
  HOI_CHECK(!who.empty(), "store {}: assign needs at least one annotator", path);
  for (size_t i = 0; i < who.size(); ++i) {
    HOI_CHECK(!who[i].empty(), "store {}: an empty annotator name", path);
    for (size_t j = i + 1; j < who.size(); ++j)
      HOI_CHECK(who[i] != who[j], "store {}: annotator '{}' named twice", path, who[i]);
  }
  HOI_CHECK(std::isfinite(options.overlap) && options.overlap >= 0 && options.overlap <= 1,
            "store {}: overlap {} is not in [0, 1]", path, options.overlap);
  HOI_CHECK(options.overlap == 0 || who.size() >= 2, "store {}: an overlap needs two or more annotators", path);
  AssignResult result;
  result.batch = fmt::format("assign seed={} overlap={}", options.seed, options.overlap);
  store.WriteTransaction([&] {
    const auto existing = Assignments(store);
    std::vector<std::string> names;
    for (const Sample& s : store.ListSamples())
      if (!existing.count(s.name)) names.push_back(s.name);
    // Fisher–Yates with a fixed generator: the same seed gives the same split everywhere.
    std::mt19937_64 rng(options.seed);
    for (size_t i = names.size(); i > 1; --i) std::swap(names[i - 1], names[rng() % i]);
    const int n = static_cast<int>(names.size());
    const int doubly = static_cast<int>(std::lround(options.overlap * n));
    std::vector<std::int64_t> ids;
    for (const std::string& a : who) ids.push_back(internal::AnnotatorIdOf(store, a, actor));
    const std::string now = NowIso8601();
    const int k = static_cast<int>(who.size());
    for (int i = 0; i < n; ++i) {
      const std::int64_t sid = internal::SampleIdOf(store, names[i]);
      std::vector<int> to{i % k};
      if (i < doubly) to.push_back((i + 1) % k);
      for (int a : to) {
        internal::Prepare(store,
                          "INSERT INTO assignments(sample_id, annotator_id, batch, created_at) VALUES (?, ?, ?, ?)")
            .Bind(1, sid)
            .Bind(2, ids[a])
            .Bind(3, result.batch)
            .Bind(4, now)
            .Run();
        ++result.per_annotator[who[a]];
      }
    }
    result.samples = n;
    result.doubly = doubly;
    internal::WriteAudit(store, actor, "assign_samples", std::nullopt,
                         {{"batch", result.batch},
                          {"annotators", who},
                          {"samples", n},
                          {"doubly", doubly},
                          {"per_annotator", result.per_annotator}});
  });
  return result;
}

std::map<std::string, std::vector<std::string>> Assignments(const AnnotationStore& store) {
  std::map<std::string, std::vector<std::string>> out;
  Stmt s = internal::Prepare(store,
                             "SELECT s.name, a.name FROM assignments x JOIN samples s ON s.id = x.sample_id "
                             "JOIN annotators a ON a.id = x.annotator_id ORDER BY s.name, a.name");
  while (s.Step()) out[s.Text(0)].push_back(s.Text(1));
  return out;
}

std::set<std::string> AssignedSamples(const AnnotationStore& store, const std::string& annotator) {
  std::set<std::string> out;
  Stmt s = internal::Prepare(store,
                             "SELECT s.name FROM assignments x JOIN samples s ON s.id = x.sample_id "
                             "JOIN annotators a ON a.id = x.annotator_id WHERE a.name = ?");
  s.Bind(1, annotator);
  while (s.Step()) out.insert(s.Text(0));
  return out;
}

std::map<std::string, Lease> ActiveLeases(const AnnotationStore& store, const std::string& task) {
  std::map<std::string, Lease> out;
  Stmt s = internal::Prepare(store,
                             "SELECT s.name, a.name, l.expires_at FROM leases l JOIN samples s ON s.id = l.sample_id "
                             "JOIN annotators a ON a.id = l.annotator_id WHERE l.task = ? AND l.expires_at_ms > ?");
  s.Bind(1, task).Bind(2, NowMs());
  while (s.Step()) out[s.Text(0)] = Lease{s.Text(0), task, s.Text(1), s.Text(2)};
  return out;
}

}  // namespace hoi::store
