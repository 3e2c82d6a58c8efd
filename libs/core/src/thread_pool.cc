#include "hoi/core/thread_pool.h"

#include <atomic>
#include <exception>
#include <memory>

namespace hoi {

int ResolveThreadCount(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

ThreadPool::ThreadPool(int num_threads) {
  const int n = ResolveThreadCount(num_threads);
  // The calling thread also works in ParallelFor, so n-1 background workers suffice.
  for (int i = 0; i + 1 < n; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::Submit(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_.push(std::move(task));
  }
  cv_.notify_one();
}

void ThreadPool::WorkerLoop() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
      if (stop_ && tasks_.empty()) return;
      task = std::move(tasks_.front());
      tasks_.pop();
    }
    task();
  }
}

void ThreadPool::ParallelFor(std::size_t begin, std::size_t end,
                             const std::function<void(std::size_t)>& body) {
  if (begin >= end) return;
  struct Shared {
    std::atomic<std::size_t> next;
    std::atomic<std::size_t> remaining_workers;
    std::mutex mutex;
    std::condition_variable done_cv;
    std::exception_ptr error;
  };
  auto shared = std::make_shared<Shared>();
  shared->next = begin;
  const std::size_t helpers = std::min<std::size_t>(workers_.size(), end - begin - 1);
  shared->remaining_workers = helpers;
  auto run = [shared, end, &body] {
    for (;;) {
      const std::size_t i = shared->next.fetch_add(1);
      if (i >= end) break;
      try {
        body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(shared->mutex);
        if (!shared->error) shared->error = std::current_exception();
        shared->next = end;
      }
    }
  };
  for (std::size_t h = 0; h < helpers; ++h) {
    Submit([shared, run] {
      run();
      std::lock_guard<std::mutex> lock(shared->mutex);
      if (--shared->remaining_workers == 0) shared->done_cv.notify_all();
    });
  }
  run();
  std::unique_lock<std::mutex> lock(shared->mutex);
  shared->done_cv.wait(lock, [&] { return shared->remaining_workers == 0; });
  if (shared->error) std::rethrow_exception(shared->error);
}

}  // namespace hoi
