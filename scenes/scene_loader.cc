// Loading a scene's geometry into the local frame.
//
// Frames: file coordinates p_file -> input frame (the scene's CRS)
//   p_crs = unit_scale * Up(p_file) + offset,  Up = identity for z-up files, and
//   (x, y, z) -> (x, -z, y) for y-up files (a +90 deg rotation about x),
// computed in double. Local frame: p_local = p_crs - origin, stored as float.
// Recentring: when any input-frame bound exceeds kRecentreAbove_m, origin = (x and y of
// the bounds' centre rounded to whole metres, lowest z of the mesh), so that float vertices
// keep sub-millimetre precision (|p_local| stays within the scene's extent) and the lowest
// point (the ground of a city mesh) is at local z = 0. Otherwise origin = 0 and local =
// input frame.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "scenes/cityjson_io.h"
#include "scenes/mesh_analysis.h"
#include "scenes/mesh_file_io.h"
#include "scenes/procedural_scenes.h"
#include "scenes/scene_loader.h"

namespace offsite {

namespace {
constexpr double kRecentreAbove_m = 1e4;
// A city scene wider than this, or with a mesh taller than kImplausibleHeight_m, is most
// likely in other units than metres (a glTF in millimetres, say): a warning names unit_scale.
constexpr double kImplausibleWidth_m = 100e3;
constexpr double kImplausibleHeight_m = 3e3;
}  // namespace

namespace {
// Buildings of a file without building ids: its own objects where it has them and they are
// compact (AssignBuildingsByObjects), else the connected components of the non-ground faces.
int BuildingsFromObjectsOrComponents(TriangleMesh* mesh, const MeshObjects& objects,
                                     const std::string& context) {
  if (!objects.names.empty()) {
    double widest_m = 0;
    const int n = AssignBuildingsByObjects(mesh, objects.triangle_object, &widest_m);
    if (n > 0) {
      spdlog::info("{}: {} buildings from the file's {} objects (nodes or groups)", context, n,
                   objects.names.size());
      return n;
    }
    spdlog::info("{}: the file's {} objects are not buildings (one is {:.0f} m wide): buildings "
                 "are the connected components of the faces", context, objects.names.size(),
                 widest_m);
  }
  return AssignBuildingsByComponents(mesh);
}
}  // namespace

Scene LoadScene(const SceneConfig& config) {
  const std::string context = !config.path.empty() ? config.path
                              : !config.mesh_path.empty() ? config.mesh_path
                                                          : config.name;
  Scene scene;
  scene.config = config;
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> file_positions;
  int generator_buildings = -1;
  MeshObjects objects;
  if (!config.generator.empty()) {
    ProceduralScene g =
        GenerateProceduralScene(config.generator, config.seed, config.generator_params, context);
    mesh = std::move(g.mesh);
    generator_buildings = g.num_buildings;
    file_positions.resize(mesh.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      file_positions[i] = mesh.vertices[i].cast<double>();
    mesh.Validate(context + ": generated mesh");
  } else {
    OFFSITE_REQUIRE(!config.mesh_path.empty(), "{}: the scene has neither a mesh nor a generator",
                    context);
    if (IsCityJsonFile(config.mesh_path)) {
      // CityJSON: metres in the file's CRS, which is the scene's unless scene.json gives one.
      CityJsonMesh city = ReadCityJson(config.mesh_path, config.lod);
      mesh = std::move(city.mesh);
      file_positions = std::move(city.positions);
      objects = std::move(city.objects);
      if (scene.config.crs.empty()) scene.config.crs = city.crs;
      mesh.Validate(config.mesh_path);
    } else {
      OFFSITE_REQUIRE(config.lod.empty(), "{}: mesh.lod applies to CityJSON meshes only, and {} is "
                      "not one", context, config.mesh_path);
      mesh = ReadMeshFileWithPositions(config.mesh_path, &file_positions, &objects);
    }
  }

  // File -> input frame, in double.
  Eigen::AlignedBox3d bounds;
  for (auto& p : file_positions) {
    Eigen::Vector3d q = p;
    if (config.up_axis == "y") q = Eigen::Vector3d(p.x(), -p.z(), p.y());
    p = config.unit_scale * q + config.offset;
    if (!p.allFinite())
      ThrowFileError(context, "a vertex is not finite after unit scale and offset");
    bounds.extend(p);
  }
  const Eigen::Vector3d size = bounds.sizes();
  if (!bounds.isEmpty() &&
      (std::max(size.x(), size.y()) > kImplausibleWidth_m || size.z() > kImplausibleHeight_m))
    spdlog::warn(
        "{}: the scene spans {:.0f} m x {:.0f} m and {:.0f} m in height after unit_scale {}: "
        "implausible for a city; is the mesh in millimetres or centimetres? Set \"unit_scale\" "
        "in scene.json (0.001 for mm, 0.01 for cm)",
        context, size.x(), size.y(), size.z(), config.unit_scale);
  const double extent = std::max(bounds.min().cwiseAbs().maxCoeff(), bounds.max().cwiseAbs().maxCoeff());
  if (extent > kRecentreAbove_m) {
    const Eigen::Vector3d c = bounds.center();
    scene.origin = Eigen::Vector3d(std::round(c.x()), std::round(c.y()), bounds.min().z());
  }
  for (size_t i = 0; i < file_positions.size(); ++i)
    mesh.vertices[i] = (file_positions[i] - scene.origin).cast<float>();
  if (!mesh.vertex_normals.empty()) {
    if (config.up_axis == "y")
      for (auto& n : mesh.vertex_normals) n = Eigen::Vector3f(n.x(), -n.z(), n.y());
  }
  mesh.Validate(context);

  // Labels and buildings.
  if (mesh.triangle_labels.size() != mesh.triangles.size() ||
      std::all_of(mesh.triangle_labels.begin(), mesh.triangle_labels.end(),
                  [](SurfaceLabel l) { return l == SurfaceLabel::kUnknown; })) {
    InferSurfaceLabels(&mesh, config.ground_z_m);
    // A terrain sheet (TIN) is ground wherever its height: at least a quarter of the scene
    // wide (and 30 m), with no walls.
    const Eigen::Vector3d size = mesh.Bounds().sizes();
    LabelTerrainComponents(&mesh, std::max(30.0, 0.25 * std::max(size.x(), size.y())));
  }
  if (generator_buildings >= 0) {
    scene.num_buildings = generator_buildings;
  } else {
    std::set<int32_t> ids;
    for (int32_t id : mesh.triangle_building_ids)
      if (id >= 0) ids.insert(id);
    scene.num_buildings = static_cast<int>(ids.size());
    if (ids.empty()) scene.num_buildings = BuildingsFromObjectsOrComponents(&mesh, objects, context);
  }

  // Region of interest.
  if (config.roi) {
    scene.roi = *config.roi;
  } else {
    const Eigen::AlignedBox3d local = mesh.Bounds();
    scene.roi.min = Vec2(local.min().x(), local.min().y()) - Vec2::Constant(config.roi_margin_m);
    scene.roi.max = Vec2(local.max().x(), local.max().y()) + Vec2::Constant(config.roi_margin_m);
  }
  OFFSITE_REQUIRE(scene.roi.valid(), "{}: the region of interest is empty ([{}, {}] .. [{}, {}])",
                  context, scene.roi.min.x(), scene.roi.min.y(), scene.roi.max.x(),
                  scene.roi.max.y());
  scene.mesh = std::move(mesh);
  return scene;
}

Scene LoadScene(const std::string& name_or_path) { return LoadScene(ResolveScene(name_or_path)); }

std::string SceneSource(const SceneConfig& c) {
  return !c.path.empty() ? c.path : !c.mesh_path.empty() ? c.mesh_path : "generator:" + c.generator;
}

std::vector<std::string> GeneratorNames() { return ProceduralGeneratorNames(); }

}  // namespace offsite
