// Progress for long work: a bar on a terminal (stderr), periodic log lines otherwise.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace offsite {

class Progress {
 public:
  // `total` steps; lines at most every `log_interval_s` seconds when stderr is not a tty.
  Progress(std::string label, size_t total, double log_interval_s = 10.0);
  ~Progress();
  void Add(size_t steps = 1);  // thread-safe
  void Finish();

 private:
  void Print(bool final_line);
  std::string label_;
  size_t total_;
  std::atomic<size_t> done_{0};
  bool tty_;
  bool finished_ = false;
  double interval_s_;
  std::chrono::steady_clock::time_point start_, last_;
  std::mutex mu_;
};

}  // namespace offsite
