// Litchi mission CSV (metric variant): one header row and a row per waypoint with latitude,
// longitude, altitude(m) above take-off (altitudemode 0), heading(deg) in [0, 360),
// curvesize(m) 0 (stop at every waypoint), rotationdir (0 clockwise, 1 counter-clockwise),
// gimbalmode 2 (interpolate between waypoints), gimbalpitchangle, fifteen action type /
// parameter pairs (-1 none, 0 stay for ms, 1 take photo, 4 rotate aircraft, 5 tilt camera),
// speed(m/s), POI fields (unused) and photo intervals (-1, off). The format stores no global
// settings: set Heading Mode to Custom and Finish Action in Litchi after import. A Litchi
// mission holds at most 99 waypoints, so longer sorties come in parts flown one after the
// other without landing.
#include <cmath>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "flight/mission_formats.h"

namespace offsite {

namespace {

constexpr int kActions = 15;

std::string Header(bool warning) {
  std::string h = "latitude,longitude,altitude(m),heading(deg),curvesize(m),rotationdir,gimbalmode,"
                  "gimbalpitchangle";
  for (int a = 1; a <= kActions; ++a) h += fmt::format(",actiontype{},actionparam{}", a, a);
  h += ",altitudemode,speed(m/s),poi_latitude,poi_longitude,poi_altitude(m),poi_altitudemode,"
       "photo_timeinterval,photo_distinterval";
  if (warning) h += ",offsite_warning";
  return h;
}

double Heading360(double h) {
  h = std::fmod(h, 360.0);
  if (h < 0) h += 360.0;
  return h >= 360.0 ? 0.0 : h;
}

std::string CsvField(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::vector<std::string> WriteLitchiCsv(const std::vector<MissionPart>& parts,
                                        const FormatOptions& o, const std::string& dir) {
  OFFSITE_REQUIRE(o.Check(), "litchi: invalid format options {}", o.ToJson().dump());
  std::vector<std::string> names;
  for (const MissionPart& part : parts) {
    std::ostringstream csv;
    csv << Header(!part.warning.empty()) << "\n";
    double prev_heading = std::nan("");
    for (const GeoPoint& g : part.points) {
      if (g.point.kind == MissionPoint::Kind::kTakeoff || g.point.kind == MissionPoint::Kind::kLand)
        continue;
      const double heading = Heading360(g.heading_deg);
      int rotation = 0;
      if (std::isfinite(prev_heading) && std::remainder(heading - prev_heading, 360.0) < 0) rotation = 1;
      prev_heading = heading;
      std::vector<std::pair<int, std::string>> actions;
      if (g.point.kind == MissionPoint::Kind::kView && g.photo) {
        actions.push_back({4, fmt::format("{:.2f}", heading)});
        actions.push_back({5, fmt::format("{:.2f}", g.pitch_deg)});
        if (o.hover_s > 0) actions.push_back({0, fmt::format("{}", std::lround(o.hover_s * 1000))});
        actions.push_back({1, "0"});
      }
      csv << fmt::format("{:.9f},{:.9f},{:.3f},{:.2f},0,{},2,{:.2f}", g.geo.lat_deg, g.geo.lon_deg,
                         g.rel_alt_m, heading, rotation, g.pitch_deg);
      for (int a = 0; a < kActions; ++a) {
        if (a < static_cast<int>(actions.size()))
          csv << "," << actions[a].first << "," << actions[a].second;
        else
          csv << ",-1,0";
      }
      csv << fmt::format(",0,{:.2f},0,0,0,0,-1,-1", o.speed_mps);
      if (!part.warning.empty()) csv << "," << CsvField(part.warning);
      csv << "\n";
    }
    const std::string name = part.FileStem() + ".csv";
    const std::string text = csv.str();
    WriteFileAtomically(dir + "/" + name, [&](std::ostream& os) { os << text; });
    names.push_back(name);
  }
  return names;
}

}  // namespace offsite
