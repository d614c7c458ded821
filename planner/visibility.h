// Which views see which samples, and q for every pair of views seeing a sample (paper
// Sec. 4, Eq. 1-4), laid out for MaxiMin: per sample, the sorted list of views that see it
// ("entries") and a dense symmetric k x k matrix of q over those views; per view, its
// entries. q is computed once per pair; Eq. 4 is applied (a view whose every pair with the
// other views of V is zero does not count as seeing the sample).
//
// delta(s, v) = 1 when s projects inside v's image, faces v, lies within d_max and the sight
// line is not occluded by the proxy. Views farther than d_max (w2 = 0) or more than 45 deg
// off the normal (theta_m > 45 deg) give q = 0 with every partner, so Eq. 4 removes them;
// they are pruned before ray casting, which gives the same delta after Eq. 4 for less work.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/ray_caster.h"
#include "planner/surface_sampling.h"

namespace offsite {

struct VisibilityOptions {
  double d_max_factor = 2.0;       // unitless; d_max = d_max_factor * d_GSD (paper: 2)
  double surface_offset_m = 0.01;  // metres; sight lines start this far off the surface
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("d_max_factor", s.d_max_factor);
    v("surface_offset_m", s.surface_offset_m);
  }
  bool Check() const { return d_max_factor > 0 && surface_offset_m >= 0; }
  static VisibilityOptions FromJson(const Json& j, const std::string& context,
                                    const VisibilityOptions& defaults);
  Json ToJson() const { return WriteFields(*this); }
};

class VisibilityModel {
 public:
  // Builds delta and q for `views` over `samples`, ray casting against the proxy.
  static VisibilityModel Build(const std::vector<SurfaceSample>& samples,
                               const std::vector<View>& views, const PinholeCamera& camera,
                               const RayCaster& proxy_caster, double d_max_m,
                               const VisibilityOptions& options, int threads = 0);

  size_t num_samples() const { return sample_begin_.size() - 1; }
  size_t num_views() const { return view_begin_.size() - 1; }
  size_t num_entries() const { return entry_view_.size(); }

  // Entries of sample s: [SampleBegin(s), SampleEnd(s)); entry e names view EntryView(e).
  uint32_t SampleBegin(size_t s) const { return sample_begin_[s]; }
  uint32_t SampleEnd(size_t s) const { return sample_begin_[s + 1]; }
  uint32_t SampleSize(size_t s) const { return sample_begin_[s + 1] - sample_begin_[s]; }
  uint32_t EntryView(uint32_t e) const { return entry_view_[e]; }
  uint32_t EntrySample(uint32_t e) const { return entry_sample_[e]; }
  // Row of q for entry e: q(s, EntryView(e), EntryView(SampleBegin(s) + j)) for j < k.
  const float* QRow(uint32_t e) const {
    const uint32_t s = entry_sample_[e];
    return q_[s].data() + static_cast<size_t>(e - sample_begin_[s]) * SampleSize(s);
  }
  // Entries of view v.
  const uint32_t* ViewEntriesBegin(size_t v) const { return view_entries_.data() + view_begin_[v]; }
  const uint32_t* ViewEntriesEnd(size_t v) const { return view_entries_.data() + view_begin_[v + 1]; }
  uint32_t ViewSize(size_t v) const { return view_begin_[v + 1] - view_begin_[v]; }

  double d_max_m() const { return d_max_m_; }
  size_t q_values() const;      // stored q values (sum of k^2)
  size_t memory_bytes() const;  // approximate

  struct Stats {
    size_t in_range = 0;      // (sample, view) within d_max and 45 deg of the normal
    size_t outside_image = 0;
    size_t occluded = 0;
    size_t visible = 0;       // delta = 1 before Eq. 4
    size_t removed_eq4 = 0;   // delta set to 0 by Eq. 4
    size_t entries = 0;       // delta = 1 after Eq. 4
    size_t unseen_samples = 0;  // samples with no entry at all
    Json ToJson() const;
  };
  const Stats& stats() const { return stats_; }

 private:
  std::vector<uint32_t> sample_begin_{0};
  std::vector<uint32_t> entry_view_, entry_sample_;
  std::vector<std::vector<float>> q_;  // per sample, k x k row-major, zero diagonal
  std::vector<uint32_t> view_begin_{0};
  std::vector<uint32_t> view_entries_;
  double d_max_m_ = 0;
  Stats stats_;
};

}  // namespace offsite
