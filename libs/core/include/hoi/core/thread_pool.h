#pragma once
// The one threading model of hoikit: a fixed-size ThreadPool that a run creates once and passes
// down (through its options, as a ThreadPool*), and ParallelFor over it. Exceptions thrown by
// tasks are rethrown in the caller (the first one wins).
//
// Counting: NumThreads() is the number of threads that work in a ParallelFor, the calling
// thread included: ThreadPool(n) starts n − 1 workers.
//
// Nesting: a ParallelFor on a pool called from inside one of that pool's own tasks (on a
// worker, or on the calling thread while it works in a ParallelFor of the pool) runs inline on
// that thread, in index order: it cannot wait for workers that are busy with the outer loop (no
// deadlock), and the results are those of the sequential loop. A ParallelFor on another pool
// runs on that pool as usual.
//
// Library queries that are not handed a pool (KD-tree and mesh queries, the camera rasterizer
// with num_threads 0) share DefaultThreadPool(): one pool of all hardware threads per process,
// started on first use, instead of a pool per call.

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <optional>
#include <queue>
#include <thread>
#include <vector>

namespace hoi {

class ThreadPool {
 public:
  // num_threads <= 0 means std::thread::hardware_concurrency(); the pool then starts
  // num_threads − 1 worker threads (the caller of ParallelFor is the last one).
  explicit ThreadPool(int num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Threads that work in ParallelFor, the calling thread included (>= 1).
  int NumThreads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs body(i) for i in [begin, end) on the pool and the calling thread; blocks until done.
  // Inline (in index order) when nested in a task of this pool (see above).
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

// Calls body(begin, end) over [0, n): on `pool`, in disjoint chunks of `grain` indices (the
// last one shorter; the boundaries depend on n and grain only, never on the number of threads),
// or inline as the one call body(0, n) when pool is nullptr, has one thread, n fits one chunk,
// or the call is nested in a task of `pool`.
void ParallelFor(ThreadPool* pool, std::size_t n, std::size_t grain,
                 const std::function<void(std::size_t begin, std::size_t end)>& body);

// True on a thread that is running a task of `pool` (where its ParallelFor runs inline).
bool InsideTaskOf(const ThreadPool& pool);

// The process's shared pool of all hardware threads (see above), started on first use.
ThreadPool& DefaultThreadPool();

// The pool for an option `num_threads` of a library call: 0 (or less) → DefaultThreadPool();
// 1 → nullptr (the calling thread alone); k > 1 → a pool of k threads made in `owned` for the
// call (an explicit request, e.g. a test of thread-count independence).
ThreadPool* PoolForThreads(int num_threads, std::optional<ThreadPool>& owned);

// Number of threads to use for `requested` (<= 0: all hardware threads).
int ResolveThreadCount(int requested);

}  // namespace hoi
