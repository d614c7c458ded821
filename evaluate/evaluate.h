// Scoring a reconstruction against a scene's ground-truth mesh (METHOD.md, "Evaluation";
// paper Sec. 5.1), with the Tanks and Temples precision / recall / F-score alongside.
//
// - Error: every reconstructed point inside the region of interest (or, for a mesh, every
//   sample drawn on it) to the closest point of the ground-truth surface.
// - Completeness: ground-truth samples drawn uniformly inside the region of interest, each
//   to the nearest reconstructed point (or to the reconstructed surface for a mesh).
// - ROI: the scene's region of interest is a footprint (x, y box) in the local frame.
//   Reconstructed points outside it are cropped (counted, not scored); ground-truth
//   samples are generated only inside it. Distances are measured to the whole other side
//   (the full ground-truth mesh; every reconstructed point), so nothing near the ROI
//   border is penalised for a neighbour just outside.
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "core/proxy.h"
#include "core/scene.h"
#include "evaluate/distance_stats.h"
#include "evaluate/evaluate_options.h"
#include "evaluate/ground_truth_samples.h"
#include "evaluate/reconstruction_io.h"

namespace offsite {

struct EvaluationTimings {
  double read_s = 0;          // reading the reconstruction file (set by the caller)
  double prepare_s = 0;       // transform, crop, mesh sampling of the reconstruction
  double error_s = 0;         // ground-truth BVH build and point-to-surface queries
  double gt_sampling_s = 0;   // ground-truth samples
  double index_s = 0;         // kd-tree (or BVH) build over the reconstruction, on its own
                              // thread while the error queries and GT sampling run
  double completeness_s = 0;  // completeness queries
  double stats_s = 0;         // percentiles and shares
  double total_s = 0;
};

// The figures of one surface class (evaluate/ground_truth_samples.h).
struct ClassFigures {
  size_t gt_samples = 0;               // ground-truth samples of the class
  double gt_area_m2 = 0;               // gt_samples * spacing^2
  std::vector<double> completeness;    // per threshold: share within it (NaN: no samples)
  double completeness_mean_m = std::numeric_limits<double>::quiet_NaN();  // finite ones
  // Error points classed by the label of their closest ground-truth triangle and their
  // height (points without a neighbour within max_distance_m are unclassed).
  size_t error_points = 0;
  double error_90_m = std::numeric_limits<double>::quiet_NaN();  // 90th percentile
};

struct EvaluationResult {
  // What was evaluated.
  std::string scene_name;
  std::string reconstruction_path;
  std::string reconstruction_format;
  bool reconstruction_is_mesh = false;
  size_t reconstruction_points = 0;     // points read (vertices for a mesh)
  size_t reconstruction_triangles = 0;  // triangles read (0 for a point cloud)
  size_t polygons_fanned = 0;           // from the file reader
  size_t non_finite_dropped = 0;        // from the file reader (non-dense PCD only)
  double transform_scale = 1.0;         // uniform scale of the transform (1 = rigid)
  Roi roi;                              // local frame
  size_t gt_triangles = 0;
  double gt_area_m2 = 0;           // whole ground-truth mesh
  double gt_candidate_area_m2 = 0;  // triangles whose xy box meets the ROI

  // Error: reconstruction -> ground truth.
  size_t mesh_samples = 0;            // samples drawn on a reconstructed mesh (0: a cloud)
  double mesh_spacing_m = 0;          // their mean spacing (0: a cloud)
  bool mesh_spacing_capped = false;   // raised to respect max_gt_samples
  size_t cropped_outside_roi = 0;     // reconstructed points (or mesh samples) cropped
  std::vector<Eigen::Vector3d> error_points;  // the evaluated points, local frame
  std::vector<double> error_m;                // their distances (+inf: no neighbour)
  std::vector<int32_t> error_triangles;       // their closest ground-truth triangle (-1: none)
  DistanceSummary error;

  // Completeness: ground truth -> reconstruction.
  double gt_spacing_requested_m = 0;
  double gt_spacing_m = 0;            // mean spacing used
  bool gt_spacing_capped = false;     // raised to respect max_gt_samples
  size_t gt_samples_outside_roi = 0;  // drawn on triangles meeting the ROI box, then dropped
  size_t gt_triangles_outside_roi = 0;  // never sampled
  std::vector<Eigen::Vector3d> gt_samples;  // local frame
  std::vector<SurfaceClass> gt_classes;     // their classes
  std::vector<double> completeness_m;       // their distances (+inf: no neighbour)
  DistanceSummary completeness;
  // Binomial standard error of each completeness share from the finite sample count.
  std::vector<double> completeness_standard_error;

  // Tanks and Temples convention, per threshold: precision = share of evaluated points with
  // error < t, recall = share of ground-truth samples with distance < t (= completeness),
  // F = 2 P R / (P + R) (0 when both are 0; NaN when either is undefined).
  std::vector<double> thresholds_m;
  std::vector<double> precision, recall, fscore;
  // Mean over both directions: (mean error + mean completeness distance) / 2, metres.
  double average_distance_m = 0;

  // Per surface class (indexed by SurfaceClass); error points that could not be classed.
  std::array<ClassFigures, kNumSurfaceClasses> classes;
  size_t error_points_unclassed = 0;
  double wall_low_band_m = 0;  // metres, the class rule's band

  EvaluationTimings timings;
};

// Evaluates `reconstruction` (in the file's frame; options.transform, then options.frame
// map it to the scene's local frame) against scene.mesh inside scene.roi.
EvaluationResult Evaluate(const Scene& scene, Reconstruction reconstruction,
                          const EvaluateOptions& options);

}  // namespace offsite
