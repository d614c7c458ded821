#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace offsite {

Progress::Progress(std::string label, size_t total, double log_interval_s)
    : label_(std::move(label)),
      total_(total),
      tty_(::isatty(STDERR_FILENO) != 0),
      interval_s_(log_interval_s),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Add(size_t steps) {
  done_ += steps;
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mu_);
  const double since = std::chrono::duration<double>(now - last_).count();
  if ((tty_ && since > 0.1) || (!tty_ && since > interval_s_)) {
    last_ = now;
    Print(false);
  }
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  finished_ = true;
  Print(true);
}

void Progress::Print(bool final_line) {
  const size_t done = done_.load();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = total_ ? static_cast<double>(done) / total_ : 1.0;
  const double eta = frac > 0 ? elapsed * (1 - frac) / frac : 0;
  if (tty_) {
    const int width = 30;
    const int fill = static_cast<int>(frac * width + 0.5);
    std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu %.0fs eta %.0fs ", label_.c_str(), fill,
                 "##############################", width - fill, "", done, total_, elapsed, eta);
    if (final_line) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "[progress] %s: %zu/%zu (%.0f%%) %.1fs%s\n", label_.c_str(), done,
                 total_, 100.0 * frac, elapsed, final_line ? " done" : "");
  }
  std::fflush(stderr);
}

}  // namespace offsite
