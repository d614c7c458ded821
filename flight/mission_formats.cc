#include "flight/mission_formats.h"

#include <cmath>

#include "core/error.h"

namespace offsite {

bool FormatOptions::Check() const {
  return std::isfinite(speed_mps) && speed_mps > 0 && hover_s >= 0 && yaw_rate_dps > 0 &&
         (qgc_firmware == "px4" || qgc_firmware == "ardupilot") &&
         (qgc_gimbal == "mount-control" || qgc_gimbal == "gimbal-manager") &&
         (qgc_camera == "image-capture" || qgc_camera == "digicam") && dji_rth_height_m >= 0;
}

FormatOptions FormatOptions::FromJson(const Json& j, const std::string& context,
                                      const FormatOptions& defaults) {
  return ReadFields(j, context, defaults);  // checked with the speeds, by ExportOptions
}

Json FormatOptions::ToJson() const {
  Json j = WriteFields(*this);
  j["speed_mps"] = speed_mps;
  j["hover_s"] = hover_s;
  j["yaw_rate_dps"] = yaw_rate_dps;
  return j;
}

std::string MissionPart::FileStem() const {
  std::string s = fmt::format("{}sortie_{:02d}", warning.empty() ? "" : "UNSAFE_", sortie);
  if (parts > 1) s += fmt::format("_part_{}", part);
  return s;
}

bool IsKnownFormat(const std::string& f) {
  return f == "qgc" || f == "dji-wpml" || f == "litchi" || f == "kml";
}

int FormatWaypointCap(const std::string& f) {
  OFFSITE_REQUIRE(IsKnownFormat(f), "unknown format \"{}\" (qgc, dji-wpml, litchi, kml)", f);
  if (f == "litchi") return 99;
  if (f == "dji-wpml") return 65535;
  return 0;
}

static bool IsAir(const GeoPoint& p) {
  return p.point.kind != MissionPoint::Kind::kTakeoff && p.point.kind != MissionPoint::Kind::kLand;
}

std::vector<MissionPart> SplitSortie(const MissionPart& whole, int cap) {
  std::vector<size_t> air;
  for (size_t k = 0; k < whole.points.size(); ++k)
    if (IsAir(whole.points[k])) air.push_back(k);
  if (cap <= 0 || static_cast<int>(air.size()) <= cap) {
    MissionPart p = whole;
    p.part = p.parts = 1;
    return {p};
  }
  OFFSITE_REQUIRE(cap >= 2, "a waypoint cap of {} cannot chain parts (need >= 2)", cap);
  std::vector<std::pair<size_t, size_t>> ranges;  // into `air`, inclusive
  for (size_t start = 0; start + 1 < air.size();) {
    const size_t end = std::min(air.size() - 1, start + static_cast<size_t>(cap) - 1);
    ranges.push_back({start, end});
    start = end;
  }
  std::vector<MissionPart> parts;
  for (size_t r = 0; r < ranges.size(); ++r) {
    MissionPart p = whole;
    p.points.clear();
    p.part = static_cast<int>(r) + 1;
    p.parts = static_cast<int>(ranges.size());
    if (r == 0)
      for (size_t k = 0; k < air.front(); ++k) p.points.push_back(whole.points[k]);  // take-off
    for (size_t a = ranges[r].first; a <= ranges[r].second; ++a) {
      GeoPoint g = whole.points[air[a]];
      if (r > 0 && a == ranges[r].first) g.photo = false;  // already photographed in part r
      p.points.push_back(g);
    }
    if (r + 1 == ranges.size())
      for (size_t k = air.back() + 1; k < whole.points.size(); ++k) p.points.push_back(whole.points[k]);
    parts.push_back(std::move(p));
  }
  return parts;
}

}  // namespace offsite
