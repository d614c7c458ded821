// A small parallel loop over std::thread: indices are handed out in chunks; callers write
// results per index, so outputs do not depend on the number of threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace offsite {

inline int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

// Calls fn(begin, end) over [0, n) in chunks of `chunk` from `threads` threads (0 = all
// cores). The first exception thrown by a worker is rethrown here.
inline void ParallelFor(size_t n, int threads, size_t chunk,
                        const std::function<void(size_t, size_t)>& fn) {
  threads = std::min<int>(ResolveThreads(threads), static_cast<int>((n + chunk - 1) / std::max<size_t>(chunk, 1)));
  if (threads <= 1) {
    if (n > 0) fn(0, n);
    return;
  }
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex mu;
  auto work = [&] {
    try {
      for (;;) {
        const size_t b = next.fetch_add(chunk);
        if (b >= n) break;
        fn(b, std::min(n, b + chunk));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace offsite
