"""Jobs and their cached steps.

A job is one (scene, planner, configuration, seed). Its steps run build/offsite
subcommands; each step's output folder is results/cache/<step>-<hash>, where the hash
covers the step's arguments, the hashes of the steps it reads, the scene's files and the
offsite binary itself (so a code change invalidates results). A step is written into
<folder>.partial and renamed when it succeeds, so a finished folder is always complete;
an interrupted step resumes in its .partial folder (the renderer skips finished images).
One process at a time works on a step: it holds a flock on <folder>.lock, so runs and
cluster tasks sharing the cache wait for each other instead of writing one .partial.
"""
import dataclasses
import json
import os
import re
import shutil
import subprocess
import threading
import time

from . import mvs_backends, progress, util
from .util import HarnessError, log

_planners = {}
_planners_mu = threading.Lock()


def planners():
    """The planners `offsite plan --planner` knows, {name: {takes_view_budget, summary,
    options_preset}}, in the binary's order (`offsite planners --json`)."""
    with _planners_mu:
        if not _planners:
            if not os.path.exists(util.OFFSITE):
                raise HarnessError("%s: not built; run scripts/setup" % util.OFFSITE)
            r = subprocess.run([util.OFFSITE, "planners", "--json"], capture_output=True, text=True)
            if r.returncode != 0:
                raise HarnessError("offsite planners --json failed: %s" % r.stderr.strip()[-500:])
            for p in json.loads(r.stdout):
                _planners[p["name"]] = p
        return dict(_planners)


def check_planner(name):
    """HarnessError naming the known planners when `name` is not one."""
    known = planners()
    if name not in known:
        raise HarnessError("unknown planner '%s' (choose from %s)" % (name, ", ".join(known)))
    return known[name]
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


FUSION_MIN_VIEWS = (2, 10)  # --fusion-min-views: the range the harness accepts


def parse_fusion_min_views(text):
    """--fusion-min-views N: an integer (as the C++ JSON reader wants for an int field; "2.5"
    or "2.0" is refused rather than truncated) in FUSION_MIN_VIEWS."""
    lo, hi = FUSION_MIN_VIEWS
    t = str(text).strip()
    if not re.fullmatch(r"[+-]?[0-9]+", t):
        raise HarnessError("--fusion-min-views %s: not an integer (views that must agree for a fused point, "
                           "%d to %d)" % (text, lo, hi))
    n = int(t)
    if not lo <= n <= hi:
        raise HarnessError("--fusion-min-views %s: out of range (views that must agree for a fused point, "
                           "%d to %d)" % (text, lo, hi))
    return n


def planner_options_tag(options_json):
    """A job name's short tag for planner options: f60s50 for a grid's forward/side overlaps
    (oblique or nadir), otherwise po<hash>."""
    o = json.loads(options_json)
    if len(o) == 1:
        (grid, g), = o.items()
        if grid in ("oblique", "nadir") and isinstance(g, dict) and g and \
                set(g) <= {"forward_overlap", "side_overlap"}:
            return "".join("%s%g" % (k[0], round(100 * g[k], 3)) for k in ("forward_overlap", "side_overlap") if k in g)
    return "po" + util.sha256_json(o)[:8]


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
    mvs: str = "builtin"      # an MVS back-end (mvs_backends.py): builtin | colmap-fusion | colmap-sparse | external:DIR
    stop_after: str = "evaluate"  # proxy | plan | render | mvs | evaluate
    heights: str = "truth"    # truth (proxy from the ground truth) | shadows (offsite: 2D map + satellite)
    scene_name: str = ""      # what folders and tables call the scene (scene_label); "": `scene`
    fusion_min_views: int = 0  # the built-in fusion's min_views; 0: the preset's (MvsOptions' default)
    planner_options: str = ""  # JSON object for `offsite plan --options` (canonical, sort_keys); "": none
    coverage: bool = True     # run the coverage step after evaluate

    @property
    def scene_title(self):
        return self.scene_name or self.scene

    @property
    def prune_group(self):
        """Jobs that may read each other's intermediates (one setting, every reconstruction
        path): a group's are pruned when its last job has finished."""
        return (self.scene, self.scene_title, self.planner, self.setting, self.preset)

    @property
    def setting(self):
        """The configuration without the reconstruction path: jobs with the same setting and
        planner differ only in how their images were reconstructed."""
        if self.heights == "shadows":
            parts = ["shadows", "s%d" % self.seed]
        else:
            parts = [self.detail, "e%02d" % round(self.height_noise * 100), "s%d" % self.seed]
        if self.views:
            parts.append("v%d" % self.views)
        if self.max_altitude:
            parts.append("c%g" % self.max_altitude)
        if self.planner_options:
            parts.append(planner_options_tag(self.planner_options))
        return "-".join(parts)

    @property
    def config(self):
        parts = [self.setting]
        if self.mvs != "builtin":
            parts.append(self.mvs.split(":")[0])
        if self.fusion_min_views:
            parts.append("fv%d" % self.fusion_min_views)
        return "-".join(parts)

    @property
    def recon_path(self):
        """The reconstruction path as reports name it: the back-end and its fusion setting."""
        return self.mvs + (" (fusion min_views %d)" % self.fusion_min_views if self.fusion_min_views else "")

    @property
    def label(self):
        """The planner as a report names it."""
        return self.planner + (" (heights from shadows)" if self.heights == "shadows" else "")

    @property
    def name(self):
        return "%s/%s-%s" % (self.scene_title, self.planner, self.config)

    def to_json(self):
        return dataclasses.asdict(self)


STEPS = ["proxy", "plan", "picture", "render", "mvs", "evaluate", "coverage"]

# The bulky parts of a step's folder that only later steps of the same job read: a render's
# images and rendered depth (read by the MVS), the built-in MVS's depth and normal maps, its
# image copies and COLMAP workspace (read by `offsite fuse` and COLMAP's fusion). Unless a
# run keeps its intermediates, they are deleted once every job of the setting that reads
# them has finished; pruned.json then lists them, and a later step that reads the folder
# runs the step's recorded command again first (same binary, same bytes).
PRUNABLE = {"render": ["images", "depth"], "mvs": ["depth", "normal", "images", "stereo"]}
HEIGHTS = ["truth", "shadows"]

# The synthetic satellite image of the offsite chain (heights from shadows): the sun and
# the image's ground sample distance. The footprints are the scene's detailed outlines
# without heights (what a 2D map gives); the heights are measured from the cast shadows.
SATELLITE = {"sun_azimuth_deg": 150.0, "sun_elevation_deg": 50.0, "gsd_m": 0.5}


class Runner:
    """Runs steps with a cache; thread-safe so jobs can share steps (e.g. one proxy)."""

    def __init__(self, preset, cache_dir=None, keep_going=True, keep_intermediates=False):
        self.preset = preset
        self.keep_intermediates = keep_intermediates
        self.pruned_bytes = 0
        self.cache_dir = cache_dir or os.path.join(util.RESULTS, "cache")
        os.makedirs(self.cache_dir, exist_ok=True)
        self.binary_hash = util.sha256_file(util.OFFSITE)
        self.code_hash = util.code_identity(util.OFFSITE)
        self.revision = util.git_revision()
        self._locks = {}
        self._locks_mu = threading.Lock()
        self._scene_hash = {}
        self.keep_going = keep_going
        self._commands = {}
        self.notes = []  # what a report should say about this run (e.g. a step skipped)
        self.reused = 0
        self.ran = 0
        self.progress = progress.NoProgress()  # told when a step starts and ends (progress.RunProgress)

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
            return self._locks.setdefault(key, threading.RLock())  # restore() re-enters

    # ------------------------------------------------------------------ steps
    def step(self, kind, args_fn, key, reads=(), script=None, program=None, env=None, finish=None):
        """Runs (or reuses) one step. args_fn(out_dir) -> the argument list of `offsite`
        (or of scripts/<script>, or of `program`: a path or a name on PATH).

        key: what identifies the step besides the binary and upstream steps.
        reads: folders of upstream steps (their names carry their hashes).
        env: variables set for the program on top of the harness's environment.
        finish(out_dir, command): called when the program succeeded, before the step is
            marked finished; may write more files; returns a dict added to step.json (e.g. a
            tool's version).
        """
        final = self.step_dir(kind, key, reads)
        # One holder per step folder: threads of this run, and other runs or cluster tasks
        # sharing the cache (the lock file sits beside the folder).
        with self._lock(final), util.file_lock(final + ".lock", "waiting for %s: another process is "
                                               "computing it" % os.path.basename(final)):
            if os.path.exists(os.path.join(final, "step.json")):
                self.reused += 1
                if self.keep_intermediates:
                    self.restore(final)
                self.progress.step_finished(kind, final, None)
                return final
            for r in reads:
                self.restore(r)
            partial = final + ".partial"
            os.makedirs(partial, exist_ok=True)
            args = args_fn(partial)
            if script:
                program = os.path.join(util.ROOT, "scripts", script)
            cmd = [program or util.OFFSITE] + args
            self.progress.step_started(kind, os.path.join(partial, "log.txt"))
            r = util.run_measured(cmd, partial, env)
            seconds = r.seconds
            if r.returncode != 0:
                tail = ""
                with open(os.path.join(partial, "log.txt")) as f:
                    tail = "".join(f.readlines()[-15:])
                raise HarnessError("%s step failed (exit %d), log %s:\n%s" % (
                    kind, r.returncode, os.path.join(partial, "log.txt"), tail))
            record = {"kind": kind, "key": key, "command": cmd, "seconds": r.seconds, "cpu_s": r.cpu_s,
                      "peak_rss_mb": r.peak_rss_mb, "reads": list(reads),
                      "revision": self.revision, "binary_sha256": self.binary_hash,
                      "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
            if env:
                record["env"] = env
            if finish:
                record.update(finish(partial, cmd) or {})
            util.write_json(os.path.join(partial, "step.json"), record)
            if os.path.exists(final):
                shutil.rmtree(final)
            os.replace(partial, final)
            self.ran += 1
            self.progress.step_finished(kind, final, seconds)
            return final

    # ------------------------------------------------------------------ intermediates
    def prune(self, folder):
        """Deletes a finished step's PRUNABLE parts (not with keep_intermediates). pruned.json
        beside step.json names them, written first, so that an interrupted prune still reads
        as one."""
        kind = os.path.basename(folder).rsplit("-", 1)[0]
        if self.keep_intermediates or kind not in PRUNABLE:
            return
        with self._lock(folder), util.file_lock(folder + ".lock"):
            parts = [p for p in PRUNABLE[kind] if os.path.exists(os.path.join(folder, p))]
            if not parts:
                return
            marker = os.path.join(folder, "pruned.json")
            before = util.read_json(marker)["pruned"] if os.path.exists(marker) else []
            util.write_json(marker, {"pruned": sorted(set(before) | set(parts))})
            for p in parts:
                self.pruned_bytes += util.tree_bytes(os.path.join(folder, p))
                shutil.rmtree(os.path.join(folder, p))

    def prune_job(self, job_dir):
        """Prunes what a finished job's later steps have read: its render once its MVS ran,
        its MVS folders once its cloud was evaluated. A job stopped earlier keeps its last
        step whole (that is what was asked for)."""
        steps = util.read_json(os.path.join(job_dir, "job.json"))["steps"]
        names = []
        if "mvs" in steps:
            names.append("render")
        if "evaluate" in steps:
            names += ["mvs", "mvs-maps", "mvs-workspace"]
        for n in names:
            if n in steps:
                self.prune(os.path.join(self.cache_dir, steps[n]))

    def restore(self, folder):
        """Makes a pruned step whole again: its upstream folders first, then the command in
        its step.json run again in <folder>.partial (with the small files it kept), renamed
        back. The binary is the one that made it (its hash is in the folder's name)."""
        marker = os.path.join(folder, "pruned.json")
        if not os.path.exists(marker):
            return
        with self._lock(folder), util.file_lock(folder + ".lock", "waiting for %s: another process is "
                                                "restoring it" % os.path.basename(folder)):
            if not os.path.exists(marker):
                return
            parts = util.read_json(marker)["pruned"]
            record = util.read_json(os.path.join(folder, "step.json"))
            for r in record.get("reads", []):
                self.restore(r)
            log("restoring %s (%s were pruned): running its step again" % (os.path.basename(folder), ", ".join(parts)))
            partial = folder + ".partial"
            if os.path.exists(partial):
                shutil.rmtree(partial)
            os.replace(folder, partial)
            r = util.run_measured(record["command"], partial, record.get("env"),
                                  note="restoring %s" % ", ".join(parts))
            if r.returncode != 0:
                raise HarnessError("restoring %s failed (exit %d), log %s" % (
                    folder, r.returncode, os.path.join(partial, "log.txt")))
            os.remove(os.path.join(partial, "pruned.json"))
            os.replace(partial, folder)
            self.ran += 1

    def step_dir(self, kind, key, reads=()):
        """The cache folder of a step: its kind and a hash of its key, the folders it reads
        and the binary's code (util.code_identity: the binary less its revision string)."""
        h = util.sha256_json({"kind": kind, "key": key, "reads": [os.path.basename(r) for r in reads],
                              "binary": self.code_hash})[:16]
        return os.path.join(self.cache_dir, "%s-%s" % (kind, h))

    def has_command(self, name):
        """Whether this offsite binary has the subcommand (`offsite NAME --help` exits 0)."""
        with self._locks_mu:
            if name not in self._commands:
                r = subprocess.run([util.OFFSITE, name, "--help"], stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
                self._commands[name] = r.returncode == 0
                if not self._commands[name]:
                    self.notes.append("this offsite binary has no `%s` command: the %s step was skipped"
                                      % (name, name))
                    log(self.notes[-1])
            return self._commands[name]

    # ------------------------------------------------------------------ a job
    def run_job(self, spec, run_dir):
        """Runs every step of a job; links them into run_dir/<scene>/<planner>-<config>/."""
        steps = self.run_steps(spec)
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
        for name in STEPS + ["mvs-workspace", "mvs-maps", "satellite", "heights"]:
            link = os.path.join(job_dir, name)  # a step this job no longer has (e.g. --no-coverage)
            if name not in steps and os.path.islink(link):
                os.unlink(link)
        util.write_json(os.path.join(job_dir, "job.json"), {
            "format_version": 1, "spec": spec.to_json(), "preset": self.preset,
            "steps": {k: os.path.basename(v) for k, v in steps.items()},
            "revision": self.revision})
        return job_dir

    def run_steps(self, spec):
        """Runs (or reuses) a job's steps up to spec.stop_after: {step name: folder}."""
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
            def plan_args(out):
                a = (["plan", spec.scene, "--proxy", steps["proxy"], "--planner", spec.planner,
                      "--seed", str(spec.seed), "--out", out]
                     + (["--views", str(spec.views)] if spec.views else [])
                     + (["--max-altitude", repr(spec.max_altitude)] if spec.max_altitude else []))
                if spec.planner_options:
                    opt = os.path.join(out, "planner_options.json")
                    util.write_json(opt, json.loads(spec.planner_options))
                    a += ["--options", opt]
                return a
            plan_key = dict(scene_key, planner=spec.planner, seed=spec.seed, views=spec.views)
            if spec.max_altitude:  # absent when unset: earlier runs' cache entries stay valid
                plan_key["max_altitude"] = spec.max_altitude
            if spec.planner_options:  # likewise
                plan_key["options"] = json.loads(spec.planner_options)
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
            mvs = mvs_backends.run(self, spec, p, steps["render"])
            steps.update(mvs.extra_steps)
            steps["mvs"] = mvs.step_dir
        if spec.stop_after == "evaluate":
            steps["evaluate"] = self.step(
                "evaluate",
                lambda out: ["evaluate", mvs.cloud, spec.scene, "--thresholds",
                             ",".join("%g" % t for t in p["thresholds_m"]), "--out", out],
                dict(scene_key, thresholds=p["thresholds_m"]), reads=[steps["mvs"]])
            if spec.coverage and self.has_command("coverage"):
                # What the plan lets the MVS see (views per sample, parallax, h_GT), crossed
                # with what the MVS reconstructed (the evaluation's completeness).
                steps["coverage"] = self.step(
                    "coverage",
                    lambda out: ["coverage", spec.scene, steps["plan"], "--out", out,
                                 "--render-dir", steps["render"], "--evaluation", steps["evaluate"]],
                    dict(scene_key), reads=[steps["plan"], steps["render"], steps["evaluate"]])
        elif spec.coverage and spec.stop_after != "proxy" and self.has_command("coverage"):
            # A job stopped before its evaluation: the plan's view set alone, at the preset's

            # A job stopped before its evaluation (and after its plan): the plan's view set alone, at the preset's
            # image size and thresholds (no cells: nothing was reconstructed).
            steps["coverage"] = self.step(
                "coverage",
                lambda out: ["coverage", spec.scene, steps["plan"], "--out", out,
                             "--width", str(p["width"]), "--height", str(p["height"]),
                             "--thresholds", ",".join("%g" % t for t in p["thresholds_m"])],
                dict(scene_key, width=p["width"], height=p["height"], thresholds=p["thresholds_m"]),
                reads=[steps["plan"]])
        return steps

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
