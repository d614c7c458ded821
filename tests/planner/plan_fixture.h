// A candidate model on a small synthetic town, shared by the MaxiMin tests.
#pragma once

#include <memory>

#include "core/camera.h"
#include "core/ray_caster.h"
#include "planner/candidate_views.h"
#include "planner/reconstructability.h"
#include "planner/safe_zone.h"
#include "planner/surface_sampling.h"
#include "planner/visibility.h"
#include "test_scenes.h"

namespace offsite {
namespace testing {

struct TownModel {
  Proxy proxy;
  NoFlyOptions nofly;
  double d_gsd = 30;
  std::vector<SurfaceSample> samples;
  CandidateResult candidates;
  std::unique_ptr<VisibilityModel> model;
  double threshold = 0;
};

inline TownModel MakeTownModel(double d_gsd = 30, uint64_t seed = 5) {
  TownModel t;
  t.proxy = SmallTown();
  t.nofly.radius_m = 5;
  t.nofly.min_altitude_m = 5;
  t.d_gsd = d_gsd;
  const TriangleMesh mesh = ProxySurfaceMesh(t.proxy);
  const RayCaster caster(mesh);
  const SafeZone zone(t.proxy, t.nofly);
  const PinholeCamera cam = PinholeCamera::FromOptions(CameraOptions());
  const double disk = ProjectedFootprintM(d_gsd, cam.HorizontalFovRad()) * 0.15;
  t.samples = PoissonDiskSample(mesh, disk, seed).samples;
  t.candidates = GenerateCandidateViews(t.samples, d_gsd, zone, caster, CandidateOptions());
  t.model = std::make_unique<VisibilityModel>(VisibilityModel::Build(
      t.samples, t.candidates.views, cam, caster, 2 * d_gsd, VisibilityOptions()));
  t.threshold = ReconstructabilityThreshold();
  return t;
}

}  // namespace testing
}  // namespace offsite
