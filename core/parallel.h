// The one parallel loop of the project, on oneTBB. Bodies write their results per index,
// so outputs do not depend on the number of threads or on how the range is split.
#pragma once

#include <cstddef>
#include <functional>

namespace offsite {

// `threads` as the stages' options give it: > 0 that many, 0 every core.
int ResolveThreads(int threads);

// Calls body(begin, end) over [0, n) in pieces of at most `grain` indices (at least 1),
// from at most `threads` threads: 1 runs the pieces in order on the calling thread, 0 uses
// the TBB arena in force (every core, or what a tbb::global_control allows). The first
// exception a body throws is rethrown here.
void ParallelFor(size_t n, int threads, size_t grain,
                 const std::function<void(size_t, size_t)>& body);

}  // namespace offsite
