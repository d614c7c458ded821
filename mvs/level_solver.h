// PatchMatch at one pyramid level: the state of a level (a plane and its cost per pixel)
// and the solver that starts it (random planes, planes upsampled from the coarser level, or
// given maps) and sweeps it red-black. Both passes of mvs/patch_match.cc run on it; see
// mvs/patch_match.h for the method.
// Internal to mvs/: only mvs/*.cc include this header.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/random.h"
#include "mvs/mvs_options.h"
#include "mvs/patch_match.h"
#include "mvs/photo_consistency.h"
#include "mvs/view_selection.h"

namespace offsite {
namespace patch_match_internal {

// Intrinsics in pixel index coordinates (integer = pixel centre) at one pyramid level.
struct LevelCamera {
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  void Ray(float x, float y, float r[3]) const {
    r[0] = (x - cx) / fx;
    r[1] = (y - cy) / fy;
    r[2] = 1.0f;
  }
};
LevelCamera MakeLevelCamera(const PinholeCamera& c, int w, int h);

// Source geometry at one level: H(plane) = A + b m^T with A = K_s R K_r^-1, b = K_s t.
struct SourceLevel {
  GreyView view;
  float a[9];
  float b[3];
};
// One per source, at pyramid level `level` of the reference camera `rcam`.
std::vector<SourceLevel> MakeSourceLevels(const StereoView& ref,
                                          const std::vector<StereoView>& sources,
                                          const LevelCamera& rcam, int level);

// A source's photometric depth map for the geometric pass, with the transform from the
// reference camera to the source's and back (both cameras in index coordinates at level 0).
struct GeomSource {
  const float* depth = nullptr;   // nullptr: the source has no map (maximal error)
  const float* normal = nullptr;  // its normals (3 channels), nullptr: none (no view hypotheses)
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float r[9], t[3];          // source_from_ref
  float rt[9];               // R^T (ref_from_source = R^T (p - t))
};
// One per source: source_depths[j] (nullptr: none) with source_normals[j] (empty or
// nullptr: none), checked against each other.
std::vector<GeomSource> MakeGeomSources(const StereoView& ref,
                                        const std::vector<StereoView>& sources,
                                        const std::vector<const ImageF32*>& source_depths,
                                        const std::vector<const ImageF32*>& source_normals);

struct LevelState {
  int width = 0, height = 0;
  std::vector<float> d, nx, ny, nz, cost;
  // The geometric pass only: the photometric part of each cost (the output's cost), and the
  // pixels left out of the sweeps (settled: already consistent with enough sources).
  std::vector<float> photo;
  std::vector<uint8_t> skip;
  void Resize(int w, int h, bool geometric = false);
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * width + x; }
  void Set(size_t i, float depth, const float n[3], float c, float ph) {
    d[i] = depth;
    nx[i] = n[0];
    ny[i] = n[1];
    nz[i] = n[2];
    cost[i] = c;
    if (!photo.empty()) photo[i] = ph;
  }
};

// A plane hypothesis: depth along the optical axis and unit normal in the camera frame.
struct Hypothesis {
  float d = 0;
  float n[3] = {0, 0, 0};
  float cost = kInvalidCost;
  float photo = kInvalidCost;  // its photometric part (the geometric pass)
};

// Evaluation counts (*counter, and *textured for the starts) are added atomically; every
// random draw is keyed by pixel, so results do not depend on the thread count.
class LevelSolver {
 public:
  // `o` with the pass's seed; depths searched in [dmin, dmax]; with `tiles` each pixel
  // matches its tile's sources only (tile_scale: working-resolution px per px of this level).
  LevelSolver(const LevelCamera& cam, GreyView ref, std::vector<SourceLevel> src,
              const WindowPattern& pattern, const float* lut, int lut_size,
              const PatchMatchOptions& o, float dmin, float dmax,
              const SourceTiles* tiles = nullptr, float tile_scale = 1);

  // Turns on the geometric term (one entry per source, in the order of the sources).
  void SetGeometric(std::vector<GeomSource> geom);

  // Starts of a level. Random hypotheses everywhere (coarsest level).
  void RandomInit(LevelState* st, std::atomic<size_t>* counter,
                  std::atomic<size_t>* textured) const;
  // Plane-exact upsampling of `coarse` (camera `ccam`) into `st`, costs evaluated here.
  void Upsample(const LevelState& coarse, const LevelCamera& ccam, LevelState* st,
                std::atomic<size_t>* counter, std::atomic<size_t>* textured) const;
  // The given map's hypotheses where it has one (depth > 0, a normal facing the camera),
  // random ones elsewhere (geometric pass).
  void InitFrom(const ImageF32& depth, const ImageF32& normal, LevelState* st,
                std::atomic<size_t>* counter, std::atomic<size_t>* textured) const;
  // InitFrom and MarkSettled at once, for a start map whose photometric costs are known
  // (`cost`: the photometric pass's own, from the same sources, window and tiles). Where
  // the start is a valid plane with cost <= max_cost that agrees with enough sources, the
  // pixel is settled with that cost and not evaluated again; everywhere else it starts as
  // InitFrom starts it and is settled as MarkSettled would settle it. Only the settled
  // pixels' aggregate cost differs from InitFrom (photometric alone, without the geometric
  // term): it ranks nothing while far propagation is off. Returns the settled pixels.
  size_t InitFromSettling(const ImageF32& depth, const ImageF32& normal, const ImageF32& cost,
                          LevelState* st, std::atomic<size_t>* counter,
                          std::atomic<size_t>* textured) const;

  // The geometric pass. Marks the pixels whose hypothesis is settled: photometrically valid
  // (photo <= max_cost) and agreeing with at least geometric_settled_views sources' maps.
  // The sweeps leave them as they are (they still propagate to their neighbours).
  size_t MarkSettled(LevelState* st) const;
  // View hypotheses: each source's map splatted into the reference (the nearest point per
  // pixel), and at every pixel not settled the plane of the splatted point tried as a
  // hypothesis. A surface the reference's own search missed but a source found comes in
  // this way; propagation then spreads it. Returns the pixels that took one.
  size_t ViewHypotheses(LevelState* st, std::atomic<size_t>* counter) const;

  // `iterations` red-black sweeps whose perturbations shrink from 2^(scale_level +
  // iterations - 1) times the finest-level ones; `rng_level` keys the random draws
  // (distinct per pass); `far_lines` turns on propagation along the 4 longer lines.
  void Sweeps(LevelState* st, int rng_level, int scale_level, int iterations, bool coarsest,
              bool far_lines, std::atomic<size_t>* counter) const;

 private:
  // What every plane evaluated at pixel (x, y) shares: its ray and its tile's sources
  // (all without tiles), compacted. Made once per pixel, not once per plane.
  struct Pixel {
    int x = 0, y = 0;
    float r[3];
    int ns = 0;
    int idx[32];
    GreyView views[32];
  };
  // The best plane of one pixel so far in a sweep, and the planes tried there (each is
  // evaluated once).
  struct Search {
    Hypothesis best;
    Hypothesis tried[12];
    int num_tried = 0;
    size_t evals = 0;
  };
  // Per reference pixel, the nearest splatted point of a source's map: its depth
  // (z-buffer), its plane offset n . P and its normal, in the reference camera frame.
  struct Splat {
    std::vector<float> zbuf, offset, normal;
  };

  // The sources matched at pixel (x, y) of this level: its tile's, or all.
  uint32_t SourceMask(int x, int y) const;
  // Forward-backward reprojection error (px, clamped) of the reference point `p` (camera
  // frame) seen from reference pixel (x, y), against source g's depth map: p into the
  // source, the source's depth at the nearest pixel, that point back into the reference.
  float GeometricError(const GeomSource& g, const float p[3], float x, float y) const;
  bool Prepare(int x, int y, RefWindow* rw) const;
  void MakePixel(int x, int y, Pixel* p) const;
  // Aggregated cost of plane (d, n) at pixel (x, y), with the geometric term when it is on;
  // *photo (when given) receives the photometric aggregate alone.
  float Evaluate(int x, int y, const RefWindow& rw, float d, const float n[3],
                 float* photo = nullptr) const;
  float Evaluate(const Pixel& px, const RefWindow& rw, float d, const float n[3],
                 float* photo = nullptr) const;
  // Depth along ray r (of the pixel it is transferred to) of the plane through neighbour
  // (px, py) at depth pd with normal n.
  bool Transfer(int px, int py, float pd, const float n[3], const float r[3], float* d) const;
  float RandomDepth(Random* rng) const;
  // A random unit normal facing the camera at (x, y).
  void RandomNormal(int x, int y, Random* rng, float n[3]) const;
  // n perturbed by up to `scale` per component; false when it no longer faces ray r.
  bool PerturbNormal(const float r[3], const float n[3], float scale, Random* rng,
                     float out[3]) const;

  // A level's starting hypothesis at (x, y), with its cost where the window is textured
  // (counted in *evals); untextured pixels keep the invalid cost.
  void Start(int x, int y, float d, const float n[3], RefWindow* rw, LevelState* st,
             size_t* evals) const;
  // The start plane at (x, y) from a given map: its own (true) where it has a depth in range
  // and a normal facing the camera, else a random one keyed by pixel index i (false).
  bool StartPlane(const ImageF32& depth, const ImageF32& normal, int x, int y, size_t i,
                  float* d, float n[3]) const;
  // Whether plane depth d at (x, y) with photometric cost `photo` is settled: valid
  // (photo <= max_cost) and agreeing with at least geometric_settled_views sources' maps.
  bool Settles(int x, int y, float d, float photo) const;
  // Sources whose maps agree with plane depth d at (x, y): forward-backward error under
  // geometric_agree_px.
  int AgreeingSources(int x, int y, float d) const;
  // Source g's map splatted into `splat` (of this level's w x h pixels).
  void SplatSource(const GeomSource& g, int w, int h, Splat* splat) const;

  // One red (colour 0) or black (colour 1) half-sweep; `level` and `iter` key the random
  // draws; `far` is the reach of the longer lines (0: none).
  void HalfSweep(LevelState* st, int colour, int level, int iter, float depth_scale,
                 float normal_scale, bool coarsest, int far,
                 std::atomic<size_t>* counter) const;
  // Plane (d, n) tried at the pixel unless it was tried there before.
  void Consider(const Pixel& px, const RefWindow& rw, float d, const float n[3],
                Search* s) const;
  // Propagation: the planes of the 4 adjacent neighbours and of the best-cost pixel on
  // each of the 4 longer lines (up to `far` px) transferred to the pixel.
  void Propagate(const LevelState& st, const Pixel& px, const RefWindow& rw, int far,
                 Search* s) const;
  // Refinement: a random plane at the coarsest level or where there is none yet, then
  // num_refinements random perturbations of the best plane's depth and normal.
  void Refine(const Pixel& px, const RefWindow& rw, bool coarsest, float depth_scale,
              float normal_scale, Random* rng, Search* s) const;

  LevelCamera cam_;
  GreyView ref_;
  std::vector<SourceLevel> src_;
  const WindowPattern& pattern_;
  const float* lut_;
  int lut_size_;
  const PatchMatchOptions& o_;
  float dmin_, dmax_;
  int top_k_;
  const SourceTiles* tiles_;  // nullptr: every source at every pixel
  float tile_scale_;          // working-resolution px per px of this level
  std::vector<GeomSource> geom_;  // empty: photometric cost only
  float geom_weight_ = 0, geom_max_px_ = 0;
};

}  // namespace patch_match_internal
}  // namespace offsite
