"""Rows, tables and reports from finished job folders.

Every figure a report shows is read from the files the stages wrote (plan.json,
metrics.json, step.json); nothing is computed here but the layout and the best-of-column
marks.
"""
import html
import json
import os
import time

from . import util
from .jobs import JobSpec


def _get(d, path, default=None):
    cur = d
    for k in path.split("."):
        if isinstance(cur, dict) and k in cur:
            cur = cur[k]
        elif isinstance(cur, list) and k.isdigit() and int(k) < len(cur):
            cur = cur[int(k)]
        else:
            return default
    return cur


def _load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _step_seconds(job_dir, step):
    s = _load(os.path.join(job_dir, step, "step.json"))
    return s.get("seconds") if s else None


def job_row(job_dir):
    """One summary row for a finished (or partly finished) job folder."""
    job = _load(os.path.join(job_dir, "job.json")) or {}
    spec = job.get("spec", {})
    plan = _load(os.path.join(job_dir, "plan", "plan.json")) or {}
    metrics = _load(os.path.join(job_dir, "evaluate", "metrics.json")) or {}
    row = {
        "job": os.path.relpath(job_dir, os.path.dirname(os.path.dirname(job_dir))),
        "scene": spec.get("scene_name") or spec.get("scene"),
        "planner": JobSpec(**spec).label if spec else None,
        "heights": spec.get("heights", "truth"),
        "config": JobSpec(**spec).config if spec else os.path.basename(job_dir),
        "detail": spec.get("detail"),
        "height_noise": spec.get("height_noise"),
        "seed": spec.get("seed"),
        "views": _get(plan, "counts.selected_views"),
        "path_m": _get(plan, "path.length_m"),
        "flight_time_s": _get(plan, "flight_time.total_s"),
        "H": _get(plan, "final.H"),
        "err90": _get(metrics, "error.percentiles_m.90"),
        "err95": _get(metrics, "error.percentiles_m.95"),
        "avgd": _get(metrics, "average_distance_m"),
        "thresholds": list(metrics.get("thresholds_m", [])) if metrics else [],
        "completeness": list(_get(metrics, "completeness.completeness", [])) if metrics else [],
        "fscore": [t.get("fscore") for t in metrics.get("tanks_and_temples", [])] if metrics else [],
        "time_s": {s: _step_seconds(job_dir, s) for s in ("proxy", "plan", "render", "mvs", "evaluate")},
        "status": "done" if metrics else ("planned" if plan else "incomplete"),
        "pictures": {
            "plan": os.path.join("picture", "plan.png"),
            "error": os.path.join("evaluate", "error.png"),
            "completeness": os.path.join("evaluate", "completeness.png"),
            "cdf": os.path.join("evaluate", "cdf.png"),
        },
    }
    return row


# Columns of the paper's Tables 6/7 plus times: (key, title, lower-is-better, format).
def columns(rows):
    cols = [("views", "Views", True, "%d"), ("path_m", "Path (m)", True, "%.0f"),
            ("flight_time_s", "Flight (min)", True, "min"),
            ("err90", "Err 90% (m)", True, "%.3f"), ("err95", "Err 95% (m)", True, "%.3f")]
    n = max([len(r["completeness"]) for r in rows] + [0])
    thresholds = next((r["thresholds"] for r in rows if r["thresholds"]), [])
    for i in range(n):
        t = thresholds[i] if i < len(thresholds) else None
        cols.append(("completeness.%d" % i, "Comp <%s m (%%)" % ("%g" % t if t else "?"), False, "pct"))
    cols.append(("avgd", "AvgD (m)", True, "%.3f"))
    for s in ("plan", "render", "mvs", "evaluate"):
        cols.append(("time_s.%s" % s, "t %s (s)" % s, True, "%.1f"))
    return cols


def _val(row, key):
    if "." in key:
        a, b = key.split(".", 1)
        v = row.get(a)
        if isinstance(v, list):
            i = int(b)
            return v[i] if i < len(v) else None
        if isinstance(v, dict):
            return v.get(b)
        return None
    return row.get(key)


def _fmt(v, f):
    if v is None:
        return "-"
    if f == "pct":
        return "%.2f" % (100 * v)
    if f == "min":
        return "%.1f" % (v / 60.0)
    if f == "%d":
        return "%d" % v
    return f % v


def best_marks(rows, cols):
    """For each column and scene, the row indices holding the best value."""
    marks = set()
    scenes = sorted(set(r["scene"] for r in rows if r["scene"]))
    for scene in scenes:
        idx = [i for i, r in enumerate(rows) if r["scene"] == scene]
        if len(idx) < 2:
            continue
        for key, _, lower, _ in cols:
            if key.startswith("time_s"):
                continue
            vals = [(i, _val(rows[i], key)) for i in idx if _val(rows[i], key) is not None]
            if len(vals) < 2:
                continue
            best = min(v for _, v in vals) if lower else max(v for _, v in vals)
            for i, v in vals:
                if v == best:
                    marks.add((i, key))
    return marks


def markdown_table(rows):
    cols = columns(rows)
    marks = best_marks(rows, cols)
    head = "| Scene | Planner | Config | " + " | ".join(c[1] for c in cols) + " |"
    sep = "|" + "---|" * (3 + len(cols))
    lines = [head, sep]
    for i, r in enumerate(rows):
        cells = []
        for key, _, _, f in cols:
            s = _fmt(_val(r, key), f)
            cells.append("**%s**" % s if (i, key) in marks else s)
        lines.append("| %s | %s | %s | %s |" % (r["scene"], r["planner"], r["config"], " | ".join(cells)))
    return "\n".join(lines) + "\n"


def _resolution_note(meta):
    """The preset's image and MVS resolution, as the reports state it (None without a preset)."""
    pr = meta.get("preset", {})
    if not pr.get("width"):
        return None
    return ("Images rendered at %d x %d; the built-in MVS reconstructs them at a longer side of %d px "
            "with %d source views per image." % (pr["width"], pr["height"], pr.get("mvs_max_image_size", 0),
                                                 pr.get("mvs_num_sources", 0)))


def write_summary(run_dir, rows, meta):
    """summary.json, summary.md and report.html in run_dir."""
    md = ["# offsite benchmark: %s" % os.path.basename(run_dir), ""]
    md.append("Revision %s, preset `%s`, %s. Best value per scene and column in bold "
              "(lower is better except completeness)." % (meta.get("revision"), meta.get("preset", {}).get("name"),
                                                         meta.get("date")))
    th = meta.get("preset", {}).get("thresholds_m")
    if th:
        md.append("Completeness thresholds: %s m (the paper's 0.02/0.05/0.075 m scaled by %.2f, "
                  "the ratio of the paper's ground sample distance to this preset's)." % (
                      ", ".join("%g" % t for t in th), meta["preset"].get("threshold_scale", 1)))
    if _resolution_note(meta):
        md.append(_resolution_note(meta))
    failed = meta.get("failed", [])
    if failed:
        md.append("")
        md.append("**%d job(s) failed:** %s" % (len(failed), ", ".join(f["job"] for f in failed)))
    md += ["", markdown_table(rows)]
    util.write_atomic(os.path.join(run_dir, "summary.md"), "\n".join(md))
    util.write_json(os.path.join(run_dir, "summary.json"), {"format_version": 1, "meta": meta, "rows": rows})
    util.write_atomic(os.path.join(run_dir, "report.html"), html_report(run_dir, rows, meta))


def html_report(run_dir, rows, meta):
    cols = columns(rows)
    marks = best_marks(rows, cols)
    e = html.escape
    out = ["<!doctype html><html><head><meta charset='utf-8'><title>offsite %s</title>" % e(os.path.basename(run_dir)),
           "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
           "td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}th{background:#eee}"
           "td.l{text-align:left}b{color:#060}.bad{background:#fdd}img{max-width:420px;margin:4px;"
           "border:1px solid #ddd}figure{display:inline-block;margin:0}</style></head><body>",
           "<h1>offsite benchmark: %s</h1>" % e(os.path.basename(run_dir)),
           "<p>Revision %s &middot; preset %s &middot; %s</p>" % (
               e(str(meta.get("revision"))), e(str(meta.get("preset", {}).get("name"))), e(str(meta.get("date"))))]
    th = meta.get("preset", {}).get("thresholds_m")
    if th:
        out.append("<p>Completeness thresholds: %s m (paper thresholds scaled to this preset's GSD).</p>"
                   % e(", ".join("%g" % t for t in th)))
    if _resolution_note(meta):
        out.append("<p>%s</p>" % e(_resolution_note(meta)))
    for f in meta.get("failed", []):
        out.append("<p class='bad'>Failed: %s: <pre>%s</pre></p>" % (e(f["job"]), e(f["error"][-1500:])))
    out.append("<table><tr><th>Scene</th><th>Planner</th><th>Config</th>%s</tr>" %
               "".join("<th>%s</th>" % e(c[1]) for c in cols))
    for i, r in enumerate(rows):
        cells = []
        for key, _, _, f in cols:
            s = e(_fmt(_val(r, key), f))
            cells.append("<td>%s</td>" % ("<b>%s</b>" % s if (i, key) in marks else s))
        out.append("<tr><td class='l'>%s</td><td class='l'>%s</td><td class='l'>%s</td>%s</tr>" % (
            e(str(r["scene"])), e(str(r["planner"])), e(str(r["config"])), "".join(cells)))
    out.append("</table>")
    for r in rows:
        out.append("<h2>%s</h2><div>" % e(r["job"]))
        job_dir = os.path.join(run_dir, r["job"])
        for title, rel in r["pictures"].items():
            if os.path.exists(os.path.join(job_dir, rel)):
                src = os.path.join(r["job"], rel)
                out.append("<figure><a href='%s'><img src='%s' alt='%s'></a><figcaption>%s</figcaption></figure>"
                           % (e(src), e(src), e(title), e(title)))
        out.append("</div>")
    out.append("<p>Generated %s by scripts/run_benchmark.</p></body></html>" % e(time.strftime("%Y-%m-%d %H:%M")))
    return "\n".join(out)
