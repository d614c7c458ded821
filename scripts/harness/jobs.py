"""Jobs and their cached steps.

A job is one (scene, planner, configuration, seed). Its steps run build/offsite
subcommands; each step's output folder is results/cache/<step>-<hash>, where the hash
covers the step's arguments, the hashes of the steps it reads, the scene's files and the
offsite binary itself (so a code change invalidates results). A step is written into
<folder>.partial and renamed when it succeeds, so a finished folder is always complete;
an interrupted step resumes in its .partial folder (the renderer skips finished images).
"""
import dataclasses
import json
import os
import re
import shutil
import subprocess
import threading
import time

from . import util
from .util import HarnessError, log

PLANNERS = ["offsite", "min-only", "oblique", "nadir", "candidates"]
DETAILS = ["bbox", "hull", "detailed"]


def scene_label(scene):
    """What a run's folders and tables call a scene. A benchmark name stays as given; a path
    (as offsite reads it: a scene.json, its folder, or a mesh file) is called by the
    scene.json's "name", a mesh by its file stem, in letters, digits and ._+- only."""
    if not os.path.exists(scene):
        return scene
    name = os.path.splitext(os.path.basename(os.path.normpath(scene)))[0]  # folder or file stem
    path = os.path.join(scene, "scene.json") if os.path.isdir(scene) else scene
    if path.endswith(".json"):
        try:
            with open(path) as f:
                n = json.load(f).get("name")
            if isinstance(n, str) and n.strip():
                name = n
        except (OSError, ValueError, AttributeError):
            pass  # offsite itself reports what is wrong with the file
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name) or "scene"


@dataclasses.dataclass(frozen=True)
class JobSpec:
    scene: str
    planner: str = "offsite"
    detail: str = "detailed"
    height_noise: float = 0.0
    seed: int = 0
    views: int = 0            # 0: the planner decides
    max_altitude: float = 0.0  # altitude ceiling above ground, metres; 0: the scene's (none by default)
    preset: str = "standard"
    mvs: str = "builtin"      # builtin | colmap-sparse | external:DIR
    stop_after: str = "evaluate"  # proxy | plan | render | mvs | evaluate
    heights: str = "truth"    # truth (proxy from the ground truth) | shadows (offsite: 2D map + satellite)
    scene_name: str = ""      # what folders and tables call the scene (scene_label); "": `scene`

    @property
    def scene_title(self):
        return self.scene_name or self.scene

    @property
    def config(self):
        if self.heights == "shadows":
            parts = ["shadows", "s%d" % self.seed]
        else:
            parts = [self.detail, "e%02d" % round(self.height_noise * 100), "s%d" % self.seed]
        if self.views:
            parts.append("v%d" % self.views)
        if self.max_altitude:
            parts.append("c%g" % self.max_altitude)
        if self.mvs != "builtin":
            parts.append(self.mvs.split(":")[0])
        return "-".join(parts)

    @property
    def label(self):
        """The planner as a report names it."""
        return self.planner + (" (heights from shadows)" if self.heights == "shadows" else "")

    @property
    def name(self):
        return "%s/%s-%s" % (self.scene_title, self.planner, self.config)

    def to_json(self):
        return dataclasses.asdict(self)


STEPS = ["proxy", "plan", "picture", "render", "mvs", "evaluate"]
HEIGHTS = ["truth", "shadows"]

# The synthetic satellite image of the offsite chain (heights from shadows): the sun and
# the image's ground sample distance. The footprints are the scene's detailed outlines
# without heights (what a 2D map gives); the heights are measured from the cast shadows.
SATELLITE = {"sun_azimuth_deg": 150.0, "sun_elevation_deg": 50.0, "gsd_m": 0.5}


class Runner:
    """Runs steps with a cache; thread-safe so jobs can share steps (e.g. one proxy)."""

    def __init__(self, preset, cache_dir=None, keep_going=True):
        self.preset = preset
        self.cache_dir = cache_dir or os.path.join(util.RESULTS, "cache")
        os.makedirs(self.cache_dir, exist_ok=True)
        self.binary_hash = util.sha256_file(util.OFFSITE)
        self.revision = util.git_revision()
        self._locks = {}
        self._locks_mu = threading.Lock()
        self._scene_hash = {}
        self.keep_going = keep_going
        self.reused = 0
        self.ran = 0

    # ------------------------------------------------------------------ hashing
    def scene_hash(self, scene):
        if scene not in self._scene_hash:
            out = self._offsite_json(["scene", "info", scene])
            self._scene_hash[scene] = util.sha256_json(out)
        return self._scene_hash[scene]

    def _offsite_json(self, args):
        r = subprocess.run([util.OFFSITE] + args, capture_output=True, text=True)
        if r.returncode != 0:
            raise HarnessError("offsite %s failed: %s" % (" ".join(args), r.stderr.strip()[-2000:]))
        try:
            return json.loads(r.stdout)
        except json.JSONDecodeError:
            raise HarnessError("offsite %s printed no JSON" % " ".join(args))

    def _lock(self, key):
        with self._locks_mu:
            return self._locks.setdefault(key, threading.Lock())

    # ------------------------------------------------------------------ steps
    def step(self, kind, args_fn, key, reads=(), script=None):
        """Runs (or reuses) one step. args_fn(out_dir) -> the argument list of
        `offsite` (or of scripts/<script> when script is given).

        key: what identifies the step besides the binary and upstream steps.
        reads: folders of upstream steps (their names carry their hashes).
        """
        h = util.sha256_json({"kind": kind, "key": key, "reads": [os.path.basename(r) for r in reads],
                              "binary": self.binary_hash})[:16]
        final = os.path.join(self.cache_dir, "%s-%s" % (kind, h))
        with self._lock(final):
            if os.path.exists(os.path.join(final, "step.json")):
                self.reused += 1
                return final
            partial = final + ".partial"
            os.makedirs(partial, exist_ok=True)
            args = args_fn(partial)
            program = os.path.join(util.ROOT, "scripts", script) if script else util.OFFSITE
            cmd = [program] + args
            t0 = time.time()
            with open(os.path.join(partial, "log.txt"), "a") as logf:
                logf.write("$ %s\n" % " ".join(cmd))
                logf.flush()
                r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=logf, text=True)
            seconds = time.time() - t0
            if r.returncode != 0:
                tail = ""
                with open(os.path.join(partial, "log.txt")) as f:
                    tail = "".join(f.readlines()[-15:])
                raise HarnessError("%s step failed (exit %d), log %s:\n%s" % (
                    kind, r.returncode, os.path.join(partial, "log.txt"), tail))
            util.write_atomic(os.path.join(partial, "stdout.txt"), r.stdout)
            util.write_json(os.path.join(partial, "step.json"), {
                "kind": kind, "key": key, "command": cmd, "seconds": seconds,
                "revision": self.revision, "binary_sha256": self.binary_hash,
                "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
            if os.path.exists(final):
                shutil.rmtree(final)
            os.replace(partial, final)
            self.ran += 1
            return final

    # ------------------------------------------------------------------ a job
    def run_job(self, spec, run_dir):
        """Runs every step of a job; links them into run_dir/<scene>/<planner>-<config>/."""
        p = self.preset
        scene_key = {"scene": spec.scene, "scene_hash": self.scene_hash(spec.scene)}
        steps = {}
        if spec.heights == "shadows":
            steps.update(self._shadow_proxy_steps(spec, scene_key))
        else:
            steps["proxy"] = self.step(
                "proxy",
                lambda out: ["proxy", spec.scene, "--detail", spec.detail, "--height-noise",
                             repr(spec.height_noise), "--seed", str(spec.seed), "--out", out],
                dict(scene_key, detail=spec.detail, noise=spec.height_noise, seed=spec.seed))
        if spec.stop_after != "proxy":
            plan_args = lambda out: (["plan", spec.scene, "--proxy", steps["proxy"], "--planner", spec.planner,
                                      "--seed", str(spec.seed), "--out", out]
                                     + (["--views", str(spec.views)] if spec.views else [])
                                     + (["--max-altitude", repr(spec.max_altitude)] if spec.max_altitude else []))
            plan_key = dict(scene_key, planner=spec.planner, seed=spec.seed, views=spec.views)
            if spec.max_altitude:  # absent when unset: earlier runs' cache entries stay valid
                plan_key["max_altitude"] = spec.max_altitude
            steps["plan"] = self.step("plan", plan_args, plan_key,
                                      reads=[steps["proxy"]])
            steps["picture"] = self.step(
                "picture",
                lambda out: ["picture", spec.scene, steps["plan"], "--proxy", steps["proxy"],
                             "--out", os.path.join(out, "plan.png")],
                dict(scene_key), reads=[steps["plan"], steps["proxy"]])
        if spec.stop_after not in ("proxy", "plan"):
            steps["render"] = self.step(
                "render",
                lambda out: ["render", spec.scene, steps["plan"], "--width", str(p["width"]),
                             "--height", str(p["height"]), "--out", out],
                dict(scene_key, width=p["width"], height=p["height"]), reads=[steps["plan"]])
        if spec.stop_after not in ("proxy", "plan", "render"):
            steps["mvs"] = self._mvs_step(spec, steps["render"])
        if spec.stop_after == "evaluate":
            cloud = os.path.join(steps["mvs"], "sparse.ply" if spec.mvs == "colmap-sparse" else "fused.ply")
            steps["evaluate"] = self.step(
                "evaluate",
                lambda out: ["evaluate", cloud, spec.scene, "--thresholds",
                             ",".join("%g" % t for t in p["thresholds_m"]), "--out", out],
                dict(scene_key, thresholds=p["thresholds_m"]), reads=[steps["mvs"]])
        job_dir = os.path.join(run_dir, spec.scene_title, "%s-%s" % (spec.planner, spec.config))
        os.makedirs(job_dir, exist_ok=True)
        for name, path in steps.items():
            link = os.path.join(job_dir, name)
            target = os.path.relpath(path, job_dir)
            if os.path.islink(link) or os.path.exists(link):
                if os.path.islink(link) and os.readlink(link) == target:
                    continue
                os.unlink(link)
            os.symlink(target, link)
        util.write_json(os.path.join(job_dir, "job.json"), {
            "format_version": 1, "spec": spec.to_json(), "preset": p,
            "steps": {k: os.path.basename(v) for k, v in steps.items()},
            "revision": self.revision})
        return job_dir

    def _shadow_proxy_steps(self, spec, scene_key):
        """The offsite proxy: a synthetic satellite image of the scene, heights measured
        from its shadows (`offsite heights`), and the proxy built from those footprints."""
        sat = SATELLITE
        steps = {}
        steps["satellite"] = self.step(
            "satellite",
            lambda out: ["satellite", spec.scene, "--sun-azimuth-deg", repr(sat["sun_azimuth_deg"]),
                         "--sun-elevation-deg", repr(sat["sun_elevation_deg"]), "--gsd", repr(sat["gsd_m"]),
                         "--seed", str(spec.seed + 1), "--out", out],
            dict(scene_key, satellite=sat, seed=spec.seed))
        steps["heights"] = self.step(
            "heights",
            lambda out: ["heights", "--footprints", os.path.join(steps["satellite"], "footprints.geojson"),
                         "--image", os.path.join(steps["satellite"], "satellite.png"),
                         "--georef", os.path.join(steps["satellite"], "georef.json"),
                         "--sun-azimuth-deg", repr(sat["sun_azimuth_deg"]),
                         "--sun-elevation-deg", repr(sat["sun_elevation_deg"]), "--out", out],
            {"satellite": sat}, reads=[steps["satellite"]])
        steps["proxy"] = self.step(
            "proxy",
            lambda out: ["proxy", "--footprints", os.path.join(steps["heights"], "footprints_with_heights.geojson"),
                         "--out", out],
            {"from": "heights"}, reads=[steps["heights"]])
        return steps

    def _mvs_step(self, spec, render_dir):
        p = self.preset
        if spec.mvs == "builtin":
            def args(out):
                a = ["mvs", render_dir, "--max-image-size", str(p["mvs_max_image_size"]),
                     "--num-sources", str(p["mvs_num_sources"]), "--out", out]
                if p.get("mvs_options"):
                    opt = os.path.join(out, "mvs_options.json")
                    util.write_json(opt, p["mvs_options"])
                    a += ["--options", opt]
                return a
            return self.step(
                "mvs", args,
                {"max_image_size": p["mvs_max_image_size"], "num_sources": p["mvs_num_sources"],
                 "options": p.get("mvs_options", {})},
                reads=[render_dir])
        if spec.mvs == "colmap-sparse":
            return self.step("mvs-colmap-sparse", lambda out: [render_dir, "--out", out], {},
                             reads=[render_dir], script="colmap_sparse")
        if spec.mvs.startswith("external:"):
            ext = spec.mvs.split(":", 1)[1]
            cloud = os.path.join(ext, spec.scene_title, "%s-%s" % (spec.planner, spec.config), "fused.ply")
            if not os.path.exists(cloud):
                cloud = os.path.join(ext, "fused.ply")
            if not os.path.exists(cloud):
                raise HarnessError("external MVS: no %s (put each job's cloud at "
                                   "DIR/<scene>/<planner>-<config>/fused.ply)" % cloud)
            return os.path.dirname(cloud)
        raise HarnessError("unknown --mvs '%s' (builtin, colmap-sparse, external:DIR)" % spec.mvs)
