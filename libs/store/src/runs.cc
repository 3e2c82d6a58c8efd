// RunHeartbeat (runs.h): a run's heartbeat written by a thread of its own.
#include "hoi/store/runs.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "store_internal.h"

namespace hoi::store {

namespace {
std::chrono::milliseconds DefaultInterval() {
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(internal::RunStaleSeconds() * 1000 / 5)));
}
}  // namespace

RunHeartbeat::RunHeartbeat(const AnnotationStore& store, std::string run_id)
    : RunHeartbeat(store, std::move(run_id), DefaultInterval()) {}

RunHeartbeat::RunHeartbeat(const AnnotationStore& store, std::string run_id, std::chrono::milliseconds interval)
    : store_(store.Reopen()), run_id_(std::move(run_id)), interval_(interval) {
  thread_ = std::thread([this] { Loop(); });
}

RunHeartbeat::~RunHeartbeat() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void RunHeartbeat::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!wake_.wait_for(lock, interval_, [this] { return stop_; })) {
    lock.unlock();
    try {
      internal::BeatRun(store_, run_id_);
      ++beats_;
    } catch (const std::exception& e) {
      spdlog::warn("run {}: heartbeat not written ({}); trying again in {} ms", run_id_, e.what(), interval_.count());
    }
    lock.lock();
  }
}

}  // namespace hoi::store
