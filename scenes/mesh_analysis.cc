#include "scenes/mesh_analysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace offsite {

void InferSurfaceLabels(TriangleMesh* mesh, double ground_z_m, double ground_tol_m) {
  mesh->triangle_labels.assign(mesh->triangles.size(), SurfaceLabel::kUnknown);
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    const Eigen::Vector3d n = mesh->TriangleNormal(t);
    const auto& f = mesh->triangles[t];
    double zmax = -1e300;
    for (int k = 0; k < 3; ++k) zmax = std::max(zmax, static_cast<double>(mesh->vertices[f[k]].z()));
    SurfaceLabel label;
    if (n.z() > 0.95 && zmax <= ground_z_m + ground_tol_m)
      label = SurfaceLabel::kGround;
    else if (std::abs(n.z()) < 0.2)
      label = SurfaceLabel::kWall;
    else if (n.z() > 0)
      label = SurfaceLabel::kRoof;
    else
      label = SurfaceLabel::kUnknown;  // faces down: building floors, undersides
    mesh->triangle_labels[t] = label;
  }
}

namespace {

struct KeyHash {
  size_t operator()(const std::array<int64_t, 3>& k) const {
    uint64_t h = 1469598103934665603ULL;
    for (int64_t v : k) h = (h ^ static_cast<uint64_t>(v)) * 1099511628211ULL;
    return static_cast<size_t>(h);
  }
};

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

std::vector<int32_t> ConnectedComponents(const TriangleMesh& mesh, const std::vector<bool>& include,
                                         int* num_components, double weld_m) {
  // Weld vertices by quantised position.
  std::unordered_map<std::array<int64_t, 3>, int, KeyHash> weld;
  weld.reserve(mesh.vertices.size());
  std::vector<int> welded(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    const std::array<int64_t, 3> key = {std::llround(v.x() / weld_m), std::llround(v.y() / weld_m),
                                        std::llround(v.z() / weld_m)};
    welded[i] = weld.emplace(key, static_cast<int>(weld.size())).first->second;
  }
  std::vector<int> parent(weld.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!include[t]) continue;
    const auto& f = mesh.triangles[t];
    const int a = Find(parent, welded[f[0]]);
    for (int k = 1; k < 3; ++k) {
      const int b = Find(parent, welded[f[k]]);
      if (a != b) parent[b] = a;
    }
  }
  std::vector<int32_t> out(mesh.triangles.size(), -1);
  std::unordered_map<int, int32_t> ids;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!include[t]) continue;
    const int root = Find(parent, welded[mesh.triangles[t][0]]);
    out[t] = ids.emplace(root, static_cast<int32_t>(ids.size())).first->second;
  }
  *num_components = static_cast<int>(ids.size());
  return out;
}

size_t LabelTerrainComponents(TriangleMesh* mesh, double min_extent_m) {
  const std::vector<bool> all(mesh->triangles.size(), true);
  int n = 0;
  const std::vector<int32_t> comp = ConnectedComponents(*mesh, all, &n);
  struct Acc {
    double area = 0, wall = 0, down = 0;
    Eigen::AlignedBox2d box;
  };
  std::vector<Acc> acc(n);
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    Acc& a = acc[comp[t]];
    const double area = mesh->TriangleArea(t);
    const double nz = mesh->TriangleNormal(t).z();
    a.area += area;
    if (std::abs(nz) < 0.2) a.wall += area;
    if (nz < -0.2) a.down += area;
    for (int k = 0; k < 3; ++k) a.box.extend(mesh->vertices[mesh->triangles[t][k]].head<2>().cast<double>());
  }
  std::vector<bool> terrain(n, false);
  for (int c = 0; c < n; ++c) {
    const Acc& a = acc[c];
    terrain[c] = a.area > 0 && a.wall < 0.02 * a.area && a.down < 0.02 * a.area &&
                 a.box.sizes().maxCoeff() >= min_extent_m;
  }
  if (mesh->triangle_labels.size() != mesh->triangles.size())
    mesh->triangle_labels.assign(mesh->triangles.size(), SurfaceLabel::kUnknown);
  size_t relabelled = 0;
  for (size_t t = 0; t < mesh->triangles.size(); ++t)
    if (terrain[comp[t]] && mesh->triangle_labels[t] != SurfaceLabel::kGround) {
      mesh->triangle_labels[t] = SurfaceLabel::kGround;
      ++relabelled;
    }
  return relabelled;
}

int AssignBuildingsByComponents(TriangleMesh* mesh) {
  std::vector<bool> include(mesh->triangles.size(), true);
  if (mesh->triangle_labels.size() == mesh->triangles.size())
    for (size_t t = 0; t < include.size(); ++t)
      include[t] = mesh->triangle_labels[t] != SurfaceLabel::kGround &&
                   mesh->triangle_labels[t] != SurfaceLabel::kBridge &&
                   mesh->triangle_labels[t] != SurfaceLabel::kVegetation;
  int n = 0;
  mesh->triangle_building_ids = ConnectedComponents(*mesh, include, &n);
  return n;
}

int AssignBuildingsByObjects(TriangleMesh* mesh, const std::vector<int32_t>& triangle_object,
                             double* widest_m) {
  const size_t n = mesh->triangles.size();
  if (triangle_object.size() != n) return -1;
  const bool has_labels = mesh->triangle_labels.size() == n;
  auto is_building = [&](size_t t) {
    if (triangle_object[t] < 0) return false;
    if (!has_labels) return true;
    const SurfaceLabel l = mesh->triangle_labels[t];
    return l != SurfaceLabel::kGround && l != SurfaceLabel::kBridge && l != SurfaceLabel::kVegetation;
  };
  // Dense building ids in order of first triangle, and each object's x/y bounds.
  std::map<int32_t, int32_t> building_of_object;
  std::vector<Eigen::AlignedBox2f> bounds;
  std::vector<size_t> triangles_of;
  Eigen::AlignedBox2f scene_bounds;
  for (const auto& v : mesh->vertices) scene_bounds.extend(Eigen::Vector2f(v.x(), v.y()));
  std::vector<int32_t> ids(n, -1);
  for (size_t t = 0; t < n; ++t) {
    if (!is_building(t)) continue;
    auto it = building_of_object.emplace(triangle_object[t], static_cast<int32_t>(bounds.size())).first;
    if (it->second == static_cast<int32_t>(bounds.size())) {
      bounds.emplace_back();
      triangles_of.push_back(0);
    }
    ids[t] = it->second;
    ++triangles_of[it->second];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& v = mesh->vertices[mesh->triangles[t][k]];
      bounds[it->second].extend(Eigen::Vector2f(v.x(), v.y()));
    }
  }
  if (bounds.empty()) return -1;
  const double limit_m = std::max(150.0, 0.3 * scene_bounds.diagonal().norm());
  size_t wide = 0, total = 0;
  double widest = 0;
  for (size_t b = 0; b < bounds.size(); ++b) {
    const double d = bounds[b].diagonal().norm();
    widest = std::max(widest, d);
    total += triangles_of[b];
    if (d > limit_m) wide += triangles_of[b];
  }
  if (widest_m) *widest_m = widest;
  if (wide > 0.05 * total) return -1;
  mesh->triangle_building_ids = std::move(ids);
  return static_cast<int>(bounds.size());
}

MeshStats ComputeMeshStats(const TriangleMesh& mesh) {
  MeshStats s;
  const bool has_labels = mesh.triangle_labels.size() == mesh.triangles.size();
  const bool has_ids = mesh.triangle_building_ids.size() == mesh.triangles.size();
  std::map<int, BuildingStats> by_id;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const double a = mesh.TriangleArea(t);
    const std::string name =
        SurfaceLabelName(has_labels ? mesh.triangle_labels[t] : SurfaceLabel::kUnknown);
    s.area_by_label_m2[name] += a;
    s.triangles_by_label[name] += 1;
    s.total_area_m2 += a;
    if (!has_ids || mesh.triangle_building_ids[t] < 0) continue;
    const int id = mesh.triangle_building_ids[t];
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      BuildingStats b;
      b.id = id;
      b.top_z_m = -1e300;
      b.base_z_m = 1e300;
      it = by_id.emplace(id, b).first;
    }
    BuildingStats& b = it->second;
    for (int k = 0; k < 3; ++k) {
      const double z = mesh.vertices[mesh.triangles[t][k]].z();
      b.top_z_m = std::max(b.top_z_m, z);
      b.base_z_m = std::min(b.base_z_m, z);
    }
    b.area_m2 += a;
    b.triangles += 1;
  }
  for (auto& kv : by_id) s.buildings.push_back(kv.second);
  return s;
}

uint64_t MeshHash(const TriangleMesh& mesh) {
  uint64_t h = 1469598103934665603ULL;
  auto feed = [&h](const void* data, size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  };
  auto feed_vec = [&](const auto& v) {
    const uint64_t n = v.size();
    feed(&n, sizeof(n));
    if (!v.empty()) feed(v.data(), v.size() * sizeof(v[0]));
  };
  feed_vec(mesh.vertices);
  feed_vec(mesh.triangles);
  feed_vec(mesh.triangle_labels);
  feed_vec(mesh.triangle_building_ids);
  feed_vec(mesh.vertex_colors);
  return h;
}

}  // namespace offsite
