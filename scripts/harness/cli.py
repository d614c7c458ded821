"""The run_benchmark command: jobs for scenes x planners x configurations, run or emitted."""

import argparse
import concurrent.futures
import math
import os
import shlex
import sys
import time
import traceback

from . import history, jobs, presets, summary, util
from .util import HarnessError, log


def parse_list(s, kind=str):
    return [kind(x) for x in s.split(",") if x.strip()]


def add_common_args(ap):
    ap.add_argument("--preset", default="standard", choices=sorted(presets.PRESETS),
                    help="image resolution and thresholds (default standard)")
    ap.add_argument("--mvs", default="builtin",
                    help="builtin | colmap-sparse | external:DIR (default builtin)")
    ap.add_argument("--jobs", type=int, default=1, help="jobs run in parallel (default 1)")
    ap.add_argument("--run-id", help="results/<run-id>/ (default: from scenes and preset)")
    ap.add_argument("--no-setup", action="store_true", help="do not run scripts/setup first")
    ap.add_argument("--no-history", action="store_true", help="do not record in results/history.sqlite")


def scene_name_of(scene):
    """JobSpec.scene_name for a scene argument: its label when that differs from the argument."""
    title = jobs.scene_label(scene)
    return title if title != scene else ""


def build_specs(args):
    heights = parse_list(args.heights)
    for h in heights:
        if h not in jobs.HEIGHTS:
            raise HarnessError("unknown --heights '%s' (choose from %s)" % (h, ", ".join(jobs.HEIGHTS)))
    if not (args.max_altitude >= 0 and math.isfinite(args.max_altitude)):
        raise HarnessError("--max-altitude %g: must be >= 0 metres (0: none)" % args.max_altitude)
    specs = []
    titles = {}
    for scene in args.scenes:
        scene_name = scene_name_of(scene)
        title = scene_name or scene
        if titles.setdefault(title, scene) != scene:
            raise HarnessError("scenes '%s' and '%s' are both called '%s': give them different names"
                               % (titles[title], scene, title))
        for planner in parse_list(args.planners):
            if planner not in jobs.PLANNERS:
                raise HarnessError("unknown planner '%s' (choose from %s)" % (planner, ", ".join(jobs.PLANNERS)))
            common = dict(scene=scene, scene_name=scene_name, planner=planner,
                          views=args.views, max_altitude=args.max_altitude, preset=args.preset, mvs=args.mvs,
                          stop_after=args.stop_after)
            if "truth" in heights:
                for detail in parse_list(args.detail):
                    if detail not in jobs.DETAILS:
                        raise HarnessError("unknown detail '%s' (bbox, hull, detailed)" % detail)
                    for noise in parse_list(args.height_noise, float):
                        if not 0 <= noise < 1:
                            raise HarnessError("--height-noise %g: must be in [0, 1)" % noise)
                        for seed in parse_list(args.seeds, int):
                            specs.append(jobs.JobSpec(detail=detail, height_noise=noise, seed=seed, **common))
            if "shadows" in heights:
                # The offsite proxy: a 2D map's footprints with heights measured from shadows
                # on a (synthetic) satellite image; no detail or noise options apply.
                for seed in parse_list(args.seeds, int):
                    specs.append(jobs.JobSpec(seed=seed, heights="shadows", **common))
    return specs


def run_specs(specs, preset, run_dir, n_jobs, record_history=True, run_id=None):
    """Runs jobs (in parallel when asked); failed jobs are reported and the others go on."""
    runner = jobs.Runner(preset)
    os.makedirs(run_dir, exist_ok=True)
    failed, job_dirs = [], {}
    progress = util.Progress("jobs", len(specs))
    t0 = time.time()

    def one(spec):
        return spec, runner.run_job(spec, run_dir)

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, n_jobs)) as pool:
        futures = {pool.submit(one, s): s for s in specs}
        for fut in concurrent.futures.as_completed(futures):
            spec = futures[fut]
            try:
                _, d = fut.result()
                job_dirs[spec] = d
                progress.add(1, spec.name)
            except HarnessError as e:
                failed.append({"job": spec.name, "error": str(e)})
                lines = str(e).splitlines()
                # The step's own error line (offsite prints "error: ..." last), not only where the log is.
                why = [l for l in lines[1:] if l.startswith("error:")]
                log("job %s FAILED: %s%s" % (spec.name, lines[0], ("\n    " + why[-1]) if why else ""))
                progress.add(1, spec.name + " failed")
            except Exception as e:  # a harness bug: report it with the job, keep going
                failed.append({"job": spec.name, "error": traceback.format_exc()})
                log("job %s FAILED (internal): %s" % (spec.name, e))
                progress.add(1, spec.name + " failed")
    rows = [summary.job_row(job_dirs[s]) for s in specs if s in job_dirs]
    meta = {"run_id": run_id or os.path.basename(run_dir), "revision": runner.revision, "preset": preset,
            "date": time.strftime("%Y-%m-%d %H:%M:%S"), "jobs": len(specs), "failed": failed,
            "steps_run": runner.ran, "steps_reused": runner.reused, "wall_s": time.time() - t0}
    summary.write_summary(run_dir, rows, meta)
    if record_history:
        history.record(rows, meta["run_id"], runner.revision, preset["name"])
    log("%d job(s): %d steps run, %d reused, %d failed; %s" % (
        len(specs), runner.ran, runner.reused, len(failed), os.path.join(run_dir, "summary.md")))
    return rows, meta


def emit(specs, args, run_dir, kind):
    """Writes a Slurm job-array script or a GNU parallel job list for the same jobs."""
    os.makedirs(run_dir, exist_ok=True)
    me = os.path.join(util.ROOT, "scripts", "run_benchmark")
    lines = []
    for s in specs:
        cmd = [me, s.scene, "--planners", s.planner, "--detail", s.detail, "--height-noise", repr(s.height_noise),
               "--seeds", str(s.seed), "--preset", args.preset, "--mvs", args.mvs, "--run-id", args.run_id,
               "--no-setup", "--no-history", "--stop-after", args.stop_after, "--heights", s.heights]
        if s.views:
            cmd += ["--views", str(s.views)]
        if s.max_altitude:
            cmd += ["--max-altitude", repr(s.max_altitude)]
        # The results folder goes with each line: a cluster task's environment may differ.
        lines.append("OFFSITE_RESULTS=%s " % shlex.quote(util.RESULTS) + " ".join(shlex.quote(c) for c in cmd))
    joblist = os.path.join(run_dir, "jobs.txt")
    util.write_atomic(joblist, "\n".join(lines) + "\n")
    if kind == "parallel":
        print("parallel --jobs 2 < %s && %s %s" % (joblist, os.path.join(util.ROOT, "scripts", "collect"), run_dir))
        return joblist
    script = os.path.join(run_dir, "slurm.sh")
    util.write_atomic(script, "\n".join([
        "#!/bin/bash",
        "#SBATCH --job-name=offsite-%s" % args.run_id,
        "#SBATCH --array=1-%d" % len(lines),
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem=8G",
        "#SBATCH --output=%s/slurm-%%A_%%a.log" % run_dir,
        "# Each array task runs one job of %s; then run: scripts/collect %s" % (joblist, run_dir),
        "set -euo pipefail",
        'cmd=$(sed -n "${SLURM_ARRAY_TASK_ID}p" %s)' % shlex.quote(joblist),
        'eval "$cmd"', ""]))
    os.chmod(script, 0o755)
    print(script)
    return script


def main(argv=None):
    ap = argparse.ArgumentParser(prog="run_benchmark", description=(
        "Runs the whole loop (proxy, plan, render, MVS, evaluate) for each planner on each scene "
        "and writes results/<run-id>/ with summary.md, summary.json and report.html."))
    ap.add_argument("scenes", nargs="+", help="benchmark scene names (NY-1, tiny, ...) or scene.json paths")
    ap.add_argument("--planners", default="offsite,oblique,nadir",
                    help="comma list of %s (default offsite,oblique,nadir)" % ",".join(jobs.PLANNERS))
    ap.add_argument("--detail", default="detailed", help="footprint detail(s): bbox,hull,detailed")
    ap.add_argument("--height-noise", default="0", help="E_r value(s), e.g. 0,0.05 (default 0)")
    ap.add_argument("--heights", default="truth",
                    help="proxy heights: truth (from the ground truth), shadows (2D map + heights measured "
                         "from a synthetic satellite image's shadows), or both: truth,shadows (default truth)")
    ap.add_argument("--seeds", default="0", help="seed(s), comma list (default 0)")
    ap.add_argument("--views", type=int, default=0, help="view budget N for offsite planners (default: free)")
    ap.add_argument("--max-altitude", type=float, default=0.0,
                    help="altitude ceiling above ground in metres for every planner, e.g. 120 (default: the "
                         "scene's nofly.max_altitude_m, else none)")
    ap.add_argument("--stop-after", default="evaluate", choices=["proxy", "plan", "render", "mvs", "evaluate"])
    ap.add_argument("--emit", choices=["slurm", "parallel"], help="write a cluster job list instead of running")
    add_common_args(ap)
    args = ap.parse_args(argv)
    try:
        preset = presets.preset(args.preset)
        specs = build_specs(args)
        if not args.run_id:
            args.run_id = "%s-%s" % ("+".join(jobs.scene_label(s) for s in args.scenes), args.preset)
        run_dir = os.path.join(util.RESULTS, args.run_id)
        if args.emit:
            util.ensure_built(args.no_setup)
            emit(specs, args, run_dir, args.emit)
            return 0
        util.ensure_built(args.no_setup)
        rows, meta = run_specs(specs, preset, run_dir, args.jobs, not args.no_history, args.run_id)
        sys.stdout.write(summary.markdown_table(rows))
        return 1 if meta["failed"] else 0
    except HarnessError as e:
        sys.stderr.write("error: %s\n" % e)
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: finished steps are kept; run the same command again to resume\n")
        return 130
