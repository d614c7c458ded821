#!/usr/bin/python3
"""End-to-end tests of scripts/run_benchmark, resume, the nightly regression flag, the MVS
back-ends, the ranking under several reconstruction paths, coverage columns and the image
budget ablation."""
import contextlib
import io
import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
import unittest

SRC = os.environ.get("OFFSITE_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
BUILD = os.environ.get("OFFSITE_BUILD_DIR", os.path.join(SRC, "build"))
SCRIPTS = os.path.join(SRC, "scripts")
os.environ.setdefault("OFFSITE_BUILD_DIR", BUILD)  # for the harness modules imported below
sys.path.insert(0, SCRIPTS)
from harness import ablate, cli, jobs, mvs_backends, presets, summary  # noqa: E402
from harness.util import HarnessError  # noqa: E402


def offsite_has(command):
    return subprocess.run([os.path.join(BUILD, "offsite"), command, "--help"], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL).returncode == 0


def read_text(path):
    with open(path) as f:
        return f.read()


def read_json(path):
    with open(path) as f:
        return json.load(f)


def write_json(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(obj, f)


def fake_job(run_dir, spec, views, completeness, err90=0.05, thresholds=(0.2, 0.5, 0.75), coverage=None,
             classes=None):
    """A finished job's folder as the harness links it, from made-up stage outputs:
    job.json, plan/plan.json, evaluate/metrics.json and (when given) coverage/coverage.json."""
    job = os.path.join(run_dir, spec.scene_title, "%s-%s" % (spec.planner, spec.config))
    write_json(os.path.join(job, "job.json"), {"format_version": 1, "spec": spec.to_json(),
                                               "preset": presets.preset("quick"), "steps": {}, "revision": "test"})
    write_json(os.path.join(job, "plan", "plan.json"), {"counts": {"selected_views": views},
                                                        "path": {"length_m": 10.0 * views}})
    metrics = {"format_version": 1, "thresholds_m": list(thresholds),
               "completeness": {"completeness": list(completeness)},
               "error": {"percentiles_m": {"90": err90, "95": 2 * err90}}, "average_distance_m": err90,
               "reconstruction": {"points_read": 1000 * views}}
    if classes is not None:
        metrics["classes"] = classes
    write_json(os.path.join(job, "evaluate", "metrics.json"), metrics)
    if coverage is not None:
        write_json(os.path.join(job, "coverage", "coverage.json"), coverage)
    return job


def chromium():
    """The headless browser the report is checked in (Debian's chromium), None without one."""
    for name in ("chromium", "chromium-browser"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def saturated_share(png):
    """The share of a screenshot's pixels with a clear colour (saturation > 0.35, not dark):
    the report's pictures; its text and tables are grey."""
    import matplotlib.image
    import numpy as np
    img = matplotlib.image.imread(png)[:, :, :3]
    mx, mn = img.max(axis=2), img.min(axis=2)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-6), 0)
    return img.shape[:2], float(img.std()), float(((sat > 0.35) & (mx > 0.25)).mean())


def screenshot_report(test, browser, folder, png, profile, width=1600, height=2000):
    """folder/report.html in headless Chromium: a width x height screenshot to png that is
    not blank and shows the pictures' colours, and every picture loaded (the page marks one
    that fails). Returns the page's DOM after it ran. OFFSITE_REPORT_SCREENSHOT=FILE keeps
    a copy of the screenshot for a person to look at."""
    args = [browser, "--headless", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
            "--user-data-dir=%s" % profile, "--virtual-time-budget=8000", "--window-size=%d,%d" % (width, height)]
    if os.geteuid() == 0:
        args.append("--no-sandbox")  # Chromium refuses to run as root with its sandbox
    url = "file://" + os.path.join(os.path.abspath(folder), "report.html")
    r = subprocess.run(args + ["--screenshot=%s" % png, url], capture_output=True, text=True, timeout=300)
    test.assertEqual(r.returncode, 0, r.stderr[-2000:])
    size, spread, colour = saturated_share(png)
    test.assertEqual(size, (height, width))
    # Not blank: text, tables and the pictures' colours; a page whose pictures are missing is
    # grey text on white (under 1% coloured).
    test.assertGreater(spread, 0.08)
    test.assertGreater(colour, 0.10, "the pictures do not show")
    dom = subprocess.run(args + ["--dump-dom", url], capture_output=True, text=True, timeout=300)
    test.assertEqual(dom.returncode, 0, dom.stderr[-2000:])
    test.assertNotIn(' data-missing="', dom.stdout)
    test.assertNotIn('class="missing"', dom.stdout)
    if os.environ.get("OFFSITE_REPORT_SCREENSHOT"):
        shutil.copy(png, os.environ["OFFSITE_REPORT_SCREENSHOT"])
    return dom.stdout


def tiny_with_sparser_grids(folder):
    """`tiny` as a scene.json of its own (folder/tiny-ci/scene.json) whose grid baselines fly
    70/60% (oblique) and 70/70% (nadir) overlap instead of 80/70 and 80/80: 272 and 108
    images instead of 497 and 204, which keeps a whole loop of the three planners near five
    minutes on 2 cores. The offsite planner's plan is the same as on `tiny` itself."""
    with open(os.path.join(SRC, "scenes", "tiny", "scene.json")) as f:
        scene = json.load(f)
    scene["name"] = "tiny-ci"
    scene["planner"]["oblique"] = {"forward_overlap": 0.7, "side_overlap": 0.6}
    scene["planner"]["nadir"] = {"forward_overlap": 0.7, "side_overlap": 0.7}
    path = os.path.join(folder, "tiny-ci", "scene.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(scene, f)
    return path


def env_for(results):
    e = dict(os.environ)
    e["OFFSITE_RESULTS"] = results
    e["OFFSITE_BUILD_DIR"] = BUILD
    return e


class TmpDirTest(unittest.TestCase):
    """A test with a results folder of its own (self.tmp), removed afterwards."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="offsite_e2e_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_script(self, args, results=None, **kw):
        return subprocess.run([os.path.join(SCRIPTS, args[0])] + args[1:], env=env_for(results or self.tmp),
                              capture_output=True, text=True, **kw)


class HarnessTest(TmpDirTest):

    def test_RunBenchmarkQuick(self):
        # Under ctest ($OFFSITE_E2E_CLUSTER_DIR), this run is the first seed of the sweep of
        # cluster_test.py, in that sweep's folder: the sweep reuses its steps.
        shared = os.environ.get("OFFSITE_E2E_CLUSTER_DIR")
        if shared:
            shutil.rmtree(shared, ignore_errors=True)
        base = shared or self.tmp
        results = os.path.join(base, "results") if shared else self.tmp
        scene = tiny_with_sparser_grids(base)
        r = self.run_script(["run_benchmark", scene, "--preset", "quick", "--no-setup",
                             "--planners", "offsite,oblique,nadir", "--run-id", "e2e"], results)
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        run = os.path.join(results, "e2e")
        for f in ("summary.md", "summary.json", "report.html"):
            self.assertTrue(os.path.getsize(os.path.join(run, f)) > 100, f)
        with open(os.path.join(run, "summary.json")) as f:
            summary = json.load(f)
        rows = {r["planner"]: r for r in summary["rows"]}
        self.assertEqual(set(rows), {"offsite", "oblique", "nadir"})
        th = summary["meta"]["preset"]["thresholds_m"]
        for name, row in rows.items():
            self.assertEqual(row["status"], "done", name)
            self.assertGreater(row["views"], 4, name)
            self.assertGreater(row["path_m"], 10, name)
            # Loose but meaningful: the reconstruction is close to the truth and covers a
            # fair share of it at the largest (GSD-scaled) threshold.
            self.assertLess(row["err90"], 3 * th[-1], name)
            self.assertGreater(row["completeness"][-1], 0.2, name)
            self.assertLessEqual(row["completeness"][0], row["completeness"][-1])
            job = os.path.join(run, row["job"])
            for rel in ("plan/plan.json", "plan/views.json", "plan/path.json", "render/sparse/images.txt",
                        "mvs/fused.ply", "evaluate/metrics.json", "evaluate/error.png", "picture/plan.png"):
                self.assertTrue(os.path.exists(os.path.join(job, rel)), "%s: %s" % (name, rel))
        # The paper's planner needs far fewer images than the oblique pattern, and its
        # reconstruction still covers most of the surface (tiny, quick: 99 views against 272
        # at 70/60% overlap).
        self.assertLess(rows["offsite"]["views"], 0.5 * rows["oblique"]["views"])
        self.assertGreater(rows["offsite"]["completeness"][-1], 0.6)
        # More images from more directions: the oblique pattern is the more complete.
        self.assertGreater(rows["oblique"]["completeness"][-1], rows["nadir"]["completeness"][-1] - 0.02)
        self.assertIn("| tiny-ci | offsite |", read_text(os.path.join(run, "summary.md")))
        con = sqlite3.connect(os.path.join(results, "history.sqlite"))
        self.assertEqual(con.execute("SELECT COUNT(*) FROM jobs WHERE run_id='e2e'").fetchone()[0], 3)
        self.assertEqual(summary["meta"]["intermediates"], "pruned")
        self.assertGreater(summary["meta"]["pruned_gb"], 0)
        # What only later steps read is gone once the jobs are done; what reports read stays.
        nadir = os.path.join(run, rows["nadir"]["job"])
        for rel in ("render/images", "render/depth", "mvs/depth", "mvs/normal", "mvs/images"):
            self.assertFalse(os.path.exists(os.path.join(nadir, rel)), rel)
        self.assertIn("depth", read_json(os.path.join(nadir, "mvs", "pruned.json"))["pruned"])
        with open(os.path.join(nadir, "mvs", "fused.ply"), "rb") as f:
            fused = f.read()
        # A later step that reads the maps (a second fusion) makes them again first, the
        # render before them, from the commands their step.json recorded: the same bytes.
        r = self.run_script(["run_benchmark", scene, "--preset", "quick", "--no-setup",
                             "--planners", "nadir", "--fusion-min-views", "2", "--keep-intermediates",
                             "--no-coverage", "--run-id", "e2e-fv2", "--no-history"], results)
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        self.assertIn("restoring render-", r.stderr)
        self.assertIn("restoring mvs-", r.stderr)
        maps = os.path.join(results, "e2e-fv2", "tiny-ci", "nadir-detailed-e00-s0-fv2", "mvs-maps")
        self.assertEqual(os.path.realpath(maps), os.path.realpath(os.path.join(nadir, "mvs")))
        self.assertFalse(os.path.exists(os.path.join(maps, "pruned.json")))
        self.assertGreater(len(os.listdir(os.path.join(maps, "depth"))), 50)
        self.assertGreater(len(os.listdir(os.path.join(nadir, "render", "images"))), 50)
        with open(os.path.join(maps, "fused.ply"), "rb") as f:
            self.assertEqual(f.read(), fused)
        # The report stands alone: copied elsewhere with results/cache gone (moved aside here,
        # and back afterwards for the cluster sweep that reuses it), every picture it shows is
        # there (each job's plan, maps, distributions and coverage).
        moved = os.path.join(self.tmp, "moved", "e2e")
        os.makedirs(os.path.dirname(moved))
        subprocess.run(["cp", "-r", run, moved], check=True)
        cache = os.path.join(results, "cache")
        os.rename(cache, cache + ".aside")
        self.addCleanup(lambda: os.path.exists(cache + ".aside") and os.rename(cache + ".aside", cache))
        page = read_text(os.path.join(moved, "report.html"))
        shown = re.findall(r"<img src='([^']+)'", page)
        self.assertEqual(len(shown), 3 * (5 if offsite_has("coverage") else 4), shown)
        for src in shown:
            self.assertTrue(src.startswith("figures/"), src)
            with open(os.path.join(moved, src), "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", src)
        if chromium():  # and it shows in a browser (e2e/ReportScreenshot skips without one)
            screenshot_report(self, chromium(), moved, os.path.join(self.tmp, "report.png"),
                              os.path.join(self.tmp, "profile"), height=3000)
        # The maps state their colour scales, chosen from the data: the error's below the
        # largest threshold (tiny reconstructs within a few centimetres at quick).
        for name, row in rows.items():
            scales = row["color_scales"]
            self.assertLess(scales["error"]["max_m"], th[-1], name)
            self.assertIn("95th percentile of the error", scales["error"]["chosen"], name)
            self.assertIn("colour scale 0 to %g m: %s" % (scales["error"]["max_m"], scales["error"]["chosen"]), page)

    def test_Resume(self):
        args = [os.path.join(SCRIPTS, "run_benchmark"), "tiny", "--preset", "quick", "--no-setup",
                "--planners", "offsite", "--run-id", "resume", "--no-history"]
        p = subprocess.Popen(args, env=env_for(self.tmp), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             start_new_session=True)
        cache = os.path.join(self.tmp, "cache")
        deadline = time.time() + 600
        # Kill the run once the plan is finished and the render has started.
        while time.time() < deadline and p.poll() is None:
            done = [d for d in os.listdir(cache)] if os.path.isdir(cache) else []
            if any(d.startswith("plan-") and not d.endswith(".partial") for d in done) and \
               any(d.startswith("render-") for d in done):
                break
            time.sleep(0.2)
        self.assertIsNone(p.poll(), "the run finished before it could be interrupted")
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        finished = {d: os.path.getmtime(os.path.join(cache, d, "step.json"))
                    for d in os.listdir(cache) if os.path.exists(os.path.join(cache, d, "step.json"))}
        self.assertTrue(any(d.startswith("plan-") for d in finished))
        self.assertFalse(any(d.startswith("evaluate-") for d in finished))
        r = subprocess.run(args, env=env_for(self.tmp), capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        for d, mtime in finished.items():  # finished steps were not redone
            self.assertEqual(os.path.getmtime(os.path.join(cache, d, "step.json")), mtime, d)
        self.assertIn("%d reused" % len(finished), r.stderr)
        self.assertTrue(any(d.startswith("evaluate-") and not d.endswith(".partial") for d in os.listdir(cache)))
        self.assertFalse(any(d.endswith(".partial") for d in os.listdir(cache)))

    def test_NightlyRegression(self):
        db = os.path.join(self.tmp, "history.sqlite")
        args = ["nightly", "--scenes", "tiny", "--planners", "offsite", "--stop-after", "plan", "--no-ablation",
                "--no-setup", "--history", db]
        r = self.run_script(args + ["--date", "2026-01-02"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])  # first night: nothing to compare
        con = sqlite3.connect(db)
        (metrics,) = con.execute("SELECT metrics FROM jobs WHERE run_id='nightly/2026-01-02'").fetchone()
        row = json.loads(metrics)
        self.assertGreater(row["views"], 0)
        # Same code again: no regression.
        r = self.run_script(args + ["--date", "2026-01-03"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        # Doctor the history: pretend the previous night needed 30% fewer views and a shorter path.
        better = dict(row, views=int(row["views"] * 0.7), path_m=row["path_m"] * 0.7)
        con.execute("UPDATE jobs SET metrics=? WHERE run_id='nightly/2026-01-03'", (json.dumps(better),))
        con.commit()
        r = self.run_script(args + ["--date", "2026-01-04"])
        self.assertEqual(r.returncode, 3, r.stderr[-3000:])
        report = open(os.path.join(self.tmp, "nightly", "2026-01-04", "report.md")).read()
        self.assertIn("REGRESSION", report)
        self.assertIn("| views |", report)
        html = open(os.path.join(self.tmp, "nightly", "2026-01-04", "report.html")).read()
        self.assertIn("class='reg'", html)
        self.assertTrue(os.path.exists(os.path.join(self.tmp, "nightly", "2026-01-04", "trend_views.png")))
        # Pinning a baseline that is the same as tonight reports no baseline regression.
        r = self.run_script(["nightly", "--pin", "nightly/2026-01-02", "--history", db, "--no-setup"])
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_HeightsFromShadows(self):
        # The offsite chain: footprints of a 2D map, heights measured from the shadows of a
        # synthetic satellite image, a plan on that proxy: its own row in the report.
        r = self.run_script(["run_benchmark", "NY-1", "--planners", "offsite", "--heights", "truth,shadows",
                             "--stop-after", "plan", "--no-setup", "--no-history", "--run-id", "shadows"])
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        summary = json.load(open(os.path.join(self.tmp, "shadows", "summary.json")))
        rows = {r["planner"]: r for r in summary["rows"]}
        self.assertEqual(set(rows), {"offsite", "offsite (heights from shadows)"})
        shadow = rows["offsite (heights from shadows)"]
        self.assertEqual(shadow["config"], "shadows-s0")
        job = os.path.join(self.tmp, "shadows", shadow["job"])
        heights = json.load(open(os.path.join(job, "heights", "heights.json")))
        proxy = json.load(open(os.path.join(job, "proxy", "proxy.json")))
        self.assertGreaterEqual(len(proxy["buildings"]), 25)  # NY-1 has 30; a few may lack a shadow
        # Measured heights, not the truth: they differ, but not wildly (NY-1: 10 to 79 m).
        tops = [max(l["z_top_m"] for l in b["layers"]) for b in proxy["buildings"]]
        self.assertTrue(all(3 < t < 120 for t in tops), tops)
        self.assertIn("buildings", heights)
        self.assertGreater(shadow["views"], 0.5 * rows["offsite"]["views"])
        self.assertLess(shadow["views"], 1.5 * rows["offsite"]["views"])
        self.assertIn("| offsite (heights from shadows) |", open(os.path.join(self.tmp, "shadows", "summary.md")).read())

    def test_EmitAndCollect(self):
        # The job list a cluster runs: each line is one job writing into the same folders;
        # collect then makes the summary of all of them.
        r = self.run_script(["run_benchmark", "tiny", "--planners", "offsite,nadir", "--seeds", "0,1",
                             "--stop-after", "plan", "--emit", "parallel", "--no-setup", "--run-id", "cl"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        with open(os.path.join(self.tmp, "cl", "jobs.txt")) as f:
            lines = [l for l in f.read().splitlines() if l.strip()]
        self.assertEqual(len(lines), 4)
        for line in lines:  # as GNU parallel or a Slurm array task would run them
            self.assertTrue(line.startswith("OFFSITE_RESULTS="), line)
            p = subprocess.run(["bash", "-c", line], env=env_for(self.tmp), capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        r = self.run_script(["collect", os.path.join(self.tmp, "cl"), "--no-history"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        with open(os.path.join(self.tmp, "cl", "summary.json")) as f:
            rows = json.load(f)["rows"]
        self.assertEqual(sorted((r["planner"], r["seed"]) for r in rows),
                         [("nadir", 0), ("nadir", 1), ("offsite", 0), ("offsite", 1)])
        self.assertTrue(all(r["views"] > 0 for r in rows))

    def test_Ceiling(self):
        # Under a 40 m ceiling the offsite plan of tiny keeps every view and leg below it; the
        # nadir grid's one altitude (tallest building + clearance, 46.9 m) is refused, the
        # other job goes on.
        r = self.run_script(["run_benchmark", "tiny", "--planners", "offsite,nadir", "--max-altitude", "40",
                             "--stop-after", "plan", "--no-setup", "--run-id", "ceil", "--no-history"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("above the altitude ceiling 40.0 m", r.stderr)
        job = os.path.join(self.tmp, "ceil", "tiny", "offsite-detailed-e00-s0-c40")
        with open(os.path.join(job, "plan", "plan.json")) as f:
            plan = json.load(f)
        self.assertEqual(plan["parameters"]["nofly"]["max_altitude_m"], 40)
        self.assertTrue(plan["safety"]["ok"])  # core's independent check, ceiling included
        with open(os.path.join(job, "plan", "views.json")) as f:
            views = json.load(f)["views"]
        with open(os.path.join(job, "plan", "path.json")) as f:
            legs = json.load(f)["legs"]
        self.assertGreater(len(views), 20)
        self.assertLessEqual(max(v["position"][2] for v in views), 40.0)
        self.assertLessEqual(max(w[2] for l in legs for w in l["waypoints"]), 40.0)
        self.assertGreater(plan["candidate_views"]["under_ceiling"], 0)  # tiny's roof views stand higher
        r = self.run_script(["run_benchmark", "tiny", "--max-altitude", "-3", "--no-setup"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("argument --max-altitude: '-3' must be >= 0", r.stderr)
        self.assertEqual(r.returncode, 2)

    def test_CacheKeyCode(self):
        """Cache keys carry the binary's code: two builds of the same code at different commits
        (the revision string differs) share it; a change of code does not; the cache folder of
        a step follows it."""
        from harness import util

        def fake(name, rev, code):
            path = os.path.join(self.tmp, name)
            with open(path, "w") as f:
                f.write("#!/bin/sh\necho offsite %s\n# %s\n" % (rev, code))
            os.chmod(path, 0o755)
            return path
        a = fake("a", "0123456789ab", "code one")
        b = fake("b", "ba9876543210", "code one")
        c = fake("c", "0123456789ab", "code two")
        self.assertEqual(util.code_identity(a), util.code_identity(b))
        self.assertNotEqual(util.code_identity(a), util.code_identity(c))
        self.assertNotEqual(util.sha256_file(a), util.sha256_file(b))
        # The real binary: its identity is not its plain hash (the revision is blanked).
        self.assertNotEqual(util.code_identity(util.OFFSITE), util.sha256_file(util.OFFSITE))

    def test_BadInput(self):
        r = self.run_script(["run_benchmark", "no-such-scene", "--preset", "quick", "--no-setup",
                             "--planners", "offsite", "--run-id", "bad", "--no-history"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no-such-scene", r.stderr)
        r = self.run_script(["run_benchmark", "tiny", "--planners", "magic", "--no-setup"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("unknown planner 'magic'", r.stderr)
        r = self.run_script(["run_benchmark", "tiny", "--preset", "huge", "--no-setup"])
        self.assertNotEqual(r.returncode, 0)
        # Two scene.json paths whose scenes have one name would share their job folders.
        paths = []
        for d in ("a", "b"):
            os.makedirs(os.path.join(self.tmp, d))
            paths.append(os.path.join(self.tmp, d, "scene.json"))
            shutil.copy(os.path.join(SRC, "scenes", "tiny", "scene.json"), paths[-1])
        r = self.run_script(["run_benchmark"] + paths + ["--no-setup", "--stop-after", "proxy"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("both called 'tiny'", r.stderr)

    # ------------------------------------------------------------------ MVS back-ends
    def test_MvsRegistry(self):
        listed = "builtin, colmap-fusion, colmap-sparse, external:DIR"
        self.assertEqual(", ".join(mvs_backends.names()), listed)
        with self.assertRaises(HarnessError) as e:
            mvs_backends.resolve("magic")
        self.assertIn("unknown --mvs 'magic' (registered back-ends: %s)" % listed, str(e.exception))
        with self.assertRaises(HarnessError) as e:
            mvs_backends.resolve("external")
        self.assertIn("external:DIR", str(e.exception))
        with self.assertRaises(HarnessError):
            mvs_backends.resolve("builtin:x")
        # A back-end is one function and one registration line.
        mvs_backends.register("copy", lambda ctx: mvs_backends.MvsOutput(ctx.render_dir, "x.ply"), "test")
        try:
            b, arg = mvs_backends.resolve("copy")
            out = b.run(mvs_backends.MvsContext(None, jobs.JobSpec("tiny"), {}, "/r"))
            self.assertEqual((out.step_dir, out.cloud, arg), ("/r", "x.ply", ""))
            self.assertIn("copy", mvs_backends.names())
        finally:
            del mvs_backends.REGISTRY["copy"]
        # Without COLMAP, a clear error before any job runs.
        which = mvs_backends.shutil.which
        mvs_backends.shutil.which = lambda name: None
        try:
            for name in ("colmap-fusion", "colmap-sparse"):
                with self.assertRaises(HarnessError) as e:
                    mvs_backends.check(name)
                self.assertIn("`colmap` is not on PATH", str(e.exception))
            mvs_backends.check("builtin")
        finally:
            mvs_backends.shutil.which = which
        # The command line: the error lists the names, nothing is written.
        r = self.run_script(["run_benchmark", "tiny", "--mvs", "builtin,magic", "--no-setup", "--run-id", "x"])
        self.assertEqual(r.returncode, 1)
        self.assertIn("registered back-ends: %s" % listed, r.stderr)
        self.assertEqual(os.listdir(self.tmp), [])
        # A comma list: one job per back-end, its own name. A cluster task is one planner and
        # setting with every back-end (its jobs share the render and the MVS run).
        r = self.run_script(["run_benchmark", "tiny", "--planners", "offsite,nadir", "--mvs", "builtin,colmap-fusion",
                             "--stop-after", "plan", "--emit", "parallel", "--no-setup", "--run-id", "m"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        lines = read_text(os.path.join(self.tmp, "m", "jobs.txt")).splitlines()
        self.assertEqual(len(lines), 2)
        self.assertTrue(all("--mvs builtin,colmap-fusion" in l for l in lines), lines)
        tasks = read_json(os.path.join(self.tmp, "m", "cluster", "manifest.json"))["tasks"]
        self.assertEqual([[j["name"] for j in t["jobs"]] for t in tasks],
                         [["tiny/%s-detailed-e00-s0" % p, "tiny/%s-detailed-e00-s0-colmap-fusion" % p]
                          for p in ("offsite", "nadir")])
        specs = cli.build_specs(cli_args(["tiny", "--mvs", "builtin,colmap-fusion"]))
        self.assertEqual([s.config for s in specs], ["detailed-e00-s0", "detailed-e00-s0-colmap-fusion"] * 3)
        self.assertEqual(len(set(s.setting for s in specs)), 1)

    def test_FusionMinViews(self):
        for bad in ("0", "11", "x", "2.5"):
            for cmd in (["run_benchmark", "tiny", "--planners", "offsite"], ["ablate", "budget", "tiny"]):
                r = self.run_script(cmd + ["--fusion-min-views", bad, "--no-setup", "--run-id", "fv"])
                self.assertEqual(r.returncode, 1, (bad, cmd, r.stderr))
                self.assertIn("error: --fusion-min-views %s: " % bad, r.stderr)
                self.assertIn("2 to 10", r.stderr)
                self.assertEqual(os.listdir(self.tmp), [], (bad, cmd))  # nothing written
        r = self.run_script(["run_benchmark", "tiny", "--mvs", "colmap-sparse", "--fusion-min-views", "2",
                             "--no-setup"])
        self.assertEqual(r.returncode, 1)
        self.assertIn("applies to the built-in MVS back-ends", r.stderr)
        # In the job's name, the MVS options and the step key; absent, the key is the one
        # earlier runs cached under.
        preset = presets.preset("quick")
        calls = []

        class FakeRunner:
            def step(self, kind, args_fn, key, reads=(), **kw):
                calls.append((kind, key, args_fn(self.out)))
                return "/cache/%s-%d" % (kind, len(calls))

        fr = FakeRunner()
        fr.out = os.path.join(self.tmp, "out")
        os.makedirs(fr.out)
        # A fusion minimum fuses the maps of the job without one again (offsite fuse): one
        # depth-map run for every fusion setting.
        for n in (0, 2, 3):
            calls.clear()
            spec = jobs.JobSpec("tiny", preset="quick", fusion_min_views=n)
            out = mvs_backends.run(fr, spec, preset, "/render")
            self.assertEqual(calls[0][0], "mvs")
            self.assertEqual(calls[0][1]["options"], {"write_workspace": False})
            if not n:
                self.assertEqual(len(calls), 1)
                self.assertEqual(out.cloud, "/cache/mvs-1/fused.ply")
                continue
            self.assertEqual([c[0] for c in calls], ["mvs", "fuse"])
            self.assertEqual(calls[1][1], {"min_views": n})
            self.assertEqual(calls[1][2], ["fuse", "/cache/mvs-1", "--min-views", str(n), "--out", fr.out])
            self.assertEqual(out.cloud, "/cache/fuse-2/fused.ply")
            self.assertEqual(out.extra_steps, {"mvs-maps": "/cache/mvs-1"})
        self.assertEqual(jobs.JobSpec("tiny", fusion_min_views=2).config, "detailed-e00-s0-fv2")
        self.assertEqual(jobs.JobSpec("tiny", fusion_min_views=2).recon_path, "builtin (fusion min_views 2)")
        self.assertEqual(jobs.JobSpec("tiny").config, "detailed-e00-s0")
        # colmap-fusion: the workspace variant is a step of its own (write_workspace in its key).
        if shutil.which("colmap"):
            calls.clear()
            out = mvs_backends.run(fr, jobs.JobSpec("tiny", mvs="colmap-fusion", fusion_min_views=2), preset, "/r")
            self.assertEqual([c[0] for c in calls], ["mvs", "colmap-fusion"])
            self.assertEqual(calls[0][1]["options"], {"write_workspace": True, "fusion": {"min_views": 2}})
            self.assertIn("COLMAP", calls[1][1]["colmap_version"])
            self.assertEqual(calls[1][2][:2], ["stereo_fusion", "--workspace_path"])
            self.assertTrue(out.cloud.endswith("/colmap_fused.ply"))
            self.assertEqual(list(out.extra_steps), ["mvs-workspace"])
        # Two values: jobs side by side.
        specs = cli.build_specs(cli_args(["tiny", "--planners", "offsite", "--fusion-min-views", "2,3"]))
        self.assertEqual([s.config for s in specs], ["detailed-e00-s0-fv2", "detailed-e00-s0-fv3"])

    def test_RankingTable(self):
        run = os.path.join(self.tmp, "rank")
        comp = {  # path -> planner -> completeness per threshold
            ("builtin", 0): {"offsite": [0.5, 0.8, 0.9], "oblique": [0.6, 0.7, 0.95], "nadir": [0.3, 0.5, 0.6]},
            ("builtin", 2): {"offsite": [0.55, 0.85, 0.92], "oblique": [0.65, 0.75, 0.96], "nadir": [0.35, 0.5, 0.6]},
            ("colmap-fusion", 0): {"offsite": [0.7, 0.8, 0.9], "oblique": [0.6, 0.7, 0.95], "nadir": [0.3, 0.5, 0.6]},
        }
        for (mvs, fv), planners in comp.items():
            for planner, c in planners.items():
                fake_job(run, jobs.JobSpec("tiny", planner=planner, preset="quick", mvs=mvs, fusion_min_views=fv),
                         100, c)
        fake_job(run, jobs.JobSpec("tiny", planner="min-only", preset="quick"), 90, [0.1, 0.2, 0.3])  # builtin only
        fake_job(run, jobs.JobSpec("tiny", planner="offsite", seed=1, preset="quick"), 90, [0.1, 0.2, 0.3])
        r = self.run_script(["collect", run, "--no-history"])
        self.assertEqual(r.returncode, 0, r.stderr)
        out = read_json(os.path.join(run, "summary.json"))
        self.assertEqual(len(out["rankings"]), 1)  # seed 1 has one path only
        g = out["rankings"][0]
        self.assertEqual(g["setting"], "detailed-e00-s0")
        self.assertEqual(g["paths"], ["builtin", "builtin (fusion min_views 2)", "colmap-fusion"])
        self.assertEqual(g["planners"], ["nadir", "oblique", "offsite"])
        self.assertEqual(g["left_out"], ["min-only"])
        self.assertEqual(g["orders"]["builtin"], ["oblique > offsite > nadir", "offsite > oblique > nadir",
                                                  "oblique > offsite > nadir"])
        self.assertEqual(g["orders"]["colmap-fusion"][0], "offsite > oblique > nadir")
        self.assertEqual(g["same_per_threshold"], [False, True, True])
        self.assertFalse(g["same"])
        md = read_text(os.path.join(run, "summary.md"))
        self.assertIn("| Path | Comp <0.2 m | Comp <0.5 m | Comp <0.75 m |", md)
        self.assertIn("| colmap-fusion | offsite > oblique > nadir | offsite > oblique > nadir | "
                      "oblique > offsite > nadir |", md)
        self.assertIn("| **order** | **differs** | **same** | **same** |", md)
        self.assertIn("tiny, detailed-e00-s0: the order differs between paths", md)
        self.assertIn("differs", read_text(os.path.join(run, "report.html")))
        # Ties are one rank; one path alone gives no table.
        self.assertEqual(summary.order_text(summary._order([("a", 0.5), ("b", 0.5), ("c", 0.7)])), "c > a = b")
        rows = [summary.job_row(os.path.join(run, "tiny", d)) for d in ("offsite-detailed-e00-s0", "nadir-detailed-e00-s0")]
        self.assertEqual(summary.rankings(rows), [])
        # Several runs' folders collected into one summary.
        other = os.path.join(self.tmp, "other")
        fake_job(other, jobs.JobSpec("tiny", planner="offsite", seed=1, preset="quick", mvs="colmap-fusion"),
                 90, [0.2, 0.3, 0.4])
        fake_job(other, jobs.JobSpec("tiny", planner="nadir", seed=1, preset="quick", mvs="colmap-fusion"),
                 90, [0.1, 0.35, 0.5])
        fake_job(other, jobs.JobSpec("tiny", planner="nadir", seed=1, preset="quick"), 90, [0.2, 0.4, 0.1])
        both = os.path.join(self.tmp, "both")
        r = self.run_script(["collect", run, other, "--out", both, "--no-history"])
        self.assertEqual(r.returncode, 0, r.stderr)
        out = read_json(os.path.join(both, "summary.json"))
        self.assertEqual(len(out["rows"]), 14)
        s1 = [g for g in out["rankings"] if g["setting"] == "detailed-e00-s1"]
        self.assertEqual(len(s1), 1)
        self.assertEqual(s1[0]["orders"]["builtin"], ["nadir > offsite", "nadir > offsite", "offsite > nadir"])
        self.assertEqual(s1[0]["same_per_threshold"], [False, True, False])

    def test_CoverageColumns(self):
        run = os.path.join(self.tmp, "cov")
        shares = {"seen_1": 0.95, "seen_2": 0.9, "seen_3": 0.8, "parallax_5_60": 0.85, "h_gt": 0.7}
        cov = {"format_version": 1, "samples": 1000, "shares": shares, "area_shares": shares,
               "classes": {c: {"samples": 250, "shares": shares} for c in ("ground", "roof", "wall_low", "wall_high")},
               "cells": {"observable_reconstructed": 0.8, "observable_missed": 0.1, "unobservable_reconstructed": 0.04,
                         "unobservable_missed": 0.06},
               "cells_by_class": {}, "threshold_m": 0.5}
        classes = {"roof": {"samples": 300, "completeness": [0.5, 0.9, 0.95], "error_90_m": 0.1},
                   "wall_low": {"samples": 300, "completeness": [0.2, 0.4, 0.6]}}
        fake_job(run, jobs.JobSpec("tiny", planner="offsite", preset="quick"), 99, [0.6, 0.8, 0.9], coverage=cov,
                 classes=classes)
        fake_job(run, jobs.JobSpec("tiny", planner="nadir", preset="quick"), 204, [0.5, 0.7, 0.8])  # an older cache
        r = self.run_script(["collect", run, "--no-history"])
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = {r["planner"]: r for r in read_json(os.path.join(run, "summary.json"))["rows"]}
        self.assertEqual(rows["offsite"]["coverage"]["seen_2"], 0.9)
        self.assertEqual(rows["offsite"]["coverage"]["unobservable_missed"], 0.06)
        self.assertEqual(rows["offsite"]["class_completeness"], {"roof": 0.9, "wall_low": 0.4})
        self.assertEqual(rows["offsite"]["coverage_detail"]["classes"]["roof"]["samples"], 250)
        self.assertIsNone(rows["nadir"]["coverage"])
        self.assertEqual(rows["nadir"]["class_completeness"], {})
        md = read_text(os.path.join(run, "summary.md"))
        self.assertIn("## Coverage", md)
        self.assertIn("| Seen >=2 views (%) | Parallax pair 5-60 deg (%) | h_GT (%) |", md)
        self.assertIn("Comp roof <0.5 m (%) | Comp wall_low <0.5 m (%) |", md)
        self.assertIn("| 90.00 | 85.00 | 70.00 | 80.00 | 10.00 | 4.00 | 6.00 | 90.00 | 40.00 |", md)
        self.assertIn("| - | - | - | - | - | - | - | - | - |", md)
        html = read_text(os.path.join(run, "report.html"))
        self.assertIn("Seen &gt;=2 views (%)", html)
        # Without any coverage: no section, no error.
        bare = os.path.join(self.tmp, "bare")
        fake_job(bare, jobs.JobSpec("tiny", planner="nadir", preset="quick"), 204, [0.5, 0.7, 0.8])
        r = self.run_script(["collect", bare, "--no-history"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("## Coverage", read_text(os.path.join(bare, "summary.md")))

    def test_CoverageStep(self):
        # The coverage step's wiring, with a stand-in `offsite coverage` (the real binary for
        # everything else) and a cloud from outside (--mvs external:DIR: no MVS to wait for):
        # what it is given, where its output goes, what the summary shows of it.
        fake_build = os.path.join(self.tmp, "fake-build")
        os.makedirs(fake_build)
        script = os.path.join(fake_build, "coverage.py")
        with open(script, "w") as f:
            f.write(FAKE_COVERAGE)
        with open(os.path.join(fake_build, "offsite"), "w") as f:
            f.write('#!/bin/bash\nif [ "$1" = coverage ]; then exec /usr/bin/python3 %s "$@"; fi\nexec %s "$@"\n'
                    % (script, os.path.join(BUILD, "offsite")))
        os.chmod(os.path.join(fake_build, "offsite"), 0o755)
        ext = os.path.join(self.tmp, "ext")
        os.makedirs(ext)
        write_ground_cloud(os.path.join(ext, "fused.ply"))
        env = dict(env_for(self.tmp), OFFSITE_BUILD_DIR=fake_build)
        args = [os.path.join(SCRIPTS, "run_benchmark"), "tiny", "--planners", "offsite", "--views", "20", "--preset",
                "quick", "--mvs", "external:" + ext, "--no-setup", "--no-history", "--run-id", "cov"]
        r = subprocess.run(args, env=env, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        run = os.path.join(self.tmp, "cov")
        (row,) = read_json(os.path.join(run, "summary.json"))["rows"]
        job = os.path.join(run, row["job"])
        cov = read_json(os.path.join(job, "coverage", "coverage.json"))
        given = cov["given"]  # what the stand-in was called with
        self.assertEqual(given["scene"], "tiny")
        for flag, step in (("plan", "plan"), ("--render-dir", "render"), ("--evaluation", "evaluate")):
            self.assertEqual(os.path.realpath(given[flag]), os.path.realpath(os.path.join(job, step)), flag)
        self.assertEqual(given["seen"], ["views.json", "images.txt", "metrics.json"])
        self.assertEqual(row["coverage"]["seen_2"], 0.75)
        self.assertEqual(row["coverage"]["observable_missed"], 0.2)
        self.assertEqual(read_json(os.path.join(job, "coverage", "step.json"))["kind"], "coverage")
        md = read_text(os.path.join(run, "summary.md"))
        self.assertIn("## Coverage", md)
        self.assertIn("| tiny | offsite | detailed-e00-s0-v20-external | 75.00 | 60.00 | 50.00 | 30.00 | 20.00 |", md)
        # --no-coverage: no step, no link, no coverage figures (the evaluator's per-class
        # completeness, from metrics.json, still shows in the section).
        r = subprocess.run(args + ["--no-coverage"], env=env, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        self.assertFalse(os.path.lexists(os.path.join(job, "coverage")))
        (row,) = read_json(os.path.join(run, "summary.json"))["rows"]
        self.assertIsNone(row["coverage"])
        self.assertIn("| tiny | offsite | detailed-e00-s0-v20-external | - | - | - | - | - | - | - |",
                      read_text(os.path.join(run, "summary.md")))

    # ------------------------------------------------------------------ the budget ablation
    def test_BudgetSettings(self):
        off = ablate.budget_settings("offsite", 99)
        self.assertEqual([s["views"] for s in off], [59, 79, 99, 124, 149])
        self.assertEqual([s["views"] for s in ablate.budget_settings("offsite+", 120)], [72, 96, 120, 150, 180])
        # A budget above the candidate count is every candidate (once).
        capped = ablate.budget_settings("offsite+", 120, 160)
        self.assertEqual([s["views"] for s in capped], [72, 96, 120, 150, 160])
        self.assertEqual(capped[-1]["setting"], "1.50 x 120 views (all 160 candidates)")
        self.assertEqual([s["views"] for s in ablate.budget_settings("offsite", 100, 120)], [60, 80, 100, 120])
        obl = ablate.budget_settings("oblique")
        self.assertEqual([json.loads(s["planner_options"]) for s in obl], [
            {"oblique": {"forward_overlap": f, "side_overlap": sd}}
            for f, sd in ((0.6, 0.5), (0.7, 0.6), (0.8, 0.7), (0.85, 0.8))])
        nad = ablate.budget_settings("nadir")
        self.assertEqual([json.loads(s["planner_options"])["nadir"]["side_overlap"] for s in nad], [0.7, 0.8, 0.85])
        self.assertEqual(len(ablate.budget_settings("offsite", 3)), 4)  # 0.6 x 3 and 0.8 x 3 both round to 2
        for bad in (("offsite", None), ("candidates", None)):
            with self.assertRaises(HarnessError):
                ablate.budget_settings(*bad)
        spec = jobs.JobSpec("tiny", planner="oblique", planner_options=obl[0]["planner_options"])
        self.assertEqual(spec.config, "detailed-e00-s0-f60s50")
        # The table and the plot from made-up step outputs (coverage on some jobs only).
        run = os.path.join(self.tmp, "budget")
        budget, rows = {}, []
        shares = {"seen_1": 0.9, "seen_2": 0.8, "seen_3": 0.7, "parallax_5_60": 0.75, "h_gt": 0.6}
        for family, sts in (("offsite", off), ("oblique", obl), ("nadir", nad)):
            for k, st in enumerate(sts):
                spec = jobs.JobSpec("tiny", planner=family, preset="quick", views=st.get("views", 0),
                                    planner_options=st.get("planner_options", ""))
                n = st.get("views") or 100 * (k + 1)
                cov = {"shares": dict(shares, seen_2=0.5 + 0.1 * k)} if family != "nadir" else None
                job = fake_job(run, spec, n, [0.3 + 0.05 * k, 0.5 + 0.05 * k, 0.6 + 0.05 * k], err90=0.1 - 0.01 * k,
                               coverage=cov)
                rows.append(summary.job_row(job))
                budget[spec.name] = dict(st, planner=family, order=k, own_views=99 if family == "offsite" else None)
        meta = {"preset": presets.preset("quick"), "revision": "test", "failed": []}
        with contextlib.redirect_stdout(io.StringIO()):  # it prints the table, as the command does
            ablate.write_budget(run, rows, meta, ["tiny"], budget)
        md = read_text(os.path.join(run, "ablation.md"))
        self.assertIn("| Planner | Setting | Images | Comp <0.2 m (%) | Comp <0.5 m (%) | Comp <0.75 m (%) | "
                      "Err 90% (m) | Seen >=2 views (%) | Parallax pair (%) | h_GT (%) |", md)
        self.assertIn("| offsite | 1.25 x 99 views | 124 | 45.00 | 65.00 | 75.00 | 0.070 | 80.00 | 75.00 | 60.00 |", md)
        self.assertIn("| oblique | overlap 85/80 % | 400 | 45.00 | 65.00 | 75.00 | 0.070 | 80.00 |", md)
        self.assertIn("| nadir | overlap 70/70 % | 100 | 30.00 | 50.00 | 60.00 | 0.100 | - | - | - |", md)
        out = read_json(os.path.join(run, "ablation.json"))
        self.assertEqual(len(out["groups"]), 12)
        self.assertEqual([g["planner"] for g in out["groups"]], ["offsite"] * 5 + ["oblique"] * 4 + ["nadir"] * 3)
        self.assertEqual(out["groups"][5]["overlaps"], [0.6, 0.5])
        with open(os.path.join(run, "budget.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_BudgetPlan(self):
        # The whole ablation planned (no MVS): offsite's budgets from its own count, the
        # grids' overlaps passed to the planner; more overlap, more images.
        r = self.run_script(["ablate", "budget", "tiny", "--preset", "quick", "--stop-after", "plan", "--no-setup",
                             "--no-history", "--run-id", "b"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        out = read_json(os.path.join(self.tmp, "b", "ablation.json"))
        fam = {}
        for g in out["groups"]:
            fam.setdefault(g["planner"], []).append(g)
        self.assertEqual({k: len(v) for k, v in fam.items()}, {"offsite": 5, "offsite+": 5, "oblique": 4, "nadir": 3})
        for family in ("offsite", "offsite+"):
            own = fam[family][0]["own_views"]
            self.assertGreater(own, 20)
            for g in fam[family]:
                self.assertEqual(g["images"], g["views_requested"], g)
            self.assertEqual(fam[family][2]["images"], own)
        # offsite+ keeps more views than offsite (its view floor), both from their own plans.
        self.assertGreater(fam["offsite+"][0]["own_views"], fam["offsite"][0]["own_views"])
        for k in ("oblique", "nadir"):
            images = [g["images"] for g in fam[k]]
            self.assertEqual(images, sorted(set(images)), (k, images))
        # The overlaps reached the planner.
        job = os.path.join(self.tmp, "b", fam["nadir"][0]["job"])
        self.assertEqual(read_json(os.path.join(job, "plan", "planner_options.json")),
                         {"nadir": {"forward_overlap": 0.7, "side_overlap": 0.7}})
        self.assertTrue(os.path.exists(os.path.join(self.tmp, "b", "budget.png")))
        # --planners restricts (and reuses the cache).
        r = self.run_script(["ablate", "budget", "tiny", "--preset", "quick", "--stop-after", "plan", "--no-setup",
                             "--no-history", "--run-id", "b2", "--planners", "nadir"])
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        out = read_json(os.path.join(self.tmp, "b2", "ablation.json"))
        self.assertEqual([g["planner"] for g in out["groups"]], ["nadir"] * 3)
        self.assertIn("0 failed", r.stderr)
        r = self.run_script(["ablate", "budget", "tiny", "--planners", "candidates", "--no-setup"])
        self.assertEqual(r.returncode, 1)
        self.assertIn("not a budget planner family", r.stderr)

    # ------------------------------------------------------------------ a real second path
    @unittest.skipIf(shutil.which("colmap") is None, "colmap is not installed: colmap-fusion needs COLMAP")
    def test_ColmapFusion(self):
        # The built-in maps fused by COLMAP next to the built-in fusion, on one plan and one
        # render (40 views of tiny at the quick preset: two MVS runs, minutes on 2 cores).
        r = self.run_script(["run_benchmark", "tiny", "--preset", "quick", "--no-setup", "--planners", "offsite",
                             "--views", "40", "--mvs", "builtin,colmap-fusion", "--run-id", "cf", "--no-history"])
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        run = os.path.join(self.tmp, "cf")
        out = read_json(os.path.join(run, "summary.json"))
        rows = {r["mvs"]: r for r in out["rows"]}
        self.assertEqual(set(rows), {"builtin", "colmap-fusion"})
        th = out["meta"]["preset"]["thresholds_m"]
        for name, row in rows.items():
            self.assertEqual(row["status"], "done", name)
            self.assertEqual(row["views"], 40)
            self.assertLess(row["err90"], 3 * th[-1], name)
            self.assertGreater(row["completeness"][-1], 0.2, name)
        # One setting under two paths: what the ranking table groups (one planner: no table).
        self.assertEqual(rows["builtin"]["setting"], rows["colmap-fusion"]["setting"])
        self.assertEqual(out["rankings"], [])
        job = os.path.join(run, rows["colmap-fusion"]["job"])
        self.assertTrue(job.endswith("offsite-detailed-e00-s0-v40-colmap-fusion"), job)
        self.assertGreater(os.path.getsize(os.path.join(job, "mvs", "colmap_fused.ply")), 10000)
        metrics = read_json(os.path.join(job, "evaluate", "metrics.json"))
        self.assertTrue(metrics["reconstruction"]["path"].endswith("colmap_fused.ply"))
        step = read_json(os.path.join(job, "mvs", "step.json"))
        self.assertIn("COLMAP 3", step["colmap"]["version"])
        self.assertEqual(step["command"][1], "stereo_fusion")
        mvs = read_json(os.path.join(job, "mvs", "mvs.json"))
        self.assertGreater(mvs["counts"]["fused_points"], 1000)
        # The shared workspace's COLMAP maps are pruned once both jobs have read them (the
        # fused cloud above exists, so the prune came after the colmap fusion).
        workspace = os.path.join(job, "mvs-workspace")
        self.assertFalse(os.path.exists(os.path.join(workspace, "stereo")))
        self.assertIn("stereo", read_json(os.path.join(workspace, "pruned.json"))["pruned"])
        # One proxy, plan and render for both jobs.
        cache = [d for d in os.listdir(os.path.join(self.tmp, "cache")) if not d.endswith(".lock")]
        self.assertEqual(sum(d.startswith("render-") for d in cache), 1)
        # One MVS step too: the builtin job writes the workspace its colmap-fusion sibling fuses.
        self.assertEqual(sum(d.startswith("mvs-") for d in cache), 1)
        builtin_job = os.path.join(run, rows["builtin"]["job"])
        self.assertEqual(os.path.realpath(os.path.join(builtin_job, "mvs")),
                         os.path.realpath(os.path.join(job, "mvs-workspace")))
        self.assertIn("| tiny | offsite | detailed-e00-s0-v40-colmap-fusion | colmap-fusion |",
                      read_text(os.path.join(run, "summary.md")))
        if offsite_has("coverage"):  # the coverage step, when the binary has it
            for row in rows.values():
                self.assertIsNotNone(row["coverage"], row["job"])
                self.assertTrue(0 <= row["coverage"]["seen_2"] <= 1)
                cov = os.path.join(run, row["job"], "coverage")
                self.assertTrue(os.path.exists(os.path.join(cov, "coverage.json")))
            self.assertIn("## Coverage", read_text(os.path.join(run, "summary.md")))
        else:
            self.assertIn("no `coverage` command", " ".join(out["meta"]["notes"]))


# A stand-in for `offsite coverage <scene> <plan-dir> --out DIR --render-dir DIR --evaluation
# DIR`: checks that it was given the folders it reads and writes a coverage.json with fixed
# figures and what it was given.
FAKE_COVERAGE = r"""
import json, os, sys
a = sys.argv[2:]
if "--help" in a:
    print("offsite coverage (test stand-in)")
    sys.exit(0)
opt = {a[i]: a[i + 1] for i in range(2, len(a) - 1, 2)}
given = dict(scene=a[0], plan=a[1], **opt)
files = [os.path.join(a[1], "views.json"), os.path.join(opt["--render-dir"], "sparse", "images.txt"),
         os.path.join(opt["--evaluation"], "metrics.json")]
given["seen"] = [os.path.basename(f) for f in files if os.path.exists(f)]
shares = {"seen_1": 0.9, "seen_2": 0.75, "seen_3": 0.6, "parallax_5_60": 0.6, "h_gt": 0.5}
cells = {"observable_reconstructed": 0.3, "observable_missed": 0.2, "unobservable_reconstructed": 0.1,
         "unobservable_missed": 0.4}
os.makedirs(opt["--out"], exist_ok=True)
with open(os.path.join(opt["--out"], "coverage.json"), "w") as f:
    json.dump({"format_version": 1, "samples": 100, "shares": shares, "area_shares": shares, "classes": {},
               "cells": cells, "cells_by_class": {}, "threshold_m": 0.5, "given": given}, f)
"""


def write_ground_cloud(path, n=120, half=60.0):
    """A binary PLY of n x n points on tiny's ground (z = 0) over its region of interest."""
    import struct
    pts = [(-half + (i + 0.5) * 2 * half / n, -half + (j + 0.5) * 2 * half / n, 0.0) for i in range(n) for j in range(n)]
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n" % len(pts)).encode())
        f.write(b"".join(struct.pack("<3f", *p) for p in pts))


def cli_args(argv):
    """run_benchmark's parsed arguments (without running anything)."""
    return cli.parser().parse_args(argv)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1] + sys.argv[1:], verbosity=2)
