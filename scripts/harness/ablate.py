"""The paper's ablations: height noise (Table 4), footprint detail (Table 3), two-step (Table 5)."""
import argparse
import os
import statistics
import sys

from . import cli, jobs, plots, presets, summary, util
from .util import HarnessError, log

KINDS = {
    "height-noise": "views and quality against height noise E_r (paper Table 4)",
    "footprint-detail": "bbox vs hull vs detailed footprints (paper Table 3)",
    "two-step": "MaxiMin without step 2 (min-only) vs both steps (paper Table 5)",
}


def _mean_std(vals):
    vals = [v for v in vals if v is not None]
    if not vals:
        return None, None
    return statistics.mean(vals), (statistics.stdev(vals) if len(vals) > 1 else 0.0)


def _fmt(m, s, f="%.3f"):
    if m is None:
        return "-"
    return (f + " ± " + f) % (m, s)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="ablate", description="Ablations: " + "; ".join(
        "%s: %s" % kv for kv in KINDS.items()))
    ap.add_argument("kind", choices=sorted(KINDS))
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--noise-levels", default="0,0.05,0.10,0.15", help="height-noise: E_r values")
    ap.add_argument("--seeds", default="0,1,2,3", help="seeds (height-noise: 4 by default)")
    ap.add_argument("--stop-after", default="evaluate", choices=["plan", "evaluate"],
                    help="plan: planning figures only (fast); evaluate: the whole loop (default)")
    cli.add_common_args(ap)
    args = ap.parse_args(argv)
    try:
        preset = presets.preset(args.preset)
        util.ensure_built(args.no_setup)
        specs = []
        seeds = cli.parse_list(args.seeds, int)
        for scene in args.scenes:
            named = dict(scene=scene, scene_name=cli.scene_name_of(scene))
            if args.kind == "height-noise":
                for e in cli.parse_list(args.noise_levels, float):
                    for s in seeds:
                        specs.append(jobs.JobSpec(**named, planner="offsite", height_noise=e, seed=s,
                                                  preset=args.preset, mvs=args.mvs, stop_after=args.stop_after))
            elif args.kind == "footprint-detail":
                for d in jobs.DETAILS:
                    specs.append(jobs.JobSpec(**named, planner="offsite", detail=d, seed=seeds[0],
                                              preset=args.preset, mvs=args.mvs, stop_after=args.stop_after))
            else:
                for p in ("min-only", "offsite"):
                    specs.append(jobs.JobSpec(**named, planner=p, seed=seeds[0], preset=args.preset,
                                              mvs=args.mvs, stop_after=args.stop_after))
        run_id = args.run_id or "ablations/%s-%s-%s" % (args.kind, "+".join(jobs.scene_label(s) for s in args.scenes),
                                                  args.preset)
        run_dir = os.path.join(util.RESULTS, run_id)
        rows, meta = cli.run_specs(specs, preset, run_dir, args.jobs, not args.no_history, run_id)
        write_ablation(args.kind, run_dir, rows, meta, args)
        return 1 if meta["failed"] else 0
    except HarnessError as e:
        sys.stderr.write("error: %s\n" % e)
        return 1


def _plan_figure(job_dir_rel, run_dir, key):
    plan = summary._load(os.path.join(run_dir, job_dir_rel, "plan", "plan.json")) or {}
    return summary._get(plan, key)


def write_ablation(kind, run_dir, rows, meta, args):
    md = ["# Ablation: %s" % kind, "", KINDS[kind] + ".", "",
          "Scenes: %s; preset `%s`; revision %s." % (", ".join(args.scenes), meta["preset"]["name"], meta["revision"]), ""]
    out = {"format_version": 1, "kind": kind, "meta": meta, "groups": []}
    for scene in args.scenes:
        title = jobs.scene_label(scene)
        srows = [r for r in rows if r["scene"] == title]
        if kind == "height-noise":
            levels = sorted(set(r["height_noise"] for r in srows))
            md += ["## %s" % scene, "",
                   "| E_r | runs | views | path (m) | Comp[0] (%) | Comp[1] (%) | Err90 (m) |", "|---|---|---|---|---|---|---|"]
            v_ms, c_ms = [], []
            base_views = None
            for e in levels:
                g = [r for r in srows if r["height_noise"] == e]
                vm, vs = _mean_std([r["views"] for r in g])
                pm, ps = _mean_std([r["path_m"] for r in g])
                c0 = _mean_std([r["completeness"][0] * 100 if r["completeness"] else None for r in g])
                c1 = _mean_std([r["completeness"][1] * 100 if len(r["completeness"]) > 1 else None for r in g])
                em, es = _mean_std([r["err90"] for r in g])
                if e == 0:
                    base_views = vm
                md.append("| %.0f%% | %d | %s | %s | %s | %s | %s |" % (
                    100 * e, len(g), _fmt(vm, vs, "%.1f"), _fmt(pm, ps, "%.0f"), _fmt(*c0, f="%.2f"),
                    _fmt(*c1, f="%.2f"), _fmt(em, es)))
                out["groups"].append({"scene": scene, "height_noise": e, "runs": len(g), "views_mean": vm,
                                      "views_std": vs, "path_mean_m": pm, "path_std_m": ps,
                                      "completeness0_mean_pct": c0[0], "completeness0_std_pct": c0[1],
                                      "err90_mean_m": em})
                v_ms.append((vm, vs))
                c_ms.append(c0)
            if base_views:
                md.append("")
                md.append("View count change at the highest E_r: %+.1f%% (the paper: +4%% at 15%%)." % (
                    100 * (v_ms[-1][0] - base_views) / base_views))
            png = os.path.join(run_dir, "height_noise_%s.png" % title)
            series = [("views", [m for m, _ in v_ms], [s for _, s in v_ms])]
            if any(m is not None for m, _ in c_ms):
                series.append(("completeness[0] (%)", [m or 0 for m, _ in c_ms], [s or 0 for _, s in c_ms]))
            plots.errorbar_panels(png, [100 * e for e in levels], series, "E_r (%)", "%s: height noise" % scene)
            md += ["", "![%s](%s)" % (scene, os.path.basename(png)), ""]
        else:
            key = "detail" if kind == "footprint-detail" else "planner"
            md += ["## %s" % scene, ""]
            extra = kind == "two-step"
            md.append("| %s | views | path (m) | %s Comp (%%) | Err90 (m) | AvgD (m) | t plan (s) |" % (
                key, "H(S,U) | R(U) | " if extra else ""))
            md.append("|---|---|---|%s---|---|---|---|" % ("---|---|" if extra else ""))
            groups, vals = [], []
            for r in srows:
                H = _plan_figure(r["job"], run_dir, "final.H")
                R = _plan_figure(r["job"], run_dir, "final.R")
                comp = " / ".join("%.2f" % (100 * c) for c in r["completeness"]) if r["completeness"] else "-"
                md.append("| %s | %s | %s | %s%s | %s | %s | %s |" % (
                    r[key], r["views"], "%.0f" % r["path_m"] if r["path_m"] else "-",
                    ("%s | %s | " % ("%.1f" % H if H is not None else "-", "%.3f" % R if R is not None else "-"))
                    if extra else "", comp, "%.3f" % r["err90"] if r["err90"] is not None else "-",
                    "%.3f" % r["avgd"] if r["avgd"] is not None else "-",
                    "%.2f" % r["time_s"]["plan"] if r["time_s"].get("plan") else "-"))
                groups.append(r[key])
                vals.append(r)
                out["groups"].append({"scene": scene, key: r[key], "views": r["views"], "path_m": r["path_m"],
                                      "H": H, "R": R, "completeness": r["completeness"], "err90": r["err90"],
                                      "avgd": r["avgd"], "time_plan_s": r["time_s"].get("plan")})
            png = os.path.join(run_dir, "%s_%s.png" % (kind.replace("-", "_"), title))
            if vals and vals[0]["completeness"]:
                labels = ["<%g m" % t for t in vals[0]["thresholds"]]
                plots.grouped_bars(png, groups, labels, [[100 * c for c in r["completeness"]] for r in vals],
                                   "completeness (%)", "%s: %s" % (scene, kind))
            else:
                plots.grouped_bars(png, groups, ["views"], [[r["views"]] for r in vals], "views", "%s: %s" % (scene, kind))
            md += ["", "![%s](%s)" % (scene, os.path.basename(png)), ""]
    util.write_atomic(os.path.join(run_dir, "ablation.md"), "\n".join(md) + "\n")
    util.write_json(os.path.join(run_dir, "ablation.json"), out)
    sys.stdout.write("\n".join(md) + "\n")
    log("ablation written to %s" % os.path.join(run_dir, "ablation.md"))
