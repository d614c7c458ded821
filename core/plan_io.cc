#include "core/plan_io.h"

#include <cmath>
#include <map>

#include "core/camera.h"
#include "core/error.h"

namespace offsite {

Eigen::Isometry3d View::WorldFromCam() const {
  return offsite::WorldFromCam(position, yaw_rad, pitch_rad);
}
Eigen::Vector3d View::Direction() const { return ViewDirection(yaw_rad, pitch_rad); }

double FlightPath::Length() const {
  double l = 0;
  for (const auto& leg : legs) l += leg.length_m;
  return l;
}

static Json Vec3ToJson(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

static Eigen::Vector3d Vec3FromJson(const Json& j, const std::string& ctx) {
  OFFSITE_REQUIRE(j.is_array() && j.size() == 3, "{}: expected [x, y, z]", ctx);
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) {
    OFFSITE_REQUIRE(j[k].is_number(), "{}: expected numbers in [x, y, z]", ctx);
    v[k] = j[k].get<double>();
  }
  OFFSITE_REQUIRE(v.allFinite(), "{}: NaN or infinite coordinate", ctx);
  return v;
}

void WriteViewsJson(const std::string& path, const std::vector<View>& views, const Json& extra) {
  Json j = Provenance(1);
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  Json arr = Json::array();
  for (const auto& v : views) {
    const Eigen::Matrix4d m = v.WorldFromCam().matrix();
    Json rows = Json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    arr.push_back({{"id", v.id},
                   {"position", Vec3ToJson(v.position)},
                   {"yaw_deg", RadToDeg(v.yaw_rad)},
                   {"pitch_deg", RadToDeg(v.pitch_rad)},
                   {"world_from_cam", rows},
                   {"sample_id", v.sample_id},
                   {"redundancy", v.redundancy}});
  }
  j["views"] = arr;
  WriteJsonFile(path, j);
}

std::vector<View> ReadViewsJson(const std::string& path) {
  const Json j = ReadJsonFile(path);
  OFFSITE_REQUIRE(j.is_object() && j.contains("views") && j["views"].is_array(),
                  "{}: no \"views\" array", path);
  std::vector<View> out;
  std::map<int, int> seen;
  for (size_t i = 0; i < j["views"].size(); ++i) {
    const Json& jv = j["views"][i];
    const std::string ctx = fmt::format("{}: views[{}]", path, i);
    OFFSITE_REQUIRE(jv.is_object(), "{}: expected an object", ctx);
    View v;
    try {
      v.id = jv.at("id").get<int>();
      v.position = Vec3FromJson(jv.at("position"), ctx);
      v.yaw_rad = DegToRad(jv.at("yaw_deg").get<double>());
      v.pitch_rad = DegToRad(jv.at("pitch_deg").get<double>());
      if (jv.contains("sample_id")) v.sample_id = jv["sample_id"].get<int>();
      if (jv.contains("redundancy")) v.redundancy = jv["redundancy"].get<double>();
    } catch (const nlohmann::json::exception& e) {
      throw Error(fmt::format("{}: {}", ctx, e.what()));
    }
    OFFSITE_REQUIRE(std::isfinite(v.yaw_rad) && std::isfinite(v.pitch_rad), "{}: NaN angle", ctx);
    OFFSITE_REQUIRE(!seen.count(v.id), "{}: duplicate view id {}", ctx, v.id);
    seen[v.id] = 1;
    out.push_back(v);
  }
  return out;
}

void WritePathJson(const std::string& path, const FlightPath& f, const Json& extra) {
  Json j = Provenance(1);
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  j["order"] = f.order;
  j["closed"] = f.closed;
  j["length_m"] = f.Length();
  Json legs = Json::array();
  for (const auto& leg : f.legs) {
    Json wps = Json::array();
    for (const auto& w : leg.waypoints) wps.push_back(Vec3ToJson(w));
    legs.push_back({{"from", leg.from_view}, {"to", leg.to_view}, {"length_m", leg.length_m},
                    {"waypoints", wps}});
  }
  j["legs"] = legs;
  WriteJsonFile(path, j);
}

FlightPath ReadPathJson(const std::string& path) {
  const Json j = ReadJsonFile(path);
  FlightPath f;
  try {
    f.order = j.at("order").get<std::vector<int>>();
    if (j.contains("closed")) f.closed = j["closed"].get<bool>();
    for (size_t i = 0; i < j.at("legs").size(); ++i) {
      const Json& jl = j["legs"][i];
      const std::string ctx = fmt::format("{}: legs[{}]", path, i);
      PathLeg leg;
      leg.from_view = jl.at("from").get<int>();
      leg.to_view = jl.at("to").get<int>();
      leg.length_m = jl.at("length_m").get<double>();
      for (const auto& w : jl.at("waypoints")) leg.waypoints.push_back(Vec3FromJson(w, ctx));
      OFFSITE_REQUIRE(leg.waypoints.size() >= 2, "{}: a leg needs at least 2 waypoints", ctx);
      f.legs.push_back(std::move(leg));
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: {}", path, e.what()));
  }
  return f;
}

std::vector<View> ViewsInFlightOrder(const std::vector<View>& views, const FlightPath& path) {
  if (path.order.empty()) return views;
  std::map<int, const View*> by_id;
  for (const auto& v : views) by_id[v.id] = &v;
  std::vector<View> out;
  for (int id : path.order) {
    auto it = by_id.find(id);
    OFFSITE_REQUIRE(it != by_id.end(), "path.json names view {} which views.json lacks", id);
    out.push_back(*it->second);
  }
  return out;
}

}  // namespace offsite
