// Triangle meshes in the scene's local metric frame (x east, y north, z up).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace offsite {

// Surface classes carried per triangle; renderers pick material, proxies pick roles.
enum class SurfaceLabel : uint8_t {
  kUnknown = 0,
  kGround = 1,
  kWall = 2,
  kRoof = 3,
  kRoofDetail = 4,  // chimneys, dormers, roof structures
  kWindow = 5,
  kBridge = 6,
  kVegetation = 7,
};
const char* SurfaceLabelName(SurfaceLabel label);

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;   // metres, local frame
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside
  // Optional per-vertex attributes: empty, or one per vertex.
  std::vector<Eigen::Vector3f> vertex_normals;
  std::vector<Eigen::Vector3f> vertex_colors;  // linear RGB in [0, 1]
  std::vector<Eigen::Vector2f> vertex_uvs;
  // Optional per-triangle attributes: empty, or one per triangle.
  std::vector<SurfaceLabel> triangle_labels;
  std::vector<int32_t> triangle_building_ids;  // -1 where not part of a building
  std::vector<int32_t> triangle_materials;     // index into `materials`
  // Materials (e.g. from assimp): a base colour and an optional texture file.
  struct Material {
    Eigen::Vector3f diffuse = Eigen::Vector3f(0.7f, 0.7f, 0.7f);
    std::string texture_path;  // absolute path, empty if none
  };
  std::vector<Material> materials;

  bool empty() const { return triangles.empty(); }
  size_t num_vertices() const { return vertices.size(); }
  size_t num_triangles() const { return triangles.size(); }

  Eigen::AlignedBox3d Bounds() const;
  double SurfaceArea() const;
  Eigen::Vector3d TriangleNormal(size_t t) const;  // unit, from winding; zero if degenerate
  double TriangleArea(size_t t) const;

  // Appends another mesh; attributes present in only one side are filled with defaults.
  void Append(const TriangleMesh& other);
  // Throws offsite::Error (prefixed by `context`) on NaN/inf coordinates, out-of-range
  // indices, attribute arrays of the wrong size, or no triangles.
  void Validate(const std::string& context) const;
};

// A quad (a, b, c, d counter-clockwise from outside) as two triangles.
void AddQuad(TriangleMesh* mesh, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
             const Eigen::Vector3f& c, const Eigen::Vector3f& d, SurfaceLabel label,
             int32_t building_id = -1);
void AddTriangle(TriangleMesh* mesh, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                 const Eigen::Vector3f& c, SurfaceLabel label, int32_t building_id = -1);

// A point on a surface with its unit normal.
struct SurfacePoint {
  Eigen::Vector3d position;
  Eigen::Vector3d normal;
  int32_t triangle = -1;
};

}  // namespace offsite
