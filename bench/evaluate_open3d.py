#!/usr/bin/env python3
"""The evaluation job of `offsite evaluate`, done with Open3D, for bench/evaluate_bench.cc.

Reads the ground-truth mesh and the reconstructed cloud, crops the cloud to the ROI
footprint, measures Error (point to mesh, open3d.t.geometry.RaycastingScene
.compute_distance), samples the ground truth uniformly (sample_points_uniformly, as many
samples as offsite drew, kept inside the ROI), measures Completeness (point to point,
PointCloud.compute_point_cloud_distance, Open3D's KDTreeFlann underneath) and computes the
same figures with numpy. Writes figures and timings as JSON.

Exit codes: 0 done, 77 Open3D not importable.
"""
import argparse
import json
import sys
import time

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"SKIP: Open3D not importable ({e})")
    sys.exit(77)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gt", required=True)
    ap.add_argument("--recon", required=True)
    ap.add_argument("--roi", required=True, help="x0,y0,x1,y1 (local frame)")
    ap.add_argument("--gt-samples", type=int, required=True)
    ap.add_argument("--thresholds", default="0.02,0.05,0.075")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    x0, y0, x1, y1 = (float(v) for v in a.roi.split(","))
    thresholds = [float(t) for t in a.thresholds.split(",")]
    timings = {}

    t = time.perf_counter()
    mesh = o3d.io.read_triangle_mesh(a.gt)
    cloud = o3d.io.read_point_cloud(a.recon)
    pts = np.asarray(cloud.points)
    timings["read"] = time.perf_counter() - t

    t = time.perf_counter()
    inside = (pts[:, 0] >= x0) & (pts[:, 1] >= y0) & (pts[:, 0] <= x1) & (pts[:, 1] <= y1)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    err = scene.compute_distance(o3d.core.Tensor(pts[inside].astype(np.float32))).numpy()
    err = err.astype(np.float64)
    timings["error"] = time.perf_counter() - t

    t = time.perf_counter()
    samples = mesh.sample_points_uniformly(number_of_points=a.gt_samples)
    sp = np.asarray(samples.points)
    keep = (sp[:, 0] >= x0) & (sp[:, 1] >= y0) & (sp[:, 0] <= x1) & (sp[:, 1] <= y1)
    samples = samples.select_by_index(np.nonzero(keep)[0])
    timings["sampling"] = time.perf_counter() - t

    t = time.perf_counter()
    comp = np.asarray(samples.compute_point_cloud_distance(cloud), dtype=np.float64)
    timings["completeness"] = time.perf_counter() - t

    t = time.perf_counter()
    prec = [float(np.mean(err < th)) for th in thresholds]
    rec = [float(np.mean(comp < th)) for th in thresholds]
    result = {
        "open3d_version": o3d.__version__,
        "points_evaluated": int(inside.sum()),
        "points_cropped": int((~inside).sum()),
        "gt_samples": int(len(comp)),
        "err90_m": float(np.percentile(err, 90)),
        "err95_m": float(np.percentile(err, 95)),
        "mean_error_m": float(err.mean()),
        "completeness": rec,
        "precision": prec,
        "fscore": [2 * p * r / (p + r) if p + r > 0 else 0.0 for p, r in zip(prec, rec)],
        "average_distance_m": 0.5 * (float(err.mean()) + float(comp.mean())),
    }
    timings["stats"] = time.perf_counter() - t
    result["timings_s"] = timings
    with open(a.out, "w") as fh:
        json.dump(result, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
