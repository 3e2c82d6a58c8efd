#include "hoi/geometry/parallel.h"

#include <algorithm>

#include "hoi/core/thread_pool.h"

namespace hoi::geometry {

void ParallelChunks(std::size_t n, std::size_t grain,
                    const std::function<void(std::size_t, std::size_t)>& body, int num_threads) {
  if (n == 0) return;
  grain = std::max<std::size_t>(grain, 1);
  const std::size_t chunks = (n + grain - 1) / grain;
  const int threads = static_cast<int>(
      std::min<std::size_t>(static_cast<std::size_t>(ResolveThreadCount(num_threads)), chunks));
  if (threads <= 1) {
    body(0, n);
    return;
  }
  ThreadPool pool(threads);
  pool.ParallelFor(0, chunks, [&](std::size_t c) {
    const std::size_t begin = c * grain;
    body(begin, std::min(n, begin + grain));
  });
}

}  // namespace hoi::geometry
