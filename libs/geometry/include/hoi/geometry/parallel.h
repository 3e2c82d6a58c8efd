#pragma once
// Chunked parallel loop over [0, n) on a hoi::ThreadPool, for the multi-threaded queries of
// hoi::geometry and the modules above it.

#include <cstddef>
#include <functional>

namespace hoi::geometry {

// Calls body(begin, end) on disjoint chunks of about `grain` indices covering [0, n), on up to
// `num_threads` threads (<= 0: all hardware threads). Runs inline when one chunk suffices.
// Exceptions from body are rethrown in the caller.
void ParallelChunks(std::size_t n, std::size_t grain,
                    const std::function<void(std::size_t begin, std::size_t end)>& body,
                    int num_threads = 0);

}  // namespace hoi::geometry
