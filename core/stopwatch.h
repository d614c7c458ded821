// Timing and memory figures for result structs: a wall-clock stopwatch with laps, the
// process's CPU time and its peak resident memory.
#pragma once

#include <chrono>
#include <cstddef>

struct rusage;

namespace offsite {

// Wall-clock time on the steady clock, started at construction.
class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()), lap_(start_) {}
  // Seconds since construction (or the last Restart()).
  double ElapsedS() const { return Seconds(Clock::now() - start_); }
  // Seconds since the last Lap() (or construction), and starts the next lap.
  double Lap() {
    const auto now = Clock::now();
    const double s = Seconds(now - lap_);
    lap_ = now;
    return s;
  }
  void Restart() { start_ = lap_ = Clock::now(); }

 private:
  using Clock = std::chrono::steady_clock;
  static double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
  Clock::time_point start_, lap_;
};

// CPU seconds used by every thread of this process so far (CLOCK_PROCESS_CPUTIME_ID).
double ProcessCpuSeconds();

// Peak resident memory of this process so far (getrusage), bytes; 0 when unavailable.
size_t PeakRssBytes();

// The same figures from a resource usage, e.g. wait4's of a finished child process: its peak
// resident memory in bytes, and its CPU seconds (user + system).
size_t PeakRssBytes(const struct rusage& usage);
double CpuSeconds(const struct rusage& usage);

}  // namespace offsite
