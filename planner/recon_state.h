// h(s, U) for a changing view set U, maintained incrementally (paper Eq. 3). For every
// entry (sample s, view x seeing s) it keeps contrib = sum of q(s, x, u) over u in U, u != x,
// so adding or removing a view costs the sum of k(s) over the samples it sees, and the change
// of h(s) under any add, remove or swap is read off without recomputation.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "planner/visibility.h"

namespace offsite {

class ReconstructabilityState {
 public:
  // Starts with U = V (every view selected) or U = {} .
  ReconstructabilityState(const VisibilityModel& model, bool all_selected);

  void Add(uint32_t v);
  void Remove(uint32_t v);

  const VisibilityModel& model() const { return model_; }
  bool selected(uint32_t v) const { return selected_[v] != 0; }
  size_t num_selected() const { return num_selected_; }
  std::vector<uint32_t> SelectedViews() const;  // ascending
  double h(size_t s) const { return h_[s]; }
  const std::vector<double>& h() const { return h_; }
  // The number of selected views that see sample s.
  uint32_t seen_by(size_t s) const { return seen_by_[s]; }
  // sum of q(s, EntryView(e), u) over u in U, u != EntryView(e).
  double contrib(uint32_t e) const { return contrib_[e]; }
  // Sum of contrib over the view's entries: the loss of H when removing a selected view, the
  // gain when adding an unselected one.
  double view_weight(uint32_t v) const { return view_weight_[v]; }
  // H(S, U) as the running sum; TotalExact() re-adds h.
  double H() const { return total_; }
  double TotalExact() const;
  // r(v) = min { h(s, U) : delta(s, v) = 1 } (paper Eq. 6 over the current U); +inf when v
  // sees no sample.
  double Redundancy(uint32_t v) const;
  // R(U) = sum of r(v) over the selected views (views seeing nothing count 0).
  double TotalRedundancy() const;
  // h(s, U) recomputed from scratch from the pair table (tests, drift checks).
  double HFromScratch(size_t s) const;

 private:
  void Apply(uint32_t v, double sign);
  const VisibilityModel& model_;
  std::vector<char> selected_;
  size_t num_selected_ = 0;
  std::vector<double> h_, contrib_, view_weight_;
  std::vector<uint32_t> seen_by_;
  double total_ = 0;
};

}  // namespace offsite
