// The byte-bounded LRU cache the MVS stages share between views processed side by side:
// eviction order, one load per key however many threads ask at once, failed loads.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "mvs/lru_cache.h"

namespace offsite {
namespace {

using Cache = LruCache<std::vector<char>>;

Cache::Loader Sized(size_t bytes, std::atomic<int>* loads) {
  return [bytes, loads](int key) {
    ++*loads;
    return std::make_shared<const std::vector<char>>(bytes, static_cast<char>(key));
  };
}
size_t SizeOf(const std::vector<char>& v) { return v.size(); }

TEST(LruCache, EvictsTheLeastRecentlyUsedOverCapacity) {
  std::atomic<int> loads{0};
  Cache cache(300, Sized(100, &loads), SizeOf);
  for (int k : {1, 2, 3}) cache.Get(k);
  EXPECT_EQ(loads, 3);
  cache.Get(1);  // 1 is now the most recent: 2 goes next
  cache.Get(4);
  EXPECT_EQ(cache.bytes(), 300u);
  EXPECT_EQ(loads, 4);
  cache.Get(1);
  cache.Get(3);
  EXPECT_EQ(loads, 4);  // both still held
  cache.Get(2);
  EXPECT_EQ(loads, 5);  // 2 was evicted
  EXPECT_EQ(cache.misses(), 5u);
  // An item held outside the cache stays valid after its eviction.
  const auto held = cache.Get(2);
  for (int k : {5, 6, 7}) cache.Get(k);
  EXPECT_EQ((*held)[0], 2);
}

TEST(LruCache, LoadsAKeyOnceWhenThreadsAskTogether) {
  std::atomic<int> loads{0};
  Cache cache(1 << 20,
              [&](int key) {
                ++loads;
                std::this_thread::sleep_for(std::chrono::milliseconds(50));
                return std::make_shared<const std::vector<char>>(10, static_cast<char>(key));
              },
              SizeOf);
  std::vector<std::thread> threads;
  std::vector<std::shared_ptr<const std::vector<char>>> got(8);
  for (int t = 0; t < 8; ++t) threads.emplace_back([&, t] { got[t] = cache.Get(t % 2); });
  for (auto& th : threads) th.join();
  EXPECT_EQ(loads, 2);
  for (int t = 0; t < 8; ++t) {
    ASSERT_TRUE(got[t]);
    EXPECT_EQ((*got[t])[0], t % 2);
    EXPECT_EQ(got[t], got[t % 2]);  // the same object, not a second copy
  }
}

TEST(LruCache, AFailedLoadThrowsForEveryWaiterAndIsRetried) {
  std::atomic<int> loads{0};
  std::atomic<bool> fail{true};
  Cache cache(1 << 20,
              [&](int key) -> std::shared_ptr<const std::vector<char>> {
                ++loads;
                std::this_thread::sleep_for(std::chrono::milliseconds(50));
                if (fail) throw std::runtime_error("cannot read map 7");
                return std::make_shared<const std::vector<char>>(10, static_cast<char>(key));
              },
              SizeOf);
  std::atomic<int> thrown{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      try {
        cache.Get(7);
      } catch (const std::runtime_error&) {
        ++thrown;
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(thrown, 4);
  EXPECT_GE(loads, 1);
  EXPECT_EQ(cache.bytes(), 0u);
  fail = false;
  EXPECT_EQ((*cache.Get(7))[0], 7);
}

}  // namespace
}  // namespace offsite
