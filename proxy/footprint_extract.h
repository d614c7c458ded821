// Building outlines from a height map: cell masks traced into polygons (OpenCV contours,
// holes kept, half-cell corrected) and the three levels of footprint detail of METHOD.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/polygon.h"
#include "proxy/height_map.h"

namespace offsite {

// A binary mask over a height map's cells (same layout: row 0 = north).
struct CellMask {
  int width = 0, height = 0;
  std::vector<uint8_t> data;  // row-major, 1 = set
  CellMask() = default;
  CellMask(int w, int h) : width(w), height(h), data(static_cast<size_t>(w) * h, 0) {}
  uint8_t& At(int col, int row) { return data[static_cast<size_t>(row) * width + col]; }
  uint8_t At(int col, int row) const { return data[static_cast<size_t>(row) * width + col]; }
  int64_t Count() const;
};

// Footprint detail levels (paper Table 3 / Fig. 8).
enum class FootprintDetail { kBBox, kHull, kDetailed };
// "bbox" | "hull" | "detailed"; throws offsite::Error naming the value otherwise.
FootprintDetail ParseFootprintDetail(const std::string& name);
const char* FootprintDetailName(FootprintDetail detail);

struct TraceStats {
  int dropped_holes = 0;        // holes below the minimum area, filled
  double dropped_hole_area_m2 = 0;
};

// Outlines of the set cells of `mask` in the local frame of `map`: one polygon per
// 8-connected component, outer ring counter-clockwise, holes (4-connected unset cells
// enclosed by the component) clockwise. The traced contour runs through boundary cell
// centres; it is offset outward by half a cell so that the outline follows the cells' outer
// edges and its area is unbiased (= set cells x cell^2 up to staircase corners). Holes smaller
// than min_hole_area_m2 are dropped and counted in `stats`.
std::vector<Polygon> TraceMaskOutlines(const CellMask& mask, const HeightMap& map,
                                       double min_hole_area_m2, TraceStats* stats = nullptr);

// A traced outline at a level of detail: detailed = each ring simplified by SimplifyRing with
// `tolerance_m` (holes kept; holes that collapse are dropped; the tolerance is halved until
// the result is simple); bbox = MinAreaRectangle and hull = ConvexHull of the simplified
// outer ring (without holes). tolerance_m = 0 uses the outline as it is. Counter-clockwise.
Polygon FootprintAtDetail(const Polygon& outline, FootprintDetail detail, double tolerance_m);

}  // namespace offsite
