"""MVS back-ends: what turns a render folder into the point cloud a job scores.

`--mvs NAME` (run_benchmark, ablate, nightly) picks one of the back-ends registered here;
run_benchmark takes a comma list, each back-end its own job (the proxy, plan and render
steps are shared through the cache). A name may carry an argument after a colon
(`external:DIR`).

The contract of a back-end
--------------------------
In: a render step's folder, as `offsite render` writes it:
    images/NAME                  the images (PNG), one per view
    sparse/cameras.txt           COLMAP text model: PINHOLE camera(s) at the image size
    sparse/images.txt            the exact poses, cam_from_world (QW QX QY QZ TX TY TZ)
    sparse/points3D.txt          no points (header only: the poses are known)
    render.json                  camera, scene and its bounds, counts (format_version 1);
                                 `offsite mvs` takes its depth range from the bounds
  (depth/ holds the rendered depth; a back-end must not use it but to report accuracy.)
Out: one point cloud, the file `evaluate` scores: a binary little-endian PLY (ASCII is read
    too) whose vertex element has x, y, z in the scene's local frame (the frame of the
    poses); nx, ny, nz and red, green, blue are optional. Points only: no faces needed.
    The back-end says where the cloud is (MvsOutput.cloud), e.g. fused.ply.
The step's folder: what the job links as mvs/. The harness writes step.json there (the
    command, its seconds, the revision, the environment it set, and what the back-end's
    finish callback adds, e.g. a tool's version). Of the mvs/ folder the summary reads only
    step.json's "seconds" (column "t mvs"; a step the back-end ran before it and returned
    in extra_steps as "mvs-workspace" or "mvs-maps" is added); every other figure of a report comes from
    the evaluate step's metrics.json. A back-end should also write mvs.json for people:
    {"format_version": 1, "backend": NAME, "cloud": FILE relative to the folder, and for
    an outside tool its "version" and "command", and "counts": {"fused_points": N}}.
    `offsite mvs` writes its own, richer mvs.json (options, counts, timings).
A back-end's steps are cached like every other: a step's key must name everything its
    output depends on besides the folders it reads and the offsite binary (options, a
    tool's version). A step runs in <folder>.partial and is renamed when it succeeds. A
    back-end may chain several steps (colmap-fusion: `offsite mvs` with the workspace,
    then COLMAP's fusion reading it); it returns the last one and the cloud in it.

Adding one: write a function `def _mine(ctx): ... return MvsOutput(step_dir, cloud)`
(ctx: MvsContext, below; ctx.step(...) runs a cached step) and register it with one line:
    register("mine", _mine, "what it does (one line for --help)")
"""
import copy
import dataclasses
import os
import shutil
import subprocess
import threading

from . import util
from .util import HarnessError


@dataclasses.dataclass
class MvsOutput:
    step_dir: str            # the folder the job links as mvs/
    cloud: str               # the point cloud the evaluate step scores
    extra_steps: dict = dataclasses.field(default_factory=dict)  # more folders to link: name -> dir


@dataclasses.dataclass
class MvsContext:
    runner: object           # jobs.Runner
    spec: object             # jobs.JobSpec
    preset: dict             # presets.preset(...)
    render_dir: str          # the render step's folder
    arg: str = ""            # what follows "NAME:" in --mvs, "" without

    def step(self, kind, args_fn, key, reads=None, **kw):
        """runner.step with the render folder as the default upstream step."""
        return self.runner.step(kind, args_fn, key, reads=[self.render_dir] if reads is None else reads, **kw)


@dataclasses.dataclass
class Backend:
    name: str
    run: object              # fn(MvsContext) -> MvsOutput
    help: str
    argument: str = ""       # the argument's name when the back-end takes one (DIR)
    mvs_options: bool = False  # runs the built-in MVS: --fusion-min-views applies
    check: object = None     # fn(arg) raising HarnessError when the environment lacks something


REGISTRY = {}


def register(name, run, help, argument="", mvs_options=False, check=None):
    REGISTRY[name] = Backend(name, run, help, argument, mvs_options, check)


def names():
    """The registered back-ends as --mvs spells them (external:DIR)."""
    return [b.name + (":" + b.argument if b.argument else "") for b in REGISTRY.values()]


def resolve(spec_mvs):
    """(Backend, argument) for an --mvs value; HarnessError naming the registered ones."""
    name, _, arg = spec_mvs.partition(":")
    b = REGISTRY.get(name)
    if b is None:
        raise HarnessError("unknown --mvs '%s' (registered back-ends: %s)" % (spec_mvs, ", ".join(names())))
    if b.argument and not arg:
        raise HarnessError("--mvs %s needs its %s: %s:%s" % (name, b.argument, name, b.argument))
    if not b.argument and arg:
        raise HarnessError("--mvs %s takes no argument (got '%s')" % (name, spec_mvs))
    return b, arg


def check(spec_mvs):
    """Resolves an --mvs value and checks that what it needs is installed."""
    b, arg = resolve(spec_mvs)
    if b.check:
        b.check(arg)
    return b


def run(runner, spec, preset, render_dir):
    b, arg = resolve(spec.mvs)
    if b.check:
        b.check(arg)
    out = b.run(MvsContext(runner, spec, preset, render_dir, arg))
    if not isinstance(out, MvsOutput):
        raise HarnessError("MVS back-end %s returned %r, not an MvsOutput" % (b.name, out))
    return out


# ---------------------------------------------------------------------- the built-in MVS
def mvs_options(preset, spec, write_workspace=None):
    """`offsite mvs --options` of a job: the preset's, the job's fusion minimum views, and
    (when given) write_workspace."""
    o = copy.deepcopy(preset.get("mvs_options", {}))
    if getattr(spec, "fusion_min_views", 0):
        o.setdefault("fusion", {})["min_views"] = spec.fusion_min_views
    if write_workspace is not None:
        o["write_workspace"] = write_workspace
    return o


def offsite_mvs_step(ctx, write_workspace=None):
    """The cached `offsite mvs` step of a job; its key holds the options it runs with (a
    job without --fusion-min-views has the key it always had, so earlier caches hold)."""
    p = ctx.preset
    opts = mvs_options(p, ctx.spec, write_workspace)

    def args(out):
        a = ["mvs", ctx.render_dir, "--max-image-size", str(p["mvs_max_image_size"]),
             "--num-sources", str(p["mvs_num_sources"]), "--out", out]
        if opts:
            path = os.path.join(out, "mvs_options.json")
            util.write_json(path, opts)
            a += ["--options", path]
        return a

    return ctx.step("mvs", args, {"max_image_size": p["mvs_max_image_size"], "num_sources": p["mvs_num_sources"],
                                  "options": opts})


def workspace_identity(spec):
    """What makes two jobs' `offsite mvs` runs the same but for write_workspace: a builtin
    and a colmap-fusion job of one setting and fusion minimum."""
    return (spec.scene, spec.scene_title, spec.planner, spec.setting, spec.preset, spec.fusion_min_views)


def share_workspaces(runner, specs):
    """Before a run: a builtin job whose colmap-fusion sibling is in the same run writes the
    COLMAP workspace too, so the two share one `offsite mvs` step (its fused.ply is the
    builtin job's cloud, its workspace the sibling's input) instead of running it twice."""
    runner.mvs_workspace = {workspace_identity(s) for s in specs if s.mvs == "colmap-fusion"}


def _builtin(ctx):
    """`offsite mvs`; a job with its own fusion minimum fuses the maps of the job without one
    again (`offsite fuse --min-views N`), so fusion settings share one depth-map run."""
    n = ctx.spec.fusion_min_views
    maps_ctx = dataclasses.replace(ctx, spec=dataclasses.replace(ctx.spec, fusion_min_views=0)) if n else ctx
    shared = workspace_identity(maps_ctx.spec) in getattr(ctx.runner, "mvs_workspace", ())
    d = offsite_mvs_step(maps_ctx, write_workspace=True if shared else None)
    if not n:
        return MvsOutput(d, os.path.join(d, "fused.ply"))
    f = ctx.step("fuse", lambda out: ["fuse", d, "--min-views", str(n), "--out", out], {"min_views": n}, reads=[d])
    return MvsOutput(f, os.path.join(f, "fused.ply"), {"mvs-maps": d})


# ---------------------------------------------------------------------- COLMAP
_colmap_version = {}
_colmap_mu = threading.Lock()


def colmap_program():
    path = shutil.which("colmap")
    if not path:
        raise HarnessError("this --mvs back-end runs COLMAP, but `colmap` is not on PATH "
                           "(Debian: apt-get install colmap; COLMAP 3.8 is what the harness is tested with)")
    return path


def colmap_version(program):
    """COLMAP's banner, e.g. "COLMAP 3.8 (Commit Unknown on Unknown without CUDA)"."""
    with _colmap_mu:
        if program not in _colmap_version:
            r = subprocess.run([program, "stereo_fusion", "-h"], capture_output=True, text=True,
                               env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
            lines = [l.strip() for l in (r.stdout + r.stderr).splitlines() if l.strip().startswith("COLMAP")]
            if not lines:
                raise HarnessError("%s stereo_fusion -h printed no version (exit %d): is it COLMAP?"
                                   % (program, r.returncode))
            _colmap_version[program] = lines[0]
        return _colmap_version[program]


def _check_colmap(_arg):
    colmap_version(colmap_program())


def ply_vertex_count(path):
    """The vertex count a PLY header declares (None when the file is not a PLY)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return None
    if not head.startswith(b"ply"):
        return None
    for line in head.split(b"\n"):
        p = line.split()
        if len(p) == 3 and p[0] == b"element" and p[1] == b"vertex":
            return int(p[2])
        if line.strip() == b"end_header":
            break
    return None


def _colmap_fusion(ctx):
    """The built-in depth and normal maps, fused by COLMAP's own stereo_fusion (its
    defaults) from the COLMAP dense workspace `offsite mvs` writes with write_workspace."""
    program = colmap_program()
    version = colmap_version(program)
    ws = offsite_mvs_step(ctx, write_workspace=True)

    def args(out):
        return ["stereo_fusion", "--workspace_path", ws, "--workspace_format", "COLMAP",
                "--input_type", "geometric", "--output_path", os.path.join(out, "colmap_fused.ply")]

    def finish(out, cmd):
        ply = os.path.join(out, "colmap_fused.ply")
        n = ply_vertex_count(ply)
        if n is None:
            raise HarnessError("colmap stereo_fusion wrote no PLY at %s" % ply)
        util.write_json(os.path.join(out, "mvs.json"), {
            "format_version": 1, "backend": "colmap-fusion", "cloud": "colmap_fused.ply",
            "workspace": ws, "version": version, "command": cmd, "counts": {"fused_points": n}})
        return {"colmap": {"version": version, "program": program}}

    d = ctx.step("colmap-fusion", args, {"colmap_version": version}, reads=[ws],
                 program=program, env={"QT_QPA_PLATFORM": "offscreen"}, finish=finish)
    return MvsOutput(d, os.path.join(d, "colmap_fused.ply"), {"mvs-workspace": ws})


def _colmap_sparse(ctx):
    d = ctx.step("mvs-colmap-sparse", lambda out: [ctx.render_dir, "--out", out], {}, script="colmap_sparse")
    return MvsOutput(d, os.path.join(d, "sparse.ply"))


# ---------------------------------------------------------------------- outside clouds
def _external(ctx):
    """Clouds made elsewhere: DIR/<scene>/<planner>-<config>/fused.ply per job, or one
    DIR/fused.ply for every job. Not a cached step: the folder is linked as it is."""
    spec = ctx.spec
    cloud = os.path.join(ctx.arg, spec.scene_title, "%s-%s" % (spec.planner, spec.config), "fused.ply")
    if not os.path.exists(cloud):
        cloud = os.path.join(ctx.arg, "fused.ply")
    if not os.path.exists(cloud):
        raise HarnessError("external MVS: no %s (put each job's cloud at "
                           "DIR/<scene>/<planner>-<config>/fused.ply)" % cloud)
    return MvsOutput(os.path.dirname(cloud), cloud)


register("builtin", _builtin, "the built-in CPU MVS and fusion (offsite mvs): fused.ply", mvs_options=True)
register("colmap-fusion", _colmap_fusion, "the built-in depth and normal maps fused by COLMAP's stereo_fusion: "
         "colmap_fused.ply", mvs_options=True, check=_check_colmap)
register("colmap-sparse", _colmap_sparse, "COLMAP's sparse triangulation with the known poses "
         "(scripts/colmap_sparse): sparse.ply", check=_check_colmap)
register("external", _external, "clouds made elsewhere: DIR/<scene>/<planner>-<config>/fused.ply",
         argument="DIR")
