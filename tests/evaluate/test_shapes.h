// Shapes and scenes built in code for the evaluator's tests.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/random.h"
#include "core/scene.h"
#include "evaluate/reconstruction_io.h"
#include "tests/test_dirs.h"

namespace offsite {
namespace test {

inline std::string TempDir(const std::string& name) { return testing_dirs::FreshTestDir("evaluate_" + name); }

// The square [x0, x1] x [y0, y1] at height z, subdivided n x n, normals up.
inline TriangleMesh Plane(double x0, double y0, double x1, double y1, double z, int n = 1) {
  TriangleMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.vertices.emplace_back(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, z);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      m.triangles.emplace_back(a, b, c);
      m.triangles.emplace_back(a, c, d);
    }
  return m;
}

// The closed axis-aligned box [lo, hi], outward normals.
inline TriangleMesh Box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  TriangleMesh m;
  auto v = [&](int i) {
    return Eigen::Vector3f(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  };
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) AddQuad(&m, v(q[0]), v(q[1]), v(q[2]), v(q[3]), SurfaceLabel::kWall);
  return m;
}

// An icosphere of `radius` around `centre`, `levels` subdivisions (20 * 4^levels faces).
inline TriangleMesh Icosphere(double radius, int levels, const Eigen::Vector3d& centre) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0},   {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t},   {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1},   {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      mid[key] = static_cast<int>(v.size()) - 1;
      return static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.emplace_back(tri[0], a, c);
      next.emplace_back(tri[1], b, a);
      next.emplace_back(tri[2], c, b);
      next.emplace_back(a, b, c);
    }
    f.swap(next);
  }
  TriangleMesh m;
  for (const auto& p : v) m.vertices.push_back((centre + radius * p).cast<float>());
  m.triangles = f;
  return m;
}

inline Scene MakeScene(TriangleMesh mesh, const Roi& roi, const std::string& name = "test") {
  Scene s;
  s.config.name = name;
  s.mesh = std::move(mesh);
  s.roi = roi;
  return s;
}

inline Roi MakeRoi(double x0, double y0, double x1, double y1) {
  Roi r;
  r.min = Eigen::Vector2d(x0, y0);
  r.max = Eigen::Vector2d(x1, y1);
  return r;
}

inline Reconstruction Cloud(std::vector<Eigen::Vector3d> points, const std::string& name = "cloud.ply") {
  Reconstruction r;
  r.path = name;
  r.format = "ply";
  r.points = std::move(points);
  return r;
}

inline Reconstruction MeshReconstruction(const TriangleMesh& m, const std::string& name = "mesh.ply") {
  Reconstruction r;
  r.path = name;
  r.format = "ply";
  for (const auto& v : m.vertices) r.points.push_back(v.cast<double>());
  r.triangles = m.triangles;
  return r;
}

// A regular grid of points at height z over [x0, x1) x [y0, y1) with `step` spacing.
inline std::vector<Eigen::Vector3d> Grid(double x0, double y0, double x1, double y1, double z,
                                         double step) {
  std::vector<Eigen::Vector3d> p;
  const int nx = static_cast<int>(std::floor((x1 - x0) / step + 1e-9));
  const int ny = static_cast<int>(std::floor((y1 - y0) / step + 1e-9));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) p.emplace_back(x0 + i * step, y0 + j * step, z);
  return p;
}

}  // namespace test
}  // namespace offsite
