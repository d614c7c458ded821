// `offsite scene info|export|dsm|list`: what a scene contains, its ground-truth mesh as a
// file, a digital surface model rasterised from the mesh, and the benchmark scenes available.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "app/cli.h"
#include "app/command.h"
#include "core/json_io.h"
#include "core/random.h"
#include "heights/dsm_heights.h"
#include "proxy/height_map.h"
#include "scenes/mesh_analysis.h"
#include "scenes/scene_loader.h"

namespace offsite {
namespace {

namespace fs = std::filesystem;

Json Vec3Json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json SceneInfoJson(const Scene& scene) {
  const TriangleMesh& m = scene.mesh;
  const Eigen::AlignedBox3d local = m.Bounds();
  Json j = Provenance(1);
  j["name"] = scene.config.name;
  if (!scene.config.generator.empty())
    j["source"] = {{"generator", scene.config.generator}, {"seed", scene.config.seed}};
  else
    j["source"] = {{"mesh", scene.config.mesh_path},
                   {"unit_scale", scene.config.unit_scale},
                   {"up_axis", scene.config.up_axis},
                   {"offset", Vec3Json(scene.config.offset)}};
  if (!scene.config.lod.empty()) j["source"]["lod"] = scene.config.lod;
  j["crs"] = scene.config.crs;
  j["triangles"] = m.num_triangles();
  j["vertices"] = m.num_vertices();
  j["materials"] = m.materials.size();
  j["has_vertex_colors"] = !m.vertex_colors.empty();
  j["has_uvs"] = !m.vertex_uvs.empty();
  j["bounds_local_m"] = {{"min", Vec3Json(local.min())}, {"max", Vec3Json(local.max())}};
  j["bounds_input_frame"] = {{"min", Vec3Json(scene.ToInputFrame(local.min()))},
                             {"max", Vec3Json(scene.ToInputFrame(local.max()))}};
  j["origin"] = Vec3Json(scene.origin);
  j["roi"] = {{"min", {scene.roi.min.x(), scene.roi.min.y()}},
              {"max", {scene.roi.max.x(), scene.roi.max.y()}},
              {"size_m", {scene.roi.max.x() - scene.roi.min.x(), scene.roi.max.y() - scene.roi.min.y()}},
              {"area_m2", scene.roi.Area()}};
  j["ground_z_m"] = scene.config.ground_z_m;
  j["buildings"] = scene.num_buildings;
  const MeshStats stats = ComputeMeshStats(m);
  if (!stats.buildings.empty()) {
    // Height of each building: its top above its own lowest point (where it meets the
    // ground, which need not be flat); and its top above the scene's ground_z_m.
    std::vector<double> heights, tops;
    for (const auto& b : stats.buildings) {
      heights.push_back(b.top_z_m - b.base_z_m);
      tops.push_back(b.top_z_m - scene.config.ground_z_m);
    }
    auto range = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return Json{{"min", v.front()}, {"median", v[v.size() / 2]}, {"max", v.back()}};
    };
    j["building_height_m"] = range(heights);
    j["building_top_above_ground_z_m"] = range(tops);
  }
  {
    // Where the ground surface lies (a terrain need not be flat): triangle centroid heights.
    std::vector<double> gz;
    for (size_t t = 0; t < m.num_triangles(); ++t)
      if (!m.triangle_labels.empty() && m.triangle_labels[t] == SurfaceLabel::kGround)
        gz.push_back((m.vertices[m.triangles[t][0]].z() + m.vertices[m.triangles[t][1]].z() +
                      m.vertices[m.triangles[t][2]].z()) / 3.0);
    if (!gz.empty()) {
      std::sort(gz.begin(), gz.end());
      j["ground_surface_z_m"] = {{"min", gz.front()}, {"median", gz[gz.size() / 2]}, {"max", gz.back()}};
    }
  }
  Json area = Json::object(), tris = Json::object();
  for (const auto& [label, a] : stats.area_by_label_m2) area[label] = a;
  for (const auto& [label, n] : stats.triangles_by_label) tris[label] = n;
  j["surface_area_m2"] = area;
  j["surface_area_total_m2"] = stats.total_area_m2;
  j["triangles_by_label"] = tris;
  j["camera"] = scene.config.camera.ToJson();
  j["nofly"] = scene.config.nofly.ToJson();
  return j;
}

int RunInfo(const std::string& arg) {
  const Scene scene = LoadScene(arg);
  std::cout << SceneInfoJson(scene).dump(2) << std::endl;
  return 0;
}

int RunExport(const std::string& arg, const std::string& out) {
  const Scene scene = LoadScene(arg);
  WriteMeshFile(out, scene.mesh);
  // Alongside: the resolved scene configuration, the origin (local -> input frame) and the
  // revision, so the file can be placed back in the input frame.
  const fs::path p(out);
  const std::string sidecar = (p.parent_path() / (p.stem().string() + ".scene.json")).string();
  Json j = SceneConfigToJson(scene.config);
  j["origin"] = Vec3Json(scene.origin);
  j["mesh_file"] = p.filename().string();
  j["frame"] = "local: p_input = origin + p_local (metres)";
  j["triangles"] = scene.mesh.num_triangles();
  j["buildings"] = scene.num_buildings;
  j.erase("format_version");
  Json out_json = Provenance(1);
  out_json.update(j);
  WriteJsonFile(sidecar, out_json);
  spdlog::info("wrote {} ({} triangles) and {}", out, scene.mesh.num_triangles(), sidecar);
  return 0;
}

// The scene's DSM as a GeoTIFF in its input CRS: the highest surface per cell (one vertical
// ray per cell centre through the mesh, vegetation included as a LiDAR or photogrammetric
// DSM sees it) over the scene's region of interest, heights in the input frame, plus
// Gaussian noise of `noise_m` metres per cell (a stand-in for LiDAR noise; seeded).
// Cells no ray hit are nodata.
int RunDsm(const std::string& arg, const std::string& out, double cell_m, double noise_m,
           uint64_t seed) {
  const Scene scene = LoadScene(arg);
  HeightMapOptions hm_options;
  hm_options.cell_m = cell_m;
  hm_options.skip_vegetation = false;
  const HeightMap hm = RasteriseHeightMap(scene.mesh, scene.roi, hm_options);
  ImageF32 z = hm.z_m;
  Random rng(seed);
  for (float& v : z.data) {
    if (std::isnan(v)) continue;
    v = static_cast<float>(v + scene.origin.z() + (noise_m > 0 ? rng.Normal(0, noise_m) : 0.0));
  }
  const Vec2 upper_left(scene.origin.x() + hm.origin.x(),
                        scene.origin.y() + hm.origin.y() + hm.height() * hm.cell_m);
  const Georef georef = Georef::NorthUp(upper_left, hm.cell_m, hm.cell_m, scene.config.crs);
  WriteDsmGeoTiff(out, z, georef);
  Json j{{"out", out},
         {"scene", scene.config.name},
         {"crs", scene.config.crs},
         {"width_cells", hm.width()},
         {"height_cells", hm.height()},
         {"cell_m", hm.cell_m},
         {"noise_m", noise_m},
         {"seed", seed},
         {"nodata_cells", hm.empty_cells}};
  std::cout << j.dump(2) << std::endl;
  return 0;
}

int RunList() {
  for (const auto& file : ListSceneFiles()) {
    const SceneConfig c = ReadSceneConfig(file);
    std::string source = !c.generator.empty()
                             ? fmt::format("generator {} seed {}", c.generator, c.seed)
                             : fmt::format("mesh {}", fs::path(c.mesh_path).filename().string());
    std::string roi = c.roi ? fmt::format("roi {:.0f} x {:.0f} m", c.roi->max.x() - c.roi->min.x(),
                                          c.roi->max.y() - c.roi->min.y())
                            : std::string("roi = mesh bounds");
    std::cout << fmt::format("{:<10} {:<28} {:<20} nofly {:g} m  {}", c.name, source, roi,
                             c.nofly.radius_m, file)
              << "\n";
  }
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"Scenes: info, export, dsm, list"};
  app.require_subcommand(1);
  std::string scene_arg, out;
  auto* info = app.add_subcommand("info", "print a scene's figures as JSON");
  info->add_option("scene", scene_arg, "scene name, scene.json, its folder, or a mesh file")->required();
  auto* exp = app.add_subcommand("export", "write the ground-truth mesh (.ply, .obj, .glb, .stl)");
  exp->add_option("scene", scene_arg, "scene name, scene.json, its folder, or a mesh file")->required();
  AddOutOption(*exp, &out, "output mesh file; the extension picks the format");
  auto* dsm = app.add_subcommand(
      "dsm",
      "rasterise a digital surface model of the ground-truth mesh (highest surface per cell, "
      "float32 GeoTIFF in the scene's CRS, nodata where nothing is hit), with optional "
      "Gaussian noise: the DSM `offsite heights --dsm` reads");
  dsm->add_option("scene", scene_arg, "scene name, scene.json, its folder, or a mesh file")->required();
  AddOutOption(*dsm, &out, "output GeoTIFF");
  double cell_m = 0.5, noise_m = 0;
  uint64_t seed = 1;
  dsm->add_option("--cell-m", cell_m, "cell edge, metres, (0, 100] (default 0.5)")
      ->check(FiniteIn(0, 100, true));
  dsm->add_option("--noise-m", noise_m,
                  "standard deviation of Gaussian noise added per cell, metres, [0, 100] "
                  "(default 0)")
      ->check(FiniteIn(0, 100));
  dsm->add_option("--seed", seed, "seed of the noise (default 1)");
  app.add_subcommand("list", "list the scenes found by name");
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  if (*info) return RunInfo(scene_arg);
  if (*exp) return RunExport(scene_arg, out);
  if (*dsm) return RunDsm(scene_arg, out, cell_m, noise_m, seed);
  return RunList();
}

}  // namespace

OFFSITE_REGISTER_COMMAND(scene, "scene", "scene info / export / list", Run);

}  // namespace offsite
