// A top-down height map of a triangle mesh: the highest surface seen from above at each
// cell centre, from one vertical ray per cell (Embree through core/ray_caster.h).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/mesh.h"
#include "core/polygon.h"
#include "core/proxy.h"

namespace offsite {

struct HeightMapOptions {
  double cell_m = 0.5;           // metres, cell edge length
  bool skip_vegetation = true;   // rays pass through triangles labelled kVegetation
  int threads = 0;               // worker threads; 0 = hardware concurrency
  bool Check() const { return std::isfinite(cell_m) && cell_m > 0 && threads >= 0; }
};

// Cell (col, row) covers x in [origin.x + col * cell, origin.x + (col + 1) * cell) and
// y in [top - (row + 1) * cell, top - row * cell) with top = origin.y + rows * cell: row 0 is
// the north edge, as in an image.
struct HeightMap {
  ImageF32 z_m;                 // top surface z (local frame, metres); NaN where nothing is hit
  // Building id of the triangle hit per cell (row-major like z_m; -1 where none), filled only
  // when the mesh carries triangle_building_ids; empty otherwise.
  std::vector<int32_t> building_id;
  // 1 where the triangle hit is labelled kGround (row-major like z_m), filled only when the
  // mesh carries triangle labels; empty otherwise.
  std::vector<uint8_t> ground_hit;
  Vec2 origin = Vec2::Zero();   // local (x, y) of the map's south-west corner, metres
  double cell_m = 0.5;          // metres
  int64_t empty_cells = 0;      // cells whose ray hit nothing
  double raster_s = 0;          // seconds spent casting

  int width() const { return z_m.width; }
  int height() const { return z_m.height; }
  Vec2 CellCentre(int col, int row) const {
    return Vec2(origin.x() + (col + 0.5) * cell_m, origin.y() + (height() - row - 0.5) * cell_m);
  }
  // Cell containing p; false when p is outside the map.
  bool CellOf(const Vec2& p, int* col, int* row) const;
  // Local (x, y) of a continuous image position (u right, v down, in cells from the
  // north-west corner): the inverse of the cell layout above.
  Vec2 ImageToLocal(double u, double v) const {
    return Vec2(origin.x() + u * cell_m, origin.y() + (height() - v) * cell_m);
  }
};

// Rasterises the top surface of `mesh` over `bounds`, grown outward to whole cells.
// Throws when the mesh is empty or the bounds are invalid or too large (> 2^28 cells).
HeightMap RasteriseHeightMap(const TriangleMesh& mesh, const Roi& bounds,
                             const HeightMapOptions& options);

}  // namespace offsite
