#include "mvs/mvs_options.h"

#include <cmath>

namespace offsite {

namespace {

bool Finite(double v) { return std::isfinite(v); }

void Require(bool ok, const std::string& context, const char* what) {
  OFFSITE_REQUIRE(ok, "{}: invalid options: {}", context, what);
}

}  // namespace

bool ViewSelectionOptions::Check() const {
  return num_sources >= 1 && grid_cols >= 2 && grid_rows >= 2 && depth_samples >= 1 &&
         Finite(min_parallax_deg) && Finite(max_parallax_deg) && min_parallax_deg >= 0 &&
         max_parallax_deg > min_parallax_deg && max_parallax_deg <= 180 &&
         min_shared_fraction >= 0 && min_shared_fraction <= 1 && Finite(ground_z_m) &&
         Finite(axis_near_fraction) && axis_near_fraction > 0 && axis_near_fraction <= 1;
}

Json ViewSelectionOptions::ToJson() const {
  return Json{{"num_sources", num_sources},       {"grid_cols", grid_cols},
              {"grid_rows", grid_rows},           {"depth_samples", depth_samples},
              {"min_parallax_deg", min_parallax_deg}, {"max_parallax_deg", max_parallax_deg},
              {"min_shared_fraction", min_shared_fraction}, {"ground_z_m", ground_z_m},
              {"axis_near_fraction", axis_near_fraction}};
}

ViewSelectionOptions ViewSelectionOptions::FromJson(const Json& j, const std::string& context,
                                                    const ViewSelectionOptions& defaults) {
  ViewSelectionOptions o = defaults;
  StrictJson r(j, context);
  r.Get("num_sources", &o.num_sources);
  r.Get("grid_cols", &o.grid_cols);
  r.Get("grid_rows", &o.grid_rows);
  r.Get("depth_samples", &o.depth_samples);
  r.Get("min_parallax_deg", &o.min_parallax_deg);
  r.Get("max_parallax_deg", &o.max_parallax_deg);
  r.Get("min_shared_fraction", &o.min_shared_fraction);
  r.Get("ground_z_m", &o.ground_z_m);
  r.Get("axis_near_fraction", &o.axis_near_fraction);
  r.Finish();
  Require(o.Check(), context,
          "num_sources >= 1, grid >= 2x2, depth_samples >= 1, 0 <= min_parallax_deg < "
          "max_parallax_deg <= 180, min_shared_fraction in [0, 1], axis_near_fraction in (0, 1]");
  return o;
}

bool SourceReselectionOptions::Check() const {
  return first_pass_level >= 0 && first_pass_level < 8 && num_candidates >= 1 &&
         probe_step_px >= 1 && Finite(max_relative_depth_error) &&
         max_relative_depth_error > 0 && max_relative_depth_error < 1 &&
         Finite(min_parallax_deg) && min_parallax_deg >= 0 && Finite(full_parallax_deg) &&
         full_parallax_deg > min_parallax_deg && Finite(wide_parallax_deg) &&
         wide_parallax_deg >= full_parallax_deg && wide_parallax_deg < 90 &&
         Finite(depth_percentile) && depth_percentile >= 0 && depth_percentile < 0.5 &&
         Finite(depth_range_margin) && depth_range_margin >= 0 && min_agreeing_points >= 1;
}

Json SourceReselectionOptions::ToJson() const {
  return Json{{"enabled", enabled},
              {"first_pass_level", first_pass_level},
              {"num_candidates", num_candidates},
              {"probe_step_px", probe_step_px},
              {"max_relative_depth_error", max_relative_depth_error},
              {"min_parallax_deg", min_parallax_deg},
              {"full_parallax_deg", full_parallax_deg},
              {"wide_parallax_deg", wide_parallax_deg},
              {"depth_percentile", depth_percentile},
              {"depth_range_margin", depth_range_margin},
              {"min_agreeing_points", min_agreeing_points},
              {"cover_own_estimates", cover_own_estimates}};
}

SourceReselectionOptions SourceReselectionOptions::FromJson(
    const Json& j, const std::string& context, const SourceReselectionOptions& defaults) {
  SourceReselectionOptions o = defaults;
  StrictJson r(j, context);
  r.Get("enabled", &o.enabled);
  r.Get("first_pass_level", &o.first_pass_level);
  r.Get("num_candidates", &o.num_candidates);
  r.Get("probe_step_px", &o.probe_step_px);
  r.Get("max_relative_depth_error", &o.max_relative_depth_error);
  r.Get("min_parallax_deg", &o.min_parallax_deg);
  r.Get("full_parallax_deg", &o.full_parallax_deg);
  r.Get("wide_parallax_deg", &o.wide_parallax_deg);
  r.Get("depth_percentile", &o.depth_percentile);
  r.Get("depth_range_margin", &o.depth_range_margin);
  r.Get("min_agreeing_points", &o.min_agreeing_points);
  r.Get("cover_own_estimates", &o.cover_own_estimates);
  r.Finish();
  Require(o.Check(), context,
          "first_pass_level in [0, 7], num_candidates >= 1, probe_step_px >= 1, "
          "max_relative_depth_error in (0, 1), 0 <= min_parallax_deg < full_parallax_deg <= "
          "wide_parallax_deg < 90, depth_percentile "
          "in [0, 0.5), depth_range_margin >= 0, min_agreeing_points >= 1");
  return o;
}

bool PatchMatchOptions::Check() const {
  return window_samples >= 2 && window_samples <= 16 && window_step_px >= 1 &&
         window_step_px <= 8 && (finest_window_samples == 0 ||
                                 (finest_window_samples >= 2 && finest_window_samples <= 16)) &&
         (window_samples % 2 == 1 || window_step_px % 2 == 0) &&
         (finest_window_samples % 2 == 1 || window_step_px % 2 == 0) && sigma_spatial_px > 0 && sigma_color > 0 &&
         Finite(sigma_spatial_px) && Finite(sigma_color) && top_k >= 1 && num_levels >= 0 &&
         num_levels <= 8 && min_level_px >= 16 && coarse_iterations >= 1 &&
         fine_iterations >= 0 && finest_iterations >= 0 && far_propagation_px >= 1 &&
         num_refinements >= 0 && depth_perturbation > 0 && depth_perturbation < 1 &&
         normal_perturbation > 0 && Finite(min_texture_std) && min_texture_std >= 0 &&
         Finite(max_cost) && max_cost > 0 && max_cost <= 2 && depth_range_margin >= 0 &&
         Finite(depth_range_margin) && geometric_iterations >= 0 && Finite(geometric_weight) &&
         geometric_weight >= 0 && Finite(geometric_max_error_px) && geometric_max_error_px > 0;
}

Json PatchMatchOptions::ToJson() const {
  return Json{{"window_samples", window_samples},
              {"window_step_px", window_step_px},
              {"finest_window_samples", finest_window_samples},
              {"sigma_spatial_px", sigma_spatial_px},
              {"sigma_color", sigma_color},
              {"top_k", top_k},
              {"num_levels", num_levels},
              {"min_level_px", min_level_px},
              {"coarse_iterations", coarse_iterations},
              {"fine_iterations", fine_iterations},
              {"finest_iterations", finest_iterations},
              {"far_propagation_px", far_propagation_px},
              {"finest_far_propagation", finest_far_propagation},
              {"num_refinements", num_refinements},
              {"depth_perturbation", depth_perturbation},
              {"normal_perturbation", normal_perturbation},
              {"min_texture_std", min_texture_std},
              {"max_cost", max_cost},
              {"depth_range_margin", depth_range_margin},
              {"geometric_iterations", geometric_iterations},
              {"geometric_weight", geometric_weight},
              {"geometric_max_error_px", geometric_max_error_px},
              {"seed", seed}};
}

PatchMatchOptions PatchMatchOptions::FromJson(const Json& j, const std::string& context,
                                              const PatchMatchOptions& defaults) {
  PatchMatchOptions o = defaults;
  StrictJson r(j, context);
  r.Get("window_samples", &o.window_samples);
  r.Get("window_step_px", &o.window_step_px);
  r.Get("finest_window_samples", &o.finest_window_samples);
  r.Get("sigma_spatial_px", &o.sigma_spatial_px);
  r.Get("sigma_color", &o.sigma_color);
  r.Get("top_k", &o.top_k);
  r.Get("num_levels", &o.num_levels);
  r.Get("min_level_px", &o.min_level_px);
  r.Get("coarse_iterations", &o.coarse_iterations);
  r.Get("fine_iterations", &o.fine_iterations);
  r.Get("finest_iterations", &o.finest_iterations);
  r.Get("far_propagation_px", &o.far_propagation_px);
  r.Get("finest_far_propagation", &o.finest_far_propagation);
  r.Get("num_refinements", &o.num_refinements);
  r.Get("depth_perturbation", &o.depth_perturbation);
  r.Get("normal_perturbation", &o.normal_perturbation);
  r.Get("min_texture_std", &o.min_texture_std);
  r.Get("max_cost", &o.max_cost);
  r.Get("depth_range_margin", &o.depth_range_margin);
  r.Get("geometric_iterations", &o.geometric_iterations);
  r.Get("geometric_weight", &o.geometric_weight);
  r.Get("geometric_max_error_px", &o.geometric_max_error_px);
  r.Get("seed", &o.seed);
  r.Finish();
  Require(o.Check(), context,
          "window_samples in [2, 16], window_step_px in [1, 8], finest_window_samples 0 or in [2, 16], an even window_step_px for even sample counts, positive "
          "sigmas, top_k >= 1, num_levels in [0, 8], min_level_px >= 16, coarse_iterations "
          ">= 1, depth_perturbation in (0, 1), max_cost in (0, 2], geometric_iterations >= 0, "
          "geometric_weight >= 0, geometric_max_error_px > 0");
  return o;
}

bool ConsistencyFilterOptions::Check() const {
  return min_consistent_views >= 0 && max_reproj_error_px > 0 && Finite(max_reproj_error_px) &&
         max_relative_depth_error > 0 && Finite(max_relative_depth_error) &&
         max_normal_error_deg > 0 && max_normal_error_deg <= 180 && num_check_views >= 1;
}

Json ConsistencyFilterOptions::ToJson() const {
  return Json{{"min_consistent_views", min_consistent_views},
              {"max_reproj_error_px", max_reproj_error_px},
              {"max_relative_depth_error", max_relative_depth_error},
              {"max_normal_error_deg", max_normal_error_deg},
              {"num_check_views", num_check_views}};
}

ConsistencyFilterOptions ConsistencyFilterOptions::FromJson(
    const Json& j, const std::string& context, const ConsistencyFilterOptions& defaults) {
  ConsistencyFilterOptions o = defaults;
  StrictJson r(j, context);
  r.Get("min_consistent_views", &o.min_consistent_views);
  r.Get("max_reproj_error_px", &o.max_reproj_error_px);
  r.Get("max_relative_depth_error", &o.max_relative_depth_error);
  r.Get("max_normal_error_deg", &o.max_normal_error_deg);
  r.Get("num_check_views", &o.num_check_views);
  r.Finish();
  Require(o.Check(), context,
          "min_consistent_views >= 0, positive errors, max_normal_error_deg <= 180, "
          "num_check_views >= 1");
  return o;
}

bool FusionOptions::Check() const {
  return min_views >= 1 && max_reproj_error_px > 0 && Finite(max_reproj_error_px) &&
         max_relative_depth_error > 0 && Finite(max_relative_depth_error) &&
         max_normal_error_deg > 0 && max_normal_error_deg <= 180 && pixel_step >= 1 &&
         max_sparse_points >= 0;
}

Json FusionOptions::ToJson() const {
  return Json{{"min_views", min_views},
              {"max_reproj_error_px", max_reproj_error_px},
              {"max_relative_depth_error", max_relative_depth_error},
              {"max_normal_error_deg", max_normal_error_deg},
              {"pixel_step", pixel_step},
              {"max_sparse_points", max_sparse_points}};
}

FusionOptions FusionOptions::FromJson(const Json& j, const std::string& context,
                                      const FusionOptions& defaults) {
  FusionOptions o = defaults;
  StrictJson r(j, context);
  r.Get("min_views", &o.min_views);
  r.Get("max_reproj_error_px", &o.max_reproj_error_px);
  r.Get("max_relative_depth_error", &o.max_relative_depth_error);
  r.Get("max_normal_error_deg", &o.max_normal_error_deg);
  r.Get("pixel_step", &o.pixel_step);
  r.Get("max_sparse_points", &o.max_sparse_points);
  r.Finish();
  Require(o.Check(), context,
          "min_views >= 1, positive errors, max_normal_error_deg <= 180, pixel_step >= 1");
  return o;
}

bool MvsOptions::Check() const {
  const bool range_ok = (depth_min_m == 0 && depth_max_m == 0) ||
                        (Finite(depth_min_m) && Finite(depth_max_m) && depth_min_m > 0 &&
                         depth_max_m > depth_min_m);
  return max_image_size_px >= 0 && threads >= 0 && range_ok && cache_mb >= 16 &&
         view_selection.Check() && reselection.Check() && patch_match.Check() && filter.Check() && fusion.Check();
}

Json MvsOptions::ToJson() const {
  return Json{{"max_image_size_px", max_image_size_px},
              {"threads", threads},
              {"depth_min_m", depth_min_m},
              {"depth_max_m", depth_max_m},
              {"cache_mb", cache_mb},
              {"keep_photometric", keep_photometric},
              {"write_workspace", write_workspace},
              {"view_selection", view_selection.ToJson()},
              {"reselection", reselection.ToJson()},
              {"patch_match", patch_match.ToJson()},
              {"filter", filter.ToJson()},
              {"fusion", fusion.ToJson()}};
}

MvsOptions MvsOptions::FromJson(const Json& j, const std::string& context,
                                const MvsOptions& defaults) {
  MvsOptions o = defaults;
  StrictJson r(j, context);
  r.Get("max_image_size_px", &o.max_image_size_px);
  r.Get("threads", &o.threads);
  r.Get("depth_min_m", &o.depth_min_m);
  r.Get("depth_max_m", &o.depth_max_m);
  r.Get("cache_mb", &o.cache_mb);
  r.Get("keep_photometric", &o.keep_photometric);
  r.Get("write_workspace", &o.write_workspace);
  if (r.Has("view_selection"))
    o.view_selection = ViewSelectionOptions::FromJson(r.Raw("view_selection"),
                                                      context + ": view_selection",
                                                      o.view_selection);
  if (r.Has("reselection"))
    o.reselection = SourceReselectionOptions::FromJson(r.Raw("reselection"),
                                                       context + ": reselection", o.reselection);
  if (r.Has("patch_match"))
    o.patch_match = PatchMatchOptions::FromJson(r.Raw("patch_match"), context + ": patch_match",
                                                o.patch_match);
  if (r.Has("filter"))
    o.filter = ConsistencyFilterOptions::FromJson(r.Raw("filter"), context + ": filter",
                                                  o.filter);
  if (r.Has("fusion"))
    o.fusion = FusionOptions::FromJson(r.Raw("fusion"), context + ": fusion", o.fusion);
  r.Finish();
  Require(o.Check(), context,
          "max_image_size_px >= 0, threads >= 0, cache_mb >= 16, depth_min_m and depth_max_m "
          "both 0 or 0 < depth_min_m < depth_max_m");
  return o;
}

}  // namespace offsite
