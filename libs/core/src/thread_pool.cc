#include "hoi/core/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <memory>

namespace hoi {

namespace {
// The pools whose tasks this thread is running, innermost first (a worker's task, or the
// caller's share of a ParallelFor), as a list threaded through the TaskScopes on its stack.
struct TaskScope {
  explicit TaskScope(const ThreadPool* p) : pool(p), outer(tls_innermost) { tls_innermost = this; }
  ~TaskScope() { tls_innermost = outer; }
  TaskScope(const TaskScope&) = delete;
  TaskScope& operator=(const TaskScope&) = delete;
  const ThreadPool* pool;
  const TaskScope* outer;
  static thread_local const TaskScope* tls_innermost;
};
thread_local const TaskScope* TaskScope::tls_innermost = nullptr;

}  // namespace

bool InsideTaskOf(const ThreadPool& pool) {
  for (const TaskScope* s = TaskScope::tls_innermost; s != nullptr; s = s->outer) {
    if (s->pool == &pool) return true;
  }
  return false;
}

ThreadPool& DefaultThreadPool() {
  static ThreadPool pool(0);
  return pool;
}

ThreadPool* PoolForThreads(int num_threads, std::optional<ThreadPool>& owned) {
  if (num_threads <= 0) return &DefaultThreadPool();
  if (num_threads == 1) return nullptr;
  owned.emplace(num_threads);
  return &*owned;
}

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

void ThreadPool::ParallelFor(std::size_t begin, std::size_t end, const std::function<void(std::size_t)>& body) {
  if (begin >= end) return;
  if (workers_.empty() || InsideTaskOf(*this)) {
    for (std::size_t i = begin; i < end; ++i) body(i);
    return;
  }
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
  auto run = [this, shared, end, &body] {
    const TaskScope scope(this);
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

void ParallelFor(ThreadPool* pool, std::size_t n, std::size_t grain,
                 const std::function<void(std::size_t, std::size_t)>& body) {
  if (n == 0) return;
  grain = std::max<std::size_t>(grain, 1);
  const std::size_t chunks = (n + grain - 1) / grain;
  if (pool == nullptr || pool->NumThreads() == 1 || chunks == 1 || InsideTaskOf(*pool)) {
    body(0, n);
    return;
  }
  pool->ParallelFor(0, chunks, [&](std::size_t c) {
    const std::size_t begin = c * grain;
    body(begin, std::min(n, begin + grain));
  });
}

}  // namespace hoi
