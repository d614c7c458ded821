#include "core/mesh.h"

#include <cmath>

#include "core/error.h"

namespace offsite {

const char* SurfaceLabelName(SurfaceLabel label) {
  switch (label) {
    case SurfaceLabel::kGround: return "ground";
    case SurfaceLabel::kWall: return "wall";
    case SurfaceLabel::kRoof: return "roof";
    case SurfaceLabel::kRoofDetail: return "roof_detail";
    case SurfaceLabel::kWindow: return "window";
    case SurfaceLabel::kBridge: return "bridge";
    case SurfaceLabel::kVegetation: return "vegetation";
    default: return "unknown";
  }
}

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& v : vertices) box.extend(v.cast<double>());
  return box;
}

double TriangleMesh::TriangleArea(size_t t) const {
  const auto& f = triangles[t];
  Eigen::Vector3d a = vertices[f[0]].cast<double>(), b = vertices[f[1]].cast<double>(),
                  c = vertices[f[2]].cast<double>();
  return 0.5 * (b - a).cross(c - a).norm();
}

Eigen::Vector3d TriangleMesh::TriangleNormal(size_t t) const {
  const auto& f = triangles[t];
  Eigen::Vector3d a = vertices[f[0]].cast<double>(), b = vertices[f[1]].cast<double>(),
                  c = vertices[f[2]].cast<double>();
  Eigen::Vector3d n = (b - a).cross(c - a);
  double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

double TriangleMesh::SurfaceArea() const {
  double area = 0;
  for (size_t t = 0; t < triangles.size(); ++t) area += TriangleArea(t);
  return area;
}

template <typename T>
static void AppendAttr(std::vector<T>* dst, size_t dst_count, const std::vector<T>& src,
                       size_t src_count, const T& fill) {
  if (dst->empty() && src.empty()) return;
  if (dst->empty()) dst->assign(dst_count, fill);
  if (src.empty()) {
    dst->insert(dst->end(), src_count, fill);
  } else {
    dst->insert(dst->end(), src.begin(), src.end());
  }
}

void TriangleMesh::Append(const TriangleMesh& o) {
  const int base = static_cast<int>(vertices.size());
  const size_t nv = vertices.size(), nt = triangles.size();
  AppendAttr(&vertex_normals, nv, o.vertex_normals, o.vertices.size(), Eigen::Vector3f(0, 0, 1));
  AppendAttr(&vertex_colors, nv, o.vertex_colors, o.vertices.size(),
             Eigen::Vector3f(0.7f, 0.7f, 0.7f));
  AppendAttr(&vertex_uvs, nv, o.vertex_uvs, o.vertices.size(), Eigen::Vector2f(0, 0));
  AppendAttr(&triangle_labels, nt, o.triangle_labels, o.triangles.size(), SurfaceLabel::kUnknown);
  AppendAttr(&triangle_building_ids, nt, o.triangle_building_ids, o.triangles.size(), -1);
  const int mat_base = static_cast<int>(materials.size());
  if (!o.triangle_materials.empty() || !triangle_materials.empty()) {
    std::vector<int32_t> shifted = o.triangle_materials;
    for (auto& m : shifted) m += mat_base;
    AppendAttr(&triangle_materials, nt, shifted, o.triangles.size(), -1);
  }
  materials.insert(materials.end(), o.materials.begin(), o.materials.end());
  vertices.insert(vertices.end(), o.vertices.begin(), o.vertices.end());
  for (const auto& f : o.triangles) triangles.push_back(f + Eigen::Vector3i::Constant(base));
}

void TriangleMesh::Validate(const std::string& context) const {
  if (triangles.empty()) throw Error(context + ": mesh has no triangles");
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite())
      throw Error(fmt::format("{}: vertex {} has a NaN or infinite coordinate", context, i));
  }
  const int n = static_cast<int>(vertices.size());
  for (size_t t = 0; t < triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (triangles[t][k] < 0 || triangles[t][k] >= n)
        throw Error(fmt::format("{}: triangle {} refers to vertex {} of {}", context, t,
                                triangles[t][k], n));
    }
  }
  auto check_size = [&](size_t got, size_t want, const char* what) {
    if (got != 0 && got != want)
      throw Error(fmt::format("{}: {} has {} entries for {} elements", context, what, got, want));
  };
  check_size(vertex_normals.size(), vertices.size(), "vertex_normals");
  check_size(vertex_colors.size(), vertices.size(), "vertex_colors");
  check_size(vertex_uvs.size(), vertices.size(), "vertex_uvs");
  check_size(triangle_labels.size(), triangles.size(), "triangle_labels");
  check_size(triangle_building_ids.size(), triangles.size(), "triangle_building_ids");
  check_size(triangle_materials.size(), triangles.size(), "triangle_materials");
}

static void PushLabel(TriangleMesh* mesh, SurfaceLabel label, int32_t building_id) {
  // Keep per-triangle arrays aligned with triangles once they are in use.
  if (mesh->triangle_labels.size() + 1 < mesh->triangles.size())
    mesh->triangle_labels.resize(mesh->triangles.size() - 1, SurfaceLabel::kUnknown);
  if (mesh->triangle_building_ids.size() + 1 < mesh->triangles.size())
    mesh->triangle_building_ids.resize(mesh->triangles.size() - 1, -1);
  mesh->triangle_labels.push_back(label);
  mesh->triangle_building_ids.push_back(building_id);
}

void AddTriangle(TriangleMesh* mesh, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                 const Eigen::Vector3f& c, SurfaceLabel label, int32_t building_id) {
  const int base = static_cast<int>(mesh->vertices.size());
  mesh->vertices.push_back(a);
  mesh->vertices.push_back(b);
  mesh->vertices.push_back(c);
  mesh->triangles.emplace_back(base, base + 1, base + 2);
  PushLabel(mesh, label, building_id);
}

void AddQuad(TriangleMesh* mesh, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
             const Eigen::Vector3f& c, const Eigen::Vector3f& d, SurfaceLabel label,
             int32_t building_id) {
  const int base = static_cast<int>(mesh->vertices.size());
  mesh->vertices.push_back(a);
  mesh->vertices.push_back(b);
  mesh->vertices.push_back(c);
  mesh->vertices.push_back(d);
  mesh->triangles.emplace_back(base, base + 1, base + 2);
  PushLabel(mesh, label, building_id);
  mesh->triangles.emplace_back(base, base + 2, base + 3);
  PushLabel(mesh, label, building_id);
}

}  // namespace offsite
