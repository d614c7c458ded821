#!/usr/bin/env python3
"""Independent cross-check of `offsite evaluate` against Open3D.

Writes a small city (ground, boxes, a gabled roof) as the ground truth and three
reconstructions (a noisy partial point cloud with outliers and points outside the ROI;
the same cloud in another frame with --transform; a perturbed partial mesh), runs
`offsite evaluate` on each, and recomputes every reported figure with Open3D:
point-to-mesh distances with open3d.t.geometry.RaycastingScene.compute_distance,
point-to-point with open3d.geometry.KDTreeFlann, percentiles with numpy. Every figure
must agree to 1e-4 (metres, or fractions for shares). It also checks that the
ground-truth samples lie on the surface, inside the ROI, in the expected number and
spread uniformly by area.

Exit codes: 0 pass, 1 fail, 77 skip (Open3D not importable).
"""
import argparse
import json
import math
import os
import subprocess
import sys

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"SKIP: Open3D / numpy not importable ({e}); install python3-open3d")
    sys.exit(77)

TOL = 1e-4
failures = []
stats = {"checks": 0, "worst": 0.0, "worst_name": ""}


def check(name, ours, theirs, tol=TOL):
    stats["checks"] += 1
    if ours is None or theirs is None or not (abs(ours - theirs) <= tol):
        failures.append(f"{name}: offsite {ours} vs Open3D {theirs} (tol {tol})")
        return False
    if tol == TOL and abs(ours - theirs) > stats["worst"]:
        stats["worst"], stats["worst_name"] = abs(ours - theirs), name
    return True


# ---------------------------------------------------------------------------------------
# Geometry


def add_quad(v, f, a, b, c, d):
    i = len(v)
    v.extend([a, b, c, d])
    f.extend([[i, i + 1, i + 2], [i, i + 2, i + 3]])


def add_box(v, f, lo, hi):
    """Walls and roof of a box standing on z = lo[2] (no bottom)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    add_quad(v, f, (x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1))
    add_quad(v, f, (x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1))
    add_quad(v, f, (x1, y1, z0), (x0, y1, z0), (x0, y1, z1), (x1, y1, z1))
    add_quad(v, f, (x0, y1, z0), (x0, y0, z0), (x0, y0, z1), (x0, y1, z1))
    add_quad(v, f, (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1))


def add_gabled(v, f, lo, hi, ridge):
    """A house: four walls up to hi[2], a gable roof along x up to `ridge`."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    ym = 0.5 * (y0 + y1)
    add_quad(v, f, (x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1))
    add_quad(v, f, (x1, y1, z0), (x0, y1, z0), (x0, y1, z1), (x1, y1, z1))
    # gable ends: pentagons as a quad and a triangle
    add_quad(v, f, (x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1))
    i = len(v)
    v.extend([(x1, y0, z1), (x1, y1, z1), (x1, ym, ridge)])
    f.append([i, i + 1, i + 2])
    add_quad(v, f, (x0, y1, z0), (x0, y0, z0), (x0, y0, z1), (x0, y1, z1))
    i = len(v)
    v.extend([(x0, y1, z1), (x0, y0, z1), (x0, ym, ridge)])
    f.append([i, i + 1, i + 2])
    add_quad(v, f, (x0, y0, z1), (x1, y0, z1), (x1, ym, ridge), (x0, ym, ridge))
    add_quad(v, f, (x1, y1, z1), (x0, y1, z1), (x0, ym, ridge), (x1, ym, ridge))


def city():
    v, f = [], []
    add_quad(v, f, (0, 0, 0), (24, 0, 0), (24, 16, 0), (0, 16, 0))
    add_box(v, f, (3, 3, 0), (8, 9, 6))
    add_box(v, f, (11, 2, 0), (15, 6, 3.5))
    house = len(f)
    add_gabled(v, f, (14, 9, 0), (21, 13, 3), 5.2)
    return np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64), house


def triangle_areas(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def sample_surface(v, f, n, rng):
    areas = triangle_areas(v, f)
    tri = rng.choice(len(f), size=n, p=areas / areas.sum())
    u, w = rng.random(n), rng.random(n)
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    a, b, c = v[f[tri, 0]], v[f[tri, 1]], v[f[tri, 2]]
    return a + u[:, None] * (b - a) + w[:, None] * (c - a)


# ---------------------------------------------------------------------------------------
# PLY io (binary little endian)


def write_ply(path, points, faces=None):
    points = np.asarray(points, dtype="<f8")
    with open(path, "wb") as out:
        header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(points)}",
                  "property double x", "property double y", "property double z"]
        if faces is not None:
            header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
        header.append("end_header")
        out.write(("\n".join(header) + "\n").encode())
        out.write(points.tobytes())
        if faces is not None:
            rec = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
            rec["n"] = 3
            rec["i"] = faces
            out.write(rec.tobytes())


PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "<i2", "ushort": "<u2", "int": "<i4",
             "uint": "<u4", "float": "<f4", "double": "<f8", "float32": "<f4",
             "float64": "<f8", "uint8": "u1", "int32": "<i4"}


def read_ply_vertices(path):
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert header[1] == "format binary_little_endian 1.0", header[1]
    count, props = 0, []
    for line in header:
        t = line.split()
        if t[:2] == ["element", "vertex"]:
            count = int(t[2])
        elif t[0] == "property":
            props.append((t[2], PLY_TYPES[t[1]]))
    return np.frombuffer(data, dtype=np.dtype(props), count=count, offset=end)


# ---------------------------------------------------------------------------------------
# Open3D reference figures


def raycasting_scene(v, f):
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(v, np.float32)),
                        o3d.core.Tensor(np.asarray(f, np.uint32)))
    return scene


def mesh_distance(scene, points):
    q = o3d.core.Tensor(np.asarray(points, np.float32))
    return scene.compute_distance(q).numpy().astype(np.float64)


def nearest_point_distance(reference, queries):
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(reference, np.float64)))
    tree = o3d.geometry.KDTreeFlann(pcd)
    out = np.empty(len(queries))
    for i, q in enumerate(np.asarray(queries, np.float64)):
        _, _, d2 = tree.search_knn_vector_3d(q, 1)
        out[i] = math.sqrt(d2[0])
    return out


def compare_summary(tag, metrics_part, d, thresholds, percentiles):
    check(f"{tag} mean", metrics_part["mean_m"], float(np.mean(d)))
    check(f"{tag} max", metrics_part["max_m"], float(np.max(d)))
    for p in percentiles:
        key = f"{p:g}"
        check(f"{tag} p{key}", metrics_part["percentiles_m"][key], float(np.percentile(d, p)))
    shares = [float(np.mean(d < t)) for t in thresholds]
    for t, s_ours, s_ref in zip(thresholds, metrics_part["share_within_threshold"], shares):
        check(f"{tag} share<{t}", s_ours, s_ref)
    return shares


def crosscheck(label, metrics, error_ply, comp_ply, gt, rec_points, rec_mesh, roi):
    """Recomputes every figure of one run. rec_points: the reconstruction in the local frame
    (a cloud) or None for a mesh; rec_mesh: (v, f) or None."""
    thresholds = metrics["thresholds_m"]
    percentiles = metrics["options"]["percentiles"]
    gt_scene = raycasting_scene(*gt)
    # Error direction: which points were evaluated.
    err = read_ply_vertices(error_ply)
    err_xyz = np.stack([err["x"], err["y"], err["z"]], 1).astype(np.float64)
    if rec_points is not None:
        inside = ((rec_points[:, 0] >= roi[0]) & (rec_points[:, 1] >= roi[1]) &
                  (rec_points[:, 0] <= roi[2]) & (rec_points[:, 1] <= roi[3]))
        evaluated = rec_points[inside]
        check(f"{label} cropped count", metrics["roi_treatment"]["reconstruction_points_cropped"],
              int((~inside).sum()), 0)
        check(f"{label} evaluated count", len(err_xyz), len(evaluated), 0)
        if len(err_xyz) == len(evaluated):
            check(f"{label} error.ply positions", float(np.abs(err_xyz - evaluated).max()), 0.0, 1e-5)
        queries = evaluated
    else:
        # Mesh samples: they lie on the reconstructed surface and inside the ROI.
        rec_scene = raycasting_scene(*rec_mesh)
        check(f"{label} mesh samples on the surface", float(mesh_distance(rec_scene, err_xyz).max()),
              0.0, 1e-5)
        in_roi = ((err_xyz[:, 0] >= roi[0]) & (err_xyz[:, 1] >= roi[1]) &
                  (err_xyz[:, 0] <= roi[2]) & (err_xyz[:, 1] <= roi[3]))
        check(f"{label} mesh samples inside the ROI", int(in_roi.sum()), len(err_xyz), 0)
        queries = err_xyz
    d_err = mesh_distance(gt_scene, queries)
    check(f"{label} per-point error", float(np.abs(d_err - err["error"].astype(np.float64)).max()), 0.0)
    precision = compare_summary(f"{label} error", metrics["error"], d_err, thresholds, percentiles)

    # Completeness direction: the GT samples offsite drew.
    comp = read_ply_vertices(comp_ply)
    gt_samples = np.stack([comp["x"], comp["y"], comp["z"]], 1).astype(np.float64)
    check(f"{label} GT samples on the GT surface", float(mesh_distance(gt_scene, gt_samples).max()),
          0.0, 1e-5)
    inside = ((gt_samples[:, 0] >= roi[0]) & (gt_samples[:, 1] >= roi[1]) &
              (gt_samples[:, 0] <= roi[2]) & (gt_samples[:, 1] <= roi[3]))
    check(f"{label} GT samples inside the ROI", int(inside.sum()), len(gt_samples), 0)
    if rec_points is not None:
        d_comp = nearest_point_distance(rec_points, gt_samples)
    else:
        d_comp = mesh_distance(raycasting_scene(*rec_mesh), gt_samples)
    check(f"{label} per-sample completeness distance",
          float(np.abs(d_comp - comp["distance"].astype(np.float64)).max()), 0.0)
    recall = compare_summary(f"{label} completeness", metrics["completeness"], d_comp, thresholds,
                             percentiles)
    for k, t in enumerate(thresholds):
        tt = metrics["tanks_and_temples"][k]
        p, r = precision[k], recall[k]
        f = 2 * p * r / (p + r) if p + r > 0 else 0.0
        check(f"{label} precision@{t}", tt["precision"], p)
        check(f"{label} recall@{t}", tt["recall"], r)
        check(f"{label} completeness@{t}", metrics["completeness"]["completeness"][k], r)
        check(f"{label} F@{t}", tt["fscore"], f)
    check(f"{label} average distance", metrics["average_distance_m"],
          0.5 * (float(np.mean(d_err)) + float(np.mean(d_comp))))
    return gt_samples


def run_offsite(offsite, args, out):
    cmd = [offsite, "evaluate"] + args + ["--out", out, "--markdown"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        print(res.stderr)
        raise SystemExit(f"FAIL: {' '.join(cmd)} exited {res.returncode}")
    row = res.stdout.strip()
    assert row.startswith("| ") and row.count("\n") == 0, row
    with open(os.path.join(out, "metrics.json")) as fh:
        return json.load(fh)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--offsite", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    rng = np.random.default_rng(12)
    gt_v, gt_f, house = city()
    write_ply(os.path.join(a.work, "gt.ply"), gt_v, gt_f)
    roi = (1.0, 1.0, 22.0, 15.0)  # cuts the ground only: buildings lie inside
    scene = {"name": "crosscheck", "mesh": {"path": "gt.ply"},
             "roi": {"min": [roi[0], roi[1]], "max": [roi[2], roi[3]]}}
    scene_path = os.path.join(a.work, "scene.json")
    with open(scene_path, "w") as fh:
        json.dump(scene, fh)

    # A. Noisy partial cloud: GT samples west of x = 16 with 1 cm noise, 2 % outliers in
    # the volume, and a strip of points outside the ROI.
    pts = sample_surface(gt_v, gt_f, 120000, rng)
    pts = pts[pts[:, 0] < 16]
    pts = pts + rng.normal(0, 0.01, pts.shape)
    outliers = rng.uniform((0, 0, 0), (24, 16, 6), (len(pts) // 50, 3))
    outside = np.stack([np.full(300, -0.5), np.linspace(0, 16, 300), np.zeros(300)], 1)
    cloud = np.concatenate([pts, outliers, outside])
    write_ply(os.path.join(a.work, "cloud.ply"), cloud)
    gt_spacing = 0.05
    common = ["--thresholds", "0.02,0.05,0.1", "--gt-spacing", str(gt_spacing)]
    out_a = os.path.join(a.work, "a")
    m_a = run_offsite(a.offsite, [os.path.join(a.work, "cloud.ply"), scene_path] + common, out_a)
    gt_samples = crosscheck("cloud", m_a, os.path.join(out_a, "error.ply"),
                            os.path.join(out_a, "completeness.ply"), (gt_v, gt_f), cloud, None, roi)
    # Sample count and uniformity: area inside the ROI = ROI of ground + all building walls
    # and roofs; share per part ~ area share (binomial, 5 sigma).
    areas = triangle_areas(gt_v, gt_f)
    ground_in_roi = (roi[2] - roi[0]) * (roi[3] - roi[1])
    area_in_roi = ground_in_roi + areas[2:].sum()
    expected = area_in_roi / gt_spacing ** 2
    n = len(gt_samples)
    check("GT sample count", n, expected, 5 * math.sqrt(expected))
    on_ground = float(np.mean(np.abs(gt_samples[:, 2]) < 1e-6))
    share = ground_in_roi / area_in_roi
    check("GT samples on the ground (area share)", on_ground, share,
          5 * math.sqrt(share * (1 - share) / n))
    check("GT spacing reported", m_a["completeness"]["gt_spacing_m"], gt_spacing, 1e-12)

    # B. The same cloud in another frame, mapped back with --transform.
    ang = 0.4
    rot = np.array([[math.cos(ang), -math.sin(ang), 0], [math.sin(ang), math.cos(ang), 0], [0, 0, 1]])
    t = np.array([100.5, -20.25, 3.0])
    # file = R^T (p - t)  so that  p = R file + t
    moved = (cloud - t) @ rot
    write_ply(os.path.join(a.work, "moved.ply"), moved)
    mat = np.eye(4)
    mat[:3, :3], mat[:3, 3] = rot, t
    np.savetxt(os.path.join(a.work, "transform.txt"), mat, fmt="%.17g")
    out_b = os.path.join(a.work, "b")
    m_b = run_offsite(a.offsite, [os.path.join(a.work, "moved.ply"), scene_path, "--transform",
                                  os.path.join(a.work, "transform.txt")] + common, out_b)
    for part in ("error", "completeness"):
        for key, value in m_a[part]["percentiles_m"].items():
            check(f"transform {part} p{key}", m_b[part]["percentiles_m"][key], value, 1e-9)
    check("transform AvgD", m_b["average_distance_m"], m_a["average_distance_m"], 1e-9)
    crosscheck("transformed cloud", m_b, os.path.join(out_b, "error.ply"),
               os.path.join(out_b, "completeness.ply"), (gt_v, gt_f), moved @ rot.T + t, None, roi)

    # C. A mesh reconstruction: the city without the gabled house, raised by 1.5 cm, with
    # its ground tilted slightly.
    keep = np.arange(len(gt_f)) < house  # the house is the last triangles
    rec_v = gt_v.copy()
    rec_v[:, 2] += 0.015 + 0.002 * rec_v[:, 0] / 24
    rec_f = gt_f[keep]
    write_ply(os.path.join(a.work, "mesh.ply"), rec_v, rec_f)
    out_c = os.path.join(a.work, "c")
    m_c = run_offsite(a.offsite, [os.path.join(a.work, "mesh.ply"), scene_path, "--mesh-spacing",
                                  "0.06"] + common, out_c)
    if m_c["reconstruction"]["kind"] != "mesh":
        failures.append("mesh reconstruction not read as a mesh")
    crosscheck("mesh", m_c, os.path.join(out_c, "error.ply"), os.path.join(out_c, "completeness.ply"),
               (gt_v, gt_f), None, (rec_v, rec_f), roi)

    if failures:
        print("FAIL: offsite and Open3D disagree:")
        for f in failures:
            print("  " + f)
        return 1
    print(f"PASS: {stats['checks']} checks; every figure agrees with Open3D {o3d.__version__} "
          f"to {TOL} (largest difference {stats['worst']:.3g} in '{stats['worst_name']}'; "
          f"3 runs; {n} GT samples; cloud {len(cloud)} points)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
