#pragma once
// A fixed-size thread pool and a blocking ParallelFor. Exceptions thrown by tasks are
// rethrown in the caller (the first one wins).

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

namespace hoi {

class ThreadPool {
 public:
  // num_threads <= 0 means std::thread::hardware_concurrency().
  explicit ThreadPool(int num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int NumThreads() const { return static_cast<int>(workers_.size()); }

  // Runs body(i) for i in [begin, end) on the pool and the calling thread; blocks until done.
  void ParallelFor(std::size_t begin, std::size_t end, const std::function<void(std::size_t)>& body);

 private:
  void Submit(std::function<void()> task);
  void WorkerLoop();

  std::vector<std::thread> workers_;
  std::queue<std::function<void()>> tasks_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
};

// Number of worker threads to use for `requested` (<= 0: all hardware threads).
int ResolveThreadCount(int requested);

}  // namespace hoi
