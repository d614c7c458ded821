#!/usr/bin/python3
"""End-to-end tests of scripts/run_benchmark, resume, and the nightly regression flag."""
import json
import os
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


def env_for(results):
    e = dict(os.environ)
    e["OFFSITE_RESULTS"] = results
    e["OFFSITE_BUILD_DIR"] = BUILD
    return e


class HarnessTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="offsite_e2e_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_script(self, args, **kw):
        return subprocess.run([os.path.join(SCRIPTS, args[0])] + args[1:], env=env_for(self.tmp),
                              capture_output=True, text=True, **kw)

    def tiny_with_sparser_grids(self):
        """`tiny` as a scene.json of its own whose grid baselines fly 70/60% (oblique) and
        70/70% (nadir) overlap instead of 80/70 and 80/80: 272 and 108 images instead of 497
        and 204, which keeps the whole loop's test near ten minutes on 2 cores. The offsite
        planner's plan is the same as on `tiny` itself."""
        with open(os.path.join(SRC, "scenes", "tiny", "scene.json")) as f:
            scene = json.load(f)
        scene["name"] = "tiny-ci"
        scene["planner"]["oblique"] = {"forward_overlap": 0.7, "side_overlap": 0.6}
        scene["planner"]["nadir"] = {"forward_overlap": 0.7, "side_overlap": 0.7}
        path = os.path.join(self.tmp, "tiny-ci", "scene.json")
        os.makedirs(os.path.dirname(path))
        with open(path, "w") as f:
            json.dump(scene, f)
        return path

    def test_RunBenchmarkQuick(self):
        r = self.run_script(["run_benchmark", self.tiny_with_sparser_grids(), "--preset", "quick", "--no-setup",
                             "--planners", "offsite,oblique,nadir", "--run-id", "e2e"])
        self.assertEqual(r.returncode, 0, r.stderr[-4000:])
        run = os.path.join(self.tmp, "e2e")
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
        self.assertIn("| tiny-ci | offsite |", open(os.path.join(run, "summary.md")).read())
        con = sqlite3.connect(os.path.join(self.tmp, "history.sqlite"))
        self.assertEqual(con.execute("SELECT COUNT(*) FROM jobs WHERE run_id='e2e'").fetchone()[0], 3)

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
        self.assertIn("--max-altitude -3", r.stderr)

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


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1] + sys.argv[1:], verbosity=2)
