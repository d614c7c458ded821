#include "planner/candidate_views.h"

#include <cmath>

#include "core/camera.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/parallel.h"

namespace offsite {

bool CandidateOptions::Check() const {
  return rotation_step_deg > 0 && rotation_step_deg <= 90 && max_pitch_deg >= -90 &&
         max_pitch_deg <= 90 && surface_offset_m >= 0 && std::isfinite(surface_offset_m);
}

CandidateOptions CandidateOptions::FromJson(const Json& j, const std::string& context,
                                            const CandidateOptions& defaults) {
  return ReadCheckedFields(j, context, defaults,
                           "needs 0 < rotation_step_deg <= 90, max_pitch_deg in [-90, 90], "
                           "surface_offset_m >= 0");
}

Json CandidateOptions::ToJson() const { return WriteFields(*this); }

Json CandidateResult::ToJson() const {
  return Json{{"candidates", views.size()},
              {"unrotated", unrotated},
              {"rotated", rotated},
              {"dropped", dropped},
              {"under_ceiling", under_ceiling},
              {"first_position_failures",
               {{"in_nofly", first_in_nofly},
                {"below_min_altitude", first_below_altitude},
                {"above_ceiling", first_above_ceiling},
                {"occluded", first_occluded},
                {"gimbal", first_gimbal}}}};
}

CandidateCheck CheckCandidatePosition(const SurfaceSample& s, const Eigen::Vector3d& p,
                                      const SafeZone& zone, const RayCaster& caster,
                                      const CandidateOptions& options) {
  CandidateCheck c;
  c.below_altitude = p.z() < zone.min_z_m();
  c.above_ceiling = p.z() > zone.max_z_m();
  c.in_nofly = !c.below_altitude && !c.above_ceiling && zone.Contains(p);
  double yaw, pitch;
  YawPitchFromDirection(s.position - p, &yaw, &pitch);
  c.gimbal = pitch > DegToRad(options.max_pitch_deg) + 1e-12;
  c.occluded = caster.SegmentBlocked(s.position + options.surface_offset_m * s.normal, p, 1e-3);
  return c;
}

CandidateResult GenerateCandidateViews(const std::vector<SurfaceSample>& samples,
                                       double d, const SafeZone& zone, const RayCaster& caster,
                                       const CandidateOptions& options, int threads) {
  OFFSITE_REQUIRE(d > 0 && std::isfinite(d), "candidate views: view distance must be positive");
  OFFSITE_REQUIRE(options.Check(), "candidate views: bad options");
  struct Out {
    bool ok = false;
    Eigen::Vector3d position;
    int steps = 0;
    bool under_ceiling = false;
    CandidateCheck first;
  };
  std::vector<Out> out(samples.size());
  const double step = DegToRad(options.rotation_step_deg);
  Progress progress("candidate views", samples.size());
  ParallelFor(samples.size(), threads, 64, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      const SurfaceSample& s = samples[i];
      const Eigen::Vector3d n = s.normal.normalized();
      // The vertical plane through n: horizontal unit h and +z. A vertical normal has only
      // the position straight above.
      const Eigen::Vector2d nh(n.x(), n.y());
      const bool vertical = nh.norm() < 1e-9;
      const Eigen::Vector3d h = vertical ? Eigen::Vector3d::UnitX()
                                         : Eigen::Vector3d(nh.x(), nh.y(), 0).normalized();
      const double e0 = std::asin(std::clamp(n.z(), -1.0, 1.0));
      const double top = 0.5 * kPi;
      for (int k = 0;; ++k) {
        const double elev = vertical ? top : std::min(top, e0 + k * step);
        const Eigen::Vector3d dir =
            vertical ? Eigen::Vector3d::UnitZ()
                     : Eigen::Vector3d(std::cos(elev) * h + std::sin(elev) * Eigen::Vector3d::UnitZ());
        Eigen::Vector3d p = s.position + d * dir;
        // Above the ceiling: down the sight line to it (dir.z() > 0 there, since the
        // sample lies below the ceiling; one above it keeps p and fails).
        const bool pull = p.z() > zone.max_z_m() && s.position.z() < zone.max_z_m();
        if (pull) p = s.position + ((zone.max_z_m() - 1e-6 - s.position.z()) / dir.z()) * dir;
        const CandidateCheck c = CheckCandidatePosition(s, p, zone, caster, options);
        if (k == 0) out[i].first = c;
        if (c.ok()) {
          out[i].ok = true;
          out[i].position = p;
          out[i].steps = k;
          out[i].under_ceiling = pull;
          break;
        }
        if (elev >= top - 1e-12) break;  // straight above and still failing: dropped
      }
    }
    progress.Add(e - b);
  });
  progress.Finish();
  CandidateResult r;
  for (size_t i = 0; i < samples.size(); ++i) {
    const Out& o = out[i];
    r.first_in_nofly += o.first.in_nofly;
    r.first_below_altitude += o.first.below_altitude;
    r.first_occluded += o.first.occluded;
    r.first_gimbal += o.first.gimbal;
    r.first_above_ceiling += o.first.above_ceiling;
    if (!o.ok) {
      ++r.dropped;
      continue;
    }
    (o.steps == 0 ? r.unrotated : r.rotated)++;
    r.under_ceiling += o.under_ceiling;
    View v;
    v.id = static_cast<int>(r.views.size());
    v.position = o.position;
    YawPitchFromDirection(samples[i].position - o.position, &v.yaw_rad, &v.pitch_rad);
    v.sample_id = static_cast<int>(i);
    r.views.push_back(v);
    r.rotation_steps.push_back(o.steps);
  }
  return r;
}

}  // namespace offsite
