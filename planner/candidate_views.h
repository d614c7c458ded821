// Candidate views, one per sample (paper Sec. 3.2, Fig. 3): v_i = s_i + d_GSD n_i looking
// along -n_i; a candidate in the no-fly zone, below the minimum altitude, or whose sight
// line to s_i is occluded by the proxy is rotated about s_i towards +z in the vertical
// plane through n_i (keeping the distance and pointing at s_i) until it passes; one that
// still fails straight above s_i is dropped and counted. Under an altitude ceiling, a
// position above it moves along its sight line towards s_i to the ceiling (closer, so a finer
// GSD) and is checked there; a sample above the ceiling has no candidate.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/json_io.h"
#include "core/plan_io.h"
#include "core/ray_caster.h"
#include "planner/safe_zone.h"
#include "planner/surface_sampling.h"

namespace offsite {

struct CandidateOptions {
  double rotation_step_deg = 5.0;   // deg, rotation towards +z per try (METHOD.md: 5 deg)
  double max_pitch_deg = 30.0;      // deg, gimbal's upper pitch limit (looking up)
  double surface_offset_m = 0.01;   // metres; sight lines start this far off the surface
  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("rotation_step_deg", s.rotation_step_deg);
    v("max_pitch_deg", s.max_pitch_deg);
    v("surface_offset_m", s.surface_offset_m);
  }
  bool Check() const;
  static CandidateOptions FromJson(const Json& j, const std::string& context,
                                   const CandidateOptions& defaults);
  Json ToJson() const;
};

struct CandidateResult {
  std::vector<View> views;  // id = index, sample_id = the sample it was made for
  size_t unrotated = 0;     // passed at the first position
  size_t rotated = 0;       // passed after one or more rotation steps
  size_t dropped = 0;       // failed every position up to straight above the sample
  size_t under_ceiling = 0; // views moved down their sight line to the altitude ceiling
  // Why the first position failed (a candidate may fail several ways; each is counted).
  size_t first_in_nofly = 0, first_below_altitude = 0, first_occluded = 0, first_gimbal = 0;
  size_t first_above_ceiling = 0;  // samples above the ceiling themselves
  std::vector<int> rotation_steps;  // per view
  Json ToJson() const;
};

// Why a position fails, for tests and counts.
struct CandidateCheck {
  bool in_nofly = false, below_altitude = false, occluded = false, gimbal = false;
  bool above_ceiling = false;
  bool ok() const { return !in_nofly && !below_altitude && !occluded && !gimbal && !above_ceiling; }
};
CandidateCheck CheckCandidatePosition(const SurfaceSample& sample, const Eigen::Vector3d& position,
                                      const SafeZone& zone, const RayCaster& proxy_caster,
                                      const CandidateOptions& options);

CandidateResult GenerateCandidateViews(const std::vector<SurfaceSample>& samples,
                                       double view_distance_m, const SafeZone& zone,
                                       const RayCaster& proxy_caster,
                                       const CandidateOptions& options, int threads = 0);

}  // namespace offsite
