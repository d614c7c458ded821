#include "proxy/proxy_builder.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <optional>
#include <vector>

#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "proxy/footprint_extract.h"
#include "proxy/height_map.h"

namespace offsite {

bool ProxyOptions::Check() const {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0; };
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  return (detail == "bbox" || detail == "hull" || detail == "detailed") && finite_pos(cell_m) &&
         finite_nonneg(min_height_m) && finite_nonneg(min_area_m2) &&
         std::isfinite(height_percentile) && height_percentile >= 0 && height_percentile <= 100 &&
         std::isfinite(simplify_tolerance_m) && open_cells >= 0 && open_cells <= 16 &&
         finite_nonneg(min_hole_area_m2) && max_layers >= 1 && finite_pos(layer_min_step_m) &&
         finite_nonneg(layer_min_area_m2) && (!ground_z_m || std::isfinite(*ground_z_m)) &&
         finite_nonneg(raster_margin_m) &&
         (ground == "auto" || ground == "terrain" || ground == "plane") && finite_nonneg(height_noise) && threads >= 0;
}

ProxyOptions ProxyOptions::FromJson(const Json& j, const std::string& context,
                                    const ProxyOptions& defaults) {
  OFFSITE_REQUIRE(j.is_object(), "{}: proxy options must be a JSON object", context);
  const ProxyOptions o = ReadFields(j, context, defaults);
  OFFSITE_REQUIRE(o.Check(), "{}: {}", context,
                  OptionsProblem(o,
                                 "detail must be bbox|hull|detailed, ground auto|terrain|plane; "
                                 "sizes, areas and heights finite and >= 0; cell_m, "
                                 "layer_min_step_m > 0; percentile in [0, 100]; max_layers >= 1; "
                                 "open_cells in [0, 16]"));
  return o;
}

Json ProxyOptions::ToJson() const { return WriteFields(*this); }

Json ProxyBuildResult::SummaryJson() const {
  Json j;
  j["buildings"] = num_buildings();
  j["layers"] = num_layers();
  j["regions"] = num_regions;
  j["merged_small_regions"] = merged_small_regions;
  j["skipped_small_regions"] = skipped_small_regions;
  j["skipped_small_area_m2"] = skipped_small_area_m2;
  j["dropped_holes"] = dropped_holes;
  j["degenerate_outlines"] = degenerate_outlines;
  j["empty_cells"] = empty_cells;
  j["features"] = features;
  j["skipped_polygons"] = skipped_polygons;
  j["repaired_polygons"] = repaired_polygons;
  j["skipped_no_height"] = skipped_no_height;
  j["invalid_heights"] = invalid_heights;
  j["height_noise"] = {{"e_r", proxy.height_noise},
                       {"seed", proxy.seed},
                       {"buildings", noise.buildings},
                       {"clamped", noise.clamped},
                       {"mean_delta_m", noise.mean_delta_m},
                       {"rms_delta_m", noise.rms_delta_m}};
  double footprint_area = 0;
  double max_height = 0;
  for (const auto& b : proxy.buildings) {
    if (!b.layers.empty()) footprint_area += Area(b.layers.front().footprint);
    max_height = std::max(max_height, b.TopZ() - proxy.ground_z_m);
  }
  j["footprint_area_m2"] = footprint_area;
  j["max_height_m"] = max_height;
  j["map"] = {{"width", height_map.width},
              {"height", height_map.height},
              {"cell_m", cell_m},
              {"origin", {map_origin.x(), map_origin.y()}}};
  j["frame"] = {{"crs", crs},
                {"local_frame", local_frame},
                {"origin", {origin.x(), origin.y(), origin.z()}}};
  j["used_building_ids"] = used_building_ids;
  j["ground_model"] = ground_model;
  if (ground_model == "terrain")
    j["terrain_z_m"] = {{"min", terrain_min_z_m}, {"max", terrain_max_z_m}};
  j["timings_s"] = {{"read", read_s},
                    {"raster", raster_s},
                    {"regions", regions_s},
                    {"outlines", outlines_s},
                    {"total", total_s}};
  return j;
}

namespace {

// The p-th percentile (nearest rank, p in [0, 100]) of `v` (reordered).
double Percentile(std::vector<float>* v, double p) {
  OFFSITE_CHECK(!v->empty(), "percentile of no values");
  const size_t k = std::min(v->size() - 1,
                            static_cast<size_t>(std::ceil(p / 100.0 * v->size())) - (p > 0 ? 1 : 0));
  std::nth_element(v->begin(), v->begin() + k, v->end());
  return (*v)[k];
}

cv::Mat Opened(const cv::Mat& mask, int radius) {
  if (radius <= 0) return mask;
  cv::Mat out;
  const cv::Mat kernel =
      cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1));
  cv::morphologyEx(mask, out, cv::MORPH_OPEN, kernel, cv::Point(-1, -1), 1,
                   cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

// One layer before tracing: its cells (in the region's window), heights above ground.
struct LayerSpec {
  cv::Mat mask;  // CV_8U, window-sized
  double z_base = 0, z_top = 0;
  int parent = -1;  // index of the layer it stands on
};

struct RegionContext {
  const ProxyOptions* options;
  double cell_sq;
};

// Splits the cells of `mask` (heights `hag` above the proxy's ground plane) into stacked
// layers: the lowest
// height level is a layer over the whole mask; each connected part standing at least
// layer_min_step_m above it (a run of nearly empty height bins that long) and at least
// layer_min_area_m2 large becomes a layer on it, split again in turn (METHOD.md: "split a
// region by height level").
void SplitLayers(const cv::Mat& mask, const cv::Mat& hag, double z_base, int level, int parent,
                 const RegionContext& ctx, std::vector<LayerSpec>* out) {
  const ProxyOptions& o = *ctx.options;
  std::vector<float> hs;
  for (int r = 0; r < mask.rows; ++r) {
    const uint8_t* m = mask.ptr<uint8_t>(r);
    const float* h = hag.ptr<float>(r);
    for (int c = 0; c < mask.cols; ++c)
      if (m[c]) hs.push_back(h[c]);
  }
  if (hs.empty()) return;
  const int self = static_cast<int>(out->size());
  out->push_back({mask, z_base, 0.0, parent});
  std::vector<float> all = hs;
  const double whole_top = Percentile(&all, o.height_percentile);
  if (!o.split_layers || level + 1 >= o.max_layers) {
    (*out)[self].z_top = whole_top;
    return;
  }
  // Histogram of heights; a gap is a run of sparse bins at least layer_min_step_m long.
  const double bin = 0.25;
  const auto [lo_it, hi_it] = std::minmax_element(hs.begin(), hs.end());
  const double lo = *lo_it, hi = *hi_it;
  const int n_bins = static_cast<int>((hi - lo) / bin) + 1;
  std::vector<int> hist(n_bins, 0);
  for (float h : hs) ++hist[std::min(n_bins - 1, static_cast<int>((h - lo) / bin))];
  const int sparse = std::max<int>(2, static_cast<int>(0.005 * hs.size()));
  const int gap_bins = static_cast<int>(std::ceil(o.layer_min_step_m / bin));
  const double min_cells = o.layer_min_area_m2 / ctx.cell_sq;
  int64_t below = 0;  // cells below the current bin
  for (int b = 0; b < n_bins;) {
    if (hist[b] > sparse) {
      below += hist[b];
      ++b;
      continue;
    }
    int e = b;
    int64_t in_run = 0;
    while (e < n_bins && hist[e] <= sparse) in_run += hist[e++];
    if (e < n_bins && e - b >= gap_bins && below > 0 && below >= min_cells) {
      // A gap from lo + b * bin to lo + e * bin: the cells above it are candidate upper parts.
      const double t = lo + b * bin;
      std::vector<float> low;
      cv::Mat high = cv::Mat::zeros(mask.size(), CV_8U);
      for (int r = 0; r < mask.rows; ++r) {
        const uint8_t* m = mask.ptr<uint8_t>(r);
        const float* h = hag.ptr<float>(r);
        uint8_t* hm = high.ptr<uint8_t>(r);
        for (int c = 0; c < mask.cols; ++c) {
          if (!m[c]) continue;
          if (h[c] < t) low.push_back(h[c]);
          else hm[c] = 1;
        }
      }
      const cv::Mat opened = Opened(high, o.open_cells);
      cv::Mat labels, stats, centroids;
      const int n = cv::connectedComponentsWithStats(opened, labels, stats, centroids, 8, CV_32S);
      std::vector<int> accepted;
      for (int k = 1; k < n; ++k)
        if (stats.at<int>(k, cv::CC_STAT_AREA) >= min_cells) accepted.push_back(k);
      if (!accepted.empty()) {
        const double podium_top = Percentile(&low, o.height_percentile);
        (*out)[self].z_top = podium_top;
        for (int k : accepted) {
          cv::Mat part = (labels == k);
          part.setTo(1, part);  // 255 -> 1
          SplitLayers(part, hag, podium_top, level + 1, self, ctx, out);
        }
        return;
      }
      // Only small parts stand above this gap: roof details, not layers.
      break;
    }
    below += in_run;
    b = e;
  }
  (*out)[self].z_top = whole_top;
}

// 8-connected components of the set cells of `mask` that share a building id (ids row-major
// like the mask); labels from 1 in raster order, stats as cv::connectedComponentsWithStats.
int LabelByBuildingId(const cv::Mat& mask, const std::vector<int32_t>& ids, cv::Mat* labels,
                      cv::Mat* stats) {
  const int w = mask.cols, h = mask.rows;
  *labels = cv::Mat::zeros(h, w, CV_32S);
  std::vector<std::array<int, 5>> st;  // left, top, right, bottom, area
  st.push_back({0, 0, 0, 0, 0});      // background
  std::vector<std::pair<int, int>> stack;
  for (int r0 = 0; r0 < h; ++r0) {
    for (int c0 = 0; c0 < w; ++c0) {
      if (!mask.at<uint8_t>(r0, c0) || labels->at<int32_t>(r0, c0)) continue;
      const int label = static_cast<int>(st.size());
      const int32_t id = ids[static_cast<size_t>(r0) * w + c0];
      std::array<int, 5> s{c0, r0, c0, r0, 0};
      labels->at<int32_t>(r0, c0) = label;
      stack.assign(1, {r0, c0});
      while (!stack.empty()) {
        const auto [r, c] = stack.back();
        stack.pop_back();
        s[0] = std::min(s[0], c);
        s[1] = std::min(s[1], r);
        s[2] = std::max(s[2], c);
        s[3] = std::max(s[3], r);
        ++s[4];
        for (int dr = -1; dr <= 1; ++dr)
          for (int dc = -1; dc <= 1; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if (rr < 0 || cc < 0 || rr >= h || cc >= w || !mask.at<uint8_t>(rr, cc)) continue;
            int32_t& l = labels->at<int32_t>(rr, cc);
            if (l || ids[static_cast<size_t>(rr) * w + cc] != id) continue;
            l = label;
            stack.push_back({rr, cc});
          }
      }
      st.push_back(s);
    }
  }
  *stats = cv::Mat(static_cast<int>(st.size()), 5, CV_32S);
  for (int k = 0; k < static_cast<int>(st.size()); ++k) {
    stats->at<int>(k, cv::CC_STAT_LEFT) = st[k][0];
    stats->at<int>(k, cv::CC_STAT_TOP) = st[k][1];
    stats->at<int>(k, cv::CC_STAT_WIDTH) = st[k][2] - st[k][0] + 1;
    stats->at<int>(k, cv::CC_STAT_HEIGHT) = st[k][3] - st[k][1] + 1;
    stats->at<int>(k, cv::CC_STAT_AREA) = st[k][4];
  }
  return static_cast<int>(st.size());
}

// Merges each region below `min_cells` into the large region (>= min_cells) it touches
// most (8-neighbours): with building ids, a small part of a building mass that carries its own
// id (an annex, a roof part) is not a building of its own. Returns the number merged.
int MergeSmallRegions(cv::Mat* labels, cv::Mat* stats, int n_labels, double min_cells) {
  auto area = [&](int k) { return stats->at<int>(k, cv::CC_STAT_AREA); };
  std::vector<std::map<int, int>> contacts(n_labels);
  const int h = labels->rows, w = labels->cols;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const int l = labels->at<int32_t>(r, c);
      if (l == 0 || area(l) >= min_cells) continue;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if (rr < 0 || cc < 0 || rr >= h || cc >= w) continue;
          const int m = labels->at<int32_t>(rr, cc);
          if (m != 0 && m != l && area(m) >= min_cells) ++contacts[l][m];
        }
    }
  std::vector<int> target(n_labels);
  int merged = 0;
  for (int l = 0; l < n_labels; ++l) {
    target[l] = l;
    int best = 0;
    for (const auto& [m, n] : contacts[l])
      if (n > best) {  // ties: the smaller label (map order)
        best = n;
        target[l] = m;
      }
    if (target[l] != l) ++merged;
  }
  if (merged == 0) return 0;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      int32_t& l = labels->at<int32_t>(r, c);
      l = target[l];
    }
  for (int l = 0; l < n_labels; ++l) {
    const int t = target[l];
    if (t == l) continue;
    const int x0 = std::min(stats->at<int>(t, cv::CC_STAT_LEFT), stats->at<int>(l, cv::CC_STAT_LEFT));
    const int y0 = std::min(stats->at<int>(t, cv::CC_STAT_TOP), stats->at<int>(l, cv::CC_STAT_TOP));
    const int x1 = std::max(stats->at<int>(t, cv::CC_STAT_LEFT) + stats->at<int>(t, cv::CC_STAT_WIDTH),
                            stats->at<int>(l, cv::CC_STAT_LEFT) + stats->at<int>(l, cv::CC_STAT_WIDTH));
    const int y1 = std::max(stats->at<int>(t, cv::CC_STAT_TOP) + stats->at<int>(t, cv::CC_STAT_HEIGHT),
                            stats->at<int>(l, cv::CC_STAT_TOP) + stats->at<int>(l, cv::CC_STAT_HEIGHT));
    stats->at<int>(t, cv::CC_STAT_LEFT) = x0;
    stats->at<int>(t, cv::CC_STAT_TOP) = y0;
    stats->at<int>(t, cv::CC_STAT_WIDTH) = x1 - x0;
    stats->at<int>(t, cv::CC_STAT_HEIGHT) = y1 - y0;
    stats->at<int>(t, cv::CC_STAT_AREA) += stats->at<int>(l, cv::CC_STAT_AREA);
    stats->at<int>(l, cv::CC_STAT_AREA) = 0;  // gone
  }
  return merged;
}

struct RegionResult {
  ProxyBuilding building;
  int dropped_holes = 0;
  int degenerate = 0;
  bool kept = false;
};

RegionResult BuildRegion(const cv::Mat& labels, int label, const cv::Rect& box, const cv::Mat& hag,
                         const HeightMap& map, double ground_z, FootprintDetail detail,
                         const ProxyOptions& o) {
  RegionResult res;
  const cv::Mat mask = (labels(box) == label) / 255;  // CV_8U, 0/1
  const cv::Mat win_hag = hag(box);
  RegionContext ctx{&o, map.cell_m * map.cell_m};
  std::vector<LayerSpec> specs;
  SplitLayers(mask, win_hag, 0.0, 0, -1, ctx, &specs);
  // The window as a map of its own, for cell -> local coordinates.
  HeightMap frame;
  frame.cell_m = map.cell_m;
  frame.z_m = ImageF32(box.width, box.height, 1, 0.f);
  frame.origin = Vec2(map.origin.x() + box.x * map.cell_m,
                      map.origin.y() + (map.height() - box.y - box.height) * map.cell_m);
  const double tol = o.SimplifyTolerance();
  std::vector<int> layer_of_spec(specs.size(), -1);
  for (size_t s = 0; s < specs.size(); ++s) {
    const LayerSpec& spec = specs[s];
    if (spec.parent >= 0 && layer_of_spec[spec.parent] < 0) {
      ++res.degenerate;  // stands on a lost layer
      continue;
    }
    CellMask cm(box.width, box.height);
    for (int r = 0; r < box.height; ++r)
      for (int c = 0; c < box.width; ++c) cm.At(c, r) = spec.mask.at<uint8_t>(r, c);
    TraceStats ts;
    // A layer standing on another keeps no courtyard smaller than the podium would.
    const std::vector<Polygon> outlines = TraceMaskOutlines(cm, frame, o.min_hole_area_m2, &ts);
    res.dropped_holes += ts.dropped_holes;
    if (outlines.empty()) {
      ++res.degenerate;
      continue;
    }
    // An opened 8-connected mask traces to one outline; keep the largest if ever more.
    size_t best = 0;
    for (size_t k = 1; k < outlines.size(); ++k)
      if (Area(outlines[k]) > Area(outlines[best])) best = k;
    res.degenerate += static_cast<int>(outlines.size()) - 1;
    ProxyLayer layer;
    layer.footprint = FootprintAtDetail(outlines[best], detail, tol);
    if (spec.parent >= 0 && detail != FootprintDetail::kBBox) {
      // Keep an upper layer inside the one it stands on (simplification may shift a shared
      // wall by up to the tolerance).
      const Polygon& below = res.building.layers[layer_of_spec[spec.parent]].footprint;
      const std::vector<Polygon> inside = Intersection(layer.footprint, below);
      if (inside.empty()) {
        ++res.degenerate;
        continue;
      }
      layer.footprint = inside.front();
    }
    if (layer.footprint.outer.size() < 3 || Area(layer.footprint) <= 0) {
      ++res.degenerate;
      continue;
    }
    layer.z_base_m = ground_z + spec.z_base;
    layer.z_top_m = ground_z + spec.z_top;
    if (!(layer.z_top_m > layer.z_base_m)) {
      ++res.degenerate;
      continue;
    }
    layer_of_spec[s] = static_cast<int>(res.building.layers.size());
    res.building.layers.push_back(std::move(layer));
  }
  res.kept = !res.building.layers.empty();
  return res;
}

}  // namespace

ProxyBuildResult BuildProxyFromMesh(const TriangleMesh& mesh, const Roi& roi, double ground_z_m,
                                    const ProxyOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "proxy: {}", OptionsProblem(options, "see docs/proxy.md"));
  OFFSITE_REQUIRE(std::isfinite(ground_z_m), "proxy: ground height is not finite");
  const Stopwatch start;
  const FootprintDetail detail = ParseFootprintDetail(options.detail);
  ProxyBuildResult result;
  result.cell_m = options.cell_m;
  Proxy& proxy = result.proxy;
  proxy.roi = roi;
  proxy.ground_z_m = ground_z_m;
  proxy.detail = options.detail;

  // 1. Height map over the ROI (grown by the margin).
  Roi bounds = roi;
  bounds.min -= Vec2::Constant(options.raster_margin_m);
  bounds.max += Vec2::Constant(options.raster_margin_m);
  HeightMapOptions hm_options;
  hm_options.cell_m = options.cell_m;
  hm_options.skip_vegetation = options.skip_vegetation;
  hm_options.threads = options.threads;
  const HeightMap map = RasteriseHeightMap(mesh, bounds, hm_options);
  result.raster_s = map.raster_s;
  result.empty_cells = map.empty_cells;
  result.map_origin = map.origin;

  // 2. Ground / building separation and connected building regions.
  const Stopwatch t_regions;
  const int w = map.width(), h = map.height();
  // Ground: the plane, or the terrain under each cell = the z of the nearest ground-labelled
  // cell (a building's interior takes the ground beside its nearest wall).
  int64_t ground_cells = 0;
  for (uint8_t g : map.ground_hit) ground_cells += g;
  const bool terrain = options.ground == "terrain" || (options.ground == "auto" && ground_cells > 0);
  OFFSITE_REQUIRE(!terrain || ground_cells > 0,
                  "proxy: ground \"terrain\" needs ground-labelled triangles; the mesh has none");
  result.ground_model = terrain ? "terrain" : "plane";
  cv::Mat terrain_z;
  if (terrain) {
    cv::Mat not_ground(h, w, CV_8U), dist, nearest;
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        not_ground.at<uint8_t>(r, c) = map.ground_hit[static_cast<size_t>(r) * w + c] ? 0 : 1;
    cv::distanceTransform(not_ground, dist, nearest, cv::DIST_L2, cv::DIST_MASK_5,
                          cv::DIST_LABEL_PIXEL);
    std::vector<float> z_of_label(static_cast<size_t>(ground_cells) + 1, 0.f);
    result.terrain_min_z_m = 1e300;
    result.terrain_max_z_m = -1e300;
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        if (!not_ground.at<uint8_t>(r, c)) {
          const float z = map.z_m.At(c, r);
          z_of_label[nearest.at<int32_t>(r, c)] = z;
          result.terrain_min_z_m = std::min<double>(result.terrain_min_z_m, z);
          result.terrain_max_z_m = std::max<double>(result.terrain_max_z_m, z);
        }
    terrain_z = cv::Mat(h, w, CV_32F);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) terrain_z.at<float>(r, c) = z_of_label[nearest.at<int32_t>(r, c)];
  }
  cv::Mat hag(h, w, CV_32F);  // z above the proxy's ground plane (layer heights)
  cv::Mat building = cv::Mat::zeros(h, w, CV_8U);
  result.height_map = ImageF32(w, h, 1, 0.f);
  for (int r = 0; r < h; ++r) {
    float* hr = hag.ptr<float>(r);
    uint8_t* br = building.ptr<uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      const float z = map.z_m.At(c, r);
      const float above_plane = std::isnan(z) ? 0.f : static_cast<float>(z - ground_z_m);
      hr[c] = above_plane;
      const bool on_ground = !map.ground_hit.empty() && map.ground_hit[static_cast<size_t>(r) * w + c];
      const float above = std::isnan(z) || (terrain && on_ground) ? 0.f
                          : terrain ? z - terrain_z.at<float>(r, c) : above_plane;
      result.height_map.At(c, r) = std::max(0.f, above);
      br[c] = above > options.min_height_m ? 1 : 0;
    }
  }
  building = Opened(building, options.open_cells);
  cv::Mat labels, stats, centroids;
  result.used_building_ids = options.split_by_building_id && !map.building_id.empty();
  const int n_labels =
      result.used_building_ids
          ? LabelByBuildingId(building, map.building_id, &labels, &stats)
          : cv::connectedComponentsWithStats(building, labels, stats, centroids, 8, CV_32S);
  const double cell_sq = options.cell_m * options.cell_m;
  if (result.used_building_ids)
    result.merged_small_regions =
        MergeSmallRegions(&labels, &stats, n_labels, options.min_area_m2 / cell_sq);
  result.num_regions = n_labels - 1 - result.merged_small_regions;
  std::vector<int> regions;
  for (int k = 1; k < n_labels; ++k) {
    if (stats.at<int>(k, cv::CC_STAT_AREA) == 0) continue;  // merged into another region
    const double area = stats.at<int>(k, cv::CC_STAT_AREA) * cell_sq;
    if (area < options.min_area_m2) {
      ++result.skipped_small_regions;
      result.skipped_small_area_m2 += area;
    } else {
      regions.push_back(k);
    }
  }
  result.regions_s = t_regions.ElapsedS();

  // 3. Layers and outlines per region, in parallel; assembled in label order.
  const Stopwatch t_outlines;
  std::vector<RegionResult> per_region(regions.size());
  std::optional<Progress> progress;
  if (regions.size() > 200) progress.emplace("footprints", regions.size());
  ParallelFor(regions.size(), options.threads, 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const int k = regions[i];
      const cv::Rect box(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                         stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
      per_region[i] = BuildRegion(labels, k, box, hag, map, ground_z_m, detail, options);
      if (progress) progress->Add();
    }
  });
  if (progress) progress->Finish();
  for (auto& r : per_region) {
    result.dropped_holes += r.dropped_holes;
    result.degenerate_outlines += r.degenerate;
    if (!r.kept) continue;
    r.building.id = static_cast<int>(proxy.buildings.size());
    proxy.buildings.push_back(std::move(r.building));
  }
  result.outlines_s = t_outlines.ElapsedS();

  // 4. Height noise (Eq. 10); also records true_height_m.
  result.noise = ApplyHeightNoise(&proxy, options.height_noise, options.seed);
  result.total_s = start.ElapsedS();
  return result;
}

ProxyBuildResult BuildProxyFromScene(const Scene& scene, const ProxyOptions& options) {
  OFFSITE_REQUIRE(!scene.mesh.empty(), "proxy: scene \"{}\" has an empty mesh", scene.config.name);
  OFFSITE_REQUIRE(scene.roi.valid(), "proxy: scene \"{}\" has no valid region of interest",
                  scene.config.name);
  const double ground = options.ground_z_m ? *options.ground_z_m : scene.config.ground_z_m;
  ProxyBuildResult result;
  try {
    result = BuildProxyFromMesh(scene.mesh, scene.roi, ground, options);
  } catch (const Error& e) {  // name the scene's file, as every input error does
    const SceneConfig& c = scene.config;
    throw Error(fmt::format("{}: {}", !c.path.empty() ? c.path : !c.mesh_path.empty() ? c.mesh_path : c.name,
                            e.what()));
  }
  result.proxy.source = scene.config.name;
  result.crs = scene.config.crs;
  result.origin = scene.origin;
  return result;
}

ProxyOptions SceneProxyOptions(const Scene& scene, const ProxyOptions& defaults) {
  const std::string ctx =
      (scene.config.path.empty() ? scene.config.name : scene.config.path) + ": proxy";
  return ProxyOptions::FromJson(scene.config.proxy.is_null() ? Json::object() : scene.config.proxy,
                                ctx, defaults);
}

}  // namespace offsite
