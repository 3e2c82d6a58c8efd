#pragma once
// Runs that tell the truth (issue 12 point 6): which run a process continues, and what makes
// two runs the same work. A run records its owner (host name and PID, schema 5); one still
// "running" whose owner is gone reads "interrupted" (Run::status). Gone: for a process of this
// host, its PID answers no more; for one of another host, its heartbeat (RunHeartbeat, schema
// 11) is older than the stale limit, $HOI_RUN_STALE_SECONDS (default 600 s). The hosts' clocks
// must agree to well within that limit (NTP).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::store {

// What identifies a run's work: its configuration without the execution settings (how many
// processes, jobs and threads did it), which change how fast the work goes, not what it is. A
// tool keeps those under the key "execution"; runs recorded before that kept them in the
// configuration itself ("jobs" at the top, as hoi-eval did; "threads" in "optimizer", as
// hoi-optimize did), and these are dropped too, so a store's older runs are still continued.
nlohmann::json RunIdentity(const nlohmann::json& config);

enum class ContinueRuns {
  kAny,          // the latest run of the same identity, whatever its status
  kInterrupted,  // only an interrupted one (a tool that recomputes everything, such as hoi-eval,
                 // leaves a finished run as it was and begins a new one)
};

struct RunStart {
  std::string id;
  bool taken_over = false;  // an interrupted run was taken over
};

// In one write transaction: the latest run of `tool` whose configuration has the same
// RunIdentity as `config` (and that `which` allows), else a new one (BeginRun). A run still
// running (its owner alive) is joined as it is; an interrupted or finished one is taken over:
// owner = this process, status running until FinishRun, its configuration replaced by
// `config` (the same identity; the record names the execution settings the work continues
// with), audited as take_over_run / continue_run. Processes started at once with the same
// configuration get the same run; they split its samples with ClaimSampleForRun.
RunStart ContinueRun(AnnotationStore& store, const std::string& tool, const nlohmann::json& config,
                     const std::string& version, ContinueRuns which = ContinueRuns::kAny);

// A run as JSON: id, tool, version, status (interrupted as Run::status reads it), started_at,
// finished_at, owner_host, owner_pid, config (hoi-store status and list --runs, hoi-eval's
// summary.json; an export's manifest.json keeps runs without their owner process).
nlohmann::json RunToJson(const Run& run);
// The runs whose status reads "interrupted", oldest first.
std::vector<Run> InterruptedRuns(const AnnotationStore& store);

// This process's part of a run is over (hoi-optimize's end, one of several processes on the
// run): in one write transaction its claims of the run (ClaimSampleForRun) are released; when a
// live process still holds claims of the run, the run stays running with that process as its
// owner (so it reads interrupted if that one dies too), else it is finished with `status`
// (FinishRun). A process of another host counts as live (it cannot be checked). Returns
// whether the run was finished.
bool FinishRunPart(AnnotationStore& store, const std::string& run_id, const std::string& status);

// Keeps this process's heartbeat for a run fresh while it lives: a thread with its own
// connection to the store (AnnotationStore::Reopen) writes the beat every `interval` (default:
// a fifth of the stale limit, so 120 s), so processes of other hosts see this one alive however
// long one sample takes. A beat that fails (the server away for a while) is logged as a warning
// and tried again at the next interval. BeginRun, ContinueRun and ClaimSampleForRun beat too;
// FinishRun and FinishRunPart remove the beats.
class RunHeartbeat {
 public:
  // Throws (naming the store) when the second connection cannot be opened.
  RunHeartbeat(const AnnotationStore& store, std::string run_id);
  RunHeartbeat(const AnnotationStore& store, std::string run_id, std::chrono::milliseconds interval);
  ~RunHeartbeat();  // stops the thread and waits for it (at most the beat being written)
  RunHeartbeat(const RunHeartbeat&) = delete;
  RunHeartbeat& operator=(const RunHeartbeat&) = delete;
  std::int64_t beats() const { return beats_.load(); }  // written so far by the thread

 private:
  void Loop();
  AnnotationStore store_;
  std::string run_id_;
  std::chrono::milliseconds interval_;
  std::atomic<std::int64_t> beats_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace hoi::store
