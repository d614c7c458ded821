// Parallel loops over index ranges for the evaluator (TBB underneath, kept out of headers).
#pragma once

#include <cstddef>
#include <functional>

namespace offsite {

// The worker count `threads` resolves to (0 = all cores).
int ResolveThreads(int threads);

// Calls body(begin, end) over disjoint chunks covering [0, n), on up to `threads` workers
// (0 = all cores). Chunks hold at least `grain` indices. Each index is visited once, so
// results written per index are identical whatever the thread count.
void ParallelFor(size_t n, int threads, size_t grain,
                 const std::function<void(size_t begin, size_t end)>& body);

}  // namespace offsite
