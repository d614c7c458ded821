#include "mvs/mvs_options.h"

#include <cmath>

namespace offsite {

namespace {

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

bool ViewSelectionOptions::Check() const {
  return num_sources >= 1 && grid_cols >= 2 && grid_rows >= 2 && depth_samples >= 1 &&
         Finite(min_parallax_deg) && Finite(max_parallax_deg) && min_parallax_deg >= 0 &&
         max_parallax_deg > min_parallax_deg && max_parallax_deg <= 180 &&
         min_shared_fraction >= 0 && min_shared_fraction <= 1 && Finite(ground_z_m) &&
         Finite(axis_near_fraction) && axis_near_fraction > 0 && axis_near_fraction <= 1;
}

Json ViewSelectionOptions::ToJson() const { return WriteFields(*this); }

ViewSelectionOptions ViewSelectionOptions::FromJson(const Json& j, const std::string& context,
                                                    const ViewSelectionOptions& defaults) {
  return ReadCheckedFields(
      j, context, defaults,
      "invalid options: "
      "num_sources >= 1, grid >= 2x2, depth_samples >= 1, 0 <= min_parallax_deg < "
      "max_parallax_deg <= 180, min_shared_fraction in [0, 1], axis_near_fraction in (0, 1]");
}

bool SourceReselectionOptions::Check() const {
  return first_pass_level >= 0 && first_pass_level < 8 && num_candidates >= 1 &&
         probe_step_px >= 1 && Finite(max_relative_depth_error) && max_relative_depth_error > 0 &&
         max_relative_depth_error < 1 && Finite(min_parallax_deg) && min_parallax_deg >= 0 &&
         Finite(full_parallax_deg) && full_parallax_deg > min_parallax_deg &&
         Finite(wide_parallax_deg) && wide_parallax_deg >= full_parallax_deg &&
         wide_parallax_deg < 90 && Finite(depth_percentile) && depth_percentile >= 0 &&
         depth_percentile < 0.5 && Finite(depth_range_margin) && depth_range_margin >= 0 &&
         min_agreeing_points >= 1 && coverage_target >= 0 && coverage_target <= 32 &&
         Finite(coverage_excess_weight) && coverage_excess_weight >= 0 &&
         coverage_excess_weight <= 1 && source_pool >= 0 && source_pool <= 32 && tile_px >= 8;
}

Json SourceReselectionOptions::ToJson() const { return WriteFields(*this); }

SourceReselectionOptions SourceReselectionOptions::FromJson(
    const Json& j, const std::string& context, const SourceReselectionOptions& defaults) {
  return ReadCheckedFields(
      j, context, defaults,
      "invalid options: "
      "first_pass_level in [0, 7], num_candidates >= 1, probe_step_px >= 1, "
      "max_relative_depth_error in (0, 1), 0 <= min_parallax_deg < full_parallax_deg <= "
      "wide_parallax_deg < 90, depth_percentile "
      "in [0, 0.5), depth_range_margin >= 0, min_agreeing_points >= 1, coverage_target in [0, 32], "
      "coverage_excess_weight in [0, 1], source_pool in [0, 32], tile_px >= 8");
}

bool PatchMatchOptions::Check() const {
  return window_samples >= 2 && window_samples <= 16 && window_step_px >= 1 &&
         window_step_px <= 8 &&
         (finest_window_samples == 0 ||
          (finest_window_samples >= 2 && finest_window_samples <= 16)) &&
         (window_samples % 2 == 1 || window_step_px % 2 == 0) &&
         (finest_window_samples % 2 == 1 || window_step_px % 2 == 0) && sigma_spatial_px > 0 &&
         sigma_color > 0 && Finite(sigma_spatial_px) && Finite(sigma_color) && top_k >= 1 &&
         num_levels >= 0 && num_levels <= 8 && min_level_px >= 16 && coarse_iterations >= 1 &&
         fine_iterations >= 0 && finest_iterations >= 0 && far_propagation_px >= 1 &&
         num_refinements >= 0 && depth_perturbation > 0 && depth_perturbation < 1 &&
         normal_perturbation > 0 && Finite(min_texture_std) && min_texture_std >= 0 &&
         Finite(max_cost) && max_cost > 0 && max_cost <= 2 && depth_range_margin >= 0 &&
         Finite(depth_range_margin) && geometric_iterations >= 0 && Finite(geometric_weight) &&
         geometric_weight >= 0 && Finite(geometric_max_error_px) && geometric_max_error_px > 0 &&
         Finite(geometric_agree_px) && geometric_agree_px > 0 && geometric_settled_views >= 0 &&
         geometric_view_hypothesis_views >= 1;
}

Json PatchMatchOptions::ToJson() const { return WriteFields(*this); }

PatchMatchOptions PatchMatchOptions::FromJson(const Json& j, const std::string& context,
                                              const PatchMatchOptions& defaults) {
  return ReadCheckedFields(
      j, context, defaults,
      "invalid options: "
      "window_samples in [2, 16], window_step_px in [1, 8], finest_window_samples 0 or in [2, 16], "
      "an even window_step_px for even sample counts, positive "
      "sigmas, top_k >= 1, num_levels in [0, 8], min_level_px >= 16, coarse_iterations "
      ">= 1, depth_perturbation in (0, 1), max_cost in (0, 2], geometric_iterations >= 0, "
      "geometric_weight >= 0, geometric_max_error_px > 0, geometric_agree_px > 0, geometric_settled_views >= 0, "
      "geometric_view_hypothesis_views >= 1");
}

bool ConsistencyFilterOptions::Check() const {
  return min_consistent_views >= 0 && max_reproj_error_px > 0 && Finite(max_reproj_error_px) &&
         max_relative_depth_error > 0 && Finite(max_relative_depth_error) &&
         max_normal_error_deg > 0 && max_normal_error_deg <= 180 && num_check_views >= 1;
}

Json ConsistencyFilterOptions::ToJson() const { return WriteFields(*this); }

ConsistencyFilterOptions ConsistencyFilterOptions::FromJson(
    const Json& j, const std::string& context, const ConsistencyFilterOptions& defaults) {
  return ReadCheckedFields(
      j, context, defaults,
      "invalid options: "
      "min_consistent_views >= 0, positive errors, max_normal_error_deg <= 180, "
      "num_check_views >= 1");
}

bool FusionOptions::Check() const {
  return min_views >= 1 && max_reproj_error_px > 0 && Finite(max_reproj_error_px) &&
         max_relative_depth_error > 0 && Finite(max_relative_depth_error) &&
         max_normal_error_deg > 0 && max_normal_error_deg <= 180 && pixel_step >= 1 &&
         max_sparse_points >= 0;
}

Json FusionOptions::ToJson() const { return WriteFields(*this); }

FusionOptions FusionOptions::FromJson(const Json& j, const std::string& context,
                                      const FusionOptions& defaults) {
  return ReadCheckedFields(
      j, context, defaults,
      "invalid options: "
      "min_views >= 1, positive errors, max_normal_error_deg <= 180, pixel_step >= 1");
}

bool MvsOptions::Check() const {
  const bool range_ok =
      (depth_min_m == 0 && depth_max_m == 0) ||
      (Finite(depth_min_m) && Finite(depth_max_m) && depth_min_m > 0 && depth_max_m > depth_min_m);
  return max_image_size_px >= 0 && threads >= 0 && range_ok && cache_mb >= 16 && views_in_flight >= 0 &&
         view_selection.Check() && reselection.Check() && patch_match.Check() && filter.Check() &&
         fusion.Check();
}

Json MvsOptions::ToJson() const { return WriteFields(*this); }

MvsOptions MvsOptions::FromJson(const Json& j, const std::string& context,
                                const MvsOptions& defaults) {
  return ReadCheckedFields(
      j, context, defaults,
      "invalid options: "
      "max_image_size_px >= 0, threads >= 0, cache_mb >= 16, views_in_flight >= 0, depth_min_m and depth_max_m "
      "both 0 or 0 < depth_min_m < depth_max_m");
}

}  // namespace offsite
