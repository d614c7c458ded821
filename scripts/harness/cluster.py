"""run_benchmark on a cluster: `--emit slurm|parallel` and `--submit`.

A run's jobs become tasks, one task per scene, planner and setting: the jobs of one task
differ only in their reconstruction path (--mvs, --fusion-min-views), so they share their
render and MVS steps, as they do in a local run. A task is one run_benchmark command line
that carries the run's every other option (passed through from the parsed arguments, so an
option added to run_benchmark reaches the tasks without a change here).

Before writing anything, every task's steps are resolved without running them (the cache
folder names are content hashes, known in advance). Steps that several tasks read (a proxy
every planner of a seed uses) are computed once, by a first array of tasks that stop after
that stage; the tasks' array runs after it, then `collect`. A task whose jobs are finished
is left out of the array, so a submission again runs only what is missing. Each step also
holds a lock while it runs (jobs.Runner.step), so tasks that meet on a step wait instead of
writing it twice.

Files in results/<run-id>/:
  jobs.txt                   one task's command line per line
  slurm.sh                   the Slurm array of jobs.txt
  cluster/manifest.json      the tasks, their jobs and each job's step folders; the binary
  cluster/shared.txt         the first array's lines (steps read by several tasks)
  cluster/slurm-shared.sh, cluster/slurm-collect.sh, cluster/submit.sh, cluster/parallel.sh
  logs/<list>-<n>.log        each task's output, every attempt appended
  cluster/tasks/<list>-<n>.json  the last attempt of each task: state, exit code, host, times
"""
import argparse
import glob
import json
import math
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time

from . import jobs, mvs_backends, presets, summary, util
from .util import HarnessError, log

# run_benchmark options a task sets itself (its scene, planner and setting; its run); every
# other option is passed through to the task as given.
OWN_OPTIONS = {"scenes", "planners", "detail", "height_noise", "heights", "seeds", "run_id", "emit", "submit",
               "wait", "jobs", "no_setup", "no_history", "help"}
STAGES = ["proxy", "plan", "render", "mvs", "evaluate"]  # --stop-after's values, in order
STAGE_OF = {"satellite": "proxy", "heights": "proxy", "proxy": "proxy", "plan": "plan", "picture": "plan",
            "render": "render", "evaluate": "evaluate", "coverage": "evaluate"}  # others: an MVS back-end's
LISTS = ("shared", "jobs")
TASK = os.path.join(util.ROOT, "scripts", "harness", "task")
COLLECT = os.path.join(util.ROOT, "scripts", "collect")

# What a step needs when the cache holds no measurement of its kind: peak RSS (MB) and the
# CPUs it keeps busy, measured on this project's 2-core machine (NY-1 at standard; tiny at
# quick). The MVS keeps both cores busy; its CPU figure is also the least an MVS task asks
# for, since a busy machine's measurement (CPU seconds over wall seconds) can be lower.
# Other kinds: plan 134 MB and render 256 MB on NY-1 at standard, so FALLBACK covers them.
MEASURED = {
    ("mvs", "standard"): {"peak_rss_mb": 4109, "cpus": 2, "source": "NY-1 at standard, 474 images (mvs.json)"},
    ("mvs", "quick"): {"peak_rss_mb": 3376, "cpus": 2, "source": "tiny at quick, 497 images (mvs.json)"},
    ("mvs", "paper"): {"peak_rss_mb": 16384, "cpus": 2, "source": "not measured: 16 GB to be safe"},
    ("evaluate", "standard"): {"peak_rss_mb": 2407, "cpus": 1, "source": "NY-1 at standard, 474 images"},
    ("coverage", "standard"): {"peak_rss_mb": 836, "cpus": 1, "source": "NY-1 at standard, 521 images"},
}
FALLBACK = {"peak_rss_mb": 1024, "cpus": 1, "source": "not measured"}
MEMORY_MARGIN = 1.25  # a request is the measured peak RSS times this, rounded up to 256 MB


class Task:
    def __init__(self, cell, specs):
        self.cell = cell     # (scene, planner, heights, detail, height noise, seed)
        self.specs = specs   # its jobs
        self.argv = []       # its run_benchmark command
        self.steps = []      # [(kind, key, folder)] in the order the task runs them, each once
        self.job_steps = {}  # spec -> {step name: folder}


def cell_of(spec):
    return (spec.scene, spec.planner, spec.heights, spec.detail, spec.height_noise, spec.seed)


def env_prefix():
    """The variables a task must see as this process does: a cluster task's environment may
    differ, and the binary (its code is in every cache key) and the results must be these."""
    env = {"OFFSITE_RESULTS": os.path.abspath(util.RESULTS), "OFFSITE_BUILD_DIR": os.path.abspath(util.BUILD)}
    for name in ("OFFSITE_SCENES", "OFFSITE_LOG"):
        if os.environ.get(name):
            env[name] = os.environ[name]
    return env


def passthrough(args, ap, overrides=None):
    """The options of args that a task does not set itself, as command-line words: every one
    that differs from its default (or from overrides, {dest: value})."""
    overrides = overrides or {}
    out = []
    for a in ap._actions:
        if not a.option_strings or a.dest in OWN_OPTIONS:
            continue
        value = overrides.get(a.dest, getattr(args, a.dest, a.default))
        if value == a.default:
            continue
        if a.nargs == 0:  # a flag (store_true and the like)
            out.append(a.option_strings[0])
        else:
            out += [a.option_strings[0], repr(value) if isinstance(value, float) else str(value)]
    return out


def task_argv(args, ap, cell, overrides=None, run_id=None):
    scene, planner, heights, detail, noise, seed = cell
    argv = [os.path.join(util.ROOT, "scripts", "run_benchmark"), scene, "--planners", planner, "--heights", heights]
    if heights == "truth":
        argv += ["--detail", detail, "--height-noise", repr(noise)]
    argv += ["--seeds", str(seed), "--run-id", run_id or args.run_id, "--no-setup", "--no-history"]
    return argv + passthrough(args, ap, overrides)


def command_line(argv):
    return " ".join("%s=%s" % (k, shlex.quote(v)) for k, v in env_prefix().items()) + " " + \
        " ".join(shlex.quote(a) for a in argv)


class DryRunner(jobs.Runner):
    """A Runner that names every step's folder without running it."""

    def __init__(self, preset):
        super().__init__(preset)
        self.trace = []

    def step(self, kind, args_fn, key, reads=(), **kw):
        final = self.step_dir(kind, key, reads)
        self.trace.append((kind, key, final))
        return final


def plan_tasks(specs, args, ap, preset, build_specs):
    """The run's tasks with their command lines and step folders. Each task's command is
    parsed again and must give exactly the task's jobs."""
    cells = {}
    for s in specs:
        cells.setdefault(cell_of(s), []).append(s)
    tasks = [Task(c, ss) for c, ss in cells.items()]
    dry = DryRunner(preset)
    for t in tasks:
        t.argv = task_argv(args, ap, t.cell)
        again = build_specs(ap.parse_args(t.argv[1:]))
        if again != t.specs:
            raise HarnessError("internal: the task line %s gives the jobs %s, not %s" % (
                " ".join(t.argv), [s.name for s in again], [s.name for s in t.specs]))
        dry.trace = []
        mvs_backends.share_workspaces(dry, t.specs)  # as the task's own run will
        for s in t.specs:
            t.job_steps[s] = {name: os.path.basename(d) for name, d in dry.run_steps(s).items()}
        seen = set()
        for kind, key, folder in dry.trace:
            if folder not in seen:
                seen.add(folder)
                t.steps.append((kind, key, folder))
    return tasks, dry


def finished(folder):
    return os.path.exists(os.path.join(folder, "step.json"))


def job_folder(spec):
    return os.path.join(spec.scene_title, "%s-%s" % (spec.planner, spec.config))


def job_done(run_dir, cache_dir, rel, steps):
    """Whether a job's folder holds this run's result: its job.json names the step folders
    the run resolved, and each is finished."""
    try:
        with open(os.path.join(run_dir, rel, "job.json")) as f:
            got = json.load(f).get("steps")
    except (OSError, ValueError):
        return False
    return got == steps and all(finished(os.path.join(cache_dir, d)) for d in steps.values())


# ---------------------------------------------------------------------- resources
def cache_measurements(cache_dir):
    """{kind: [(key, peak RSS MB, CPUs kept busy, where)]} of the cache's finished steps."""
    out = {}
    for sj in glob.glob(os.path.join(cache_dir, "*", "step.json")):
        try:
            with open(sj) as f:
                rec = json.load(f)
        except (OSError, ValueError):
            continue
        d = os.path.dirname(sj)
        peak, cpus = rec.get("peak_rss_mb"), None
        if rec.get("cpu_s") is not None and rec.get("seconds"):
            cpus = rec["cpu_s"] / rec["seconds"]
        for name in ("mvs.json", "fuse.json"):  # the MVS's own record of its peak
            p = os.path.join(d, name)
            if os.path.exists(p):
                try:
                    with open(p) as f:
                        m = json.load(f)
                    mem, t = m.get("memory", {}), m.get("timings_s", {})
                    peak = max(peak or 0, mem.get("peak_rss_mb") or m.get("peak_rss_mb") or 0) or None
                    if cpus is None and t.get("cpu") and t.get("total"):
                        cpus = t["cpu"] / t["total"]
                except (OSError, ValueError, AttributeError):
                    pass
        if peak:
            out.setdefault(rec.get("kind"), []).append((rec.get("key"), peak, cpus, os.path.relpath(d, cache_dir)))
    return out


def step_need(kind, key, preset_name, measured):
    """What one step needs: {"peak_rss_mb", "cpus", "source"}. The largest peak RSS of the
    cache's finished steps of the same kind and key (any binary), else of the same kind on
    the same scene, else MEASURED's figure for the kind at this preset, else that of any
    finished step of the kind, else FALLBACK. CPUs: the most those steps kept busy (CPU over
    wall seconds, rounded up), at least MEASURED's figure."""
    found = measured.get(kind, [])
    scene = key.get("scene") if isinstance(key, dict) else None
    table = MEASURED.get((kind, preset_name))
    tiers = [("same kind and key", lambda k: k == key),
             ("same kind and scene", lambda k: scene is not None and isinstance(k, dict) and k.get("scene") == scene),
             ("table", None), ("same kind", lambda k: True)]
    for how, pick in tiers:
        if pick is None:
            if table:
                return dict(table, source="the project's figure: " + table["source"])
            continue
        hits = [m for m in found if pick(m[0])]
        if hits:
            top = max(hits, key=lambda m: m[1])
            busy = max((m[2] or 1) for m in hits)
            return {"peak_rss_mb": top[1], "cpus": max((table or FALLBACK)["cpus"], math.ceil(busy - 0.25)),
                    "source": "measured (%s): cache/%s" % (how, top[3])}
    return dict(FALLBACK)


def request(steps, preset_name, measured):
    """The Slurm request of an array whose tasks run these steps: the CPUs and memory of the
    most demanding step kind. -> {"cpus", "mem_mb", "by_kind": {kind: need}}."""
    by_kind = {}
    for kind, key, _ in steps:
        need = step_need(kind, key, preset_name, measured)
        if kind not in by_kind or need["peak_rss_mb"] > by_kind[kind]["peak_rss_mb"]:
            by_kind[kind] = need
    if not by_kind:
        return {"cpus": 1, "mem_mb": 1024, "by_kind": {}}
    peak = max(n["peak_rss_mb"] for n in by_kind.values())
    return {"cpus": max(n["cpus"] for n in by_kind.values()),
            "mem_mb": max(512, int(math.ceil(peak * MEMORY_MARGIN / 256.0)) * 256), "by_kind": by_kind}


# ---------------------------------------------------------------------- emit
def array_spec(indices):
    """Slurm's --array value for 1-based indices: 1-6, or 2,5,7."""
    if indices == list(range(indices[0], indices[-1] + 1)):
        return "%d-%d" % (indices[0], indices[-1]) if len(indices) > 1 else str(indices[0])
    return ",".join(str(i) for i in indices)


def slurm_script(name, run_dir, list_name, indices, req, cwd):
    lines = ["#!/bin/bash",
             "#SBATCH --job-name=%s" % name]
    if indices is not None:
        lines.append("#SBATCH --array=%s" % array_spec(indices))
    lines += ["#SBATCH --cpus-per-task=%d" % req["cpus"],
              "#SBATCH --mem=%dM" % req["mem_mb"],
              "#SBATCH --output=%s" % os.path.join(run_dir, "logs", "slurm-%A_%a.out" if indices else "slurm-%j.out"),
              "#SBATCH --chdir=%s" % cwd]
    for kind, need in sorted(req.get("by_kind", {}).items()):
        lines.append("# %s: %.0f MB peak RSS, %d CPU(s): %s" % (kind, need["peak_rss_mb"], need["cpus"],
                                                                 need["source"]))
    if req.get("by_kind"):
        lines.append("# The request: the most demanding step, its peak RSS x %g. Partition, account and time "
                     "limit: sbatch's own (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT)." % MEMORY_MARGIN)
    task_args = [TASK, run_dir, list_name] + (['"$SLURM_ARRAY_TASK_ID"'] if indices is not None else [])
    lines += ["exec " + " ".join(a if a.startswith('"') else shlex.quote(a) for a in task_args), ""]
    return "\n".join(lines)


def shared_tasks(tasks, args, ap):
    """The first array: the unfinished steps that several tasks read, each computed by the
    first task that reads it, stopped after the deepest such step's stage.
    -> [{"line", "stage", "steps", "folders" (the shared ones)}]."""
    users = {}
    for i, t in enumerate(tasks):
        for _, _, folder in t.steps:
            users.setdefault(folder, []).append(i)
    prep = {}  # task index -> deepest stage of the shared steps it computes
    for i, t in enumerate(tasks):
        for step_kind, _, folder in t.steps:
            if len(users[folder]) > 1 and users[folder][0] == i and not finished(folder):
                stage = STAGE_OF.get(step_kind, "mvs")
                prep[i] = max(stage, prep.get(i, stage), key=STAGES.index)
    shared = []
    for i in sorted(prep):
        t, stage = tasks[i], prep[i]
        argv = task_argv(args, ap, t.cell, {"stop_after": stage, "no_coverage": True},
                         run_id=os.path.join(args.run_id, ".shared"))
        steps = [s for s in t.steps if STAGES.index(STAGE_OF.get(s[0], "mvs")) <= STAGES.index(stage)]
        shared.append({"line": command_line(argv), "stage": stage, "steps": steps,
                       "folders": [os.path.basename(f) for _, _, f in steps if len(users[f]) > 1]})
    return shared


def emit(specs, args, run_dir, kind, ap, build_specs):
    """Writes the task lists, the manifest and the scripts of a run for Slurm or GNU
    parallel; with args.submit, submits them (Slurm). Prints what to run (or the job ids)."""
    preset = presets.preset(args.preset)
    if args.submit:
        check_not_queued(os.path.abspath(run_dir))
    tasks, dry = plan_tasks(specs, args, ap, preset, build_specs)
    cache_dir = dry.cache_dir
    run_dir = os.path.abspath(run_dir)
    cdir = os.path.join(run_dir, "cluster")
    shared = shared_tasks(tasks, args, ap)
    pending = [i for i, t in enumerate(tasks)
               if not all(job_done(run_dir, cache_dir, job_folder(s), t.job_steps[s]) for s in t.specs)]
    measured = cache_measurements(cache_dir)
    req_jobs = request([s for i in pending for s in tasks[i].steps], preset["name"], measured)
    req_shared = request([s for p in shared for s in p["steps"]], preset["name"], measured)
    collect = [COLLECT, run_dir] + (["--no-history"] if args.no_history else [])
    cwd = os.getcwd()
    manifest = {
        "format_version": 1, "run_id": args.run_id, "run_dir": run_dir, "kind": kind, "cwd": cwd,
        "binary": os.path.abspath(util.OFFSITE), "binary_sha256": dry.binary_hash, "revision": dry.revision,
        "cache": os.path.abspath(cache_dir),
        "preset": preset["name"], "emitted_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "tasks": [{"index": i + 1, "line": command_line(t.argv), "pending": i in pending,
                   "jobs": [{"name": s.name, "folder": job_folder(s), "steps": t.job_steps[s]} for s in t.specs]}
                  for i, t in enumerate(tasks)],
        "shared": [{"index": n + 1, "line": p["line"], "stage": p["stage"], "folders": p["folders"]}
                   for n, p in enumerate(shared)],
        "collect": " ".join(shlex.quote(a) for a in collect),
        "requests": {"jobs": req_jobs, "shared": req_shared},
    }
    os.makedirs(os.path.join(run_dir, "logs"), exist_ok=True)
    os.makedirs(os.path.join(cdir, "tasks"), exist_ok=True)
    util.write_atomic(os.path.join(run_dir, "jobs.txt"), "".join(t["line"] + "\n" for t in manifest["tasks"]))
    util.write_atomic(os.path.join(cdir, "shared.txt"), "".join(p["line"] + "\n" for p in manifest["shared"]))
    util.write_json(os.path.join(cdir, "manifest.json"), manifest)
    name = "offsite-%s" % args.run_id
    scripts = {
        "jobs": os.path.join(run_dir, "slurm.sh"),
        "shared": os.path.join(cdir, "slurm-shared.sh"),
        "collect": os.path.join(cdir, "slurm-collect.sh"),
    }
    pend = [i + 1 for i in pending]
    # With every task finished, the array script still runs them all (each reuses its steps).
    texts = {"jobs": slurm_script(name, run_dir, "jobs", pend or list(range(1, len(tasks) + 1)),
                                  req_jobs if pend else request([s for t in tasks for s in t.steps], preset["name"],
                                                                measured), cwd),
             "shared": slurm_script(name + "-shared", run_dir, "shared", list(range(1, len(shared) + 1)),
                                    req_shared, cwd) if shared else None,
             "collect": slurm_script(name + "-collect", run_dir, "collect", None,
                                     {"cpus": 1, "mem_mb": 1024}, cwd)}
    for k, path in scripts.items():
        if texts[k] is None:  # no first array this time
            if os.path.exists(path):
                os.unlink(path)
            continue
        util.write_atomic(path, texts[k])
        util.make_executable(path)
    submit_sh = ["#!/bin/bash", "# Submits %s: %d task(s) to run, %d of shared steps first, then collect."
                 % (args.run_id, len(pend), len(shared)), "set -euo pipefail"]
    dep = ""
    if shared:
        submit_sh.append("shared=$(sbatch --parsable %s)" % shlex.quote(scripts["shared"]))
        dep = "--dependency=afterany:${shared%%;*} "
    if pend:
        submit_sh.append("jobs=$(sbatch --parsable %s%s)" % (dep, shlex.quote(scripts["jobs"])))
        dep = "--dependency=afterany:${jobs%%;*} "
    submit_sh.append("sbatch --parsable %s%s" % (dep, shlex.quote(scripts["collect"])))
    util.write_atomic(os.path.join(cdir, "submit.sh"), "\n".join(submit_sh) + "\n")
    n_par = args.jobs if args.jobs > 1 else 2
    par = []
    if shared:
        par.append("parallel --jobs %d %s %s shared ::: %s" % (n_par, shlex.quote(TASK), shlex.quote(run_dir),
                                                             " ".join(str(i) for i in range(1, len(shared) + 1))))
    if pend:
        par.append("parallel --jobs %d %s %s jobs ::: %s" % (n_par, shlex.quote(TASK), shlex.quote(run_dir),
                                                           " ".join(str(i) for i in pend)))
    # Each array runs whatever the one before left (a failed task's jobs are reported by collect).
    par_line = "; ".join(par + ["%s %s collect" % (shlex.quote(TASK), shlex.quote(run_dir))])
    util.write_atomic(os.path.join(cdir, "parallel.sh"), "#!/bin/bash\n" + par_line + "\n")
    log("%d job(s) in %d task(s), %d to run; %d task(s) of shared steps first; %s" % (
        len(specs), len(tasks), len(pend), len(shared), os.path.join(cdir, "manifest.json")))
    if kind == "parallel":
        print(par_line)
        return 0
    if not args.submit:
        print("bash %s" % shlex.quote(os.path.join(cdir, "submit.sh")))
        return 0
    ids = submit(run_dir, scripts, bool(shared), bool(pend))
    print(json.dumps(ids))
    sys.stdout.flush()
    if args.wait:
        return wait(run_dir, ids["collect"])
    return 0


# ---------------------------------------------------------------------- Slurm
def sbatch(argv):
    if not shutil.which("sbatch"):
        raise HarnessError("--submit: `sbatch` is not on PATH (a Slurm client is needed: Debian's slurm-client; "
                           "scripts/cluster-up starts a local test cluster)")
    r = subprocess.run(["sbatch", "--parsable"] + argv, capture_output=True, text=True)
    if r.returncode != 0:
        raise HarnessError("sbatch %s failed (exit %d): %s" % (" ".join(argv), r.returncode, r.stderr.strip()))
    return r.stdout.strip().split(";")[0]


def check_not_queued(run_dir):
    """--submit while the run's last submission is still queued would run its tasks twice."""
    subs = os.path.join(run_dir, "cluster", "submissions.txt")
    if not os.path.exists(subs):
        return
    if not shutil.which("squeue"):
        raise HarnessError("--submit: `squeue` is not on PATH (a Slurm client is needed: Debian's slurm-client)")
    with open(subs) as f:
        last = f.read().splitlines()[-1:]
    queued = [i for line in last for i in json.loads(line.split(" ", 1)[1]).values() if in_queue(i)]
    if queued:
        raise HarnessError("--submit: the run's last submission is still queued (job %s): wait for it, or scancel "
                           "it first" % ", ".join(queued))


def submit(run_dir, scripts, has_shared, has_jobs):
    """sbatch the arrays: shared steps, then the tasks (afterany: a task whose shared step
    failed computes it again and reports the failure itself), then collect (afterany)."""
    ids, dep = {}, []
    if has_shared:
        ids["shared"] = sbatch([scripts["shared"]])
        dep = ["--dependency=afterany:%s" % ids["shared"]]
    if has_jobs:
        ids["jobs"] = sbatch(dep + [scripts["jobs"]])
        dep = ["--dependency=afterany:%s" % ids["jobs"]]
    ids["collect"] = sbatch(dep + [scripts["collect"]])
    with open(os.path.join(run_dir, "cluster", "submissions.txt"), "a") as f:
        f.write("%s %s\n" % (time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), json.dumps(ids)))
    log("submitted: %s; follow with squeue, logs in %s" % (
        ", ".join("%s job %s" % kv for kv in ids.items()), os.path.join(run_dir, "logs")))
    return ids


def in_queue(job_id, tries=30, pause_s=2.0):
    """Whether Slurm still has the job pending or running. squeue failing otherwise than on
    an unknown job id (slurmctld busy: a timeout) is tried again, then an error."""
    for _ in range(tries):
        r = subprocess.run(["squeue", "-h", "-j", str(job_id), "-o", "%T"], capture_output=True, text=True)
        if r.returncode == 0:
            return bool(r.stdout.strip())
        if "Invalid job id" in r.stderr:
            return False
        time.sleep(pause_s)
    raise HarnessError("squeue -j %s failed %d times: %s" % (job_id, tries, r.stderr.strip()))


def wait(run_dir, collect_id, poll_s=2.0):
    """Waits for the collect job; prints the summary table; collect's exit code."""
    while in_queue(collect_id):
        time.sleep(poll_s)
    status = read_status(run_dir, "collect", None)
    if not status or status.get("exit") is None:
        raise HarnessError("the collect job %s ended without a result (cancelled?): see %s" % (
            collect_id, os.path.join(run_dir, "logs")))
    p = os.path.join(run_dir, "summary.json")
    if os.path.exists(p):
        sys.stdout.write(summary.markdown_table(util.read_json(p)["rows"]))
    return status["exit"]


# ---------------------------------------------------------------------- a task
def status_path(run_dir, list_name, index):
    return os.path.join(run_dir, "cluster", "tasks", "%s.json" % task_name(list_name, index))


def log_path(run_dir, list_name, index):
    return os.path.join(run_dir, "logs", "%s.log" % task_name(list_name, index))


def task_name(list_name, index):
    return list_name if index is None else "%s-%d" % (list_name, index)


def read_status(run_dir, list_name, index):
    try:
        with open(status_path(run_dir, list_name, index)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def run_task(run_dir, list_name, index):
    """Runs one task of a run's list (jobs, shared: line `index`; collect) with its output
    appended to logs/<list>-<index>.log and its state in cluster/tasks/<list>-<index>.json.
    Refuses when the offsite binary is not the one the run was emitted with."""
    manifest = util.read_json(os.path.join(run_dir, "cluster", "manifest.json"))
    if list_name == "collect":
        line = manifest["collect"]
    else:
        entries = manifest["tasks" if list_name == "jobs" else "shared"]
        if not 1 <= index <= len(entries):
            raise HarnessError("%s: no %s task %d (1 to %d)" % (run_dir, list_name, index, len(entries)))
        line = entries[index - 1]["line"]
    logp, statp = log_path(run_dir, list_name, index), status_path(run_dir, list_name, index)
    os.makedirs(os.path.dirname(logp), exist_ok=True)
    os.makedirs(os.path.dirname(statp), exist_ok=True)
    state = {"task": task_name(list_name, index), "log": logp, "host": socket.gethostname(), "pid": os.getpid(),
             "slurm_job": os.environ.get("SLURM_JOB_ID"), "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                                   time.gmtime())}
    t0 = time.time()
    state["started_s"] = round(t0, 3)

    def record(**kw):
        state.update(kw, seconds=round(time.time() - t0, 1))
        if state["state"] != "running":
            state["finished_s"] = round(time.time(), 3)
        util.write_json(statp, state)

    with open(logp, "a") as logf:
        logf.write("== %s, %s on %s%s\n$ %s\n" % (
            state["task"], state["started_utc"], state["host"],
            ", Slurm job %s" % state["slurm_job"] if state["slurm_job"] else "", line))
        logf.flush()
        if list_name != "collect" and util.sha256_file(manifest["binary"]) != manifest["binary_sha256"]:
            msg = ("error: %s is not the binary this run was emitted with (its code is in every cache key); "
                   "emit the run again\n" % manifest["binary"])
            logf.write(msg)
            record(state="failed", exit=1, error=msg.strip())
            sys.stderr.write(msg)
            return 1
        record(state="running")
        child = subprocess.Popen(["bash", "-c", line], stdout=logf, stderr=subprocess.STDOUT, cwd=manifest["cwd"],
                                 start_new_session=False)

        signals = []

        def stop(signum, _frame):  # scancel: pass it on; the wait below returns when the child ends
            signals.append(signum)
            try:
                child.send_signal(signum)
            except OSError:
                pass

        signal.signal(signal.SIGTERM, stop)
        signal.signal(signal.SIGINT, stop)
        rc = child.wait()
    if signals or rc < 0:  # scancel signals the child too, which may end before we hear of it
        signum = signals[0] if signals else -rc
        rc = 128 + signum
        record(state="killed", exit=rc, signal=signum)
        log("%s: killed by signal %d; log %s" % (state["task"], signum, logp))
        return rc
    record(state="done" if rc == 0 else "failed", exit=rc)
    log("%s: %s (exit %d) in %.0f s; log %s" % (state["task"], state["state"], rc, state["seconds"], logp))
    return rc


def task_main(argv=None):
    ap = argparse.ArgumentParser(prog="task", description=(
        "Runs one task of a cluster run emitted by run_benchmark --emit: line N of jobs.txt "
        "(jobs N) or of cluster/shared.txt (shared N), or the run's collect (collect), with its "
        "output in RUN_DIR/logs/ and its state in RUN_DIR/cluster/tasks/."))
    ap.add_argument("run_dir", metavar="RUN_DIR")
    ap.add_argument("list", choices=["jobs", "shared", "collect"])
    ap.add_argument("index", nargs="?", type=int, metavar="N")
    args = ap.parse_args(argv)
    try:
        if args.list != "collect" and args.index is None:
            raise HarnessError("task %s: give the task's number N" % args.list)
        return run_task(os.path.abspath(args.run_dir), args.list, None if args.list == "collect" else args.index)
    except HarnessError as e:
        sys.stderr.write("error: %s\n" % e)
        return 1


# ---------------------------------------------------------------------- collect
def missing_jobs(run_dir, manifest):
    """The manifest's jobs whose folder does not hold this run's result, each
    {"job", "error", "log", "task"} saying what became of its task."""
    cache_dir = manifest["cache"]
    out = []
    for t in manifest["tasks"]:
        for j in t["jobs"]:
            if job_done(run_dir, cache_dir, j["folder"], j["steps"]):
                continue
            st = read_status(run_dir, "jobs", t["index"])
            logp = log_path(run_dir, "jobs", t["index"])
            if st is None:
                what = "its task (jobs %d) has not run" % t["index"]
            elif st.get("state") == "running":
                what = "its task (jobs %d) started %s on %s and did not finish (killed, or still running)" % (
                    t["index"], st.get("started_utc"), st.get("host"))
            elif st.get("state") == "killed":
                what = "its task (jobs %d) was killed (signal %s)" % (t["index"], st.get("signal"))
            elif st.get("exit"):
                what = "its task (jobs %d) failed (exit %s)%s" % (t["index"], st.get("exit"),
                                                                  failure_lines(logp, j["name"]))
            else:
                what = "its task (jobs %d) finished but the job's folder does not hold this run's steps" % t["index"]
            out.append({"job": j["name"], "error": "%s; log %s" % (what, logp), "log": logp,
                        "task": "jobs-%d" % t["index"]})
    return out


def failure_lines(logp, job_name):
    """': <why>' from a task's log: the harness's FAILED line of the job and the step's
    error line, of the last attempt."""
    try:
        with open(logp) as f:
            text = f.read()
    except OSError:
        return ""
    last = text.rsplit("\n== ", 1)[-1].splitlines()
    for n, l in enumerate(last):
        m = re.search(r"job %s FAILED(?: \(internal\))?: (.*)" % re.escape(job_name), l)
        if m:
            more = last[n + 1].strip() if n + 1 < len(last) and last[n + 1].startswith("    ") else ""
            return ": " + m.group(1) + (" " + more if more else "")
    return ""


def manifest_of(run_dir):
    p = os.path.join(run_dir, "cluster", "manifest.json")
    return util.read_json(p) if os.path.exists(p) else None
