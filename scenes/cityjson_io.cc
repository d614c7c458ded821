// CityJSON reading: boundaries (MultiSurface, CompositeSurface, Solid, MultiSolid,
// CompositeSolid) as rings with holes, each surface projected on its Newell plane and
// triangulated in 2D with core's Triangulate; semantic surfaces to SurfaceLabel; the
// reference system's horizontal part through PROJ.
#include "scenes/cityjson_io.h"

#include <proj.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"
#include "core/polygon.h"
#include "scenes/mesh_analysis.h"

namespace offsite {
namespace fs = std::filesystem;

namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "cannot be opened");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Semantic surface types (CityJSON 2.0 names; older versions use the same) to labels; false
// for a type that says nothing offsite uses (ClosureSurface, interior surfaces, extensions).
// A building's GroundSurface is its floor plate: `unknown`, as the loader labels floors (not
// seen from the air, and not terrain: a BuildingPart's floor may be metres up).
bool LabelOfSemantic(const std::string& type, SurfaceLabel* label) {
  *label = SurfaceLabel::kUnknown;
  if (type == "GroundSurface") return true;
  if (type == "RoofSurface" || type == "OuterFloorSurface")  // both face up, seen from above
    *label = SurfaceLabel::kRoof;
  else if (type == "WallSurface" || type == "Door" || type == "OuterCeilingSurface")
    *label = SurfaceLabel::kWall;
  else if (type == "Window")
    *label = SurfaceLabel::kWindow;
  else if (type == "TrafficArea" || type == "AuxiliaryTrafficArea" ||
           type == "WaterGroundSurface" || type == "WaterSurface")
    *label = SurfaceLabel::kGround;
  else
    return false;
  return true;
}

// Labels that follow from the object type alone (terrain, vegetation, bridges).
SurfaceLabel LabelOfObjectType(const std::string& type) {
  if (type == "TINRelief" || type == "LandUse" || type == "Road" || type == "Railway" ||
      type == "TransportSquare" || type == "WaterBody" || type == "Waterway")
    return SurfaceLabel::kGround;
  if (type == "PlantCover" || type == "SolitaryVegetationObject") return SurfaceLabel::kVegetation;
  if (type.rfind("Bridge", 0) == 0) return SurfaceLabel::kBridge;
  return SurfaceLabel::kUnknown;
}

// An LoD as written ("2.2", 2, 1.3) as a number; NaN if not one.
double LodValue(const Json& j) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    try {
      size_t used = 0;
      const std::string s = j.get<std::string>();
      const double v = std::stod(s, &used);
      if (used == s.size()) return v;
    } catch (const std::exception&) {
    }
  }
  return std::nan("");
}

// "EPSG:7415", "urn:ogc:def:crs:EPSG::7415", "https://www.opengis.net/def/crs/EPSG/0/7415"
// -> the EPSG code (the last number after "EPSG"); 0 if none.
int EpsgCode(const std::string& s) {
  static const std::regex re(".*EPSG(.*[^0-9])?([0-9]+)\\s*", std::regex::icase);
  std::smatch m;
  return std::regex_match(s, m, re) ? std::stoi(m[2].str()) : 0;
}

// The horizontal CRS of an EPSG code: the first component of a compound CRS (7415 = 28992 +
// NAP height), else the code itself. PROJ's database decides; a code PROJ does not know is
// kept with a warning.
std::string HorizontalCrs(const std::string& path, int code) {
  const std::string given = "EPSG:" + std::to_string(code);
  PJ_CONTEXT* ctx = proj_context_create();
  proj_log_level(ctx, PJ_LOG_NONE);
  std::string out = given;
  PJ* crs = proj_create(ctx, given.c_str());
  if (!crs) {
    spdlog::warn("{}: PROJ does not know the reference system {}; used as the scene's CRS as is",
                 path, given);
  } else {
    if (proj_get_type(crs) == PJ_TYPE_COMPOUND_CRS) {
      PJ* h = proj_crs_get_sub_crs(ctx, crs, 0);
      const char* auth = h ? proj_get_id_auth_name(h, 0) : nullptr;
      const char* c = h ? proj_get_id_code(h, 0) : nullptr;
      if (auth && c) {
        out = std::string(auth) + ":" + c;
        spdlog::info(
            "{}: reference system {} is compound ({}); the scene's CRS is its horizontal "
            "part {} (heights as in the file)",
            path, given, proj_get_name(crs), out);
      }
      if (h) proj_destroy(h);
    }
    proj_destroy(crs);
  }
  proj_context_destroy(ctx);
  return out;
}

struct Reader {
  const std::string& path;
  const std::vector<Eigen::Vector3d>& file_vertices;
  CityJsonMesh* out;
  std::vector<int> mesh_index;  // file vertex -> mesh vertex, -1 if not used yet
  std::vector<bool> labelled;   // per triangle: by semantics or by object type

  int Vertex(const Json& idx, const std::string& id) {
    if (!idx.is_number_integer())
      ThrowFileError(path, fmt::format("CityObject '{}': a vertex index is not an integer ({})", id,
                                       idx.dump()));
    const int64_t i = idx.get<int64_t>();
    if (i < 0 || i >= static_cast<int64_t>(file_vertices.size()))
      ThrowFileError(path, fmt::format("CityObject '{}': vertex index {} out of range (the file "
                                       "has {} vertices)",
                                       id, i, file_vertices.size()));
    int& m = mesh_index[static_cast<size_t>(i)];
    if (m < 0) {
      m = static_cast<int>(out->positions.size());
      out->positions.push_back(file_vertices[static_cast<size_t>(i)]);
    }
    return m;
  }

  // One surface: [outer ring, hole rings...], each ring a list of vertex indices.
  void Surface(const Json& surface, const std::string& id, SurfaceLabel label, bool semantic,
               int32_t object) {
    if (!surface.is_array() || surface.empty())
      ThrowFileError(path, fmt::format("CityObject '{}': a surface is not a list of rings", id));
    std::vector<std::vector<int>> rings;
    for (const Json& ring : surface) {
      if (!ring.is_array())
        ThrowFileError(path,
                       fmt::format("CityObject '{}': a ring is not a list of vertex indices", id));
      std::vector<int> r;
      for (const Json& idx : ring) {
        const int v = Vertex(idx, id);
        if (r.empty() || r.back() != v) r.push_back(v);
      }
      while (r.size() > 1 && r.front() == r.back()) r.pop_back();
      rings.push_back(std::move(r));
    }
    const std::vector<int>& outer = rings[0];
    if (outer.size() < 3) {
      ++out->skipped_degenerate;
      return;
    }
    // Newell normal and a basis of the best-fit plane, about the first point.
    const Eigen::Vector3d o = out->positions[outer[0]];
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < outer.size(); ++k) {
      const Eigen::Vector3d a = out->positions[outer[k]] - o;
      const Eigen::Vector3d b = out->positions[outer[(k + 1) % outer.size()]] - o;
      n += a.cross(b);
    }
    if (n.norm() < 1e-12) {
      ++out->skipped_degenerate;
      return;
    }
    n.normalize();
    const Eigen::Vector3d u = n.unitOrthogonal();
    const Eigen::Vector3d w = n.cross(u);
    auto project = [&](int v) {
      const Eigen::Vector3d d = out->positions[v] - o;
      return Vec2(d.dot(u), d.dot(w));
    };
    Polygon poly;
    std::map<std::pair<double, double>, int> vertex_of_point;
    for (size_t r = 0; r < rings.size(); ++r) {
      if (r > 0 && rings[r].size() < 3) continue;
      Ring ring2;
      for (int v : rings[r]) {
        const Vec2 p = project(v);
        ring2.push_back(p);
        vertex_of_point.emplace(std::make_pair(p.x(), p.y()), v);
      }
      if (r == 0)
        poly.outer = std::move(ring2);
      else
        poly.holes.push_back(std::move(ring2));
    }
    std::vector<Vec2> pts;
    std::vector<Eigen::Vector3i> tris;
    if (rings.size() == 1 && outer.size() == 3) {
      pts = poly.outer;
      tris.emplace_back(0, 1, 2);
    } else {
      Triangulate(poly, &pts, &tris);
    }
    if (tris.empty()) {
      ++out->skipped_degenerate;
      return;
    }
    ++out->num_surfaces;
    for (const auto& t : tris) {
      Eigen::Vector3i tri;
      for (int k = 0; k < 3; ++k) tri[k] = vertex_of_point.at({pts[t[k]].x(), pts[t[k]].y()});
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
      // Keep the ring's orientation (outward for CityJSON): Triangulate may have flipped it.
      const Eigen::Vector3d tn = (out->positions[tri[1]] - out->positions[tri[0]])
                                     .cross(out->positions[tri[2]] - out->positions[tri[0]]);
      if (tn.dot(n) < 0) std::swap(tri[1], tri[2]);
      out->mesh.triangles.push_back(tri);
      out->mesh.triangle_labels.push_back(label);
      labelled.push_back(semantic || label != SurfaceLabel::kUnknown);
      out->objects.triangle_object.push_back(object);
      if (semantic) ++out->semantic_triangles;
    }
  }

  // The label of a surface from semantics.values at this position (null or absent: none).
  SurfaceLabel SemanticLabel(const Json& semantics, const Json* value, bool* semantic) const {
    *semantic = false;
    if (!value || !value->is_number_integer()) return SurfaceLabel::kUnknown;
    const Json& surfaces = semantics.at("surfaces");
    const int64_t i = value->get<int64_t>();
    if (i < 0 || i >= static_cast<int64_t>(surfaces.size())) return SurfaceLabel::kUnknown;
    SurfaceLabel l = SurfaceLabel::kUnknown;
    *semantic = LabelOfSemantic(surfaces[static_cast<size_t>(i)].value("type", ""), &l);
    return l;
  }

  // A list of surfaces (a shell, a MultiSurface) with its semantics values (or null).
  void Surfaces(const Json& surfaces, const Json* values, const Json& semantics,
                const std::string& id, SurfaceLabel type_label, int32_t object) {
    if (!surfaces.is_array())
      ThrowFileError(path, fmt::format("CityObject '{}': boundaries are not nested lists", id));
    for (size_t s = 0; s < surfaces.size(); ++s) {
      const Json* v = values && values->is_array() && s < values->size() ? &(*values)[s] : nullptr;
      bool semantic = false;
      SurfaceLabel l = SemanticLabel(semantics, v, &semantic);
      if (!semantic) l = type_label;
      Surface(surfaces[s], id, l, semantic, object);
    }
  }

  void Geometry(const Json& g, const std::string& id, SurfaceLabel type_label, int32_t object) {
    const std::string type = g.value("type", "");
    const Json& b = g.contains("boundaries") ? g.at("boundaries") : Json::array();
    const Json semantics = g.contains("semantics") && g.at("semantics").is_object() &&
                                   g.at("semantics").contains("surfaces")
                               ? g.at("semantics")
                               : Json();
    const Json* values =
        semantics.is_object() && semantics.contains("values") ? &semantics.at("values") : nullptr;
    auto child = [](const Json* v, size_t i) -> const Json* {
      return v && v->is_array() && i < v->size() ? &(*v)[i] : nullptr;
    };
    if (type == "MultiSurface" || type == "CompositeSurface") {
      Surfaces(b, values, semantics, id, type_label, object);
    } else if (type == "Solid") {
      for (size_t sh = 0; sh < b.size(); ++sh)
        Surfaces(b[sh], child(values, sh), semantics, id, type_label, object);
    } else if (type == "MultiSolid" || type == "CompositeSolid") {
      for (size_t so = 0; so < b.size(); ++so)
        for (size_t sh = 0; sh < b[so].size(); ++sh)
          Surfaces(b[so][sh], child(child(values, so), sh), semantics, id, type_label, object);
    } else if (type == "MultiPoint" || type == "MultiLineString") {
      ++out->skipped_non_surface;
      return;
    } else if (type == "GeometryInstance") {
      ++out->skipped_instances;
      return;
    } else {
      ThrowFileError(path, fmt::format("CityObject '{}': unknown geometry type '{}'", id, type));
    }
    ++out->num_geometries_used;
  }
};

}  // namespace

bool IsCityJsonFile(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (name.size() < 5) return false;
  std::string ext = name.substr(name.size() - 5);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".json") return false;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  // A member "type": "CityJSON" (a scene.json has none); the reader checks that it is the
  // top-level one on the parsed document.
  const std::string text = ReadText(path);
  for (size_t at = text.find("\"CityJSON\""); at != std::string::npos;
       at = text.find("\"CityJSON\"", at + 1)) {
    size_t k = at;
    while (k > 0 && std::isspace(static_cast<unsigned char>(text[k - 1]))) --k;
    if (k == 0 || text[k - 1] != ':') continue;
    --k;
    while (k > 0 && std::isspace(static_cast<unsigned char>(text[k - 1]))) --k;
    if (k >= 6 && text.compare(k - 6, 6, "\"type\"") == 0) return true;
  }
  return false;
}

CityJsonMesh ReadCityJson(const std::string& path, const std::string& lod) {
  Json j;
  try {
    j = Json::parse(ReadText(path));
  } catch (const Json::exception& e) {
    ThrowFileError(path, std::string("is not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("type", "") != "CityJSON")
    ThrowFileError(path, "is not a CityJSON file (no top-level \"type\": \"CityJSON\")");
  CityJsonMesh out;
  out.version =
      j.contains("version") && j["version"].is_string() ? j["version"].get<std::string>() : "";
  const double version = LodValue(Json(out.version));
  if (!(version >= 0.8 && version < 2.1))
    ThrowFileError(path,
                   fmt::format("CityJSON version '{}' is not read (0.8 to 2.0 are)", out.version));
  double requested = std::nan("");
  if (!lod.empty()) {
    requested = LodValue(Json(lod));
    if (std::isnan(requested))
      ThrowFileError(path, fmt::format("mesh.lod '{}' is not a number", lod));
  }

  // Vertices, with the transform (1.0+: always; 0.8/0.9: optional) applied in double.
  if (!j.contains("vertices") || !j["vertices"].is_array() || j["vertices"].empty())
    ThrowFileError(path, "has no vertices");
  Eigen::Vector3d scale = Eigen::Vector3d::Ones(), translate = Eigen::Vector3d::Zero();
  if (j.contains("transform")) {
    const Json& t = j["transform"];
    try {
      for (int k = 0; k < 3; ++k) {
        scale[k] = t.at("scale").at(k).get<double>();
        translate[k] = t.at("translate").at(k).get<double>();
      }
    } catch (const Json::exception&) {
      ThrowFileError(path, "transform needs \"scale\" and \"translate\", three numbers each");
    }
  }
  std::vector<Eigen::Vector3d> file_vertices;
  file_vertices.reserve(j["vertices"].size());
  for (const Json& v : j["vertices"]) {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
      ThrowFileError(path, fmt::format("vertex {} is not three numbers", file_vertices.size()));
    file_vertices.emplace_back(scale.x() * v[0].get<double>() + translate.x(),
                               scale.y() * v[1].get<double>() + translate.y(),
                               scale.z() * v[2].get<double>() + translate.z());
  }

  // Reference system.
  if (j.contains("metadata") && j["metadata"].is_object()) {
    const Json& m = j["metadata"];
    for (const char* key : {"referenceSystem", "crs"}) {
      if (!m.contains(key)) continue;
      const Json& rs = m[key];
      if (rs.is_string()) out.reference_system = rs.get<std::string>();
      if (rs.is_object() && rs.contains("epsg")) out.reference_system = "EPSG:" + rs["epsg"].dump();
      break;
    }
  }
  if (!out.reference_system.empty()) {
    const int code = EpsgCode(out.reference_system);
    if (code > 0)
      out.crs = HorizontalCrs(path, code);
    else
      spdlog::warn("{}: reference system '{}' is not an EPSG code; the scene has no CRS from it",
                   path, out.reference_system);
  }

  // CityObjects: roots (no parents) are the objects; children fold into their root.
  if (!j.contains("CityObjects") || !j["CityObjects"].is_object())
    ThrowFileError(path, "has no \"CityObjects\"");
  const Json& cos = j["CityObjects"];
  out.num_city_objects = static_cast<int>(cos.size());
  auto parent_of = [&](const Json& o) -> std::string {
    if (o.contains("parents") && o["parents"].is_array() && !o["parents"].empty() &&
        o["parents"][0].is_string())
      return o["parents"][0].get<std::string>();
    if (o.contains("parent") && o["parent"].is_string()) return o["parent"].get<std::string>();
    return "";
  };
  auto root_of = [&](const std::string& id) {
    std::string r = id;
    for (int guard = 0; guard < 64; ++guard) {
      const std::string p = parent_of(cos.at(r));
      if (p.empty() || !cos.contains(p)) return r;
      r = p;
    }
    ThrowFileError(path, fmt::format("CityObject '{}': its parents form a cycle", id));
  };
  std::map<std::string, int32_t> object_of_root;
  MeshObjects& objects = out.objects;
  Reader reader{path, file_vertices, &out, std::vector<int>(file_vertices.size(), -1), {}};
  for (auto it = cos.begin(); it != cos.end(); ++it) {
    const std::string& id = it.key();
    const Json& o = it.value();
    if (!o.is_object()) ThrowFileError(path, fmt::format("CityObject '{}' is not an object", id));
    const std::string type = o.value("type", "");
    const std::string root = root_of(id);
    const std::string root_type = cos.at(root).value("type", "");
    if (root == id) {
      ++out.num_top_level;
      if (type == "Building") ++out.num_buildings;
    }
    if (!o.contains("geometry") || !o["geometry"].is_array() || o["geometry"].empty()) continue;
    const Json& geoms = o["geometry"];
    // The LoD kept for this object.
    double keep = requested;
    if (lod.empty()) {
      keep = -1;
      for (const Json& g : geoms)
        if (g.contains("lod")) keep = std::max(keep, LodValue(g["lod"]));
    }
    int32_t object = -1;
    if (root_type.rfind("Building", 0) == 0) {
      auto [pos, added] = object_of_root.emplace(root, static_cast<int32_t>(objects.names.size()));
      if (added) objects.names.push_back(root);
      object = pos->second;
    }
    const SurfaceLabel type_label = LabelOfObjectType(type);
    bool any = false;
    for (const Json& g : geoms) {
      const bool has_lod = g.contains("lod");
      if (has_lod && std::abs(LodValue(g["lod"]) - keep) > 1e-9) {
        ++out.skipped_other_lod;
        continue;
      }
      any = true;
      reader.Geometry(g, id, type_label, object);
    }
    if (!any) ++out.objects_without_lod;
  }
  if (out.mesh.triangles.empty())
    ThrowFileError(path, lod.empty() ? std::string("has no surfaces to triangulate")
                                     : fmt::format("has no surfaces at LoD {}", lod));

  out.mesh.vertices.reserve(out.positions.size());
  for (const auto& p : out.positions) out.mesh.vertices.push_back(p.cast<float>());
  // Labels: semantic ones and those of the object type; the rest from their normals (walls,
  // roofs; no ground: a GroundSurface says so), computed about the bounds' corner so that
  // float precision holds. No label at all: left to the scene loader's inference.
  const std::vector<bool>& labelled = reader.labelled;
  const bool any_label = std::find(labelled.begin(), labelled.end(), true) != labelled.end();
  if (!any_label) {
    out.mesh.triangle_labels.clear();
  } else {
    Eigen::Vector3d lo = out.positions[0];
    for (const auto& p : out.positions) lo = lo.cwiseMin(p);
    TriangleMesh local;
    local.triangles = out.mesh.triangles;
    for (const auto& p : out.positions) local.vertices.push_back((p - lo).cast<float>());
    InferSurfaceLabels(&local, -1e9);
    for (size_t t = 0; t < out.mesh.triangles.size(); ++t)
      if (!labelled[t]) out.mesh.triangle_labels[t] = local.triangle_labels[t];
  }
  if (objects.names.size() < 2) objects = MeshObjects{};

  if (out.skipped_instances > 0)
    spdlog::warn("{}: skipped {} GeometryInstance geometries (templates are not read)", path,
                 out.skipped_instances);
  if (out.skipped_non_surface > 0)
    spdlog::warn("{}: skipped {} point/line geometries", path, out.skipped_non_surface);
  if (out.skipped_degenerate > 0)
    spdlog::warn("{}: skipped {} degenerate surfaces (no area or no triangulation)", path,
                 out.skipped_degenerate);
  if (out.objects_without_lod > 0)
    spdlog::warn("{}: {} CityObjects have no geometry at LoD {}", path, out.objects_without_lod,
                 lod);
  spdlog::info(
      "{}: CityJSON {}, {} CityObjects ({} top-level, {} Buildings), {} geometries, {} "
      "surfaces, {} triangles ({} with semantic labels), {} geometries of other LoDs "
      "skipped, CRS {}",
      path, out.version, out.num_city_objects, out.num_top_level, out.num_buildings,
      out.num_geometries_used, out.num_surfaces, out.mesh.triangles.size(), out.semantic_triangles,
      out.skipped_other_lod, out.crs.empty() ? "none" : out.crs);
  return out;
}

}  // namespace offsite
