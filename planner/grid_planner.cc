#include "planner/grid_planner.h"

#include <cmath>

#include "core/error.h"
#include "planner/planner_registry.h"

namespace offsite {

bool GridOptions::Check() const {
  return forward_overlap >= 0 && forward_overlap < 1 && side_overlap >= 0 && side_overlap < 1 &&
         tilt_deg > 0 && tilt_deg <= 90 && std::isfinite(altitude_m) && std::isfinite(clearance_m);
}

GridOptions GridOptions::FromJson(const Json& j, const std::string& context, const GridOptions& d) {
  return ReadCheckedFields(j, context, d, "needs overlaps in [0, 1) and tilt_deg in (0, 90]");
}

Json GridOptions::ToJson() const { return WriteFields(*this); }

Json GridPlan::ToJson() const {
  return Json{{"views", views.size()},
              {"altitude_m", altitude_m},
              {"height_above_ground_m", height_above_ground_m},
              {"gsd_nadir_m", gsd_nadir_m},
              {"passes", passes},
              {"views_per_pass", views_per_pass},
              {"dropped_in_nofly", dropped_in_nofly}};
}

GridPlan PlanGrid(const Proxy& proxy, const CameraOptions& camera_options, const NoFlyOptions& nofly,
                  const SafeZone& zone, const GridOptions& o) {
  OFFSITE_REQUIRE(o.Check(), "grid planner: bad options");
  OFFSITE_REQUIRE(proxy.roi.valid(), "grid planner: the proxy has no valid region of interest");
  GridPlan plan;
  const double clearance = o.clearance_m >= 0 ? o.clearance_m : nofly.radius_m + 10.0;
  plan.altitude_m = o.altitude_m >= 0 ? o.altitude_m : proxy.MaxTopZ() + clearance;
  plan.height_above_ground_m = plan.altitude_m - proxy.ground_z_m;
  OFFSITE_REQUIRE(plan.height_above_ground_m > 0,
                  "grid planner: altitude {:.1f} m is not above the ground", plan.altitude_m);
  OFFSITE_REQUIRE(plan.altitude_m >= zone.min_z_m(),
                  "grid planner: altitude {:.1f} m is below the minimum flight altitude {:.1f} m",
                  plan.altitude_m, zone.min_z_m());
  OFFSITE_REQUIRE(plan.altitude_m <= zone.max_z_m(),
                  "grid planner: flight altitude {:.1f} m above ground ({}) is above the altitude "
                  "ceiling {:.1f} m; lower the clearance or the altitude, or raise the ceiling",
                  plan.height_above_ground_m,
                  o.altitude_m >= 0 ? "as asked"
                                    : fmt::format("tallest building {:.1f} m + clearance {:.1f} m",
                                                  proxy.MaxTopZ() - proxy.ground_z_m, clearance),
                  zone.max_z_m() - proxy.ground_z_m);
  const PinholeCamera cam = PinholeCamera::FromOptions(camera_options);
  plan.gsd_nadir_m = cam.GsdAt(plan.height_above_ground_m);

  struct Pass {
    double yaw_rad, pitch_rad;
    Vec2 shift;  // of camera positions relative to the covered ground points
  };
  std::vector<Pass> passes;
  // Nadir: yaw 90 deg (heading east, along the lines) puts the image width across the lines.
  passes.push_back({DegToRad(90), -0.5 * kPi, Vec2::Zero()});
  if (o.oblique) {
    const double tilt = DegToRad(o.tilt_deg);
    const double reach = plan.height_above_ground_m / std::tan(tilt);  // ground offset of the axis
    for (int k = 0; k < 4; ++k) {  // facing N, E, S, W
      const double yaw = k * 0.5 * kPi;
      const Vec2 facing(std::sin(yaw), std::cos(yaw));
      passes.push_back({yaw, -tilt, -reach * facing});
    }
  }
  int next_id = 0;
  for (const Pass& p : passes) {
    const double axis_dist = plan.height_above_ground_m / std::sin(-p.pitch_rad);
    const double extent_w = axis_dist * cam.width / cam.fx;   // image width at that distance
    const double extent_h = axis_dist * cam.height / cam.fy;  // image height
    // Camera x (image width) is horizontal at (cos yaw, -sin yaw): mostly along x or y.
    const bool width_along_lines = std::abs(std::cos(p.yaw_rad)) > std::abs(std::sin(p.yaw_rad));
    const double along = width_along_lines ? extent_w : extent_h;
    const double across = width_along_lines ? extent_h : extent_w;
    const double shot = (1 - o.forward_overlap) * along, line = (1 - o.side_overlap) * across;
    const Vec2 lo = proxy.roi.min + p.shift, hi = proxy.roi.max + p.shift;
    const int nx = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / shot - 1e-9)) + 1);
    const int ny = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / line - 1e-9)) + 1);
    // Centre the grid on the covered box.
    const double x0 = 0.5 * (lo.x() + hi.x()) - 0.5 * (nx - 1) * shot;
    const double y0 = 0.5 * (lo.y() + hi.y()) - 0.5 * (ny - 1) * line;
    size_t count = 0;
    for (int iy = 0; iy < ny; ++iy) {
      for (int ixr = 0; ixr < nx; ++ixr) {
        const int ix = (iy % 2 == 0) ? ixr : nx - 1 - ixr;  // boustrophedon
        View v;
        v.position = Eigen::Vector3d(x0 + ix * shot, y0 + iy * line, plan.altitude_m);
        if (zone.Contains(v.position)) {
          ++plan.dropped_in_nofly;
          continue;
        }
        v.id = next_id++;
        v.yaw_rad = p.yaw_rad;
        v.pitch_rad = p.pitch_rad;
        v.sample_id = -1;
        plan.views.push_back(v);
        ++count;
      }
    }
    plan.views_per_pass.push_back(count);
  }
  plan.passes = static_cast<int>(passes.size());
  return plan;
}

// The baselines as registered planners: the grid's views, measured on the samples.
namespace {

PlannedViews PlanGridBaseline(const PlanInputs& in, PlanContext& shared, const char* name,
                               const GridOptions& options) {
  GridPlan grid = PlanGrid(in.proxy, in.camera, in.nofly, shared.zone(), options);
  shared.Stage("grid");
  OFFSITE_REQUIRE(!grid.views.empty(), "planner: the {} grid has no views", name);
  PlannedViews s = shared.MeasureViews(grid.views);
  s.own.sections["grid"] = grid.ToJson();
  s.own.figures = std::move(grid);
  return s;
}

}  // namespace

PlannedViews PlanOblique(const PlanInputs& in, PlanContext& shared) {
  return PlanGridBaseline(in, shared, "oblique", in.options.oblique);
}

PlannedViews PlanNadir(const PlanInputs& in, PlanContext& shared) {
  return PlanGridBaseline(in, shared, "nadir", in.options.nadir);
}

}  // namespace offsite
