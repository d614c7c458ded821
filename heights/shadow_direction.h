// The shadows' direction in the image (the paper's Sec. 3.1): a straight-line Hough transform
// on the edges of the shadow mask, and the dominant line orientations by accumulated votes.
// A line has an orientation, not a sense: each dominant orientation gives two candidate
// shadow directions, and shadow_heights.h picks the one along which rays from footprints
// run through shadow most consistently (the user may give the azimuth instead).
#pragma once

#include <string>
#include <vector>

#include "core/json_io.h"
#include "heights/shadow_detection.h"

namespace offsite {

struct ShadowDirectionOptions {
  double rho_px = 1.0;                 // Hough distance resolution, pixels
  double theta_deg = 0.5;              // Hough angle resolution, degrees
  double min_line_length_m = 6.0;      // metres; a line needs this many edge pixels of votes
  double footprint_exclusion_px = 2.5; // edge pixels this close to a footprint are ignored
                                       // (wall/shadow contact lines follow the buildings)
  int max_lines = 400;                 // strongest Hough lines accumulated
  int num_directions = 4;              // dominant orientations reported
  double peak_separation_deg = 10.0;   // degrees between reported orientations at least
  double scan_step_deg = 5.0;          // choosing the azimuth automatically: also score every
                                       // direction at this step (0 = Hough candidates only)

  // The JSON keys, each once (core/json_io.h: ReadFields, WriteFields).
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v("rho_px", s.rho_px);
    v("theta_deg", s.theta_deg);
    v("min_line_length_m", s.min_line_length_m);
    v("footprint_exclusion_px", s.footprint_exclusion_px);
    v("max_lines", s.max_lines);
    v("num_directions", s.num_directions);
    v("peak_separation_deg", s.peak_separation_deg);
    v("scan_step_deg", s.scan_step_deg);
  }
  bool Check() const;
  static ShadowDirectionOptions FromJson(const Json& j, const std::string& context,
                                         const ShadowDirectionOptions& defaults);
  Json ToJson() const;
};

struct LineOrientation {
  double image_angle_deg = 0;  // orientation in [0, 180): angle of the line's direction,
                               // clockwise from image up (-y) (0 = vertical, 90 = horizontal)
  double votes = 0;            // accumulated Hough votes (edge pixels on such lines)
  int lines = 0;               // Hough lines merged into it
};

struct ShadowDirections {
  std::vector<LineOrientation> dominant;  // strongest first
  int edge_pixels = 0;                    // after the footprint exclusion
  int excluded_edge_pixels = 0;
  int lines = 0;                          // Hough lines found
  double time_s = 0;
  Json SummaryJson() const;
};

// Hough lines on the mask's edges; building_index (or empty) excludes edges along
// footprints. Throws when the mask has no edges.
ShadowDirections FindShadowDirections(const ShadowMask& mask,
                                      const std::vector<int32_t>& building_index,
                                      double pixel_size_m, const ShadowDirectionOptions& options);

}  // namespace offsite
