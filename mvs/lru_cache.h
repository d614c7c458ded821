// A least-recently-used cache of immutable items keyed by view index, bounded in bytes, so
// that datasets of hundreds of views keep only the images and maps in use in memory.
// Thread-safe: views processed side by side share it. A key is loaded once even when
// several threads ask for it at the same time (the later ones wait for the first's load);
// loads of different keys run in parallel, outside the lock.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace offsite {

template <typename T>
class LruCache {
 public:
  using Loader = std::function<std::shared_ptr<const T>(int key)>;
  using Sizer = std::function<size_t(const T&)>;

  LruCache(size_t capacity_bytes, Loader load, Sizer size)
      : capacity_(capacity_bytes), load_(std::move(load)), size_(std::move(size)) {}

  // The item for `key`, loaded on a miss; evicts least recently used items over capacity
  // (items still referenced elsewhere stay alive through their shared_ptr). A failed load
  // throws in every thread waiting for it and leaves the key absent.
  std::shared_ptr<const T> Get(int key) {
    std::unique_lock<std::mutex> lock(mu_);
    for (;;) {
      auto it = map_.find(key);
      if (it != map_.end()) {
        order_.splice(order_.begin(), order_, it->second.second);
        return it->second.first;
      }
      if (!loading_.count(key)) break;
      loaded_.wait(lock);  // another thread is loading it
      auto failed = failed_.find(key);
      if (failed != failed_.end()) std::rethrow_exception(failed->second);
    }
    ++misses_;
    loading_.insert(key);
    failed_.erase(key);
    lock.unlock();
    std::shared_ptr<const T> item;
    try {
      item = load_(key);
    } catch (...) {
      lock.lock();
      loading_.erase(key);
      failed_[key] = std::current_exception();
      loaded_.notify_all();
      throw;
    }
    lock.lock();
    loading_.erase(key);
    Insert(key, item);
    loaded_.notify_all();
    return item;
  }

  // Stores an item computed elsewhere (replacing any previous one).
  void Put(int key, std::shared_ptr<const T> item) {
    std::lock_guard<std::mutex> lock(mu_);
    EraseLocked(key);
    Insert(key, std::move(item));
  }

  void Erase(int key) {
    std::lock_guard<std::mutex> lock(mu_);
    EraseLocked(key);
  }

  void Clear() {
    std::lock_guard<std::mutex> lock(mu_);
    map_.clear();
    order_.clear();
    bytes_ = 0;
  }

  size_t bytes() const {
    std::lock_guard<std::mutex> lock(mu_);
    return bytes_;
  }
  size_t misses() const {
    std::lock_guard<std::mutex> lock(mu_);
    return misses_;
  }

 private:
  void EraseLocked(int key) {
    auto it = map_.find(key);
    if (it == map_.end()) return;
    bytes_ -= size_(*it->second.first);
    order_.erase(it->second.second);
    map_.erase(it);
  }

  void Insert(int key, std::shared_ptr<const T> item) {
    bytes_ += size_(*item);
    order_.push_front(key);
    map_[key] = {std::move(item), order_.begin()};
    while (bytes_ > capacity_ && order_.size() > 1) {
      const int victim = order_.back();
      auto vit = map_.find(victim);
      bytes_ -= size_(*vit->second.first);
      map_.erase(vit);
      order_.pop_back();
    }
  }

  size_t capacity_;
  Loader load_;
  Sizer size_;
  mutable std::mutex mu_;
  std::condition_variable loaded_;
  size_t bytes_ = 0;
  size_t misses_ = 0;
  std::list<int> order_;
  std::unordered_map<int, std::pair<std::shared_ptr<const T>, std::list<int>::iterator>> map_;
  std::unordered_map<int, std::exception_ptr> failed_;  // the last failed load of a key
  std::unordered_set<int> loading_;                      // keys being loaded now
};

}  // namespace offsite
