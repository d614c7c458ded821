#include "evaluate/evaluate.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>
#include <exception>
#include <functional>
#include <memory>
#include <thread>

#include "core/error.h"
#include "core/random.h"
#include "core/ray_caster.h"
#include "evaluate/distances.h"
#include "core/parallel.h"
#include "core/stopwatch.h"
#include "evaluate/surface_sampling.h"

namespace offsite {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Runs a function on its own thread; Join() waits for it and rethrows what it threw. The
// destructor joins too, so an exception on the calling thread never leaves it running.
class Background {
 public:
  explicit Background(std::function<void()> fn)
      : thread_([this, fn = std::move(fn)] {
          try {
            fn();
          } catch (...) {
            error_ = std::current_exception();
          }
        }) {}
  ~Background() {
    if (thread_.joinable()) thread_.join();
  }
  void Join() {
    thread_.join();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::exception_ptr error_;  // before thread_: set up before the thread starts
  std::thread thread_;
};

// Reconstruction coordinates -> the scene's local frame, in double precision.
void ToLocalFrame(const Scene& scene, const EvaluateOptions& o, std::vector<Eigen::Vector3d>* pts,
                  int threads) {
  const Eigen::Matrix4d t = o.transform ? *o.transform : Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d a = t.topLeftCorner<3, 3>();
  Eigen::Vector3d b = t.topRightCorner<3, 1>();
  if (o.frame == "input") b -= scene.origin;
  ParallelFor(pts->size(), threads, 1 << 16, [&](size_t lo, size_t hi) {
    for (size_t i = lo; i < hi; ++i) (*pts)[i] = a * (*pts)[i] + b;
  });
}

TriangleMesh ToMesh(const std::vector<Eigen::Vector3d>& vertices,
                    const std::vector<Eigen::Vector3i>& triangles) {
  TriangleMesh m;
  m.vertices.reserve(vertices.size());
  for (const auto& v : vertices) m.vertices.push_back(v.cast<float>());
  m.triangles = triangles;
  return m;
}

// Completeness per class of the ground-truth samples, and Error per class of the closest
// ground-truth triangle (at the error point's height).
void ClassifyFigures(const Scene& scene, const EvaluateOptions& o, EvaluationResult* r) {
  r->wall_low_band_m = o.wall_low_band_m;
  const auto by_class = IndicesByClass(r->gt_classes);
  std::vector<SurfaceClass> error_classes;
  error_classes.reserve(r->error_points.size());
  std::vector<size_t> classed;
  const TriangleMesh& mesh = scene.mesh;
  const bool labelled = mesh.triangle_labels.size() == mesh.triangles.size();
  for (size_t i = 0; i < r->error_points.size(); ++i) {
    const int32_t t = r->error_triangles[i];
    if (t < 0) {
      ++r->error_points_unclassed;
      continue;
    }
    classed.push_back(i);
    const SurfaceLabel label = labelled ? mesh.triangle_labels[t] : SurfaceLabel::kUnknown;
    error_classes.push_back(ClassifySurface(label, r->error_points[i].z(), scene.config.ground_z_m,
                                            o.wall_low_band_m));
  }
  const auto error_by_class = IndicesByClass(error_classes);
  std::vector<double> d;
  for (int c = 0; c < kNumSurfaceClasses; ++c) {
    ClassFigures& f = r->classes[c];
    d.clear();
    for (size_t i : by_class[c]) d.push_back(r->completeness_m[i]);
    const DistanceSummary comp = SummarizeDistances(d, {}, o.thresholds_m);
    f.gt_samples = d.size();
    f.gt_area_m2 = static_cast<double>(d.size()) * r->gt_spacing_m * r->gt_spacing_m;
    f.completeness = comp.share;
    f.completeness_mean_m = comp.mean_m;
    d.clear();
    for (size_t k : error_by_class[c]) d.push_back(r->error_m[classed[k]]);
    const DistanceSummary err = SummarizeDistances(d, {90}, {});
    f.error_points = d.size();
    f.error_90_m = err.percentiles_m[0];
  }
}

}  // namespace

EvaluationResult Evaluate(const Scene& scene, Reconstruction rec, const EvaluateOptions& o) {
  OFFSITE_REQUIRE(o.Check(), "evaluate: impossible options");
  OFFSITE_REQUIRE(!scene.mesh.empty(), "evaluate: scene '{}' has no ground-truth triangles",
                  scene.config.name);
  OFFSITE_REQUIRE(scene.roi.valid(), "evaluate: scene '{}' has an empty region of interest",
                  scene.config.name);
  OFFSITE_REQUIRE(!rec.points.empty(), "{}: no points", rec.path);
  const int threads = ResolveThreads(o.threads);
  Stopwatch total, lap;
  EvaluationResult r;
  r.scene_name = scene.config.name;
  r.reconstruction_path = rec.path;
  r.reconstruction_format = rec.format;
  r.reconstruction_is_mesh = rec.is_mesh();
  r.reconstruction_points = rec.points.size();
  r.reconstruction_triangles = rec.triangles.size();
  r.polygons_fanned = rec.polygons_fanned;
  r.non_finite_dropped = rec.non_finite_dropped;
  r.transform_scale = o.transform ? TransformScale(*o.transform) : 1.0;
  r.roi = scene.roi;
  r.gt_triangles = scene.mesh.num_triangles();
  r.thresholds_m = o.thresholds_m;
  const Roi& roi = scene.roi;

  // Ground-truth sampling budget (decided first: a reconstructed mesh uses it as well).
  const GtSamplingOptions gt_sampling = o.GtSampling();
  const GtSpacing gt_spacing = ResolveGtSpacing(scene, gt_sampling);
  r.gt_candidate_area_m2 = gt_spacing.candidate_area_m2;
  r.gt_spacing_requested_m = gt_spacing.requested_m;
  r.gt_spacing_m = gt_spacing.spacing_m;
  r.gt_spacing_capped = gt_spacing.capped;

  // 1. The reconstruction in the local frame; a mesh is sampled; then the ROI crop.
  ToLocalFrame(scene, o, &rec.points, threads);
  std::unique_ptr<TriangleMesh> rec_mesh;
  std::vector<Eigen::Vector3d> candidates;
  if (rec.is_mesh()) {
    rec_mesh = std::make_unique<TriangleMesh>(ToMesh(rec.points, rec.triangles));
    const double requested = o.mesh_spacing_m > 0 ? o.mesh_spacing_m : r.gt_spacing_requested_m;
    r.mesh_spacing_m = ResolveSpacing(CandidateArea(*rec_mesh, &roi), requested, o.max_gt_samples,
                                      &r.mesh_spacing_capped);
    // Sampled whole, then cropped like a point cloud (so the crop is counted).
    SurfaceSamples s = SampleSurface(*rec_mesh, r.mesh_spacing_m, Random::Derive(o.seed, 2),
                                     nullptr, threads);
    r.mesh_samples = s.points.size();
    candidates = std::move(s.points);
    OFFSITE_REQUIRE(!candidates.empty(),
                    "{}: the mesh has no area to sample at {:.4g} m spacing", rec.path,
                    r.mesh_spacing_m);
  }
  const std::vector<Eigen::Vector3d>& scored = rec.is_mesh() ? candidates : rec.points;
  r.error_points.reserve(scored.size());
  for (const auto& p : scored)
    if (roi.Contains(p.head<2>())) r.error_points.push_back(p);
  r.cropped_outside_roi = scored.size() - r.error_points.size();
  candidates.clear();
  candidates.shrink_to_fit();
  r.timings.prepare_s = lap.Lap();
  if (r.error_points.empty())
    spdlog::warn("evaluate: every one of the {} reconstructed points lies outside the region of "
                 "interest; Error and precision are undefined", scored.size());

  // The reconstruction's index (kd-tree, or BVH for a mesh) is built on its own thread
  // while the error queries and the ground-truth sampling run: nanoflann builds serially.
  std::unique_ptr<PointIndex> point_index;
  std::unique_ptr<RayCaster> rec_surface;
  Background index_build([&] {
    Stopwatch build;
    if (rec_mesh) rec_surface = std::make_unique<RayCaster>(*rec_mesh);
    else point_index = std::make_unique<PointIndex>(rec.points);
    r.timings.index_s = build.Lap();
  });

  // 2. Error: each evaluated point to the ground-truth surface.
  const double first_radius = 2 * o.MaxThreshold();
  {
    RayCaster gt(scene.mesh);
    r.error_m = SurfaceDistances(gt, r.error_points, o.max_distance_m, first_radius, threads,
                                 "evaluate: error", &r.error_triangles);
  }
  r.timings.error_s = lap.Lap();

  // 3. Ground-truth samples inside the ROI.
  {
    GtSamples s = SampleGroundTruth(scene, gt_spacing, gt_sampling, threads);
    r.gt_area_m2 = s.samples.total_area_m2;
    r.gt_samples = std::move(s.samples.points);
    r.gt_classes = std::move(s.classes);
    r.gt_samples_outside_roi = s.samples.outside_roi;
    r.gt_triangles_outside_roi = s.samples.skipped_triangles;
  }
  OFFSITE_REQUIRE(!r.gt_samples.empty(),
                  "evaluate: scene '{}' has no ground-truth surface inside its region of interest "
                  "at {:.4g} m spacing", scene.config.name, r.gt_spacing_m);
  r.timings.gt_sampling_s = lap.Lap();

  // 4. Completeness: each sample to the reconstruction (its surface, or its nearest point).
  index_build.Join();
  if (rec_surface) {
    r.completeness_m = SurfaceDistances(*rec_surface, r.gt_samples, o.max_distance_m,
                                        first_radius, threads, "evaluate: completeness");
    rec_surface.reset();
  } else {
    r.completeness_m = point_index->NearestDistances(r.gt_samples, o.max_distance_m, threads,
                                                     "evaluate: completeness");
    point_index.reset();
  }
  r.timings.completeness_s = lap.Lap();

  // 5. Figures (both summaries at once).
  {
    Background comp([&] {
      r.completeness = SummarizeDistances(r.completeness_m, o.percentiles, o.thresholds_m);
    });
    r.error = SummarizeDistances(r.error_m, o.percentiles, o.thresholds_m);
    comp.Join();
  }
  for (size_t k = 0; k < o.thresholds_m.size(); ++k) {
    const double p = r.error.share[k], q = r.completeness.share[k];
    r.precision.push_back(p);
    r.recall.push_back(q);
    r.fscore.push_back(std::isnan(p) || std::isnan(q) ? kNan
                       : p + q > 0                     ? 2 * p * q / (p + q)
                                                       : 0.0);
    const double n = static_cast<double>(r.completeness.count);
    r.completeness_standard_error.push_back(std::sqrt(q * (1 - q) / n));
  }
  r.average_distance_m = 0.5 * (r.error.mean_m + r.completeness.mean_m);
  ClassifyFigures(scene, o, &r);
  r.timings.stats_s = lap.Lap();
  r.timings.total_s = total.ElapsedS();
  spdlog::info("evaluate: {} points scored ({} cropped outside the ROI), {} ground-truth samples "
               "at {:.4g} m spacing; {:.2f} s",
               r.error_points.size(), r.cropped_outside_roi, r.gt_samples.size(), r.gt_spacing_m,
               r.timings.total_s);
  return r;
}

}  // namespace offsite
