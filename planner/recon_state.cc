#include "planner/recon_state.h"

#include <algorithm>

#include "core/error.h"

namespace offsite {

ReconstructabilityState::ReconstructabilityState(const VisibilityModel& m, bool all)
    : model_(m),
      selected_(m.num_views(), all ? 1 : 0),
      num_selected_(all ? m.num_views() : 0),
      h_(m.num_samples(), 0.0),
      contrib_(m.num_entries(), 0.0),
      view_weight_(m.num_views(), 0.0),
      seen_by_(m.num_samples(), 0) {
  if (!all) return;
  for (size_t s = 0; s < m.num_samples(); ++s) {
    const uint32_t b = m.SampleBegin(s), k = m.SampleSize(s);
    seen_by_[s] = k;
    double twice = 0;
    for (uint32_t a = 0; a < k; ++a) {
      const float* row = m.QRow(b + a);
      double c = 0;
      for (uint32_t j = 0; j < k; ++j) c += row[j];
      contrib_[b + a] = c;
      view_weight_[m.EntryView(b + a)] += c;
      twice += c;
    }
    h_[s] = 0.5 * twice;
    total_ += h_[s];
  }
}

void ReconstructabilityState::Apply(uint32_t v, double sign) {
  const VisibilityModel& m = model_;
  for (const uint32_t* it = m.ViewEntriesBegin(v); it != m.ViewEntriesEnd(v); ++it) {
    const uint32_t e = *it;
    const uint32_t s = m.EntrySample(e);
    const double dh = sign * contrib_[e];
    seen_by_[s] += sign > 0 ? 1u : -1u;
    h_[s] += dh;
    total_ += dh;
    const uint32_t b = m.SampleBegin(s), k = m.SampleSize(s);
    const float* row = m.QRow(e);
    for (uint32_t j = 0; j < k; ++j) {
      if (row[j] == 0.0f) continue;
      const double d = sign * row[j];
      contrib_[b + j] += d;
      view_weight_[m.EntryView(b + j)] += d;
    }
  }
}

void ReconstructabilityState::Add(uint32_t v) {
  OFFSITE_CHECK(v < selected_.size() && !selected_[v], "Add: view {} already selected", v);
  Apply(v, +1.0);
  selected_[v] = 1;
  ++num_selected_;
}

void ReconstructabilityState::Remove(uint32_t v) {
  OFFSITE_CHECK(v < selected_.size() && selected_[v], "Remove: view {} not selected", v);
  Apply(v, -1.0);
  selected_[v] = 0;
  --num_selected_;
}

std::vector<uint32_t> ReconstructabilityState::SelectedViews() const {
  std::vector<uint32_t> out;
  out.reserve(num_selected_);
  for (uint32_t v = 0; v < selected_.size(); ++v)
    if (selected_[v]) out.push_back(v);
  return out;
}

double ReconstructabilityState::TotalExact() const {
  double t = 0;
  for (double x : h_) t += x;
  return t;
}

double ReconstructabilityState::Redundancy(uint32_t v) const {
  double r = std::numeric_limits<double>::infinity();
  for (const uint32_t* it = model_.ViewEntriesBegin(v); it != model_.ViewEntriesEnd(v); ++it)
    r = std::min(r, h_[model_.EntrySample(*it)]);
  return r;
}

double ReconstructabilityState::TotalRedundancy() const {
  double t = 0;
  for (uint32_t v = 0; v < selected_.size(); ++v) {
    if (!selected_[v]) continue;
    const double r = Redundancy(v);
    if (std::isfinite(r)) t += r;
  }
  return t;
}

double ReconstructabilityState::HFromScratch(size_t s) const {
  const uint32_t b = model_.SampleBegin(s), k = model_.SampleSize(s);
  double h = 0;
  for (uint32_t a = 0; a < k; ++a) {
    if (!selected_[model_.EntryView(b + a)]) continue;
    const float* row = model_.QRow(b + a);
    for (uint32_t j = a + 1; j < k; ++j)
      if (selected_[model_.EntryView(b + j)]) h += row[j];
  }
  return h;
}

}  // namespace offsite
