// Pictures of an evaluation: coloured points seen from above, and cumulative distributions.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/image.h"
#include "core/proxy.h"

namespace offsite {

// The colour of a distance on the evaluation scale [0, color_max_m] (core Colormap,
// saturating above); +inf ("no neighbour") is magenta.
void DistanceColor(double distance_m, double color_max_m, uint8_t rgb[3]);

// Top-down orthographic splat of `points` (local frame, north up) over `extent`: each pixel
// shows the highest point falling in it, coloured by its value; pixels left empty between
// points are filled from their highest neighbour (2 px at most). Colours are hill-shaded
// by the slope of the top heights so that structures show (a level surface keeps the
// scale's exact colour). A colour bar with the
// thresholds marked, a scale bar and `title` are drawn beside it. `long_side_px` is the
// map's long side.
ImageRgb8 DrawTopDownMap(const std::vector<Eigen::Vector3d>& points,
                         const std::vector<double>& values_m, const Roi& extent,
                         double color_max_m, const std::vector<double>& thresholds_m,
                         const std::string& title, const std::string& value_label,
                         int long_side_px);

// A category of DrawTopDownCategoryMap: its colour and legend text.
struct MapCategory {
  std::string label;
  uint8_t rgb[3];
};

// DrawTopDownMap with a category per point (an index into `categories`) instead of a value,
// and a legend of colour swatches, each with its label and point count, instead of the
// colour bar.
ImageRgb8 DrawTopDownCategoryMap(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<uint8_t>& category,
                                 const std::vector<MapCategory>& categories, const Roi& extent,
                                 const std::string& title, const std::string& legend_title,
                                 int long_side_px);

// Cumulative distributions (percent of points below a distance) of both directions, with
// the thresholds marked and the shares at each threshold written beside the curves.
ImageRgb8 DrawCdfPlot(const std::vector<double>& error_m,
                      const std::vector<double>& completeness_m,
                      const std::vector<double>& thresholds_m, double x_max_m,
                      const std::string& title);

}  // namespace offsite
