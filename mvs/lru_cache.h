// A least-recently-used cache of immutable items keyed by view index, bounded in bytes, so
// that datasets of hundreds of views keep only the images and maps in use in memory.
// Not thread-safe: the pipeline touches it from one thread between parallel stages.
#pragma once

#include <functional>
#include <list>
#include <memory>
#include <unordered_map>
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
  // (items still referenced elsewhere stay alive through their shared_ptr).
  std::shared_ptr<const T> Get(int key) {
    auto it = map_.find(key);
    if (it != map_.end()) {
      order_.splice(order_.begin(), order_, it->second.second);
      return it->second.first;
    }
    ++misses_;
    std::shared_ptr<const T> item = load_(key);
    Insert(key, item);
    return item;
  }

  // Stores an item computed elsewhere (replacing any previous one).
  void Put(int key, std::shared_ptr<const T> item) {
    Erase(key);
    Insert(key, std::move(item));
  }

  void Erase(int key) {
    auto it = map_.find(key);
    if (it == map_.end()) return;
    bytes_ -= size_(*it->second.first);
    order_.erase(it->second.second);
    map_.erase(it);
  }

  void Clear() {
    map_.clear();
    order_.clear();
    bytes_ = 0;
  }

  size_t bytes() const { return bytes_; }
  size_t misses() const { return misses_; }

 private:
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
  size_t bytes_ = 0;
  size_t misses_ = 0;
  std::list<int> order_;
  std::unordered_map<int, std::pair<std::shared_ptr<const T>, std::list<int>::iterator>> map_;
};

}  // namespace offsite
